"""Mecanum kinematics, Eqs. (1)-(4).

Wheel order 1..4 = front-left, front-right, rear-left, rear-right; roller angle pi/4.
"""

from __future__ import annotations

import math

import numpy as np

from .params import RobotParams

#: Null-space direction of J: the rolling constraint (3) is ``NULL_DIRECTION @ q_dot = 0``.
NULL_DIRECTION = np.array([1.0, 1.0, -1.0, -1.0])

#: Wheel signs of the three body-velocity components in Eq. (2) (rows: wheels).
_WHEEL_SIGNS = np.array(
    [
        [1.0, -1.0, -1.0],
        [1.0, 1.0, 1.0],
        [1.0, 1.0, -1.0],
        [1.0, -1.0, 1.0],
    ]
)


def jacobian(robot: RobotParams) -> np.ndarray:
    """J of Eq. (1): body velocity ``[vx, vy, omega] = J q_dot``."""
    k = 1.0 / (robot.L + robot.l)
    return robot.R / 4.0 * np.array(
        [
            [1.0, 1.0, 1.0, 1.0],
            [-1.0, 1.0, 1.0, -1.0],
            [-k, k, -k, k],
        ]
    )


def jacobian_pinv(robot: RobotParams) -> np.ndarray:
    """J+ of Eq. (2): wheel speeds ``q_dot = J+ v`` (the exact pseudo-inverse of J)."""
    return _WHEEL_SIGNS * np.array([1.0, 1.0, robot.L + robot.l]) / robot.R


def world_velocity(theta: float, body_velocity) -> list[float]:
    """Eq. (4): ``[x_dot, y_dot, theta_dot] = Rot(theta) v`` (floats)."""
    vx, vy, omega = body_velocity
    c, s = math.cos(theta), math.sin(theta)
    return [c * vx - s * vy, s * vx + c * vy, omega]


def constraint_residual(q_dot: np.ndarray) -> np.ndarray:
    """Residual of the rolling constraint (3), ``w1 + w2 - w3 - w4`` (zero when satisfied).

    Accepts one wheel-speed vector (4,) or a time series (N, 4)."""
    return np.asarray(q_dot) @ NULL_DIRECTION
