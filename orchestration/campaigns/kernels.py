"""Reference kernels of the benchmark (``mwmr bench``): each block's equations for the paper's configuration written
as plainly as Python allows, scalars in local variables, no checks, no state format, no generality.

They are *not* part of the product: no run uses them.  They measure how close a block's ``step_values`` is to the
cost of its own arithmetic (issue 26: within 1.5x), and ``tests/blocks/test_kernels.py`` checks that they compute the
blocks' numbers bit for bit (same operations in the same order), so that the comparison is of equal work.

Each ``*_kernel(block)`` returns ``(state0, step)`` with ``step(t, state, u, dt) -> (state, outputs)``; the state is
a tuple of floats, the constants are read from the block once (its matrices, its parameters).
"""

from __future__ import annotations

import math


def plant_kernel(block):
    """The plant (paper disturbance, RK4, one sub-step): Eqs. (29)-(30) and (4) with the 7 rows of ``[J; M^-1 H]``
    and the 4 of ``M^-1``."""
    if (block.params.method, block.params.substeps, block.disturbance.params.kind) != ("rk4", 1, "paper"):
        raise ValueError("the plant kernel covers the paper's configuration (rk4, 1 sub-step, paper disturbance)")
    (a1, a2, a3, a4), (b1, b2, b3, b4), (c1, c2, c3, c4), *hm = block._J_M_inv_H
    (m11, m12, m13, m14), (m21, m22, m23, m24), (m31, m32, m33, m34), (m41, m42, m43, m44) = block._M_inv
    (h11, h12, h13, h14), (h21, h22, h23, h24), (h31, h32, h33, h34), (h41, h42, h43, h44) = hm
    tmax, amp, om = block.robot.tau_max, block.disturbance.params.amplitude, block.disturbance.params.omega
    cos, sin = math.cos, math.sin
    p = block.params

    def deriv(t, th, w1, w2, w3, w4, d1, d2, d3, d4):
        vx = a1 * w1 + a2 * w2 + a3 * w3 + a4 * w4
        vy = b1 * w1 + b2 * w2 + b3 * w3 + b4 * w4
        wz = c1 * w1 + c2 * w2 + c3 * w3 + c4 * w4
        s, c = amp * sin(om * t), amp * cos(om * t)
        ct, st = cos(th), sin(th)
        return (ct * vx - st * vy, st * vx + ct * vy, wz,
                d1 - (h11 * w1 + h12 * w2 + h13 * w3 + h14 * w4) + -s,
                d2 - (h21 * w1 + h22 * w2 + h23 * w3 + h24 * w4) + s,
                d3 - (h31 * w1 + h32 * w2 + h33 * w3 + h34 * w4) + -c,
                d4 - (h41 * w1 + h42 * w2 + h43 * w3 + h44 * w4) + c)

    def step(t, z, u, dt):
        x, y, th, w1, w2, w3, w4 = z[:7]
        t1, t2, t3, t4 = [tmax if v > tmax else -tmax if v < -tmax else v for v in u]
        d1 = m11 * t1 + m12 * t2 + m13 * t3 + m14 * t4
        d2 = m21 * t1 + m22 * t2 + m23 * t3 + m24 * t4
        d3 = m31 * t1 + m32 * t2 + m33 * t3 + m34 * t4
        d4 = m41 * t1 + m42 * t2 + m43 * t3 + m44 * t4
        hh = 0.5 * dt
        k1 = deriv(t, th, w1, w2, w3, w4, d1, d2, d3, d4)
        k2 = deriv(t + hh, th + hh * k1[2], w1 + hh * k1[3], w2 + hh * k1[4], w3 + hh * k1[5], w4 + hh * k1[6],
                   d1, d2, d3, d4)
        k3 = deriv(t + hh, th + hh * k2[2], w1 + hh * k2[3], w2 + hh * k2[4], w3 + hh * k2[5], w4 + hh * k2[6],
                   d1, d2, d3, d4)
        k4 = deriv(t + dt, th + dt * k3[2], w1 + dt * k3[3], w2 + dt * k3[4], w3 + dt * k3[5], w4 + dt * k3[6],
                   d1, d2, d3, d4)
        h6 = dt / 6.0
        z = tuple(v + h6 * (a + 2.0 * b + 2.0 * c + d) for v, a, b, c, d in zip((x, y, th, w1, w2, w3, w4), k1, k2, k3, k4))
        w1, w2, w3, w4 = z[3:]
        te = t + dt
        s, c = amp * sin(om * te), amp * cos(om * te)
        out = [*z[:3], a1 * w1 + a2 * w2 + a3 * w3 + a4 * w4, b1 * w1 + b2 * w2 + b3 * w3 + b4 * w4,
               c1 * w1 + c2 * w2 + c3 * w3 + c4 * w4, w1, w2, w3, w4, -s, s, -c, c, t1, t2, t3, t4]
        return (*z, t1, t2, t3, t4), out

    return (p.x0, p.y0, p.theta0, *map(float, p.w0), 0.0, 0.0, 0.0, 0.0), step


