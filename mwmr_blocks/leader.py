"""The leader robot: a kinematic reference, Eqs. (47), (1) and (4)."""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

from .block import Block, State
from .dynamics import integrate
from .kinematics import jacobian, jacobian_pinv, world_velocity
from .params import LeaderParams, RobotParams
from .plant import BODY_VELOCITY, POSE, WHEELS

BodyProfile = Callable[[float], np.ndarray]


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
        self.profile = profile
        p = self.params
        # (47) as w(t) = w_mean + cos(omega_ref t) w_amp, so that v(t) = J w_mean + cos(omega_ref t) J w_amp
        self._w_mean = np.full(4, p.a)
        self._w_amp = p.b * np.array([-1.0, 1.0, 1.0, -1.0])
        self._v_mean, self._v_amp = self.J @ self._w_mean, self.J @ self._w_amp

    def wheel_speeds(self, t: float) -> np.ndarray:
        p = self.params
        if p.kind == "paper" and self.profile is None:
            return self._w_mean + math.cos(p.omega_ref * t) * self._w_amp
        return self.J_pinv @ self.body_velocity(t)

    def body_velocity(self, t: float) -> np.ndarray:
        p = self.params
        if self.profile is not None:
            return np.asarray(self.profile(t), dtype=float)
        if p.kind == "paper":
            return self._v_mean + math.cos(p.omega_ref * t) * self._v_amp
        return np.asarray(p.v0) + np.asarray(p.v_amp) * np.cos(p.v_omega * t + np.asarray(p.v_phase))

    def initial_state(self) -> State:
        p = self.params
        return {"pose": np.array([p.x0, p.y0, p.theta0], dtype=float)}

    def _outputs(self, t: float, pose: np.ndarray) -> dict:
        values = np.concatenate((pose, self.body_velocity(t), self.wheel_speeds(t)))
        return dict(zip(self.outputs, values.tolist()))

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return self._outputs(t, state["pose"])

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        self._check_step(inputs, dt)
        pose = integrate(lambda s, x: world_velocity(x[2], self.body_velocity(s)), t, state["pose"], dt,
                         self.params.method, self.params.substeps)
        return {"pose": pose}, self._outputs(t + dt, pose)
