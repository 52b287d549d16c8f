"""Formation MPC as a block, Eqs. (14)-(24): one follower, or the stacked problem (17) of n followers."""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

from .block import Sampler, State, StepOut, names
from .dynamics import matvec3, rows
from .formation import NX, discrete_model, discretize, relative_position, relative_state, stacked_linear_model
from .kinematics import jacobian_pinv
from .params import UNBOUNDED, MPCParams, RobotParams
from .qp import MPCProblem, QPBackend, QPResult, Repeated, backend_options, make_backend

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
    """The QP back end named by ``params.qp`` with its options from ``params`` (the registry
    :data:`mwmr_blocks.qp.BACKENDS` says which fields)."""
    return make_backend(params.qp, **backend_options(params.qp, params))


def state_bound(bound) -> np.ndarray:
    """A state bound of (20) as the QP takes it: a component at or beyond :data:`~mwmr_blocks.params.UNBOUNDED` in
    magnitude (the finite default that stands for none) is infinite."""
    b = np.asarray(bound, dtype=float)
    return np.where(np.abs(b) >= UNBOUNDED, np.copysign(np.inf, b), b)


@functools.lru_cache(maxsize=32)
def constant_data(params: MPCParams, n_followers: int) -> dict:
    """The parts of the QP data that depend on the parameters only (cached; read-only arrays), with the same
    repeated over the horizon (:class:`mwmr_blocks.qp.Repeated`)."""
    tile = lambda v: np.tile(np.asarray(v, dtype=float), n_followers)  # noqa: E731
    n = NX * n_followers
    out = dict(B_d=params.Ts * np.eye(n), x_ref=tile(params.offset), q=np.full(n, params.q), p=np.full(n, params.p),
               u_max=tile(params.u_max), du_max=tile(params.du_max), x_min=tile(state_bound(params.x_min)),
               x_max=tile(state_bound(params.x_max)))
    for a in out.values():
        a.setflags(write=False)
    probe = MPCProblem(A_d=np.eye(n), x0=np.zeros(n), u_prev=np.zeros(n), Np=params.Np, **out)
    out["repeated_vectors"] = Repeated.of(probe)  # the same arrays over the horizon, made once
    return out


def build_problem(params: MPCParams, x: np.ndarray, u_prev: np.ndarray, leader_velocity: np.ndarray,
                  n_followers: int = 1, constants: dict[str, np.ndarray] | None = None) -> MPCProblem:
    """The QP data of Eqs. (18)-(23) at one instant for ``n_followers`` stacked followers (17):
    ``A_d = I + Ts A(k)`` with A of (16) frozen at the leader's current body velocity, ``B_d = Ts I``.
    ``constants``: :func:`constant_data` of ``params`` and ``n_followers``, when the caller holds it."""
    if constants is None:
        constants = constant_data(params, n_followers)
    if n_followers == 1:
        A_d = discrete_model(leader_velocity, params.Ts)  # (18)
    else:
        A_d = discretize(stacked_linear_model(leader_velocity, n_followers), params.Ts)[0]
    return MPCProblem.of(constants, A_d=A_d, x0=np.asarray(x, dtype=float), u_prev=np.asarray(u_prev, dtype=float),
                         Np=params.Np)


