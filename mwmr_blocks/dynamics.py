"""Wheel dynamics (7)-(11), (29)-(30), disturbances and the fixed-step methods' stability intervals.

The matrices are built once with numpy (:func:`mass_matrix`, :func:`friction_matrix`); the per-step arithmetic
works on plain floats (:func:`matvec3`, :func:`matvec4`, :func:`saturate`), see :mod:`mwmr_blocks.block`.  Each
block integrates its own equations (RK4 or forward Euler, the stages carrying what its rate reads:
``Plant._integrator``, ``Leader._pose_step``); ``tests/blocks/oracle.py`` integrates the whole state with numpy.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .params import DisturbanceParams, RobotParams

#: Number of wheels of a Mecanum robot.
N_WHEELS = 4

Matrix = tuple[tuple[float, ...], ...]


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


def rows(matrix: np.ndarray) -> Matrix:
    """A matrix as a tuple of rows of Python floats (for :func:`matvec3`, :func:`matvec4`)."""
    return tuple(tuple(r) for r in np.asarray(matrix, dtype=float).tolist())


def matvec3(m: Matrix, v: Sequence[float]) -> list[float]:
    """``m @ v`` on floats for a matrix of three columns (a body-velocity vector ``v``, e.g. ``J+ v`` of (2))."""
    v1, v2, v3 = v
    return [a * v1 + b * v2 + c * v3 for a, b, c in m]


def matvec4(m: Matrix, v: Sequence[float]) -> list[float]:
    """``m @ v`` on floats for a matrix of four columns (a wheel vector ``v``; rows of :func:`rows`)."""
    v1, v2, v3, v4 = v
    return [a * v1 + b * v2 + c * v3 + d * v4 for a, b, c, d in m]


def saturate(tau: Sequence[float], tau_max: float) -> list[float]:
    """sat(tau) of Eq. (30): each torque clipped to ``[-tau_max, tau_max]`` (the value of
    ``min(max(x, -tau_max), tau_max)``, without its two calls)."""
    low = -tau_max
    return [tau_max if x > tau_max else low if x < low else x for x in tau]


class Disturbance:
    """The total disturbance f_dis(t) of Eq. (29) (rad/s^2), see :class:`DisturbanceParams`: ``paper``
    ``A [-sin(w t), sin(w t), -cos(w t), cos(w t)]``, ``sinusoid`` ``a_i sin(w t + phi_i) + c_i``, ``none``."""

    def __init__(self, params: DisturbanceParams):
        self.params = params
        #: ``f_dis(t)`` as a function of t alone, made for the profile once (its constants bound)
        self.at: Callable[[float], tuple[float, float, float, float]] = getattr(self, f"_{params.kind}")()

    def __call__(self, t: float) -> tuple[float, float, float, float]:
        return self.at(t)

    def _paper(self):
        amp, omega, sin, cos = self.params.amplitude, self.params.omega, math.sin, math.cos

        def at(t):
            s, c = amp * sin(omega * t), amp * cos(omega * t)
            return -s, s, -c, c
        return at

    def _none(self):
        zero = (0.0,) * N_WHEELS
        return lambda t: zero

    def _sinusoid(self):
        p = self.params
        omega, sin = p.omega, math.sin
        terms = tuple(zip(*(tuple(map(float, v)) for v in (p.amplitudes, p.phases, p.offsets))))

        def at(t):
            wt = omega * t
            return tuple([a * sin(wt + phi) + c for a, phi, c in terms])
        return at


#: The stability interval of each fixed-step method on the negative real axis: a linear mode of rate ``r`` (1/s)
#: decays under the method only while ``r h`` stays below this (forward Euler: 2; classical RK4: the real root
#: of ``|1 + z + z^2/2 + z^3/6 + z^4/24| = 1``, 2.785).
STABILITY_INTERVAL = {"euler": 2.0, "rk4": 2.785}


def stable_step(rate: float, method: str) -> float:
    """The longest step of ``method`` that keeps a decaying mode of ``rate`` (1/s) decaying (inf for rate 0)."""
    return STABILITY_INTERVAL[method] / rate if rate > 0 else math.inf
