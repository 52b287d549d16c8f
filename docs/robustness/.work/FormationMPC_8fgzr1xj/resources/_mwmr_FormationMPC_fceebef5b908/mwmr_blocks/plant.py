"""One Mecanum robot as a plant: wheel dynamics (29)-(30) and world kinematics (4)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .block import Block, State, StepOut, names
from .dynamics import Disturbance, integrate, mass_matrix, matvec4, rows, saturate, stable_step
from .kinematics import jacobian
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
        M_inv = np.linalg.inv(mass_matrix(self.robot))
        self._M_inv = rows(M_inv)
        self._M_inv_H = rows(M_inv * self.robot.lam)  # M^-1 H with H = lambda I (9)
        self._J = rows(jacobian(self.robot))
        self._J_M_inv_H = self._J + self._M_inv_H
        # the step rule: the wheel modes of (29) decay at the rates lambda * eig(M^-1); a sub-step beyond the
        # method's stability interval for the fastest would let them grow (refused by check_step)
        self.fastest_rate = float(self.robot.lam * np.linalg.eigvalsh(M_inv).max())
        self.max_substep = stable_step(self.fastest_rate, self.params.method)

    def derivative(self, t: float, z: Sequence[float], drive: Sequence[float]) -> list[float]:
        """Time derivative of ``z = [x, y, theta, w1..w4]``, Eqs. (4) and (29), with the torque term
        ``drive = M^-1 sat(tau)`` (constant over a step) given."""
        theta, w1, w2, w3, w4 = z[2:]
        # v = J w (1) and the friction term M^-1 H w of (29): the seven rows of [J; M^-1 H] times w
        vx, vy, omega, h1, h2, h3, h4 = [a * w1 + b * w2 + c * w3 + d * w4 for a, b, c, d in self._J_M_inv_H]
        f1, f2, f3, f4 = self.disturbance(t)
        d1, d2, d3, d4 = drive
        c, s = math.cos(theta), math.sin(theta)
        return [c * vx - s * vy, s * vx + c * vy, omega,  # Eq. (4): Rot(theta) v
                d1 - h1 + f1, d2 - h2 + f2, d3 - h3 + f3, d4 - h4 + f4]  # Eq. (29)

    def initial_state(self) -> State:
        p = self.params
        return {
            "z": np.array([p.x0, p.y0, p.theta0, *p.w0], dtype=float),
            "tau_sat": np.zeros(4),
        }

    def _outputs(self, t: float, z: Sequence[float], tau_sat: Sequence[float]) -> list[float]:
        w = z[3:]
        return [*z[:3], *matvec4(self._J, w), *w, *self.disturbance(t), *tau_sat]

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, self._outputs(t, state["z"].tolist(), state["tau_sat"].tolist())))

    def check_step(self, dt: float) -> None:
        """A sub-step within the method's stability interval for the fastest wheel mode of (29)."""
        if dt > self.max_substep * self.params.substeps:
            raise ValueError(f"step {dt!r} s in {self.params.substeps} sub-step(s) of {self.params.method} is beyond "
                             f"its stability limit {self.max_substep:.6g} s per sub-step for the wheel dynamics (29) "
                             f"(fastest mode {self.fastest_rate:.6g} 1/s): take a shorter step or more substeps")

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        tau_sat = saturate(u, self.robot.tau_max)  # Eq. (30), held over the step
        drive = matvec4(self._M_inv, tau_sat)
        z = integrate(lambda s, z: self.derivative(s, z, drive), t, state["z"].tolist(), dt,
                      self.params.method, self.params.substeps)
        return {"z": np.array(z), "tau_sat": np.array(tau_sat)}, self._outputs(t + dt, z, tau_sat), None
