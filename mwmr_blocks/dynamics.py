"""Wheel dynamics (7)-(11), (29)-(30), disturbances and fixed-step integrators."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .params import DisturbanceParams, RobotParams

#: Number of wheels of a Mecanum robot.
N_WHEELS = 4


def mass_matrix(robot: RobotParams) -> np.ndarray:
    """M_n of Eqs. (7)-(8).

    ``C = m R^2/8 + Iz R^2/(16 (L+l)^2) + Iw``, ``D = Iz R^2/(16 (L+l)^2)``,
    ``F = m R^2/8 - Iz R^2/(16 (L+l)^2)``.  Adopted: the paper's ``(L+1)^2`` in C is read as ``(L+l)^2``.
    """
    R, a = robot.R, robot.L + robot.l
    d = robot.Iz * R**2 / (16.0 * a**2)
    c = robot.m * R**2 / 8.0 + d + robot.Iw
    f = robot.m * R**2 / 8.0 - d
    return np.array(
        [
            [c, -d, d, f],
            [-d, c, f, d],
            [d, f, c, -d],
            [f, d, -d, c],
        ]
    )


def friction_matrix(robot: RobotParams) -> np.ndarray:
    """H_n = diag(lambda_i) of Eq. (9)."""
    return robot.lam * np.eye(N_WHEELS)


def saturate(tau: np.ndarray, tau_max: float) -> np.ndarray:
    """sat(tau) of Eq. (30): each torque clipped to ``[-tau_max, tau_max]``."""
    return np.minimum(np.maximum(tau, -tau_max), tau_max)


class WheelModel:
    """Right-hand side of Eq. (29): ``w_dot = M^-1 sat(tau) - M^-1 H w + f_dis(t)``.

    The matrices are those of the *true* robot given here, which may differ from the controllers'
    nominal ones (the paper's dM, dH)."""

    def __init__(self, robot: RobotParams):
        self.robot = robot
        self.M = mass_matrix(robot)
        self.M_inv = np.linalg.inv(self.M)
        self.M_inv_H = self.M_inv @ friction_matrix(robot)


class Disturbance:
    """The total disturbance f_dis(t) of Eq. (29) (rad/s^2), see :class:`DisturbanceParams`."""

    def __init__(self, params: DisturbanceParams):
        self.params = params
        self._amplitudes = np.asarray(params.amplitudes, dtype=float)
        self._phases = np.asarray(params.phases, dtype=float)
        self._offsets = np.asarray(params.offsets, dtype=float)

    def __call__(self, t: float) -> np.ndarray:
        p = self.params
        if p.kind == "none":
            return np.zeros(N_WHEELS)
        if p.kind == "paper":
            s, c = p.amplitude * math.sin(p.omega * t), p.amplitude * math.cos(p.omega * t)
            return np.array([-s, s, -c, c])
        return self._amplitudes * np.sin(p.omega * t + self._phases) + self._offsets


Rhs = Callable[[float, np.ndarray], np.ndarray]


def euler_step(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One forward Euler step."""
    return x + h * f(t, x)


def rk4_step(f: Rhs, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One classical fourth-order Runge-Kutta step."""
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


STEPPERS = {"euler": euler_step, "rk4": rk4_step}


def integrate(f: Rhs, t: float, x: np.ndarray, dt: float, method: str, substeps: int = 1) -> np.ndarray:
    """Advance ``x`` from ``t`` to ``t + dt`` with ``substeps`` equal fixed steps of ``method``.

    Sub-step times are ``t + i * dt / substeps`` (computed, never accumulated)."""
    try:
        stepper = STEPPERS[method]
    except KeyError:
        raise ValueError(f"method = {method!r} is invalid: must be one of {', '.join(STEPPERS)}") from None
    h = dt / substeps
    for i in range(substeps):
        x = stepper(f, t + i * h, x, h)
    return x
