"""Wheel-level dynamics control, Section 4 and Eqs. (31)-(46).

One block, :class:`WheelController`, with the law chosen by name (``eso-asmc``, ``smc``, ``ratsmc``).
Every law computes an acceleration command ``a`` and the block applies the common torque map
``tau = M_n a + H_n w`` of (42), (45), (46) with the *nominal* robot, so no law repeats it.

The block is sampled: at each call (time t) it reads ``w_d``, ``w_d_dot`` and ``w``, computes the torque,
holds it over ``[t, t + dt)`` and advances its internal states (ESO, integrals, adaptive gains) by forward
Euler sub-steps of ``dt``.  The outputs returned are those computed at t.  The arithmetic is per wheel on
floats (every gain matrix of the paper is a multiple of the identity but ``M_n``).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .block import Block, State, StepOut, names
from .dynamics import N_WHEELS, friction_matrix, mass_matrix, matvec4, rows, saturate
from .params import ControllerParams, ESOParams, ParameterError, RobotParams
from .plant import WHEELS
from .registry import CONTROL_LAWS
from .mpc import W_D, W_D_DOT

Vec = list[float]

TAU = names("tau", 4)
F_HAT = names("f_hat", 4)
S = names("s", 4)
E1 = names("e1_", 4)
E2 = names("e2_", 4)


def sig(e: float, power: float) -> float:
    """``sig^a(e) = |e|^a sgn(e)`` of Eq. (46)."""
    return math.copysign(abs(e) ** power, e) if e else 0.0


def sgn(x: float) -> float:
    """``sgn`` of Eq. (45) (zero at zero)."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


class ESO:
    """Extended state observer (32): ``w_hat_dot = -M^-1 H w_hat + f_hat + M^-1 sat(tau) + K_z1 (w - w_hat)``,
    ``f_hat_dot = K_z2 (w - w_hat)``, with the nominal M, H.  Error dynamics (33):
    ``A_tilde = [[-M^-1 H - K_z1, I], [-K_z2, 0]]``."""

    def __init__(self, params: ESOParams, robot: RobotParams):
        self.params = params
        self.robot = robot
        M_inv = np.linalg.inv(mass_matrix(robot))
        self.M_inv = M_inv
        self.M_inv_H = M_inv @ friction_matrix(robot)
        self._M_inv, self._M_inv_H = rows(M_inv), rows(self.M_inv_H)

    def error_matrix(self) -> np.ndarray:
        """``A_tilde`` of Eq. (33); Hurwitz for the adopted gains."""
        I = np.eye(N_WHEELS)
        return np.block([[-self.M_inv_H - self.params.kz1 * I, I], [-self.params.kz2 * I, np.zeros((4, 4))]])

    def euler_limit(self) -> float:
        """The longest forward-Euler step ``h`` of (32) whose error dynamics (33) still decay: ``|1 + h lambda| < 1``
        for every eigenvalue ``lambda`` of ``A_tilde``, i.e. ``h < min(-2 Re(lambda) / |lambda|^2)`` (about 0.134 s
        for the adopted gains and the nominal robot)."""
        lam = np.linalg.eigvals(self.error_matrix())
        return float(np.min(-2.0 * lam.real / np.abs(lam) ** 2))

    def drive(self, tau: Vec) -> Vec:
        """``M^-1 sat(tau)`` of (32) for the commanded torque ``tau`` (saturated here)."""
        return matvec4(self._M_inv, saturate(tau, self.robot.tau_max))

    def euler_step(self, w_hat: Vec, f_hat: Vec, w: Vec, drive: Vec, h: float) -> tuple[Vec, Vec]:
        """``(w_hat, f_hat)`` after one forward-Euler step ``h`` of (32) (the same operations as
        ``x + h * derivative``, in one pass)."""
        kz1, kz2 = self.params.kz1, self.params.kz2
        w_new, f_new = [], []
        for fr, f, d, wi, x in zip(matvec4(self._M_inv_H, w_hat), f_hat, drive, w, w_hat):
            e = wi - x  # the speed error w - w_hat
            w_new.append(x + h * (-fr + f + d + kz1 * e))
            f_new.append(f + h * (kz2 * e))
        return w_new, f_new


