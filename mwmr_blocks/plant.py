"""One Mecanum robot as a plant: wheel dynamics (29)-(30) and world kinematics (4)."""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .block import Block, State, StepOut, names
from .dynamics import Disturbance, mass_matrix, matvec4, rows, saturate, stable_step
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
    state_layout = (("z", 7), ("tau_sat", 4))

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
        self._rate = self._derivative_function()
        self._outputs = self._outputs_function()
        self._integrate = self._integrator()

    def derivative(self, t: float, z: Sequence[float], drive: Sequence[float]) -> list[float]:
        """Time derivative of ``z = [x, y, theta, w1..w4]``, Eqs. (4) and (29), with the torque term
        ``drive = M^-1 sat(tau)`` (constant over a step) given."""
        return list(self._rate(t, *z[2:], *drive))

    def _derivative_function(self) -> Callable[..., tuple[float, ...]]:
        """``rate(t, theta, w1, w2, w3, w4, d1, d2, d3, d4)``: the time derivative of
        ``z = [x, y, theta, w1..w4]``, Eqs. (4) and (29), which depends on t, theta and w only, with the torque
        term ``d = M^-1 sat(tau)`` (constant over a step) given; the rows of ``[J; M^-1 H]`` and the
        disturbance profile bound once."""
        (a1, a2, a3, a4), (b1, b2, b3, b4), (c1, c2, c3, c4), *friction = self._J_M_inv_H
        (p1, p2, p3, p4), (q1, q2, q3, q4), (r1, r2, r3, r4), (s1, s2, s3, s4) = friction
        disturbance, cos, sin = self.disturbance.at, math.cos, math.sin

        def derivative(t, theta, w1, w2, w3, w4, d1, d2, d3, d4):
            # v = J w (1) and the friction term M^-1 H w of (29)
            vx = a1 * w1 + a2 * w2 + a3 * w3 + a4 * w4
            vy = b1 * w1 + b2 * w2 + b3 * w3 + b4 * w4
            omega = c1 * w1 + c2 * w2 + c3 * w3 + c4 * w4
            f1, f2, f3, f4 = disturbance(t)
            c, s = cos(theta), sin(theta)
            return (c * vx - s * vy, s * vx + c * vy, omega,  # Eq. (4): Rot(theta) v
                    d1 - (p1 * w1 + p2 * w2 + p3 * w3 + p4 * w4) + f1,  # Eq. (29)
                    d2 - (q1 * w1 + q2 * w2 + q3 * w3 + q4 * w4) + f2,
                    d3 - (r1 * w1 + r2 * w2 + r3 * w3 + r4 * w4) + f3,
                    d4 - (s1 * w1 + s2 * w2 + s3 * w3 + s4 * w4) + f4)
        return derivative

    def _integrator(self) -> Callable[[float, Sequence[float], float, Sequence[float]], tuple[float, ...]]:
        """``integrate(t, z, dt, drive)``: z over ``[t, t + dt]`` by ``params.method`` (classical RK4 or forward
        Euler) in ``params.substeps`` equal sub-steps at the times ``t + i h`` (computed, never accumulated).  The
        stages carry theta and w alone (the rate reads nothing else): the same operations as the methods on all of
        z (``tests/blocks/oracle.py`` does that, with numpy)."""
        f = self._rate
        n = self.params.substeps

        def rk4(t, z, h, d):
            x, y, th, w1, w2, w3, w4 = z
            hh = 0.5 * h
            k1 = f(t, th, w1, w2, w3, w4, *d)
            k2 = f(t + hh, th + hh * k1[2], w1 + hh * k1[3], w2 + hh * k1[4], w3 + hh * k1[5], w4 + hh * k1[6], *d)
            k3 = f(t + hh, th + hh * k2[2], w1 + hh * k2[3], w2 + hh * k2[4], w3 + hh * k2[5], w4 + hh * k2[6], *d)
            k4 = f(t + h, th + h * k3[2], w1 + h * k3[3], w2 + h * k3[4], w3 + h * k3[5], w4 + h * k3[6], *d)
            h6 = h / 6.0
            return tuple([v + h6 * (a + 2.0 * b + 2.0 * c + e) for v, a, b, c, e in zip(z, k1, k2, k3, k4)])

        def euler(t, z, h, d):
            return tuple([v + h * k for v, k in zip(z, f(t, *z[2:], *d))])

        one = {"rk4": rk4, "euler": euler}[self.params.method]
        if n == 1:
            return one

        def substeps(t, z, dt, d):
            h = dt / n
            for i in range(n):
                z = one(t + i * h, z, h, d)
            return z
        return substeps

    def initial_state(self) -> State:
        p = self.params
        return (p.x0, p.y0, p.theta0, *map(float, p.w0), 0.0, 0.0, 0.0, 0.0)  # z, then sat(tau) of the last step

    def _outputs_function(self) -> Callable[[float, Sequence[float], Sequence[float]], list[float]]:
        """``outputs(t, z, tau_sat)``: pose, ``J w`` (1), w, ``f_dis(t)`` and the applied torques."""
        (a1, a2, a3, a4), (b1, b2, b3, b4), (c1, c2, c3, c4) = self._J
        disturbance = self.disturbance.at

        def outputs(t, z, tau_sat):
            x, y, theta, w1, w2, w3, w4 = z
            return [x, y, theta, a1 * w1 + a2 * w2 + a3 * w3 + a4 * w4, b1 * w1 + b2 * w2 + b3 * w3 + b4 * w4,
                    c1 * w1 + c2 * w2 + c3 * w3 + c4 * w4, w1, w2, w3, w4, *disturbance(t), *tau_sat]
        return outputs

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, self._outputs(t, state[:7], state[7:])))

    def check_step(self, dt: float) -> None:
        """A sub-step within the method's stability interval for the fastest wheel mode of (29)."""
        if dt > self.max_substep * self.params.substeps:
            raise ValueError(f"step {dt!r} s in {self.params.substeps} sub-step(s) of {self.params.method} is beyond "
                             f"its stability limit {self.max_substep:.6g} s per sub-step for the wheel dynamics (29) "
                             f"(fastest mode {self.fastest_rate:.6g} 1/s): take a shorter step or more substeps")

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        tau_sat = saturate(u, self.robot.tau_max)  # Eq. (30), held over the step
        z = self._integrate(t, state[:7], dt, matvec4(self._M_inv, tau_sat))
        return (*z, *tau_sat), self._outputs(t + dt, z, tau_sat), None
