"""Formation MPC as a block, Eqs. (14)-(24): one follower, or the stacked problem (17) of n followers."""

from __future__ import annotations

import functools
import math
from typing import Mapping, Sequence

import numpy as np

from .block import Block, State, names, scatter, vector
from .formation import NX, discretize, linear_model, relative_state, stacked_linear_model
from .kinematics import jacobian_pinv
from .params import MPCParams, RobotParams
from .qp import MPCProblem, QPBackend, QPResult, make_backend

LEADER_POSE = ("x_l", "y_l", "theta_l")
LEADER_VELOCITY = ("vx_l", "vy_l", "omega_l")
FOLLOWER_POSE = ("x_f", "y_f", "theta_f")
W_D = names("w_d", 4)
W_D_DOT = names("w_d_dot", 4)
U = names("u", 3)
DU = names("du", 3)
FORMATION = ("lx", "ly", "theta_e")
QP_INFO = ("qp_status", "qp_iterations", "qp_solve_time")


def backend_from_params(params: MPCParams) -> QPBackend:
    """The QP back end named by ``params.qp`` with the tolerances of ``params``."""
    if params.qp == "osqp":
        return make_backend("osqp", eps_abs=params.eps_abs, eps_rel=params.eps_rel, max_iter=params.max_iter,
                            rho=params.rho)
    if params.qp == "dnn":
        return make_backend("dnn", step=params.dnn_step, delay=params.dnn_delay, tol=params.dnn_tol,
                            max_iter=params.dnn_max_iter, kappa_max=params.dnn_kappa_max)
    if params.qp in ("daqp", "cvxpy"):
        return make_backend(params.qp)
    raise ValueError(f"MPCParams.qp = {params.qp!r} is invalid: no QP back end of that name")


@functools.lru_cache(maxsize=32)
def _constant_data(params: MPCParams, n_followers: int) -> dict[str, np.ndarray]:
    """The parts of the QP data that depend on the parameters only (cached; read-only arrays)."""
    tile = lambda v: np.tile(np.asarray(v, dtype=float), n_followers)  # noqa: E731
    n = NX * n_followers
    out = dict(B_d=params.Ts * np.eye(n), x_ref=tile(params.offset), q=np.full(n, params.q), p=np.full(n, params.p),
               u_max=tile(params.u_max), du_max=tile(params.du_max), x_min=tile(params.x_min), x_max=tile(params.x_max))
    for a in out.values():
        a.setflags(write=False)
    return out


def build_problem(params: MPCParams, x: np.ndarray, u_prev: np.ndarray, leader_velocity: np.ndarray,
                  n_followers: int = 1) -> MPCProblem:
    """The QP data of Eqs. (18)-(23) at one instant for ``n_followers`` stacked followers (17):
    ``A_d = I + Ts A(k)`` with A of (16) frozen at the leader's current body velocity, ``B_d = Ts I``."""
    if n_followers == 1:
        A_d = np.eye(NX) + params.Ts * linear_model(leader_velocity)
    else:
        A_d = discretize(stacked_linear_model(leader_velocity, n_followers), params.Ts)[0]
    return MPCProblem(A_d=A_d, x0=np.asarray(x, dtype=float), u_prev=np.asarray(u_prev, dtype=float), Np=params.Np,
                      **_constant_data(params, n_followers))


