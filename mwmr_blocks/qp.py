"""The MPC's quadratic programme, Eqs. (18)-(28), and its solver back ends.

One :class:`MPCProblem` describes the optimisation of one sampling instant: the model
``x(j+1) = A_d x(j) + B_d u(j)`` frozen at step k (adopted reading of (19)-(22)), the increments
``u(j) = u(j-1) + du(j)``, the cost (23) and the bounds (20).  It holds one follower (3 states) or the
stacked problem (17) of n followers (3n states); nothing here depends on that.

Back ends share one interface, :meth:`QPBackend.solve`, chosen by name with :func:`make_backend`:

- ``osqp``: the condensed QP (24), set up once with a fixed sparsity pattern, updated per step,
  warm-started from the caller's state, its status always checked;
- ``daqp``: the same condensed QP on a dual active-set solver (optional package);
- ``dnn``: the paper's delayed projection neural network (25)-(28) integrated in fictitious time;
- ``cvxpy``: the reference, written from the cost (23) and constraints (20) with ``cp.Variable`` over
  states, inputs and increments, without the condensed matrices, so that it checks the assembly too.

``osqp`` and ``daqp`` condense (19)-(24) in one compiled call (:mod:`mwmr_blocks.condense`, C); the numpy
formulation here (:func:`prediction`, :func:`condensed_cost`, :func:`inequality_rows`) is its oracle and the
fallback where no compiled library can be had.

A failed solve never raises: it returns a :class:`QPResult` with ``ok = False``, its status text and the
documented fallback ``du = 0`` (hold the previous input, which satisfied every input bound).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import signal
import time
from dataclasses import dataclass, field, replace

import numpy as np

from . import condense


#: Status codes reported by every back end (and by the FormationMPC output ``qp_status``).
STATUS_SOLVED = 0
STATUS_INACCURATE = 1
STATUS_FAILED = 2


@dataclass(frozen=True)
class MPCProblem:
    """Data of one MPC optimisation, Eqs. (18)-(23).

    Weights are diagonals (Q = diag(q), P = diag(p)); bounds are per component and may be ``inf``."""

    A_d: np.ndarray
    B_d: np.ndarray
    x0: np.ndarray
    u_prev: np.ndarray
    x_ref: np.ndarray
    Np: int
    q: np.ndarray
    p: np.ndarray
    u_max: np.ndarray
    du_max: np.ndarray
    x_min: np.ndarray
    x_max: np.ndarray
    #: the weights and bounds repeated over the horizon (:func:`repeated`), when the caller has them
    #: (:func:`mwmr_blocks.mpc.build_problem` passes the set made once per parameters); None: computed here
    repeated_vectors: "Repeated | None" = None

    @classmethod
    def of(cls, common: "dict | None" = None, **fields) -> "MPCProblem":
        """The problem of ``common`` (a dict of fields shared by many problems, such as
        :func:`mwmr_blocks.mpc.constant_data`'s) and ``fields`` (every field but ``repeated_vectors`` given in one or
        the other), made without the frozen dataclass's per-field ``object.__setattr__`` (4 us of an MPC step of
        30); the same object as ``cls(**common, **fields)``."""
        problem = object.__new__(cls)
        d = problem.__dict__
        if common:
            d.update(common)
        d.update(fields)
        d.setdefault("repeated_vectors", None)
        if problem.__dict__.keys() != _PROBLEM_FIELDS:
            raise TypeError(f"MPCProblem.of: fields {sorted(_PROBLEM_FIELDS ^ problem.__dict__.keys())} missing or unknown")
        return problem

    @property
    def nx(self) -> int:
        return self.A_d.shape[0]

    @property
    def nu(self) -> int:
        return self.B_d.shape[1]

    @property
    def n_var(self) -> int:
        return self.nu * self.Np

    @property
    def has_state_bounds(self) -> bool:
        return repeated(self).state_bounds


_PROBLEM_FIELDS = frozenset(f.name for f in dataclasses.fields(MPCProblem))


@dataclass(frozen=True)
class QPResult:
    """Outcome of one solve.  ``du`` is the optimal increment sequence (or the fallback zeros)."""

    du: np.ndarray
    status: int
    status_text: str
    iterations: int
    solve_time: float
    primal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dual: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: seconds inside the solver's own solve call (``solve_time`` is the whole step: QP data, updates, solve)
    solver_time: float = math.nan

    @property
    def ok(self) -> bool:
        return self.status != STATUS_FAILED


# ------------------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=64)
def _layout(nx: int, nu: int, Np: int) -> tuple[np.ndarray, ...]:
    """Constant arrays of the condensed form for one shape (cached, read-only): the repeat indices of
    per-step state and input vectors over the horizon, T, the power-count matrix ``C`` with
    ``C[j Np + m, i] = 1`` for ``i <= j - m``, so that block (j, m) of Phi is ``sum_i C[j Np + m, i] A^i B``,
    and the stack of powers ``[A^0 = I, 0, ..., 0]`` that :func:`prediction` fills."""
    rep_x = np.tile(np.arange(nx), Np)
    rep_u = np.tile(np.arange(nu), Np)
    T = np.kron(np.tril(np.ones((Np, Np))), np.eye(nu))
    j, m, i = np.meshgrid(np.arange(Np), np.arange(Np), np.arange(Np), indexing="ij")
    counts = (i <= j - m).astype(float).reshape(Np * Np, Np)
    powers0 = np.zeros((Np + 1, nx, nx))
    powers0[0] = np.eye(nx)
    for a in (rep_x, rep_u, T, counts, powers0):
        a.setflags(write=False)
    return rep_x, rep_u, T, counts, powers0


@dataclass(frozen=True)
class Repeated:
    """``x_ref, u_max, du_max, x_min, x_max`` repeated over the horizon (and ``q``, ``p`` doubled), with the
    arrays they repeat (``sources``: a problem uses them only if its own fields are these very arrays)."""

    x_ref: np.ndarray
    u_max: np.ndarray
    du_max: np.ndarray
    x_min: np.ndarray
    x_max: np.ndarray
    sources: tuple
    #: some state bound is finite (the state rows of (20) exist)
    state_bounds: bool
    #: ``2 q``, ``2 p`` and ``-du_max`` over the horizon (the cost (24) and the increment box as used)
    q2: np.ndarray
    p2: np.ndarray
    neg_du_max: np.ndarray

    @classmethod
    def of(cls, problem: MPCProblem) -> "Repeated":
        rep_x, rep_u = _layout(problem.nx, problem.nu, problem.Np)[:2]
        src = (problem.q, problem.p, problem.x_ref, problem.u_max, problem.du_max, problem.x_min, problem.x_max)
        q, x_ref, x_min, x_max = (v[rep_x] for v in (problem.q, problem.x_ref, problem.x_min, problem.x_max))
        p, u_max, du_max = (v[rep_u] for v in (problem.p, problem.u_max, problem.du_max))
        state_bounds = bool(np.isfinite(problem.x_min).any() or np.isfinite(problem.x_max).any())
        return cls(x_ref, u_max, du_max, x_min, x_max, src, state_bounds, 2.0 * q, 2.0 * p, -du_max)


def repeated(problem: MPCProblem) -> Repeated:
    """The problem's weights and bounds over the horizon: the set it carries when that set was made from its
    own arrays (checked by identity: a ``dataclasses.replace`` with new values is never answered with old
    ones), else computed."""
    r = problem.repeated_vectors
    if r is not None:
        s = r.sources
        if (s[0] is problem.q and s[1] is problem.p and s[2] is problem.x_ref and s[3] is problem.u_max
                and s[4] is problem.du_max and s[5] is problem.x_min and s[6] is problem.x_max):
            return r
    return Repeated.of(problem)


def prediction(problem: MPCProblem) -> tuple[np.ndarray, np.ndarray]:
    """Condensed prediction of Eqs. (19)-(22): ``X = x_free + Phi dU`` with
    ``X = [x(k+1); ...; x(k+Np)]`` and ``dU = [du(k); ...; du(k+Np-1)]``.

    With ``G_r = sum_{i=0..r} A^i B``: block (j, m) of Phi is ``G_{j-m}`` for ``m <= j`` (zero above), and
    ``x_free(k+r+1) = A^(r+1) x0 + G_r u(k-1)`` is the response to ``dU = 0`` (input held at ``u(k-1)``).
    The powers ``A^0..A^Np`` are the only per-step products; Phi is one product of them with the constant
    power-count matrix of :func:`_layout` (a few numpy calls whatever Np, see BENCHMARKS.md)."""
    A, B, Np, nx, nu = problem.A_d, problem.B_d, problem.Np, problem.nx, problem.nu
    layout = _layout(nx, nu, Np)
    counts = layout[3]
    powers = layout[4].copy()  # [I, ?, ..., ?]
    for r in range(Np):
        np.matmul(A, powers[r], out=powers[r + 1])
    sums = (counts @ powers[:Np].reshape(Np, nx * nx)).reshape(Np, Np, nx, nx)  # (j, m): sum_{i <= j-m} A^i
    Phi = (sums @ B).transpose(0, 2, 1, 3).reshape(Np * nx, Np * nu)
    x_free = (powers[1:] @ problem.x0).reshape(-1) + Phi[:, :nu] @ problem.u_prev
    return x_free, Phi


def cumulative_matrix(nu: int, Np: int) -> np.ndarray:
    """T with ``[u(k); ...; u(k+Np-1)] = 1 u(k-1) + T dU`` (the paper's E-tilde)."""
    return np.array(_layout(1, nu, Np)[2])


def condensed_cost(problem: MPCProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (24): ``Y = 2 (Phi' Qbar Phi + Pbar)``, ``gamma = 2 Phi' Qbar (x_free - X_ref)``.

    Returns ``(Y, gamma, x_free, Phi)``."""
    x_free, Phi = prediction(problem)
    r = repeated(problem)
    Q2Phi = r.q2[:, None] * Phi  # 2 Qbar Phi (the factor 2 is exact in binary floating point)
    Y = Phi.T @ Q2Phi
    Y.flat[::Y.shape[0] + 1] += r.p2  # + 2 Pbar on the diagonal
    gamma = Q2Phi.T @ (x_free - r.x_ref)
    return Y, gamma, x_free, Phi


def inequality_rows(problem: MPCProblem, x_free: np.ndarray, Phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constraints (20) other than the increment box, as two-sided rows ``lo <= C dU <= hi``:
    input bounds through T, then state bounds through Phi (rows kept only when state bounds exist)."""
    rep_u, T = _layout(problem.nx, problem.nu, problem.Np)[1:3]
    r = repeated(problem)
    u_prev = problem.u_prev[rep_u]
    u_max = r.u_max
    if not problem.has_state_bounds:
        return T, -u_max - u_prev, u_max - u_prev
    return (np.vstack([T, Phi]), np.concatenate([-u_max - u_prev, r.x_min - x_free]),
            np.concatenate([u_max - u_prev, r.x_max - x_free]))


def fallback(problem: MPCProblem, status_text: str, iterations: int, solve_time: float) -> QPResult:
    """The documented fallback of a failed solve: ``du = 0``, i.e. hold ``u(k-1)``."""
    return QPResult(np.zeros(problem.n_var), STATUS_FAILED, status_text, iterations, solve_time)


def _finite(v: np.ndarray) -> bool:
    """Every entry finite (a NaN or an infinity makes the sum non-finite; so would an overflow of the sum,
    which no usable increment comes near)."""
    return math.isfinite(sum(np.ravel(v).tolist()))


class QPBackend:
    """Interface: ``solve(problem, primal0, dual0) -> QPResult``.

    ``primal0``/``dual0`` are the warm start (from the caller's state; empty arrays for none).  A back end
    may cache solver objects, but its answer depends only on its arguments."""

    #: the name the MPC's ``qp`` parameter selects (:data:`BACKENDS`)
    name = ""
    #: how the FormationMPC's description names it
    title = ""
    #: constructor keyword -> the :class:`mwmr_blocks.params.MPCParams` field it takes its value from
    options: dict[str, str] = {}
    #: the variants the benchmark times, name -> constructor keywords (default: the back end itself as configured)
    bench_variants: dict[str, dict] = {}

    def solve(self, problem: MPCProblem, primal0: np.ndarray, dual0: np.ndarray) -> QPResult:
        raise NotImplementedError  # pragma: no cover - interface


# ------------------------------------------------------------------------------------------------
def _pattern(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row indices, column indices and indptr of a fixed CSC pattern (column-major order)."""
    cols, rows = np.nonzero(mask.T)
    indptr = np.concatenate(([0], np.cumsum(mask.sum(axis=0))))
    return rows, cols, indptr


#: OSQP's texts of its two usable statuses (read from the solver only for the others).
OSQP_STATUS_TEXT = {1: "solved", 2: "solved inaccurate"}
#: OSQP's status of a solve its own SIGINT listener stopped (OSQP_SIGINT): the wheels are built with that listener,
#: which holds SIGINT for the duration of every solve, so Python's handler never sees a Ctrl-C that arrives then.
OSQP_INTERRUPTED = 10
#: The signal OSQP's listener takes, held in the solving thread for the duration of each solve.
_HELD = frozenset({signal.SIGINT})


def _solve_holding_sigint(solver) -> None:
    """``solver.solve()`` with SIGINT held: OSQP's listener never takes it (it would end the solve "interrupted",
    print "Solver interrupted" to stdout and keep the signal from Python's handler); a SIGINT that arrives during the
    solve is delivered when the mask is restored, to Python's handler (the run's stop request, or a
    KeyboardInterrupt raised here), and the solve is complete.  Measured: 4.3 us per solve for the two mask changes
    (about 0.6 % of the paper scenario's stepping loop; BENCHMARKS.md)."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        solver.solve()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


#: Iterations between OSQP's rho adaptations (fixed for reproducibility).
OSQP_RHO_INTERVAL = 25


#: Off-diagonal entries of the canonical Hessian OSQP is set up on (any non-zero value: it only fixes a dense
#: sparsity pattern, and every solve replaces all of the data).
CANONICAL_COUPLING = 1e-3


class OSQPBackend(QPBackend):
    """OSQP on the condensed QP (24): ``min 1/2 dU' Y dU + gamma' dU`` s.t. the increment box, the input
    bounds and (optionally) state bounds, as ``l <= [I; T; Phi] dU <= u``.

    Set up once on a canonical problem with a dense pattern that fixes the sparsity; every solve updates
    all of ``Px``, ``Ax``, ``q``, ``l``, ``u``, resets rho, warm-starts from the given primal/dual and
    checks the status."""

    name = "osqp"
    title = "osqp"
    options = {"eps_abs": "eps_abs", "eps_rel": "eps_rel", "max_iter": "max_iter", "rho": "rho"}

    def __init__(self, eps_abs: float = 1e-10, eps_rel: float = 1e-10, max_iter: int = 20000, rho: float = 0.1):
        # adaptive_rho_interval is fixed: OSQP's default (0) derives it from measured setup time, which would
        # make the iterates depend on the machine's load.  Data scaling is off: OSQP re-scales its stored
        # data from the previous scaling on every update, so the iterates would depend on the history of
        # problems and a restored state would not rerun bit for bit (measured: 1e-13 differences); these
        # QPs are small and well conditioned without it.  Polishing is off: it prints to stdout from C
        # whenever no constraint is active, and the tight tolerances make it unnecessary.
        self.settings = dict(eps_abs=eps_abs, eps_rel=eps_rel, max_iter=max_iter, rho=rho, polishing=False,
                             verbose=False, warm_starting=True, adaptive_rho_interval=OSQP_RHO_INTERVAL,
                             scaling=0)
        self.rho = rho
        self._solver = None
        self._key = None
        # the imports here, when the back end is made (an FMU's instantiation), not at the first solve inside a
        # run's stepping loop (scipy.sparse alone is about a tenth of a second)
        import osqp  # noqa: F401
        from scipy import sparse  # noqa: F401

    def _setup(self, problem: MPCProblem, key: tuple) -> None:
        import osqp
        from scipy import sparse

        n = problem.n_var
        self._P_rows, self._P_cols, P_ptr = _pattern(np.triu(np.ones((n, n), dtype=bool)))
        self._P_flat = self._P_rows * n + self._P_cols  # the upper triangle of Y in CSC order, as flat indices
        C_mask = np.vstack([np.eye(n, dtype=bool), cumulative_matrix(problem.nu, problem.Np) != 0])
        if problem.has_state_bounds:
            C_mask = np.vstack([C_mask, np.kron(np.tril(np.ones((problem.Np, problem.Np))),
                                                np.ones((problem.nx, problem.nu))) != 0])
        self._A_rows, self._A_cols, A_ptr = _pattern(C_mask)
        m = C_mask.shape[0]
        # canonical problem: identity model, every entry of the pattern present
        Y0 = np.eye(n) + np.triu(np.ones((n, n))) * CANONICAL_COUPLING
        P = sparse.csc_matrix((Y0[self._P_rows, self._P_cols], self._P_rows, P_ptr), shape=(n, n))
        A = sparse.csc_matrix((np.ones(len(self._A_rows)), self._A_rows, A_ptr), shape=(m, n))
        self._solver = osqp.OSQP()
        self._solver.setup(P=P, q=np.zeros(n), A=A, l=-np.ones(m), u=np.ones(m), **self.settings)
        self._core = self._solver._solver
        self._inf = float(self._solver.constant("OSQP_INFTY"))
        self._key = key
        self._condenser = condense.condenser(problem, self._inf)  # None: numpy condenses

    def solve(self, problem: MPCProblem, primal0: np.ndarray, dual0: np.ndarray) -> QPResult:
        start = time.perf_counter()
        r = repeated(problem)
        key = (*problem.B_d.shape, problem.Np, r.state_bounds)  # (nx, nu, Np, state bounds)
        if self._solver is None or key != self._key:
            self._setup(problem, key)
        n = problem.n_var
        if self._condenser is not None:  # (19)-(24) and the bounds of (20) in one compiled call
            Y, gamma, x_free, Phi, P_x, l, u = self._condenser.qp_data(problem, r)
        else:
            Y, gamma, x_free, Phi = condensed_cost(problem)
            _, lo, hi = inequality_rows(problem, x_free, Phi)
            l = np.maximum(np.concatenate([r.neg_du_max, lo]), -self._inf)
            u = np.minimum(np.concatenate([r.du_max, hi]), self._inf)
            P_x = Y.take(self._P_flat)
        # the compiled solver object behind osqp.OSQP: its update/solve calls are the same as the public
        # wrapper's without the wrapper's per-call bookkeeping (about 40 us of the MPC step; see BENCHMARKS.md)
        s = self._core
        if problem.has_state_bounds:  # A = [I; T; Phi]; without state bounds A = [I; T] is constant, as set up
            C = inequality_rows(problem, x_free, Phi)[0]
            Ax = np.vstack([np.eye(n), C])[self._A_rows, self._A_cols]
        else:
            Ax = None
        s.update_data_vec(q=gamma, l=l, u=u)
        s.update_data_mat(P_x=P_x, P_i=None, A_x=Ax, A_i=None)
        s.update_rho(self.rho)
        m = l.shape[0]
        x0 = primal0 if primal0.shape == (n,) else np.zeros(n)
        y0 = dual0 if dual0.shape == (m,) else np.zeros(m)
        s.warm_start(x0, y0)
        solve_start = time.perf_counter()
        _solve_holding_sigint(s)
        while int(s.info.status_val) == OSQP_INTERRUPTED:
            # a SIGINT that OSQP's listener took all the same (delivered to another thread of the process while
            # the listener was installed): handed to Python's handler, then the same solve again from the same
            # start, so that this sample is the one an uninterrupted solve gives
            signal.raise_signal(signal.SIGINT)
            s.update_rho(self.rho)
            s.warm_start(x0, y0)
            _solve_holding_sigint(s)
        solver_time = time.perf_counter() - solve_start
        elapsed = time.perf_counter() - start
        info = s.info
        status_val = int(info.status_val)
        text = OSQP_STATUS_TEXT.get(status_val) or str(info.status)
        solution = s.solution
        x, y = solution.x, solution.y  # (each access copies OSQP's arrays into new numpy arrays)
        iters = int(info.iter)
        if status_val == 1 and _finite(x):
            return QPResult(x, STATUS_SOLVED, text, iters, elapsed, x, y, solver_time)
        if status_val == 2 and _finite(x):
            return QPResult(x, STATUS_INACCURATE, text, iters, elapsed, x, y, solver_time)
        return replace(fallback(problem, f"osqp: {text}", iters, elapsed), solver_time=solver_time)


# ------------------------------------------------------------------------------------------------
class DNNBackend(QPBackend):
    """The paper's delayed projection neural network, Eqs. (25)-(28).

    ``mu = [dU; kappa]``, ``G = [[Y, S'], [-S, 0]]``, ``p = [gamma; psi]`` (adopted: ``+psi``, the sign the
    KKT point of ``S dU <= psi`` needs), ``P_Phi`` = clipping to ``[mu_min, mu_max]`` with the increment box
    on dU and ``kappa in [0, kappa_max]``.  The network

        mu_dot = -2 mu + P_Phi(mu - D (G mu + p)) + mu(t - eps)

    is integrated by explicit Euler in fictitious time with step ``step`` and the delay ``eps`` equal to
    ``delay`` Euler steps (history before the start: the initial value), warm-started from the last
    solution, and stops when the fixed-point residual ``|mu - P_Phi(mu - D (G mu + p))|_inf`` of (25) is
    below ``tol``.  Adopted: the scalar alpha of the paper is replaced by the diagonal ``D`` with
    ``D_i = 1/Y_ii`` on the primal rows and ``D_j = 1/(S_j Y^-1 S_j')`` on the multiplier rows; a positive
    diagonal leaves the equilibrium (the QP's KKT point) unchanged."""

    name = "dnn"
    title = "the delayed projection network (25)-(28)"
    options = {"step": "dnn_step", "delay": "dnn_delay", "tol": "dnn_tol", "max_iter": "dnn_max_iter",
               "kappa_max": "dnn_kappa_max"}

    def __init__(self, step: float = 0.4, delay: int = 1, tol: float = 1e-11, max_iter: int = 200000,
                 kappa_max: float = 1e8):
        self.step, self.delay, self.tol, self.max_iter, self.kappa_max = step, delay, tol, max_iter, kappa_max

    def solve(self, problem: MPCProblem, primal0: np.ndarray, dual0: np.ndarray) -> QPResult:
        start = time.perf_counter()
        Y, gamma, x_free, Phi = condensed_cost(problem)
        C, lo, hi = inequality_rows(problem, x_free, Phi)
        # one-sided rows S dU <= psi, keeping only finite bounds
        S = np.vstack([C, -C])
        psi = np.concatenate([hi, -lo])
        keep = np.isfinite(psi)
        S, psi = S[keep], psi[keep]
        n, m = problem.n_var, S.shape[0]
        G = np.block([[Y, S.T], [-S, np.zeros((m, m))]])
        p = np.concatenate([gamma, psi])
        du_max = np.tile(problem.du_max, problem.Np)
        mu_min = np.concatenate([-du_max, np.zeros(m)])
        mu_max = np.concatenate([du_max, np.full(m, self.kappa_max)])
        Y_inv = np.linalg.inv(Y)
        D = np.concatenate([1.0 / np.diag(Y), 1.0 / np.einsum("ij,jk,ik->i", S, Y_inv, S)])
        mu = np.concatenate([primal0 if primal0.shape == (n,) else np.zeros(n),
                             dual0 if dual0.shape == (m,) else np.zeros(m)])
        mu = np.clip(mu, mu_min, mu_max)
        history = [mu] * (self.delay + 1)  # history[0] = mu(t - eps), history[-1] = mu(t)
        h = self.step
        residual = math.inf
        for it in range(1, self.max_iter + 1):
            projected = np.clip(mu - D * (G @ mu + p), mu_min, mu_max)
            residual = float(np.max(np.abs(mu - projected))) if mu.size else 0.0
            if residual < self.tol:
                break
            delayed = history[0]
            mu = mu + h * (-2.0 * mu + projected + delayed)
            history = history[1:] + [mu]
        else:
            elapsed = time.perf_counter() - start
            return fallback(problem, f"dnn: residual {residual:.3g} above tol {self.tol:g} after {it} iterations",
                            it, elapsed)
        elapsed = time.perf_counter() - start
        if not _finite(mu):
            return fallback(problem, "dnn: non-finite state", it, elapsed)
        return QPResult(mu[:n].copy(), STATUS_SOLVED, "solved", it, elapsed, mu[:n].copy(), mu[n:].copy())


# ------------------------------------------------------------------------------------------------
class CVXPYBackend(QPBackend):
    """Reference solution with cvxpy, written from the cost (23) and the constraints (20) directly:
    variables ``x(k..k+Np)``, ``u(k..k+Np-1)``, ``du(k..k+Np-1)``, equality constraints of the model (18)
    and of the increments, bounds on u, du and x.  None of the condensed matrices is used.

    The problem is built once per shape with cvxpy Parameters (A_d, B_d, x0, u(k-1), x_d, bounds) and solved
    with ``solver`` (Clarabel by default)."""

    name = "cvxpy"
    title = "cvxpy (the reference)"
    bench_variants = {"cvxpy-osqp": {"solver": "OSQP"}, "cvxpy-clarabel": {"solver": "CLARABEL"}}

    def __init__(self, solver: str = "CLARABEL", **solver_options):
        try:
            import cvxpy  # noqa: F401
        except ImportError:
            raise ValueError("qp = 'cvxpy' needs the optional package cvxpy (pip install 'mwmr-fmi[cvxpy]')") from None
        self.solver = solver
        defaults = REFERENCE_OPTIONS.get(solver, {})
        self.solver_options = {**defaults, **solver_options}
        self._cache: dict = {}

    def _build(self, problem: MPCProblem):
        import cvxpy as cp

        nx, nu, Np = problem.nx, problem.nu, problem.Np
        par = dict(
            A=cp.Parameter((nx, nx)), B=cp.Parameter((nx, nu)), x0=cp.Parameter(nx), u_prev=cp.Parameter(nu),
            u_max=cp.Parameter(nu, nonneg=True), du_max=cp.Parameter(nu, nonneg=True),
            sq=cp.Parameter(nx, nonneg=True), sp=cp.Parameter(nu, nonneg=True), sq_x_ref=cp.Parameter(nx),
        )
        x = cp.Variable((Np + 1, nx))
        u = cp.Variable((Np, nu))
        du = cp.Variable((Np, nu))
        cons = [x[0] == par["x0"]]
        cost = 0
        for j in range(Np):
            u_before = par["u_prev"] if j == 0 else u[j - 1]
            cons += [
                u[j] == u_before + du[j],
                x[j + 1] == par["A"] @ x[j] + par["B"] @ u[j],
                cp.abs(u[j]) <= par["u_max"],
                cp.abs(du[j]) <= par["du_max"],
            ]
            # |x - x_d|^2_Q + |du|^2_P, Q = diag(q), P = diag(p), written through sqrt weights
            # (sqrt(q) * x_d is its own parameter so that the problem stays DPP)
            cost += cp.sum_squares(cp.multiply(par["sq"], x[j + 1]) - par["sq_x_ref"])
            cost += cp.sum_squares(cp.multiply(par["sp"], du[j]))
        if problem.has_state_bounds:
            for j in range(1, Np + 1):
                for i in range(nx):
                    if np.isfinite(problem.x_min[i]):
                        cons.append(x[j, i] >= problem.x_min[i])
                    if np.isfinite(problem.x_max[i]):
                        cons.append(x[j, i] <= problem.x_max[i])
        prob = cp.Problem(cp.Minimize(cost), cons)
        return prob, par, du

    def solve(self, problem: MPCProblem, primal0: np.ndarray, dual0: np.ndarray) -> QPResult:
        import cvxpy as cp

        start = time.perf_counter()
        key = (problem.nx, problem.nu, problem.Np, tuple(problem.x_min), tuple(problem.x_max))
        if key not in self._cache:
            self._cache[key] = self._build(problem)
        prob, par, du = self._cache[key]
        par["A"].value, par["B"].value = problem.A_d, problem.B_d
        par["x0"].value, par["u_prev"].value = problem.x0, problem.u_prev
        # an infinite bound is a bound no value reaches; cvxpy parameters must be finite
        par["u_max"].value = np.minimum(problem.u_max, _BIG)
        par["du_max"].value = np.minimum(problem.du_max, _BIG)
        par["sq"].value, par["sp"].value = np.sqrt(problem.q), np.sqrt(problem.p)
        par["sq_x_ref"].value = np.sqrt(problem.q) * problem.x_ref
        try:
            prob.solve(solver=self.solver, **self.solver_options)
        except cp.error.SolverError as exc:
            return fallback(problem, f"cvxpy: {exc}", 0, time.perf_counter() - start)
        elapsed = time.perf_counter() - start
        iters = int(prob.solver_stats.num_iters or 0) if prob.solver_stats is not None else 0
        value = du.value
        if prob.status in ("optimal", "optimal_inaccurate") and value is not None and _finite(value):
            code = STATUS_SOLVED if prob.status == "optimal" else STATUS_INACCURATE
            flat = np.asarray(value, dtype=float).reshape(-1)
            return QPResult(flat, code, prob.status, iters, elapsed, flat.copy())
        return fallback(problem, f"cvxpy: {prob.status}", iters, elapsed)


class DAQPBackend(QPBackend):
    """DAQP, a dual active-set solver for small dense QPs (optional dependency ``daqp``), on the condensed
    QP (24): the increment box as simple bounds, the input (and state) bounds as general rows.  A
    ``daqp.Model`` is set up once per problem shape and updated at every solve; every solve starts from
    an empty active set (``sense`` reset), so its answer depends only on its arguments."""

    name = "daqp"
    title = "daqp (optional package)"

    def __init__(self, primal_tol: float = 1e-10):
        try:
            import daqp
        except ImportError:
            raise ValueError("qp = 'daqp' needs the optional package daqp (pip install daqp)") from None
        self._daqp = daqp
        self.primal_tol = primal_tol
        self._model = None
        self._key = None
        self._condenser = None

    def solve(self, problem: MPCProblem, primal0: np.ndarray, dual0: np.ndarray) -> QPResult:
        start = time.perf_counter()
        key = (problem.nx, problem.nu, problem.Np, problem.has_state_bounds)
        if self._condenser is None or self._condenser.key != key:
            self._condenser = condense.condenser(problem, _BIG)  # None: numpy condenses
        r = repeated(problem)
        if self._condenser is not None:  # (19)-(24) and the bounds of (20) in one compiled call
            Y, gamma, x_free, Phi, _, lower, upper = self._condenser.qp_data(problem, r)
            C = (inequality_rows(problem, x_free, Phi)[0]
                 if problem.has_state_bounds or self._model is None or key != self._key else None)
        else:
            Y, gamma, x_free, Phi = condensed_cost(problem)
            C, lo, hi = inequality_rows(problem, x_free, Phi)
            upper = np.minimum(np.concatenate([r.du_max, hi]), _BIG)
            lower = np.maximum(np.concatenate([r.neg_du_max, lo]), -_BIG)
        try:
            if self._model is None or key != self._key:
                self._model = self._daqp.Model()
                self._model.settings = {"primal_tol": self.primal_tol}
                self._sense = np.zeros(upper.shape[0], dtype=np.int32)
                # (copies: DAQP may keep the arrays it is set up with, and the condenser's buffers change)
                flag = self._model.setup(Y.copy(), gamma.copy(), np.array(C, order="C"), upper.copy(), lower.copy(),
                                         self._sense)
                flag = flag[0] if isinstance(flag, tuple) else flag
                if flag < 0:
                    self._model = None
                    return fallback(problem, f"daqp: setup exitflag {flag}", 0, time.perf_counter() - start)
                self._key = key
            else:
                self._sense.fill(0)  # a cold active set (DAQP may have written its last one here)
                # the constraint matrix [T] (or [T; Phi]) is constant without state bounds
                self._model.update(H=Y, f=gamma, A=np.array(C, order="C") if problem.has_state_bounds else None,
                                   bupper=upper, blower=lower, sense=self._sense)
            solve_start = time.perf_counter()
            x, _, exitflag, info = self._model.solve()
            solver_time = time.perf_counter() - solve_start
        except Exception as exc:  # the solver's own error: report, never raise
            self._model = None
            return fallback(problem, f"daqp: {exc}", 0, time.perf_counter() - start)
        elapsed = time.perf_counter() - start
        iters = int(info.get("iterations", 0)) if isinstance(info, dict) else 0
        x = np.asarray(x, dtype=float)
        if exitflag in DAQP_OK and _finite(x):
            return QPResult(x.copy(), STATUS_SOLVED if exitflag == 1 else STATUS_INACCURATE,
                            f"daqp exitflag {exitflag}", iters, elapsed, x.copy(), solver_time=solver_time)
        return replace(fallback(problem, f"daqp: exitflag {exitflag}", iters, elapsed), solver_time=solver_time)


#: DAQP exit flags that carry a usable solution (1 optimal, 2 soft optimal).
DAQP_OK = (1, 2)

#: Tight tolerances of the reference solvers (the defaults stop near 1e-8 relative).
REFERENCE_OPTIONS = {
    "CLARABEL": dict(tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12, tol_ktratio=1e-10),
    "OSQP": dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=100000, polish=True),
}

#: Stand-in for an infinite bound in the cvxpy reference (far beyond any reachable value).
_BIG = 1e12

#: The registry of the MPC's QP back ends (24), name -> class, in the order every list shows them: adding a back end
#: is its class and its entry here (plus the MPCParams fields of its options, if it has any).  The ``qp``
#: parameter's choices, the command line's ``--qp``, the sweep's ``qp`` quantity, the FormationMPC's description and
#: the benchmark's rows are all made from it.
BACKENDS: dict[str, type[QPBackend]] = {c.name: c for c in (OSQPBackend, DNNBackend, CVXPYBackend, DAQPBackend)}


def make_backend(name: str, **options) -> QPBackend:
    """The QP back end called ``name`` (one of :data:`BACKENDS`)."""
    if name not in BACKENDS:
        raise ValueError(f"qp = {name!r} is invalid: must be one of {', '.join(BACKENDS)}")
    return BACKENDS[name](**options)


def backend_options(name: str, params) -> dict:
    """The constructor keywords of back end ``name`` from the MPC parameters ``params`` (its :attr:`options`)."""
    return {k: getattr(params, f) for k, f in BACKENDS[name].options.items()}


def bench_variants() -> dict[str, tuple[str, dict]]:
    """Every variant the benchmark times: row name -> (back end, constructor keywords)."""
    out: dict[str, tuple[str, dict]] = {}
    for name, cls in BACKENDS.items():
        for row, kwargs in (cls.bench_variants or {name: {}}).items():
            out[row] = (name, kwargs)
    return out
