"""Wheel dynamics (7)-(11), (29)-(30), disturbances and integrators against exact solutions."""

import numpy as np
import pytest
from scipy.linalg import expm

from mwmr_blocks import DisturbanceParams, ESOParams, RobotParams
from mwmr_blocks.controllers import ESO
from mwmr_blocks.dynamics import (
    Disturbance,
    friction_matrix,
    mass_matrix,
    saturate,
)

ROBOT = RobotParams()


def test_mass_matrix_symmetric_positive_definite():
    M = mass_matrix(ROBOT)
    np.testing.assert_array_equal(M, M.T)
    eig = np.linalg.eigvalsh(M)
    assert eig.min() > 0
    # PAPER.md: eigenvalues about 5.00 to 5.19
    assert eig.min() == pytest.approx(5.0, abs=0.01)
    assert eig.max() == pytest.approx(5.19, abs=0.01)


def test_mass_matrix_from_lagrangian():
    """M_n equals Iw I + J' diag(m, m, Iz) J: the kinetic energy of the body seen through (1)."""
    from mwmr_blocks.kinematics import jacobian

    J = jacobian(ROBOT)
    M_energy = ROBOT.Iw * np.eye(4) + J.T @ np.diag([ROBOT.m, ROBOT.m, ROBOT.Iz]) @ J
    np.testing.assert_allclose(mass_matrix(ROBOT), M_energy, atol=1e-12)


def test_eso_error_matrix_hurwitz_with_adopted_gains():
    eso = ESO(ESOParams(), ROBOT)
    eig = np.linalg.eigvals(eso.error_matrix())
    assert eig.real.max() < 0
    # PAPER.md: the magnitudes give -10.05 +- 7.0j
    assert np.min(np.abs(eig - (-10.05 + 7.0j))) < 0.05


def test_eso_error_matrix_unstable_with_printed_signs():
    """The paper prints Kz1 = -20, Kz2 = -150: with (33) that is unstable (why the magnitudes are adopted)."""
    M_inv_H = np.linalg.inv(mass_matrix(ROBOT)) @ friction_matrix(ROBOT)
    I = np.eye(4)
    A = np.block([[-M_inv_H + 20 * I, I], [150 * I, 0 * I]])
    assert np.linalg.eigvals(A).real.max() == pytest.approx(25.7, abs=0.1)


def test_saturation():
    np.testing.assert_array_equal(saturate(np.array([-80.0, -50.0, 10.0, 70.0]), 50.0), [-50.0, -50.0, 10.0, 50.0])


def test_paper_disturbance_profile():
    d = Disturbance(DisturbanceParams())
    t = 3.0
    np.testing.assert_allclose(d(t), [-np.sin(0.6), np.sin(0.6), -np.cos(0.6), np.cos(0.6)], atol=1e-15)
    assert not any(Disturbance(DisturbanceParams(kind="none"))(t))
    s = Disturbance(DisturbanceParams(kind="sinusoid", omega=2.0, amplitudes=(1, 2, 3, 4),
                                      phases=(0, 0.5, 1, 1.5), offsets=(0.1, 0, 0, 0)))
    np.testing.assert_allclose(s(t)[1], 2 * np.sin(6.5), atol=1e-15)
    np.testing.assert_allclose(s(t)[0], np.sin(6.0) + 0.1, atol=1e-15)


def _exact_wheels(t, w0, tau, robot):
    """Exact solution of w_dot = M^-1 tau - M^-1 H w for constant unsaturated tau."""
    M_inv = np.linalg.inv(mass_matrix(robot))
    A = -M_inv @ friction_matrix(robot)
    w_ss = np.linalg.solve(friction_matrix(robot), tau)
    return w_ss + expm(A * t) @ (w0 - w_ss)


@pytest.mark.parametrize("method, order", [("rk4", 4), ("euler", 1)])
def test_integrator_order(method, order):
    # a stiffer robot (small inertias) so that the error is well above round-off
    robot = RobotParams(Iw=0.05, m=30.0, Iz=20.0, lam=0.5)
    w0 = [1.0, 0.0, -1.0, 2.0]
    T = 0.5
    exact = _exact_wheels(T, np.array(w0), np.array([3.0, -2.0, 1.0, 0.5]), robot)
    # Eq. (29) with |tau| below tau_max and no disturbance, integrated by the plant itself in n sub-steps
    from mwmr_blocks import Plant, PlantParams

    def wheels(n):
        plant = Plant(robot, PlantParams(method=method, substeps=n, w0=tuple(w0)), DisturbanceParams(kind="none"))
        _, out, _ = plant.step_values(0.0, plant.initial_state(), [3.0, -2.0, 1.0, 0.5], T)
        return np.array(out[6:10])

    errors = [np.abs(wheels(n) - exact).max() for n in (32, 64, 128, 256)]
    assert min(errors) > 1e3 * np.finfo(float).eps, "errors must stay well above round-off"
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 2.0**order, rtol=0.1)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_stability_interval_of_each_method(method):
    """One step of the method on x' = -r x multiplies x by g(r h); |g| <= 1 exactly up to the interval used by the
    step rules (the amplification measured by stepping, not from the formula)."""
    from mwmr_blocks.dynamics import STABILITY_INTERVAL

    from .oracle import integrate

    limit = STABILITY_INTERVAL[method]
    gain = lambda z: abs(integrate(lambda t, x: -x, 0.0, np.array([1.0]), z, method, 1)[0])  # noqa: E731  (r = 1, h = z)
    assert gain(limit * 0.999) <= 1.0 < gain(limit * 1.001)


def test_plant_refuses_a_step_beyond_its_stability_limit():
    """The plant's rule (fmus/csrc returns fmi2Discard with the message): a sub-step beyond the stability interval
    of the fastest wheel mode of (29) is refused; more sub-steps make the same step acceptable."""
    from mwmr_blocks.params import PlantParams
    from mwmr_blocks.plant import Plant

    plant = Plant()
    # the fastest mode from the linear part of (29) by finite differences of the derivative in w (drive 0)
    z0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    jac = np.array([[(plant.derivative(0.0, [*z0[:3], *(np.eye(4)[j] * 1e-6)], [0.0] * 4)[3 + i]
                      - plant.derivative(0.0, z0, [0.0] * 4)[3 + i]) / 1e-6 for j in range(4)] for i in range(4)])
    assert plant.fastest_rate == pytest.approx(-np.linalg.eigvals(jac).real.min(), rel=1e-6)
    state = plant.initial_state()
    plant.step_values(0.0, state, [0.0] * 4, 0.99 * plant.max_substep)
    with pytest.raises(ValueError, match="stability limit"):
        plant.step_values(0.0, state, [0.0] * 4, 1.01 * plant.max_substep)
    finer = Plant(params=PlantParams(substeps=2))
    finer.step_values(0.0, finer.initial_state(), [0.0] * 4, 1.5 * plant.max_substep)


def test_controller_refuses_a_step_of_unbounded_work():
    from mwmr_blocks.controllers import MAX_SUBSTEPS, WheelController

    ctrl = WheelController()
    state = ctrl.initial_state()
    u = [1.0] * 12
    ctrl.step_values(0.0, state, u, MAX_SUBSTEPS * ctrl.params.max_substep)  # the longest accepted step
    with pytest.raises(ValueError, match="sub-steps"):
        ctrl.step_values(0.0, state, u, 1e6)