class FormationMPC(Block):
    """One follower's MPC, sampled every ``Ts``.

    It samples at its first call and every ``Ts`` after (``dt`` must divide ``Ts``; between two samples a call
    holds the outputs, so a host that steps every component at one rate ``h = Ts / r`` runs it unchanged: state
    ``countdown``).  At a sample (time t) it measures ``x = [lx, ly, theta_e]`` by (14), solves
    the QP (24) with the model (16)-(18) of the leader's body velocity, applies the first increment
    ``u(k) = u(k-1) + du(k)`` and holds, until the next call, the desired wheel speeds
    ``w_d = J+ (v_l + u)`` and ``w_d_dot = (w_d(k) - w_d(k-1)) / Ts`` (adopted; ``zero`` optional).

    State: ``u_prev`` = u(k-1), ``w_d_prev``, ``has_prev`` and the QP warm start ``primal``/``dual``.
    A failed QP uses the fallback du = 0 and reports ``qp_status = 2`` (see :mod:`mwmr_blocks.qp`).
    ``qp_solve_time`` is wall-clock time, the only output that is not a function of the state.
    """

    inputs = LEADER_POSE + LEADER_VELOCITY + FOLLOWER_POSE
    outputs = W_D + W_D_DOT + U + DU + FORMATION + QP_INFO

    #: Relative tolerance on ``Ts / dt`` being a whole number.
    DT_RTOL = 1e-9

    def __init__(self, params: MPCParams | None = None, robot: RobotParams | None = None,
                 backend: QPBackend | None = None):
        self.params = params or MPCParams()
        self.robot = robot or RobotParams()
        self.backend = backend or backend_from_params(self.params)
        self.J_pinv = jacobian_pinv(self.robot)
        self.last_result: QPResult | None = None

    def initial_state(self) -> State:
        return {
            "u_prev": np.zeros(3),
            "countdown": np.array(0.0),
            "w_d_prev": np.zeros(4),
            "has_prev": np.array(0.0),
            "primal": np.zeros(0),
            "dual": np.zeros(0),
            "held": np.zeros(len(self.outputs)),
        }

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, state["held"].tolist()))

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        self._check_step(inputs, dt)
        Ts = self.params.Ts
        ratio = Ts / dt
        r = round(ratio)
        if r < 1 or not math.isclose(ratio, r, rel_tol=self.DT_RTOL):
            raise ValueError(f"step size dt = {dt!r} is invalid: it must divide the sampling period Ts = {Ts!r} s "
                             f"(Ts / dt a whole number)")
        if state["countdown"] > 0:  # between two samples: hold
            held = {**state, "countdown": np.array(float(state["countdown"]) - 1.0)}
            return held, dict(zip(self.outputs, state["held"].tolist()))
        v_l = vector(inputs, LEADER_VELOCITY)
        x = relative_state(vector(inputs, LEADER_POSE), vector(inputs, FOLLOWER_POSE))
        problem = build_problem(self.params, x, state["u_prev"], v_l)
        result = self.backend.solve(problem, state["primal"], state["dual"])
        self.last_result = result
        du = result.du[:3]
        u = state["u_prev"] + du
        w_d = self.J_pinv @ (v_l + u)
        w_d_dot = self._wd_dot(w_d, state, v_l)
        out: dict = {}
        scatter(out, W_D, w_d)
        scatter(out, W_D_DOT, w_d_dot)
        scatter(out, U, u)
        scatter(out, DU, du)
        scatter(out, FORMATION, x)
        out["qp_status"] = float(result.status)
        out["qp_iterations"] = float(result.iterations)
        out["qp_solve_time"] = float(result.solve_time)
        # a failed solve does not seed the next warm start
        primal = result.primal if result.ok else np.zeros(0)
        dual = result.dual if result.ok else np.zeros(0)
        new = {
            "countdown": np.array(float(r - 1)),
            "u_prev": u,
            "w_d_prev": w_d,
            "has_prev": np.array(1.0),
            "primal": np.asarray(primal, dtype=float),
            "dual": np.asarray(dual, dtype=float),
            "held": np.array([out[k] for k in self.outputs]),
        }
        return new, out


    def _wd_dot(self, w_d: np.ndarray, state: State, v_l: np.ndarray) -> np.ndarray:
        """The desired wheel acceleration held over the coming period (PAPER.md section 3, adopted).

        ``backward``: ``(w_d(k) - w_d(k-1)) / Ts``.  At the first sample ``w_d(-1)`` is the one the increment
        model (18) implies, ``J+ (v_l(t0) + u(-1))`` with ``u(-1)`` the initial ``u_prev`` (zero), unless
        ``wd_dot_first = "zero"``, which gives zero there.  ``wd_dot = "zero"`` gives zero always."""
        p = self.params
        if p.wd_dot == "zero":
            return np.zeros(4)
        if state["has_prev"] > 0:
            w_d_prev = state["w_d_prev"]
        elif p.wd_dot_first == "backward":
            w_d_prev = self.J_pinv @ (v_l + state["u_prev"])
        else:
            return np.zeros(4)
        return (w_d - w_d_prev) / p.Ts


class StackedFormationMPC:
    """The centralised MPC of Eq. (17): one QP over all n followers of one leader.

    Used to show that it equals n per-follower :class:`FormationMPC` problems (the stacked problem is
    separable: block-diagonal model, diagonal weights, per-follower bounds)."""

    def __init__(self, n_followers: int, params: MPCParams | None = None, backend: QPBackend | None = None):
        if n_followers < 1:
            raise ValueError(f"n_followers = {n_followers!r} is invalid: must be at least 1")
        self.n = n_followers
        self.params = params or MPCParams()
        self.backend = backend or backend_from_params(self.params)

    def solve(self, leader_pose: np.ndarray, leader_velocity: np.ndarray,
              follower_poses: Sequence[np.ndarray], u_prev: np.ndarray) -> QPResult:
        """Solve the stacked QP; ``u_prev`` is (n, 3).  Returns the result with ``du`` ordered
        ``[du(k) of followers 1..n; du(k+1) of followers 1..n; ...]``."""
        if len(follower_poses) != self.n:
            raise ValueError(f"follower_poses has {len(follower_poses)} entries, expected {self.n}")
        x = np.concatenate([relative_state(leader_pose, pose) for pose in follower_poses])
        problem = build_problem(self.params, x, np.asarray(u_prev, dtype=float).reshape(-1), leader_velocity, self.n)
        return self.backend.solve(problem, np.zeros(0), np.zeros(0))