class ControlLaw:
    """A law gives ``command`` (acceleration command, sliding variable, disturbance estimate, per wheel, and
    what its update needs of them, ``aux``) and ``advance`` (its own states' forward-Euler update over ``dt``).
    ``e2 = int e1`` is kept by the block for every law.  A law's state is a flat tuple of floats, its parts
    named by ``state_layout`` (the block's state holds it after ``e2``)."""

    #: the law's state parts, ``(name, length)`` in order
    state_layout: tuple[tuple[str, int], ...] = ()

    def __init__(self, params: ControllerParams):
        self.params = params

    def initial_state(self) -> tuple[float, ...]:
        return ()

    def command(self, state: tuple, e1: Vec, e2: Vec, w_d_dot: Vec) -> tuple[Vec, Vec, Vec, object]:
        raise NotImplementedError  # pragma: no cover - interface

    def prepare(self, tau: Vec) -> object:
        """What ``advance`` needs of the held torque, computed once per call (the ESO's drive)."""
        return None

    def advance(self, state: tuple, aux: object, s: Vec, w: Vec, held: object, dt: float) -> tuple[float, ...]:
        return state


class ESOASMC(ControlLaw):
    """ESO-ASMC, Eqs. (37)-(42) with the ESO (32).

    ``s = e1 + K1 e2`` (38); ``sat(s_i/chi)`` (39); ``s_delta = s - chi sat(s)``;
    ``k2_i_dot = Upsilon_i |s_delta_i|``, ``k3_i_dot = zeta_i s_delta_i^2`` (40);
    ``a = K1 e1 + w_d_dot + K2 sat(s) + K3 s_delta - f_hat`` (42, without the proof-only ``dtau``)."""

    state_layout = (("w_hat", N_WHEELS), ("f_hat", N_WHEELS), ("k2", N_WHEELS), ("k3", N_WHEELS))

    def __init__(self, params: ControllerParams):
        super().__init__(params)
        self.eso = ESO(params.eso, params.robot)

    def initial_state(self):
        g = self.params.asmc
        return (*map(float, self.params.w_hat0), *[0.0] * N_WHEELS, *[float(g.k2_0)] * N_WHEELS,
                *[float(g.k3_0)] * N_WHEELS)

    def command(self, state, e1, e2, w_d_dot):
        K1, chi = self.params.asmc.K1, self.params.asmc.chi
        f_hat = state[4:8]
        a, s, s_delta = [], [], []
        for e, i, wdd, k2, k3, fh in zip(e1, e2, w_d_dot, state[8:12], state[12:16], f_hat):
            si = e + K1 * i  # (38)
            sat_s = si / chi  # sat(s_i / chi) (39)
            sat_s = 1.0 if sat_s > 1.0 else -1.0 if sat_s < -1.0 else sat_s
            sd = si - chi * sat_s  # s_delta
            a.append(K1 * e + wdd + k2 * sat_s + k3 * sd - fh)  # (42)
            s.append(si)
            s_delta.append(sd)
        return a, s, f_hat, s_delta

    def prepare(self, tau):
        return self.eso.drive(tau)

    def advance(self, state, s_delta, s, w, held, dt):
        g = self.params.asmc
        w_hat, f_hat = self.eso.euler_step(state[0:4], state[4:8], w, held, dt)
        rate2, rate3 = dt * g.upsilon, dt * g.zeta
        k2, k3 = [], []
        for a, b, sd in zip(state[8:12], state[12:16], s_delta):  # (40)
            k2.append(a + rate2 * abs(sd))
            k3.append(b + rate3 * sd**2)
        return (*w_hat, *f_hat, *k2, *k3)


class SMC(ControlLaw):
    """Conventional SMC, Eq. (45): ``s = e1 + K1 e2``, ``a = K1 e1 + w_d_dot + K2 sgn(s) + K3 s``;
    no disturbance estimate (``f_hat = 0``)."""

    def command(self, state, e1, e2, w_d_dot):
        g = self.params.smc
        s = [a + g.K1 * b for a, b in zip(e1, e2)]
        a = [g.K1 * e + wdd + g.K2 * sgn(si) + g.K3 * si for e, si, wdd in zip(e1, s, w_d_dot)]
        return a, s, [0.0] * N_WHEELS, None


class RATSMC(ControlLaw):
    """RATSMC, Eq. (46): ``s = e1 + int(c1 sig^s1(e1) + c2 sig^s2(e1))`` (the integral sign lost in print),
    ``a = K2 |s|^nu sgn(s) + K3 s + w_d_dot + c1 sig^s1(e1) + c2 sig^s2(e1) - f_hat``,
    ``f_hat_dot = varsigma1 s``."""

    state_layout = (("sigma_int", N_WHEELS), ("f_hat", N_WHEELS))

    def initial_state(self):
        return (0.0,) * (2 * N_WHEELS)

    def _terminal(self, e1: Vec) -> Vec:
        g = self.params.ratsmc
        return [g.c1 * sig(e, g.sigma1) + g.c2 * sig(e, g.sigma2) for e in e1]

    def command(self, state, e1, e2, w_d_dot):
        g = self.params.ratsmc
        terminal = self._terminal(e1)
        s = [e + i for e, i in zip(e1, state[0:4])]
        f_hat = state[4:8]
        a = [g.K2 * sig(si, g.nu) + g.K3 * si + wdd + term - fh
             for si, wdd, term, fh in zip(s, w_d_dot, terminal, f_hat)]
        return a, s, f_hat, terminal

    def advance(self, state, terminal, s, w, held, dt):
        g = self.params.ratsmc
        return (*[i + dt * term for i, term in zip(state[0:4], terminal)],
                *[f + dt * g.varsigma1 * si for f, si in zip(state[4:8], s)])


