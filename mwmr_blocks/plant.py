"""One Mecanum robot as a plant: wheel dynamics (29)-(30) and world kinematics (4)."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .block import Block, State, names, vector
from .dynamics import Disturbance, WheelModel, integrate, saturate
from .kinematics import jacobian, world_velocity
from .params import DisturbanceParams, PlantParams, RobotParams

POSE = ("x", "y", "theta")
BODY_VELOCITY = ("vx", "vy", "omega")
WHEELS = names("w", 4)
TORQUES = names("tau", 4)
DISTURBANCES = names("f", 4)
APPLIED = names("tau_sat", 4)


class Plant(Block):
    """Robot with state ``[x, y, theta, w1..w4]`` driven by the wheel torques.

    ``w_dot = M^-1 sat(tau) - M^-1 H w + f_dis(t)`` (29) with the *true* parameters ``robot``,
    ``[x_dot, y_dot, theta_dot] = Rot(theta) J w`` (4).  The torque input is held over the step and
    saturated (30); both equations are integrated together with ``params.method`` in
    ``params.substeps`` sub-steps.

    Inputs ``tau1..tau4`` (N m); outputs pose, body velocity ``J w``, wheel speeds, the true
    disturbance ``f1..f4`` at the output time and the applied torques ``sat(tau)`` of the last step.
    """

    inputs = TORQUES
    outputs = POSE + BODY_VELOCITY + WHEELS + DISTURBANCES + APPLIED

    def __init__(
        self,
        robot: RobotParams | None = None,
        params: PlantParams | None = None,
        disturbance: DisturbanceParams | None = None,
    ):
        self.robot = robot or RobotParams()
        self.params = params or PlantParams()
        self.disturbance = Disturbance(disturbance or DisturbanceParams())
        self.model = WheelModel(self.robot)
        self.J = jacobian(self.robot)

    def _derivative(self, t: float, z: np.ndarray, drive: np.ndarray) -> np.ndarray:
        """Time derivative of ``z = [x, y, theta, w1..w4]``, Eqs. (4) and (29), with the torque term
        ``drive = M^-1 sat(tau)`` (constant over a step) given."""
        w = z[3:]
        out = np.empty(7)
        out[:3] = world_velocity(z[2], self.J @ w)  # Eq. (4): Rot(theta) J w
        out[3:] = drive - self.model.M_inv_H @ w + self.disturbance(t)  # Eq. (29)
        return out

    def initial_state(self) -> State:
        p = self.params
        return {
            "z": np.array([p.x0, p.y0, p.theta0, *p.w0], dtype=float),
            "tau_sat": np.zeros(4),
        }

    def _outputs(self, t: float, z: np.ndarray, tau_sat: np.ndarray) -> dict:
        values = np.concatenate((z[:3], self.J @ z[3:], z[3:], self.disturbance(t), tau_sat))
        return dict(zip(self.outputs, values.tolist()))

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return self._outputs(t, state["z"], state["tau_sat"])

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        self._check_step(inputs, dt)
        tau_sat = saturate(vector(inputs, TORQUES), self.robot.tau_max)
        drive = self.model.M_inv @ tau_sat
        z = integrate(lambda s, z: self._derivative(s, z, drive), t, state["z"], dt,
                      self.params.method, self.params.substeps)
        new = {"z": z, "tau_sat": tau_sat}
        return new, self._outputs(t + dt, z, tau_sat)
