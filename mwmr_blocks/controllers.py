"""Wheel-level dynamics control, Section 4 and Eqs. (31)-(46).

One block, :class:`WheelController`, with the law chosen by name (``eso-asmc``, ``smc``, ``ratsmc``).
Every law computes an acceleration command ``a`` and the block applies the common torque map
``tau = M_n a + H_n w`` of (42), (45), (46) with the *nominal* robot, so no law repeats it.

The block is sampled: at each call (time t) it reads ``w_d``, ``w_d_dot`` and ``w``, computes the torque,
holds it over ``[t, t + dt)`` and advances its internal states (ESO, integrals, adaptive gains) by one
forward Euler step of ``dt``.  The outputs returned are those computed at t.
"""

from __future__ import annotations

import math

from typing import Mapping

import numpy as np

from .block import Block, State, names, vector
from .dynamics import N_WHEELS, friction_matrix, mass_matrix, saturate
from .params import ControllerParams, ESOParams, RobotParams
from .plant import WHEELS
from .registry import CONTROL_LAWS
from .mpc import W_D, W_D_DOT

TAU = names("tau", 4)
F_HAT = names("f_hat", 4)
S = names("s", 4)
E1 = names("e1_", 4)
E2 = names("e2_", 4)


def sig(e: np.ndarray, power: float) -> np.ndarray:
    """``sig^a(e) = |e|^a sgn(e)`` of Eq. (46), elementwise."""
    return np.abs(e) ** power * np.sign(e)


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

    def error_matrix(self) -> np.ndarray:
        """``A_tilde`` of Eq. (33); Hurwitz for the adopted gains."""
        I = np.eye(N_WHEELS)
        return np.block([[-self.M_inv_H - self.params.kz1 * I, I], [-self.params.kz2 * I, np.zeros((4, 4))]])

    def derivative(self, w_hat: np.ndarray, f_hat: np.ndarray, w: np.ndarray, tau: np.ndarray):
        """Right-hand side of (32) for ``(w_hat, f_hat)``; ``tau`` is the commanded torque, saturated here."""
        w_err = w - w_hat
        w_hat_dot = (-self.M_inv_H @ w_hat + f_hat + self.M_inv @ saturate(tau, self.robot.tau_max)
                     + self.params.kz1 * w_err)
        f_hat_dot = self.params.kz2 * w_err
        return w_hat_dot, f_hat_dot


