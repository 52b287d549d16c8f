"""ESO and the wheel controllers in closed loop with the plant, against known answers."""

import numpy as np
import pytest

from mwmr_blocks import (
    ControllerParams,
    DisturbanceParams,
    Plant,
    PlantParams,
    WheelController,
)
from mwmr_blocks.controllers import E1, F_HAT, TAU
from mwmr_blocks.kinematics import jacobian_pinv
from mwmr_blocks.plant import WHEELS

H = 0.01
W0 = (0.25, 1.5, 1.5, 0.25)


def closed_loop(controller, w_d, disturbance, T, w0=W0):
    """Controller + plant with constant desired wheel speeds; returns the last controller outputs
    and the plant's wheel speeds."""
    plant = Plant(params=PlantParams(w0=w0), disturbance=disturbance)
    ctrl = WheelController(ControllerParams(controller=controller, w_hat0=w0))
    sp, sc = plant.initial_state(), ctrl.initial_state()
    op = plant.initial_outputs(sp)
    for k in range(int(round(T / H))):
        t = k * H
        inputs = {**{f"w_d{i + 1}": w_d[i] for i in range(4)}, **{f"w_d_dot{i + 1}": 0.0 for i in range(4)},
                  **{w: op[w] for w in WHEELS}}
        sc, oc = ctrl.step(t, sc, inputs, H)
        sp, op = plant.step(t, sp, {k_: oc[k_] for k_ in TAU}, H)
    return oc, np.array([op[w] for w in WHEELS])


def test_eso_estimate_converges_to_constant_disturbance():
    d = np.array([0.3, -0.2, 0.5, -0.4])
    dist = DisturbanceParams(kind="sinusoid", amplitudes=(0, 0, 0, 0), offsets=tuple(d))
    out, _ = closed_loop("eso-asmc", np.array(W0), dist, T=5.0)
    np.testing.assert_allclose([out[k] for k in F_HAT], d, atol=1e-4)


def test_eso_asmc_tracks_a_step():
    # a step of the desired body velocity, mapped to wheels by (2) so that (3) holds
    w_d = np.array(W0) + jacobian_pinv(ControllerParams().robot) @ np.array([0.02, -0.01, 0.01])
    out, w = closed_loop("eso-asmc", w_d, DisturbanceParams(), T=10.0)
    np.testing.assert_allclose(w, w_d, atol=2e-3)
    assert np.abs([out[k] for k in E1]).max() < 2e-3


@pytest.mark.parametrize("controller", ["smc", "ratsmc"])
def test_other_laws_track_without_disturbance(controller):
    w_d = np.array(W0) + 0.1
    _, w = closed_loop(controller, w_d, DisturbanceParams(kind="none"), T=15.0)
    np.testing.assert_allclose(w, w_d, atol=5e-3)


def test_smc_has_no_disturbance_estimate():
    out, _ = closed_loop("smc", np.array(W0), DisturbanceParams(), T=1.0)
    assert all(out[k] == 0.0 for k in F_HAT)


def test_laws_differ_only_in_the_acceleration_command():
    """tau = M_n a + H_n w is applied once, by the block: for SMC at e = 0, s = 0 the command is w_d_dot."""
    ctrl = WheelController(ControllerParams(controller="smc"))
    w = np.array(W0)
    inputs = {**{f"w_d{i + 1}": w[i] for i in range(4)}, **{f"w_d_dot{i + 1}": 0.1 * (i + 1) for i in range(4)},
              **{f"w{i + 1}": w[i] for i in range(4)}}
    _, out = ctrl.step(0.0, ctrl.initial_state(), inputs, H)
    expected = ctrl.M @ (0.1 * np.arange(1, 5)) + ctrl.H @ w
    np.testing.assert_allclose([out[k] for k in TAU], expected, atol=1e-12)


def test_controller_sub_steps_the_observer_no_longer_than_max_substep():
    """A communication step of 0.16 s (the FMU Compliance Checker's default) is integrated in sub-steps of at
    most max_substep: the ESO stays bounded, while one forward-Euler step of 0.16 s is unstable for (33)."""
    import numpy as np

    from mwmr_blocks import WheelController
    from mwmr_blocks.params import ControllerParams

    inputs = {**{f"w_d{i}": 1.0 for i in range(1, 5)}, **{f"w_d_dot{i}": 0.0 for i in range(1, 5)},
              **{f"w{i}": 1.0 + 0.1 * i for i in range(1, 5)}}
    ctrl = WheelController()
    state = ctrl.initial_state()
    for k in range(500):  # 80 s
        state, out = ctrl.step(0.16 * k, state, inputs, 0.16)
    w_hat = ctrl.state_dict(state)["w_hat"]
    assert np.all(np.isfinite(w_hat)) and np.abs(w_hat).max() < 10.0
    # (a step equal to max_substep is one sub-step: tests/test_golden.py holds the paper scenario's numbers)
    from mwmr_blocks.params import ParameterError

    with pytest.raises(ParameterError, match="parameter max_substep = 1.0 s is invalid"):  # (it would diverge: below)
        WheelController(ControllerParams(max_substep=1.0))


def test_the_observers_euler_limit_is_where_its_error_dynamics_stop_decaying():
    """ESO.euler_limit (the longest forward-Euler step of (32) whose error dynamics (33) decay) against the error
    dynamics themselves, stepped: 1 % below the limit the error of 2,000 Euler steps shrinks, 1 % above it grows;
    the controller refuses a max_substep at the limit (the ESO-ASMC law), and the laws without an observer take it."""
    import dataclasses

    from mwmr_blocks.controllers import ESO
    from mwmr_blocks.params import ESOParams, ParameterError, RobotParams

    for gains in (ESOParams(), ESOParams(kz1=40.0, kz2=600.0)):
        eso = ESO(gains, RobotParams())
        limit, A = eso.euler_limit(), eso.error_matrix()
        for factor, shrinks in ((0.99, True), (1.01, False)):
            e = np.ones(8)
            for _ in range(2000):
                e = e + factor * limit * (A @ e)
            assert (np.linalg.norm(e) < 1e-3) == shrinks, (gains, factor, np.linalg.norm(e))
    assert ESO(ESOParams(), RobotParams()).euler_limit() == pytest.approx(0.134, abs=5e-4)  # (params.py's prose)
    at_limit = dataclasses.replace(ControllerParams(), max_substep=ESO(ESOParams(), RobotParams()).euler_limit())
    with pytest.raises(ParameterError, match="stability limit of its error dynamics"):
        WheelController(at_limit)
    for law in ("smc", "ratsmc"):
        WheelController(dataclasses.replace(at_limit, controller=law))