LAWS = {"eso-asmc": ESOASMC, "smc": SMC, "ratsmc": RATSMC}
if tuple(LAWS) != CONTROL_LAWS:  # pragma: no cover - a law added in one place only
    raise RuntimeError(f"mwmr_blocks.registry.CONTROL_LAWS {CONTROL_LAWS} and LAWS {tuple(LAWS)} differ")
#: Relative tolerance when a communication step is cut into sub-steps (dt = max_substep is one sub-step).
SUBSTEP_RTOL = 1e-9
#: The most observer sub-steps one communication step may take (at max_substep = 0.1 s: 1000 s), so that a call
#: returns in bounded time (about 20 us of Python per sub-step); a longer step is refused.
MAX_SUBSTEPS = 10_000


class WheelController(Block):
    """The dynamics controller of one robot: inputs ``w_d1..4``, ``w_d_dot1..4``, ``w1..4``; outputs the
    commanded torque ``tau1..4`` (unsaturated; the plant saturates), ``f_hat1..4``, ``s1..4``,
    ``e1_1..4 = w_d - w`` and ``e2_1..4 = int e1`` (37), all computed at the call time and held over the step
    (zero before the first call).  State: ``e2``, then the law's (:attr:`ControlLaw.state_layout`)."""

    inputs = W_D + W_D_DOT + WHEELS
    outputs = TAU + F_HAT + S + E1 + E2

    def __init__(self, params: ControllerParams | None = None):
        self.params = params or ControllerParams()
        self.law: ControlLaw = LAWS[self.params.controller](self.params)
        eso = getattr(self.law, "eso", None)
        if eso is not None and not self.params.max_substep < (limit := eso.euler_limit()):
            # the observer's sub-step beyond the forward-Euler limit of (33): its estimates grow without bound
            raise ParameterError(f"parameter max_substep = {self.params.max_substep!r} s is invalid: the observer's "
                                 f"forward-Euler sub-step must be below {limit:.6g} s, the stability limit of its "
                                 f"error dynamics (33) with Kz1 = {eso.params.kz1!r}, Kz2 = {eso.params.kz2!r} and the "
                                 f"nominal robot", "max_substep", self.params.max_substep)
        self.state_layout = (("e2", N_WHEELS), *self.law.state_layout)
        self.M = mass_matrix(self.params.robot)
        self.H = friction_matrix(self.params.robot)
        self._M = rows(self.M)
        self._lam = float(self.params.robot.lam)  # H_n = lambda I (9)

    def _substeps(self, dt: float) -> int:
        return max(1, math.ceil(dt / self.params.max_substep * (1.0 - SUBSTEP_RTOL)))

    def check_step(self, dt: float) -> None:
        """At most :data:`MAX_SUBSTEPS` observer sub-steps of at most ``max_substep`` (bounded time per call)."""
        n = self._substeps(dt)
        if n > MAX_SUBSTEPS:
            raise ValueError(f"step {dt!r} s needs {n} observer sub-steps of at most max_substep = "
                             f"{self.params.max_substep!r} s; at most {MAX_SUBSTEPS} per step: take a shorter step")

    def initial_state(self) -> State:
        return (0.0,) * N_WHEELS + self.law.initial_state()

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict.fromkeys(self.outputs, 0.0)

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        w = u[8:12]
        e1 = [a - b for a, b in zip(u[0:4], w)]  # (37)
        e2, law_state = state[0:4], state[4:]
        a, s, f_hat, aux = self.law.command(law_state, e1, e2, u[4:8])
        lam, (a1, a2, a3, a4) = self._lam, a
        tau = [m1 * a1 + m2 * a2 + m3 * a3 + m4 * a4 + lam * wi  # tau = M_n a + H_n w
               for (m1, m2, m3, m4), wi in zip(self._M, w)]
        values = [*tau, *f_hat, *s, *e1, *e2]  # in the order of self.outputs
        # the command holds over dt; the observer and the integrals advance in n equal forward-Euler sub-steps
        n = self._substeps(dt) if dt > self.params.max_substep else 1
        h = dt / n
        held = self.law.prepare(tau)
        for _ in range(n):
            law_state = self.law.advance(law_state, aux, s, w, held, h)
        return (*[b + dt * a for a, b in zip(e1, e2)], *law_state), values, None
