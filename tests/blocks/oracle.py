"""The numpy formulation of the blocks' per-step equations: the independent oracle of the float kernels.

Written from the paper's equations in matrix form (M_n, H_n, J, J+ as numpy matrices, Rot(theta) as a
rotation matrix, ``np.sign``/``np.clip`` on wheel vectors), as the blocks computed them before the kernels were
rewritten in plain floats; nothing here is imported by the product.
"""

from __future__ import annotations

import numpy as np

from mwmr_blocks.dynamics import friction_matrix, mass_matrix
from mwmr_blocks.kinematics import jacobian, jacobian_pinv
from mwmr_blocks.params import (
    ControllerParams,
    DisturbanceParams,
    LeaderParams,
    PlantParams,
    RobotParams,
)


def rot(theta: float) -> np.ndarray:
    """Rot(theta) of Eq. (4) as a matrix."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def disturbance(p: DisturbanceParams, t: float) -> np.ndarray:
    if p.kind == "none":
        return np.zeros(4)
    if p.kind == "paper":
        return p.amplitude * np.array([-np.sin(p.omega * t), np.sin(p.omega * t), -np.cos(p.omega * t),
                                       np.cos(p.omega * t)])
    return np.asarray(p.amplitudes) * np.sin(p.omega * t + np.asarray(p.phases)) + np.asarray(p.offsets)


def rk4(f, t, x, h):
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler(f, t, x, h):
    return x + h * f(t, x)


def integrate(f, t, x, dt, method, substeps):
    step = {"rk4": rk4, "euler": euler}[method]
    h = dt / substeps
    for i in range(substeps):
        x = step(f, t + i * h, x, h)
    return x


def plant_step(robot: RobotParams, params: PlantParams, dist: DisturbanceParams, t, z, tau, dt):
    """Eqs. (29)-(30) and (4): the new state z = [x, y, theta, w] and the applied torque."""
    M_inv = np.linalg.inv(mass_matrix(robot))
    J = jacobian(robot)
    tau_sat = np.clip(tau, -robot.tau_max, robot.tau_max)

    def f(s, z):
        w = z[3:]
        return np.concatenate((rot(z[2]) @ J @ w,
                               M_inv @ tau_sat - M_inv @ friction_matrix(robot) @ w + disturbance(dist, s)))

    return integrate(f, t, np.asarray(z, dtype=float), dt, params.method, params.substeps), tau_sat


def leader_body_velocity(p: LeaderParams, robot: RobotParams, t: float) -> np.ndarray:
    if p.kind == "paper":
        c = np.cos(p.omega_ref * t)
        return jacobian(robot) @ np.array([p.a - p.b * c, p.a + p.b * c, p.a + p.b * c, p.a - p.b * c])
    return np.asarray(p.v0) + np.asarray(p.v_amp) * np.cos(p.v_omega * t + np.asarray(p.v_phase))


def leader_step(p: LeaderParams, robot: RobotParams, t, pose, dt):
    """Eq. (4) with the reference (47) / the body-velocity profile; returns the new pose and ``J+ v``."""
    f = lambda s, x: rot(x[2]) @ leader_body_velocity(p, robot, s)  # noqa: E731
    pose = integrate(f, t, np.asarray(pose, dtype=float), dt, p.method, p.substeps)
    v = leader_body_velocity(p, robot, t + dt)
    return pose, v, jacobian_pinv(robot) @ v


def sig(e, a):
    return np.abs(e) ** a * np.sign(e)


def controller_step(p: ControllerParams, state: dict, w_d, w_d_dot, w, dt):
    """Eqs. (32), (37)-(42), (45), (46) and tau = M_n a + H_n w: the new state and (tau, f_hat, s, e1, e2)."""
    M, H = mass_matrix(p.robot), friction_matrix(p.robot)
    M_inv = np.linalg.inv(M)
    e1, e2 = np.asarray(w_d) - w, state["e2"]
    new = {k: np.array(v, dtype=float) for k, v in state.items()}
    n = max(1, int(np.ceil(dt / p.max_substep * (1.0 - 1e-9))))
    h = dt / n
    if p.controller == "eso-asmc":
        g = p.asmc
        s = e1 + g.K1 * e2
        sat_s = np.clip(s / g.chi, -1.0, 1.0)
        s_delta = s - g.chi * sat_s
        f_hat = state["f_hat"]
        a = g.K1 * e1 + w_d_dot + state["k2"] * sat_s + state["k3"] * s_delta - f_hat
        tau = M @ a + H @ w
        for _ in range(n):
            err = w - new["w_hat"]
            w_hat_dot = (-M_inv @ H @ new["w_hat"] + new["f_hat"] + M_inv @ np.clip(tau, -p.robot.tau_max,
                                                                                    p.robot.tau_max)
                         + p.eso.kz1 * err)
            new["w_hat"], new["f_hat"] = new["w_hat"] + h * w_hat_dot, new["f_hat"] + h * p.eso.kz2 * err
            new["k2"] = new["k2"] + h * g.upsilon * np.abs(s_delta)
            new["k3"] = new["k3"] + h * g.zeta * s_delta**2
    elif p.controller == "smc":
        g = p.smc
        s = e1 + g.K1 * e2
        f_hat = np.zeros(4)
        tau = M @ (g.K1 * e1 + w_d_dot + g.K2 * np.sign(s) + g.K3 * s) + H @ w
    else:
        g = p.ratsmc
        terminal = g.c1 * sig(e1, g.sigma1) + g.c2 * sig(e1, g.sigma2)
        s = e1 + state["sigma_int"]
        f_hat = state["f_hat"]
        tau = M @ (g.K2 * sig(s, g.nu) + g.K3 * s + w_d_dot + terminal - f_hat) + H @ w
        for _ in range(n):
            new["sigma_int"] = new["sigma_int"] + h * terminal
            new["f_hat"] = new["f_hat"] + h * g.varsigma1 * s
    new["e2"] = e2 + dt * e1
    return new, np.concatenate((tau, f_hat, s, e1, e2))


def objective(problem, du: np.ndarray) -> float:
    """The cost (23) of an increment sequence of an ``mwmr_blocks.qp.MPCProblem``, by simulating the model
    step by step (independent of the condensing the QP back ends solve)."""
    x, u, cost = problem.x0, problem.u_prev, 0.0
    for j in range(problem.Np):
        d = du[j * problem.nu:(j + 1) * problem.nu]
        u = u + d
        x = problem.A_d @ x + problem.B_d @ u
        cost += float(np.sum(problem.q * (x - problem.x_ref) ** 2) + np.sum(problem.p * d**2))
    return cost