class FormationMPC(Sampler):
    """One follower's MPC, sampled every ``Ts``.

    It samples at its first call and every ``Ts`` after, by time (``dt`` must divide ``Ts`` and stay the step of
    its first call; between two samples a call holds the outputs, so a host that steps every component at one rate
    ``h = Ts / r`` runs it unchanged: state ``t0``, ``n``, ``dt``, see :class:`~mwmr_blocks.block.Sampler`).  At a sample (time t) it measures
    ``x = [lx, ly, theta_e]`` by (14), solves the QP (24) with the model (16)-(18) of the leader's body velocity,
    applies the first increment ``u(k) = u(k-1) + du(k)`` and holds, until the next call, the desired wheel
    speeds ``w_d = J+ (v_l + u)`` and ``w_d_dot = (w_d(k) - w_d(k-1)) / Ts`` (adopted; ``zero`` optional).

    State: ``u_prev`` = u(k-1), ``w_d_prev``, ``has_prev`` and the QP warm start ``primal``/``dual``.
    A failed QP uses the fallback du = 0, reports ``qp_status = 2`` (see :mod:`mwmr_blocks.qp`) and returns
    the solver's reason as the step's note.  ``qp_solve_time`` is wall-clock time, the only output that is
    not a function of the state.
    """

    inputs = LEADER_POSE + LEADER_VELOCITY + FOLLOWER_POSE
    outputs = W_D + W_D_DOT + U + DU + FORMATION + QP_INFO

    def __init__(self, params: MPCParams | None = None, robot: RobotParams | None = None,
                 backend: QPBackend | None = None):
        self.params = params or MPCParams()
        self.period = self.params.Ts
        self.robot = robot or RobotParams()
        self.backend = backend or backend_from_params(self.params)
        self.J_pinv = jacobian_pinv(self.robot)
        self._J_pinv = rows(self.J_pinv)
        self.constants = constant_data(self.params, 1)  # the QP data that depend on the parameters only

    def solve_qp(self, x: np.ndarray, u_prev: np.ndarray, v_l: Sequence[float], primal: np.ndarray,
                 dual: np.ndarray) -> QPResult:
        """The QP (24) of one sample: the data of (18)-(23) for the formation state ``x``, ``u(k-1)`` and the
        leader's body velocity, solved by the back end warm-started from ``primal``/``dual``."""
        return self.backend.solve(build_problem(self.params, x, u_prev, np.array(v_l), constants=self.constants),
                                  primal, dual)

    def initial_sampler_state(self) -> State:
        # u(k-1), w_d(k-1) as tuples of floats and the flag as a float (a restored state holds arrays: both work);
        # the warm start as the solver's arrays
        return {
            "u_prev": (0.0, 0.0, 0.0),
            "w_d_prev": (0.0, 0.0, 0.0, 0.0),
            "has_prev": 0.0,
            "primal": np.zeros(0),
            "dual": np.zeros(0),
        }

    def sample(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        leader_pose, v_l, follower_pose = u[0:3], u[3:6], u[6:9]
        x = relative_position(leader_pose, follower_pose)  # (14), floats
        u_prev = [float(v) for v in state["u_prev"]]
        result = self.solve_qp(x, u_prev, v_l, state["primal"], state["dual"])
        du = result.du[:3].tolist()
        u_k = [a + b for a, b in zip(u_prev, du)]
        w_d = matvec3(self._J_pinv, [a + b for a, b in zip(v_l, u_k)])
        w_d_dot = self._wd_dot(w_d, state, v_l, u_prev)
        values = [*w_d, *w_d_dot, *u_k, *du, *x,
                  float(result.status), float(result.iterations), float(result.solve_time)]
        # a failed solve does not seed the next warm start
        new = {
            "u_prev": tuple(u_k),
            "w_d_prev": tuple(w_d),
            "has_prev": 1.0,
            "primal": result.primal if result.ok else np.zeros(0),
            "dual": result.dual if result.ok else np.zeros(0),
        }
        note = None if result.ok else f"QP failed at t = {t!r} ({result.status_text}); fallback du = 0 (u(k-1) held)"
        return new, values, note

    def _wd_dot(self, w_d: list[float], state: State, v_l: Sequence[float], u_prev: list[float]) -> list[float]:
        """The desired wheel acceleration held over the coming period (PAPER.md section 3, adopted).

        ``backward``: ``(w_d(k) - w_d(k-1)) / Ts``.  At the first sample ``w_d(-1)`` is the one the increment
        model (18) implies, ``J+ (v_l(t0) + u(-1))`` with ``u(-1)`` the initial ``u_prev`` (zero), unless
        ``wd_dot_first = "zero"``, which gives zero there.  ``wd_dot = "zero"`` gives zero always."""
        p = self.params
        if p.wd_dot == "zero":
            return [0.0] * 4
        if state["has_prev"] > 0:
            w_d_prev = state["w_d_prev"]
        elif p.wd_dot_first == "backward":
            w_d_prev = matvec3(self._J_pinv, [a + b for a, b in zip(v_l, u_prev)])
        else:
            return [0.0] * 4
        Ts = p.Ts
        return [(a - float(b)) / Ts for a, b in zip(w_d, w_d_prev)]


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
