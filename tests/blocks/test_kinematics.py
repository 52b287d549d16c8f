"""Kinematics (1)-(4) against exact identities."""

import numpy as np
import pytest

from mwmr_blocks import RobotParams
from mwmr_blocks.kinematics import (
    constraint_residual,
    jacobian,
    jacobian_pinv,
    world_velocity,
)


def rotation(theta: float) -> np.ndarray:
    """The planar rotation of Eq. (4) as a matrix: the oracle of world_velocity (which the product computes
    in scalars)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

ROBOT = RobotParams()


def test_j_times_pinv_is_identity():
    J, Jp = jacobian(ROBOT), jacobian_pinv(ROBOT)
    np.testing.assert_allclose(J @ Jp, np.eye(3), atol=1e-14)
    # J+ is the Moore-Penrose pseudo-inverse, computed independently by numpy
    np.testing.assert_allclose(Jp, np.linalg.pinv(J), atol=1e-10)


def test_rolling_constraint_holds_for_any_body_velocity():
    rng = np.random.default_rng(1)
    Jp = jacobian_pinv(ROBOT)
    for v in rng.normal(scale=2.0, size=(100, 3)):
        assert abs(constraint_residual(Jp @ v)) < 1e-12
    # and it is violated by a wheel-speed vector along the null space
    assert constraint_residual(np.array([1.0, 1.0, -1.0, -1.0])) == pytest.approx(4.0)


@pytest.mark.parametrize(
    "v, pattern",
    [
        ((0.3, 0.0, 0.0), (1, 1, 1, 1)),  # pure forward: all wheels equal
        ((0.0, 0.3, 0.0), (-1, 1, 1, -1)),  # pure lateral: diagonal pairs opposite
        ((0.0, 0.0, 0.3), (-1, 1, -1, 1)),  # pure rotation: left side against right side
    ],
)
def test_pure_motions(v, pattern):
    Jp = jacobian_pinv(ROBOT)
    w = Jp @ np.array(v)
    scale = max(v[0], v[1]) / ROBOT.R if v[2] == 0 else v[2] * (ROBOT.L + ROBOT.l) / ROBOT.R
    np.testing.assert_allclose(w, scale * np.array(pattern, dtype=float), atol=1e-12)
    np.testing.assert_allclose(jacobian(ROBOT) @ w, v, atol=1e-12)


def test_world_velocity_rotates_body_velocity():
    v = np.array([1.0, 0.0, 0.2])
    np.testing.assert_allclose(world_velocity(np.pi / 2, v), [0.0, 1.0, 0.2], atol=1e-15)
    R = rotation(0.7)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
