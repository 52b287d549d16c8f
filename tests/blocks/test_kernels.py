"""The blocks' float kernels against the numpy formulation of the same equations (tests/blocks/oracle.py),
on random states and inputs, to round-off (1e-12 relative)."""

import numpy as np
import pytest

from mwmr_blocks import (
    ControllerParams,
    DisturbanceParams,
    Leader,
    LeaderParams,
    Plant,
    PlantParams,
    RobotParams,
    WheelController,
)

from . import oracle

RTOL = 1e-12
RNG_SEEDS = range(5)
#: a robot other than the default, so that no constant of the defaults hides in a kernel
ROBOT = RobotParams(m=120.0, Iz=60.0, Iw=2.0, R=0.07, L=0.6, l=0.4, lam=0.8, tau_max=30.0)


@pytest.mark.parametrize("method, substeps", [("rk4", 1), ("rk4", 3), ("euler", 2)])
@pytest.mark.parametrize("kind", ["paper", "none", "sinusoid"])
def test_plant_step_equals_oracle(method, substeps, kind):
    params = PlantParams(method=method, substeps=substeps)
    dist = DisturbanceParams(kind=kind, omega=0.7, amplitude=1.3, amplitudes=(0.1, 0.2, -0.3, 0.4),
                             phases=(0.0, 1.0, 2.0, 3.0), offsets=(0.01, -0.02, 0.0, 0.05))
    plant = Plant(ROBOT, params, dist)
    for seed in RNG_SEEDS:
        rng = np.random.default_rng(seed)
        z = rng.normal(size=7)
        tau = rng.normal(scale=40.0, size=4)  # some beyond tau_max: (30) is exercised
        t, dt = rng.uniform(0, 80), rng.uniform(0.001, 0.2)
        new, out, _ = plant.step_values(t, plant.state_from_dict({"z": z, "tau_sat": np.zeros(4)}), tau.tolist(), dt)
        z_ref, tau_sat = oracle.plant_step(ROBOT, params, dist, t, z, tau, dt)
        np.testing.assert_allclose(plant.state_dict(new)["z"], z_ref, rtol=RTOL, atol=RTOL)
        np.testing.assert_allclose(out[14:], tau_sat, rtol=RTOL)
        np.testing.assert_allclose(out[10:14], oracle.disturbance(dist, t + dt), rtol=RTOL, atol=RTOL)


@pytest.mark.parametrize("kind", ["paper", "body-velocity"])
@pytest.mark.parametrize("method, substeps", [("rk4", 1), ("euler", 4)])
def test_leader_step_equals_oracle(kind, method, substeps):
    p = LeaderParams(kind=kind, method=method, substeps=substeps, a=0.7, b=0.4, omega_ref=0.3,
                     v0=(0.1, -0.05, 0.02), v_amp=(0.03, 0.02, 0.01), v_omega=0.5, v_phase=(0.0, 0.4, 1.1))
    leader = Leader(p, ROBOT)
    for seed in RNG_SEEDS:
        rng = np.random.default_rng(seed)
        pose, t, dt = rng.normal(size=3), rng.uniform(0, 80), rng.uniform(0.001, 0.2)
        new, out, _ = leader.step_values(t, leader.state_from_dict({"pose": pose}), [], dt)
        pose_ref, v_ref, w_ref = oracle.leader_step(p, ROBOT, t, pose, dt)
        np.testing.assert_allclose(leader.state_dict(new)["pose"], pose_ref, rtol=RTOL, atol=RTOL)
        np.testing.assert_allclose(out[3:6], v_ref, rtol=RTOL, atol=RTOL)
        np.testing.assert_allclose(out[6:], w_ref, rtol=RTOL, atol=RTOL)


@pytest.mark.parametrize("controller", ["eso-asmc", "smc", "ratsmc"])
@pytest.mark.parametrize("dt", [0.01, 0.25])  # 0.25 s: three sub-steps of the observer and integrals
def test_controller_step_equals_oracle(controller, dt):
    params = ControllerParams(controller=controller, robot=ROBOT)
    ctrl = WheelController(params)
    for seed in RNG_SEEDS:
        rng = np.random.default_rng(seed)
        state = {k: rng.normal(size=v.shape) for k, v in ctrl.state_dict(ctrl.initial_state()).items()}
        if "k2" in state:
            state["k2"], state["k3"] = np.abs(state["k2"]), np.abs(state["k3"])
        w_d, w_d_dot, w = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4)
        new, out, _ = ctrl.step_values(rng.uniform(0, 80), ctrl.state_from_dict(state), [*w_d, *w_d_dot, *w], dt)
        ref_state, ref_out = oracle.controller_step(params, state, w_d, w_d_dot, w, dt)
        np.testing.assert_allclose(out, ref_out, rtol=RTOL, atol=RTOL)
        new = ctrl.state_dict(new)
        assert new.keys() == ref_state.keys()
        for k, v in ref_state.items():
            np.testing.assert_allclose(new[k], v, rtol=RTOL, atol=RTOL, err_msg=k)
