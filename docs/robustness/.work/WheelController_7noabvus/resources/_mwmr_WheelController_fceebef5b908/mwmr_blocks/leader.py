"""The leader robot: a kinematic reference, Eqs. (47), (1) and (4)."""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .block import Block, State, StepOut
from .dynamics import integrate, matvec3, rows
from .kinematics import jacobian, jacobian_pinv, world_velocity
from .params import LeaderParams, RobotParams
from .plant import BODY_VELOCITY, POSE, WHEELS

BodyProfile = Callable[[float], Sequence[float]]


class Leader(Block):
    """Kinematic leader (adopted: it follows its reference exactly).

    ``kind='paper'``: wheel speeds (47), ``w1 = w4 = a - b cos(omega_ref t)``, ``w2 = w3 = a + b cos(omega_ref t)``,
    body velocity ``v = J w`` (1).  ``kind='body-velocity'``: ``v(t) = v0 + v_amp cos(v_omega t + v_phase)``
    and ``w = J+ v`` (2); a Python callable ``profile(t) -> v`` may replace the formula.
    The pose integrates (4).  No inputs; outputs pose, body velocity and wheel speeds at the output time.
    """

    inputs = ()
    outputs = POSE + BODY_VELOCITY + WHEELS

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

    def wheel_speeds(self, t: float) -> list[float]:
        """Eq. (47) (``paper``), else ``J+ v(t)`` (2)."""
        if self._paper:
            c = math.cos(self.params.omega_ref * t)
            return [m + c * a for m, a in zip(self._w_mean, self._w_amp)]
        return matvec3(self._J_pinv, self.body_velocity(t))

    def body_velocity(self, t: float) -> list[float]:
        """``v(t)``: ``J w(t)`` of (47) and (1), the profile callable, or the body-velocity formula."""
        p = self.params
        if self._paper:
            c = math.cos(p.omega_ref * t)
            return [m + c * a for m, a in zip(self._v_mean, self._v_amp)]
        if self.profile is not None:
            return [float(x) for x in self.profile(t)]
        return [v0 + a * math.cos(p.v_omega * t + phi) for v0, a, phi in self._v_terms]

    def initial_state(self) -> State:
        p = self.params
        return {"pose": np.array([p.x0, p.y0, p.theta0], dtype=float)}

    def _outputs(self, t: float, pose: Sequence[float]) -> list[float]:
        return [*pose, *self.body_velocity(t), *self.wheel_speeds(t)]

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, self._outputs(t, state["pose"].tolist())))

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        pose = integrate(lambda s, x: world_velocity(x[2], self.body_velocity(s)), t, state["pose"].tolist(), dt,
                         self.params.method, self.params.substeps)  # Eq. (4)
        return {"pose": np.array(pose)}, self._outputs(t + dt, pose), None
