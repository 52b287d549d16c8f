"""The MPC's condensed QP (19)-(24) in compiled C (``csrc/mwmr_condense.c``), called through ctypes.

:class:`Condenser` holds, for one problem shape, the buffers the C function reads and writes, and returns the QP data
of a :class:`mwmr_blocks.qp.MPCProblem` in one call: ``Y``, ``gamma``, ``x_free``, ``Phi`` (as
:func:`mwmr_blocks.qp.condensed_cost`, which stays as the oracle: 1e-12), the upper triangle of ``Y`` in
compressed-column order (OSQP's ``P_x``) and the bound vectors ``l``, ``u`` of (20).

The library: ``_condense.so`` beside this module when a build put it there (an FMU carries its own, compiled when it
is built, so that it needs no compiler where it runs), else compiled once per source version into the user's cache
(``$MWMR_CACHE_DIR``, else ``$XDG_CACHE_HOME/mwmr-fmi``, else ``~/.cache/mwmr-fmi``) with the project's toolchain
(:mod:`mwmr_blocks.toolchain`).  Where neither is possible :func:`library` is None and :attr:`UNAVAILABLE` says why:
the back ends then condense with numpy (the same numbers to round-off, slower).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

CSRC = Path(__file__).resolve().parent / "csrc"
SOURCE = CSRC / "mwmr_condense.c"
HEADER = CSRC / "mwmr_condense.h"
#: The library a build placed beside this module (an FMU's private copy has one).
PREBUILT = Path(__file__).resolve().parent / "_condense.so"
#: Environment variable naming the cache folder of the compiled library.
CACHE_ENV = "MWMR_CACHE_DIR"
#: Environment variable that turns the compiled condensing off (any non-empty value): numpy condenses.
DISABLE_ENV = "MWMR_NO_COMPILED_CONDENSING"

_P = ctypes.POINTER(ctypes.c_double)


class Args(ctypes.Structure):
    """``mwmr_condense_args`` of ``csrc/mwmr_condense.h``, field for field."""

    _fields_ = [("nx", ctypes.c_int), ("nu", ctypes.c_int), ("np", ctypes.c_int), ("state_bounds", ctypes.c_int),
                ("inf_value", ctypes.c_double),
                *[(name, _P) for name in ("A", "B", "x0", "u_prev", "q2", "p2", "x_ref", "u_max", "du_max", "x_min",
                                          "x_max", "work", "Y", "P_x", "gamma", "x_free", "Phi", "l", "u")]]


def source_digest() -> str:
    """The hash of the C source and header (the cached library's name carries it)."""
    h = hashlib.sha256()
    for path in (SOURCE, HEADER):
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "mwmr-fmi"


def build(out: Path) -> Path:
    """Compile the library into ``out`` (atomically: a temporary file beside it, then renamed)."""
    from .toolchain import compile_shared

    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        compile_shared([SOURCE], Path(tmp), [CSRC], what="the MPC's condensing (mwmr_blocks/csrc/mwmr_condense.c)")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


#: Why the compiled condensing is not used in this process (None: it is, or it was not asked for yet).
UNAVAILABLE: str | None = None
_LIBRARY: "ctypes.CDLL | None | bool" = False  # False: not looked for yet


def library():
    """The ``mwmr_condense`` function of the compiled library, or None (see :data:`UNAVAILABLE`)."""
    global _LIBRARY, UNAVAILABLE
    if _LIBRARY is False:
        _LIBRARY, UNAVAILABLE = None, None
        if os.environ.get(DISABLE_ENV):
            UNAVAILABLE = f"turned off by {DISABLE_ENV}"
        else:
            try:
                path = PREBUILT if PREBUILT.is_file() else cache_dir() / f"mwmr_condense-{source_digest()}.so"
                if not path.is_file():
                    build(path)
                fn = ctypes.CDLL(str(path)).mwmr_condense
                fn.argtypes, fn.restype = [ctypes.POINTER(Args)], ctypes.c_int
                _LIBRARY = fn
            except Exception as exc:  # no compiler, an unwritable cache, a library that does not load
                UNAVAILABLE = f"{type(exc).__name__}: {exc}"
    return _LIBRARY


class Condenser:
    """The compiled condensing for one problem shape ``(nx, nu, Np, state_bounds)``; :meth:`qp_data` fills and
    returns its buffers, which the next call overwrites (the caller hands them to its solver, which copies)."""

    def __init__(self, function, nx: int, nu: int, Np: int, state_bounds: bool, inf_value: float):
        self.key = (nx, nu, Np, state_bounds)
        self._fn = function
        n, rows = Np * nu, Np * nx
        m = 2 * n + (rows if state_bounds else 0)
        f = lambda size: np.zeros(size)  # noqa: E731
        self.A, self.B, self.x0, self.u_prev = f(nx * nx), f(nx * nu), f(nx), f(nu)
        self.q2, self.p2, self.x_ref = f(rows), f(n), f(rows)
        self.u_max, self.du_max, self.x_min, self.x_max = f(n), f(n), f(rows), f(rows)
        self.work = f((Np + 2) * nx * nx + Np * nx * nu)
        self.Y, self.P_x, self.gamma = f(n * n), f(n * (n + 1) // 2), f(n)
        self.x_free, self.Phi, self.l, self.u = f(rows), f(rows * n), f(m), f(m)
        ptr = lambda a: a.ctypes.data_as(_P)  # noqa: E731
        self._args = Args(nx, nu, Np, int(state_bounds), float(inf_value),
                          *[ptr(getattr(self, name)) for name, _ in Args._fields_[5:]])
        self._ref = ctypes.byref(self._args)
        self._constants = self._B_source = None
        self.Y_matrix, self.Phi_matrix = self.Y.reshape(n, n), self.Phi.reshape(rows, n)
        self.A_matrix, self.B_matrix = self.A.reshape(nx, nx), self.B.reshape(nx, nu)

    def qp_data(self, problem, r) -> tuple[np.ndarray, ...]:
        """``(Y, gamma, x_free, Phi, P_x, l, u)`` of ``problem`` (its repeated weights and bounds ``r``,
        :func:`mwmr_blocks.qp.repeated`), in this condenser's buffers."""
        if self._constants is not r:  # the weights and bounds: copied when they are other arrays
            for name in ("q2", "p2", "x_ref", "u_max", "du_max", "x_min", "x_max"):
                getattr(self, name)[:] = getattr(r, name)
            self._constants = r
        self.A_matrix[:] = problem.A_d
        B = problem.B_d
        if B is not self._B_source or B.flags.writeable:  # (a read-only array seen last is as it was copied)
            self.B_matrix[:] = B
            self._B_source = B
        self.x0[:] = problem.x0
        self.u_prev[:] = problem.u_prev
        if self._fn(self._ref) != 0:  # pragma: no cover - the shape is checked when the condenser is made
            raise ValueError(f"mwmr_condense refused the shape {self.key}")
        return self.Y_matrix, self.gamma, self.x_free, self.Phi_matrix, self.P_x, self.l, self.u


def condenser(problem, inf_value: float = np.inf) -> Condenser | None:
    """A :class:`Condenser` for the problem's shape, or None when the compiled library is not available."""
    fn = library()
    if fn is None:
        return None
    nx, nu, Np = problem.nx, problem.nu, problem.Np
    if min(nx, nu, Np) < 1:
        raise ValueError(f"problem shape nx = {nx}, nu = {nu}, Np = {Np} is invalid: every size must be at least 1")
    return Condenser(fn, nx, nu, Np, problem.has_state_bounds, inf_value)