class ControlLaw:
    """A law fills ``command`` (acceleration command, sliding variable, disturbance estimate) and ``advance``
    (its own states' Euler update).  ``e2 = int e1`` is kept by the block for every law."""

    def __init__(self, params: ControllerParams):
        self.params = params

    def initial_state(self) -> State:
        return {}

    def command(self, state: State, e1, e2, w, w_d_dot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError  # pragma: no cover - interface

    def advance(self, state: State, e1, s, w, tau, dt) -> State:
        return {}


class ESOASMC(ControlLaw):
    """ESO-ASMC, Eqs. (37)-(42) with the ESO (32).

    ``s = e1 + K1 e2`` (38); ``sat(s_i/chi)`` (39); ``s_delta = s - chi sat(s)``;
    ``k2_i_dot = Upsilon_i |s_delta_i|``, ``k3_i_dot = zeta_i s_delta_i^2`` (40);
    ``a = K1 e1 + w_d_dot + K2 sat(s) + K3 s_delta - f_hat`` (42, without the proof-only ``dtau``)."""

    def __init__(self, params: ControllerParams):
        super().__init__(params)
        self.eso = ESO(params.eso, params.robot)

    def initial_state(self) -> State:
        g = self.params.asmc
        return {
            "w_hat": np.asarray(self.params.w_hat0, dtype=float),
            "f_hat": np.zeros(N_WHEELS),
            "k2": np.full(N_WHEELS, g.k2_0),
            "k3": np.full(N_WHEELS, g.k3_0),
        }

    def _surface(self, s):
        chi = self.params.asmc.chi
        sat_s = np.clip(s / chi, -1.0, 1.0)
        return sat_s, s - chi * sat_s

    def command(self, state, e1, e2, w, w_d_dot):
        g = self.params.asmc
        s = e1 + g.K1 * e2
        sat_s, s_delta = self._surface(s)
        f_hat = state["f_hat"]
        a = g.K1 * e1 + w_d_dot + state["k2"] * sat_s + state["k3"] * s_delta - f_hat
        return a, s, f_hat

    def advance(self, state, e1, s, w, tau, dt):
        g = self.params.asmc
        _, s_delta = self._surface(s)
        w_hat_dot, f_hat_dot = self.eso.derivative(state["w_hat"], state["f_hat"], w, tau)
        return {
            "w_hat": state["w_hat"] + dt * w_hat_dot,
            "f_hat": state["f_hat"] + dt * f_hat_dot,
            "k2": state["k2"] + dt * g.upsilon * np.abs(s_delta),
            "k3": state["k3"] + dt * g.zeta * s_delta**2,
        }


class SMC(ControlLaw):
    """Conventional SMC, Eq. (45): ``s = e1 + K1 e2``, ``a = K1 e1 + w_d_dot + K2 sgn(s) + K3 s``;
    no disturbance estimate (``f_hat = 0``)."""

    def command(self, state, e1, e2, w, w_d_dot):
        g = self.params.smc
        s = e1 + g.K1 * e2
        a = g.K1 * e1 + w_d_dot + g.K2 * np.sign(s) + g.K3 * s
        return a, s, np.zeros(N_WHEELS)


class RATSMC(ControlLaw):
    """RATSMC, Eq. (46): ``s = e1 + int(c1 sig^s1(e1) + c2 sig^s2(e1))`` (the integral sign lost in print),
    ``a = K2 |s|^nu sgn(s) + K3 s + w_d_dot + c1 sig^s1(e1) + c2 sig^s2(e1) - f_hat``,
    ``f_hat_dot = varsigma1 s``."""

    def initial_state(self) -> State:
        return {"sigma_int": np.zeros(N_WHEELS), "f_hat": np.zeros(N_WHEELS)}

    def _terminal(self, e1):
        g = self.params.ratsmc
        return g.c1 * sig(e1, g.sigma1) + g.c2 * sig(e1, g.sigma2)

    def command(self, state, e1, e2, w, w_d_dot):
        g = self.params.ratsmc
        terminal = self._terminal(e1)
        s = e1 + state["sigma_int"]
        f_hat = state["f_hat"]
        a = g.K2 * sig(s, g.nu) + g.K3 * s + w_d_dot + terminal - f_hat
        return a, s, f_hat

    def advance(self, state, e1, s, w, tau, dt):
        g = self.params.ratsmc
        return {
            "sigma_int": state["sigma_int"] + dt * self._terminal(e1),
            "f_hat": state["f_hat"] + dt * g.varsigma1 * s,
        }


LAWS = {"eso-asmc": ESOASMC, "smc": SMC, "ratsmc": RATSMC}
if tuple(LAWS) != CONTROL_LAWS:  # pragma: no cover - a law added in one place only
    raise RuntimeError(f"mwmr_blocks.registry.CONTROL_LAWS {CONTROL_LAWS} and LAWS {tuple(LAWS)} differ")
#: Relative tolerance when a communication step is cut into sub-steps (dt = max_substep is one sub-step).
SUBSTEP_RTOL = 1e-9


class WheelController(Block):
    """The dynamics controller of one robot: inputs ``w_d1..4``, ``w_d_dot1..4``, ``w1..4``; outputs the
    commanded torque ``tau1..4`` (unsaturated; the plant saturates), ``f_hat1..4``, ``s1..4``,
    ``e1_1..4 = w_d - w`` and ``e2_1..4 = int e1`` (37), all computed at the call time and held."""

    inputs = W_D + W_D_DOT + WHEELS
    outputs = TAU + F_HAT + S + E1 + E2

    def __init__(self, params: ControllerParams | None = None):
        self.params = params or ControllerParams()
        self.law: ControlLaw = LAWS[self.params.controller](self.params)
        self.M = mass_matrix(self.params.robot)
        self.H = friction_matrix(self.params.robot)

    def initial_state(self) -> State:
        state = {"e2": np.zeros(N_WHEELS), "held": np.zeros(len(self.outputs))}
        state.update(self.law.initial_state())
        return state

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, state["held"].tolist()))

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        self._check_step(inputs, dt)
        w_d, w_d_dot, w = vector(inputs, W_D), vector(inputs, W_D_DOT), vector(inputs, WHEELS)
        e1, e2 = w_d - w, state["e2"]
        a, s, f_hat = self.law.command(state, e1, e2, w, w_d_dot)
        tau = self.M @ a + self.H @ w
        held = np.concatenate((tau, f_hat, s, e1, e2))  # in the order of self.outputs
        out = dict(zip(self.outputs, held.tolist()))
        # the command holds over dt; the observer and the integrals advance in n equal forward-Euler sub-steps
        n = max(1, math.ceil(dt / self.params.max_substep * (1.0 - SUBSTEP_RTOL)))
        h = dt / n
        law_state = state
        for _ in range(n):
            law_state = self.law.advance(law_state, e1, s, w, tau, h)
        new = {"e2": e2 + dt * e1, "held": held}
        new.update(law_state)
        return new, out
