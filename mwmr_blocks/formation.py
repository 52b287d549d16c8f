"""Leader-follower formation model, Eqs. (14)-(17)."""

from __future__ import annotations

import math

import numpy as np

#: Number of formation states per follower, x = [lx, ly, theta_e].
NX = 3


def relative_state(leader_pose: np.ndarray, follower_pose: np.ndarray) -> np.ndarray:
    """Eq. (14): the follower's position in the leader frame and the heading error.

    ``lx = (xf-xl) cos thl + (yf-yl) sin thl``, ``ly = -(xf-xl) sin thl + (yf-yl) cos thl``,
    ``the = thf - thl``."""
    xl, yl, thl = leader_pose
    xf, yf, thf = follower_pose
    c, s = np.cos(thl), np.sin(thl)
    dx, dy = xf - xl, yf - yl
    return np.array([dx * c + dy * s, -dx * s + dy * c, thf - thl])


def relative_position(leader_pose, follower_pose) -> tuple[float, float, float]:
    """Eq. (14) on floats, one follower: ``(lx, ly, theta_e)`` as :func:`relative_state` (with ``math``'s cosine and
    sine, which may differ from numpy's in the last bit)."""
    xl, yl, thl = leader_pose
    xf, yf, thf = follower_pose
    c, s = math.cos(thl), math.sin(thl)
    dx, dy = xf - xl, yf - yl
    return dx * c + dy * s, -dx * s + dy * c, thf - thl


def relative_rate(leader_pose, follower_pose, leader_world_velocity, follower_world_velocity) -> np.ndarray:
    """Eq. (15), with the adopted sign correction of its second line.

    ``lx_dot = ly thl_dot - (xl_dot - xf_dot) cos thl - (yl_dot - yf_dot) sin thl``,
    ``ly_dot = -lx thl_dot + (xl_dot - xf_dot) sin thl - (yl_dot - yf_dot) cos thl``,
    ``the_dot = thf_dot - thl_dot``."""
    lx, ly, _ = relative_state(leader_pose, follower_pose)
    thl = leader_pose[2]
    xl_d, yl_d, thl_d = leader_world_velocity
    xf_d, yf_d, thf_d = follower_world_velocity
    c, s = np.cos(thl), np.sin(thl)
    return np.array(
        [
            ly * thl_d - (xl_d - xf_d) * c - (yl_d - yf_d) * s,
            -lx * thl_d + (xl_d - xf_d) * s - (yl_d - yf_d) * c,
            thf_d - thl_d,
        ]
    )


def linear_model(leader_body_velocity: np.ndarray) -> np.ndarray:
    """A(t) of Eq. (16), ``x_dot = A x + u`` with ``u = v_f - v_l``:
    ``A = [[0, wl, -vyl], [-wl, 0, vxl], [0, 0, 0]]``."""
    vxl, vyl, wl = leader_body_velocity
    return np.array([[0.0, wl, -vyl], [-wl, 0.0, vxl], [0.0, 0.0, 0.0]])


def discrete_model(leader_body_velocity, Ts: float) -> np.ndarray:
    """Eq. (18) of one follower, ``A_d = I + Ts A`` with A of (16), from floats: the same numbers as
    ``discretize(linear_model(v), Ts)[0]`` (each entry is one product, ``0 - Ts a`` where A holds ``-a``), without
    building A."""
    vxl, vyl, wl = leader_body_velocity
    a, b, c = Ts * float(wl), Ts * float(vyl), Ts * float(vxl)
    return np.array([[1.0, a, 0.0 - b], [0.0 - a, 1.0, c], [0.0, 0.0, 1.0]])


def stacked_linear_model(leader_body_velocity: np.ndarray, n_followers: int) -> np.ndarray:
    """Eq. (17): block-diagonal A of n followers of one leader (one 3-state block each)."""
    return np.kron(np.eye(n_followers), linear_model(leader_body_velocity))


def discretize(A: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (18): ``A_d = I + Ts A``, ``B_d = Ts I``."""
    n = A.shape[0]
    return np.eye(n) + Ts * A, Ts * np.eye(n)
