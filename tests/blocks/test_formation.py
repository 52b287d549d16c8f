"""Formation model (14)-(17) against finite differences of the exact relative kinematics."""

import numpy as np

from mwmr_blocks.formation import (
    discretize,
    linear_model,
    relative_rate,
    relative_state,
    stacked_linear_model,
)
from mwmr_blocks.kinematics import world_velocity

H = 1e-6


def _trajectory(p0, v_world, a_world):
    return lambda t: np.asarray(p0) + np.asarray(v_world) * t + 0.5 * np.asarray(a_world) * t**2


def test_corrected_eq15_matches_finite_differences_of_eq14():
    rng = np.random.default_rng(2)
    for _ in range(50):
        lead = _trajectory(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
        foll = _trajectory(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
        t = rng.uniform(0, 2)
        fd = (relative_state(lead(t + H), foll(t + H)) - relative_state(lead(t - H), foll(t - H))) / (2 * H)
        vl = (lead(t + H) - lead(t - H)) / (2 * H)
        vf = (foll(t + H) - foll(t - H)) / (2 * H)
        np.testing.assert_allclose(relative_rate(lead(t), foll(t), vl, vf), fd, atol=1e-7)


def _exact_rate(x, v_l, u, theta_l=0.4):
    """Rate of (14) for a follower at formation state x moving with body velocity v_l + u."""
    leader = np.array([1.0, -2.0, theta_l])
    c, s = np.cos(theta_l), np.sin(theta_l)
    follower = np.array([leader[0] + c * x[0] - s * x[1], leader[1] + s * x[0] + c * x[1], theta_l + x[2]])
    return relative_rate(leader, follower, world_velocity(leader[2], v_l), world_velocity(follower[2], v_l + u))


def test_linear_model_exact_at_zero_heading_error():
    rng = np.random.default_rng(3)
    for _ in range(50):
        x = np.array([*rng.normal(size=2), 0.0])
        v_l, u = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(linear_model(v_l) @ x + u, _exact_rate(x, v_l, u), atol=1e-12)


def test_linear_model_error_is_second_order_in_heading_error():
    rng = np.random.default_rng(4)
    v_l = rng.normal(size=3)
    base = np.array([0.3, -0.2, 0.0])
    errors = []
    for eps in (1e-2, 5e-3, 2.5e-3):
        x = base + np.array([0, 0, eps])
        errors.append(np.abs(linear_model(v_l) @ x - _exact_rate(x, v_l, np.zeros(3))).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)


def test_stacking_and_discretisation():
    v_l = np.array([0.1, 0.2, 0.3])
    A = stacked_linear_model(v_l, 3)
    assert A.shape == (9, 9)
    np.testing.assert_array_equal(A[3:6, 3:6], linear_model(v_l))
    assert not A[0:3, 3:].any()
    A_d, B_d = discretize(linear_model(v_l), 0.1)
    np.testing.assert_allclose(A_d, np.eye(3) + 0.1 * linear_model(v_l))
    np.testing.assert_allclose(B_d, 0.1 * np.eye(3))
