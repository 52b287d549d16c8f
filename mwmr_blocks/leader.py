"""The leader robot: a kinematic reference, Eqs. (47), (1) and (4)."""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .block import Block, State, StepOut
from .dynamics import matvec3, rows
from .kinematics import jacobian, jacobian_pinv
from .params import LeaderParams, RobotParams
from .plant import BODY_VELOCITY, POSE, WHEELS

BodyProfile = Callable[[float], Sequence[float]]

#: rad: the most the leader's reference may turn within one integrator sub-step, at its fastest angular rate
#: (:meth:`Leader.fastest_rate`): its accuracy bound. RK4's relative error per sub-step on a rotation of that angle
#: is about angle^5 / 120 (3e-6); the paper's scenario turns 0.001 rad per 0.01 s step. A longer step needs more
#: ``substeps``: a host's step of 1000 s in one RK4 step put the leader 43,750 m away.
MAX_TURN_PER_SUBSTEP = 0.2


class Leader(Block):
    """Kinematic leader (adopted: it follows its reference exactly).

    ``kind='paper'``: wheel speeds (47), ``w1 = w4 = a - b cos(omega_ref t)``, ``w2 = w3 = a + b cos(omega_ref t)``,
    body velocity ``v = J w`` (1).  ``kind='body-velocity'``: ``v(t) = v0 + v_amp cos(v_omega t + v_phase)``
    and ``w = J+ v`` (2); a Python callable ``profile(t) -> v`` may replace the formula.
    The pose integrates (4).  No inputs; outputs pose, body velocity and wheel speeds at the output time.
    """

    inputs = ()
    outputs = POSE + BODY_VELOCITY + WHEELS
    state_layout = (("pose", 3),)

    def __init__(self, params: LeaderParams | None = None, robot: RobotParams | None = None,
                 profile: BodyProfile | None = None):
        self.params = params or LeaderParams()
        self.robot = robot or RobotParams()
        self.J = jacobian(self.robot)
        self.J_pinv = jacobian_pinv(self.robot)
        self._J_pinv = rows(self.J_pinv)
        self.profile = profile
        p = self.params
        self._paper = p.kind == "paper" and profile is None
        # (47) as w(t) = w_mean + cos(omega_ref t) w_amp, so that v(t) = J w_mean + cos(omega_ref t) J w_amp
        w_mean = np.full(4, p.a)
        w_amp = p.b * np.array([-1.0, 1.0, 1.0, -1.0])
        self._w_mean, self._w_amp = w_mean.tolist(), w_amp.tolist()
        self._v_mean, self._v_amp = (self.J @ w_mean).tolist(), (self.J @ w_amp).tolist()
        self._v_terms = tuple(zip(*(tuple(map(float, v)) for v in (p.v0, p.v_amp, p.v_phase))))

        self._fastest = self.fastest_rate()
        self.body_velocity: Callable[[float], Sequence[float]] = self._velocity_function()
        self._step = self._pose_step()
        self._outputs = self._outputs_function()

    def fastest_rate(self) -> float | None:
        """rad/s: the fastest angular rate in the pose's rate (4), ``Rot(theta) v(t)``: the frequency of the reference
        (``omega_ref`` of (47), ``v_omega``) where it varies, and the largest yaw rate ``|omega_z(t)|``; 0 for a
        constant body velocity without yaw (any step is exact then); None for a profile callable (not known)."""
        p = self.params
        if self.profile is not None:
            return None
        if self._paper:
            mean, amp, freq = self._v_mean, self._v_amp, p.omega_ref
        else:
            mean, amp, freq = [float(v) for v in p.v0], [float(v) for v in p.v_amp], p.v_omega
        varies = any(a != 0.0 for a in amp)
        return max(freq if varies else 0.0, abs(mean[2]) + abs(amp[2]))

    def check_step(self, dt: float) -> None:
        """The accuracy bound: a sub-step (``dt / substeps``) turns the reference by at most
        :data:`MAX_TURN_PER_SUBSTEP` at its fastest rate (:meth:`fastest_rate`); a longer one is refused, saying how
        many sub-steps would do."""
        rate, n = self._fastest, self.params.substeps
        if rate and rate * dt / n > MAX_TURN_PER_SUBSTEP:
            need = math.ceil(rate * dt / MAX_TURN_PER_SUBSTEP)
            raise ValueError(f"step {dt!r} s in {n} sub-step(s) turns the leader's reference by {rate * dt / n:.3g} rad "
                             f"per sub-step at its fastest rate {rate:.3g} rad/s, beyond its accuracy bound of "
                             f"{MAX_TURN_PER_SUBSTEP} rad: take a shorter step, or substeps = {need} or more")

    def wheel_speeds(self, t: float) -> list[float]:
        """Eq. (47) (``paper``), else ``J+ v(t)`` (2)."""
        if self._paper:
            c = math.cos(self.params.omega_ref * t)
            return [m + c * a for m, a in zip(self._w_mean, self._w_amp)]
        return matvec3(self._J_pinv, self.body_velocity(t))

    def _velocity_function(self) -> Callable[[float], Sequence[float]]:
        """``body_velocity(t)``: ``v(t)``, ``J w(t)`` of (47) and (1), the profile callable, or the body-velocity
        formula, with its constants bound once."""
        p = self.params
        cos = math.cos
        if self._paper:
            (m1, m2, m3), (a1, a2, a3), omega = self._v_mean, self._v_amp, p.omega_ref

            def paper(t):
                c = cos(omega * t)
                return m1 + c * a1, m2 + c * a2, m3 + c * a3
            return paper
        if self.profile is not None:
            profile = self.profile
            return lambda t: [float(x) for x in profile(t)]
        terms, omega = self._v_terms, p.v_omega
        return lambda t: [v0 + a * cos(omega * t + phi) for v0, a, phi in terms]

    def initial_state(self) -> State:
        p = self.params
        return (float(p.x0), float(p.y0), float(p.theta0))  # the pose

    def _outputs_function(self) -> Callable[[float, Sequence[float]], list[float]]:
        """``outputs(t, pose)``: the pose, ``v(t)`` and ``w(t)`` (for (47): both from one cosine)."""
        if not self._paper:
            return lambda t, pose: [*pose, *self.body_velocity(t), *self.wheel_speeds(t)]
        (m1, m2, m3), (a1, a2, a3) = self._v_mean, self._v_amp
        (n1, n2, n3, n4), (b1, b2, b3, b4) = self._w_mean, self._w_amp
        omega, cos = self.params.omega_ref, math.cos

        def paper(t, pose):
            c = cos(omega * t)
            return [*pose, m1 + c * a1, m2 + c * a2, m3 + c * a3, n1 + c * b1, n2 + c * b2, n3 + c * b3, n4 + c * b4]
        return paper

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, self._outputs(t, state)))

    def _pose_step(self) -> Callable[[float, Sequence[float], float], tuple[float, float, float]]:
        """``step(t, pose, dt)``: the pose integrated over ``[t, t + dt]`` by (4), ``Rot(theta) v(t)``, with the
        method in its sub-steps.  The rate depends on t and theta only, so RK4's stages carry theta alone (the
        same operations as classical RK4 on the whole pose, whose x and y stages no rate reads)."""
        velocity, cos, sin = self.body_velocity, math.cos, math.sin
        n = self.params.substeps

        if self._paper:  # v(t) of (47) and (1) in the rate itself (one call less per stage)
            (m1, m2, m3), (a1, a2, a3), omega = self._v_mean, self._v_amp, self.params.omega_ref

            def rate(t, th):
                k = cos(omega * t)
                vx, vy = m1 + k * a1, m2 + k * a2
                c, s = cos(th), sin(th)
                return c * vx - s * vy, s * vx + c * vy, m3 + k * a3
        else:
            def rate(t, th):
                vx, vy, wz = velocity(t)
                c, s = cos(th), sin(th)
                return c * vx - s * vy, s * vx + c * vy, wz

        def rk4(t, pose, h):
            x, y, th = pose
            hh = 0.5 * h
            a = rate(t, th)
            b = rate(t + hh, th + hh * a[2])
            c = rate(t + hh, th + hh * b[2])
            d = rate(t + h, th + h * c[2])
            h6 = h / 6.0
            return (x + h6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]), y + h6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]),
                    th + h6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2]))

        def euler(t, pose, h):
            x, y, th = pose
            dx, dy, dth = rate(t, th)
            return x + h * dx, y + h * dy, th + h * dth

        one = {"rk4": rk4, "euler": euler}[self.params.method]
        if n == 1:
            return one

        def substeps(t, pose, dt):  # sub-step times t + i h, computed (never accumulated)
            h = dt / n
            for i in range(n):
                pose = one(t + i * h, pose, h)
            return pose
        return substeps

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        pose = self._step(t, state, dt)  # Eq. (4)
        return pose, self._outputs(t + dt, pose), None