def leader_kernel(block):
    """The leader (paper reference (47), RK4, one sub-step): the pose integrates Rot(theta) J w(t) (4)."""
    p = block.params
    if (p.kind, p.method, p.substeps, block.profile) != ("paper", "rk4", 1, None):
        raise ValueError("the leader kernel covers the paper's configuration (47) with rk4 in one sub-step")
    (vm1, vm2, vm3), (va1, va2, va3) = block._v_mean, block._v_amp
    (wm1, wm2, wm3, wm4), (wa1, wa2, wa3, wa4) = block._w_mean, block._w_amp
    om = p.omega_ref
    cos, sin = math.cos, math.sin

    def deriv(t, th):
        c = cos(om * t)
        vx, vy, wz = vm1 + c * va1, vm2 + c * va2, vm3 + c * va3
        ct, st = cos(th), sin(th)
        return ct * vx - st * vy, st * vx + ct * vy, wz

    def step(t, z, u, dt):
        x, y, th = z
        hh = 0.5 * dt
        k1 = deriv(t, th)
        k2 = deriv(t + hh, th + hh * k1[2])
        k3 = deriv(t + hh, th + hh * k2[2])
        k4 = deriv(t + dt, th + dt * k3[2])
        h6 = dt / 6.0
        z = (x + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]), y + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
             th + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]))
        c = cos(om * (t + dt))
        return z, [*z, vm1 + c * va1, vm2 + c * va2, vm3 + c * va3, wm1 + c * wa1, wm2 + c * wa2, wm3 + c * wa3,
                   wm4 + c * wa4]

    return (p.x0, p.y0, p.theta0), step


def eso_asmc_kernel(block):
    """The ESO-ASMC wheel controller, Eqs. (32), (37)-(42), one observer sub-step per call (dt <= max_substep)."""
    par = block.params
    if par.controller != "eso-asmc":
        raise ValueError("the controller kernel covers ESO-ASMC")
    g, e = par.asmc, par.eso
    K1, chi, ups, zeta, kz1, kz2 = g.K1, g.chi, g.upsilon, g.zeta, e.kz1, e.kz2
    M, lam, tmax = block._M, block._lam, par.robot.tau_max
    Mi, MiH = block.law.eso._M_inv, block.law.eso._M_inv_H

    def mv(m, v1, v2, v3, v4):
        return [a * v1 + b * v2 + c * v3 + d * v4 for a, b, c, d in m]

    def step(t, z, u, dt):
        w = u[8:12]
        f_hat = z[8:12]
        e1, s, acc, sd, e2n, k2n, k3n = [], [], [], [], [], [], []
        r2, r3 = dt * ups, dt * zeta
        for wd, wdd, wi, e2, fh, k2, k3 in zip(u[0:4], u[4:8], w, z[0:4], f_hat, z[12:16], z[16:20]):
            e = wd - wi
            si = e + K1 * e2
            sat_s = si / chi
            sat_s = 1.0 if sat_s > 1.0 else -1.0 if sat_s < -1.0 else sat_s
            d = si - chi * sat_s
            acc.append(K1 * e + wdd + k2 * sat_s + k3 * d - fh)
            e1.append(e)
            s.append(si)
            sd.append(d)
            e2n.append(e2 + dt * e)
            k2n.append(k2 + r2 * abs(d))
            k3n.append(k3 + r3 * d**2)
        a1, a2, a3, a4 = acc
        tau = [m1 * a1 + m2 * a2 + m3 * a3 + m4 * a4 + lam * wi for (m1, m2, m3, m4), wi in zip(M, w)]
        drive = mv(Mi, *[tmax if x > tmax else -tmax if x < -tmax else x for x in tau])
        w_hat = z[4:8]
        wn, fn = [], []
        for x, f, h, dr, wi in zip(w_hat, f_hat, mv(MiH, *w_hat), drive, w):
            er = wi - x
            wn.append(x + dt * (-h + f + dr + kz1 * er))
            fn.append(f + dt * (kz2 * er))
        return (*e2n, *wn, *fn, *k2n, *k3n), [*tau, *f_hat, *s, *e1, *z[0:4]]

    return (0.0, 0.0, 0.0, 0.0, *map(float, par.w_hat0), 0.0, 0.0, 0.0, 0.0, *[g.k2_0] * 4, *[g.k3_0] * 4), step
