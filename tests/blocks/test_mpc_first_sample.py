"""The first-sample rule of w_d_dot (PAPER.md section 3): w_d(-1) = J+ (v_l(t0) + u(-1)), u(-1) = 0."""

import dataclasses

import numpy as np
import pytest

from mwmr_blocks import FormationMPC, MPCParams
from mwmr_blocks.params import ParameterError

R, L, LW = 0.05, 0.8, 0.5
#: J+ of Eq. (2), written out here independently of mwmr_blocks.kinematics
J_PINV = np.array([[1, -1, -(L + LW)], [1, 1, L + LW], [1, 1, -(L + LW)], [1, -1, L + LW]]) / R
INPUTS = dict(x_l=0.0, y_l=0.0, theta_l=0.0, vx_l=0.04375, vy_l=0.03125, omega_l=0.0, x_f=-0.2, y_f=0.0, theta_f=0.0)
V_L = np.array([0.04375, 0.03125, 0.0])


def _first_two(params):
    mpc = FormationMPC(params)
    s1, o1 = mpc.step(0.0, mpc.initial_state(), INPUTS, params.Ts)
    s2, o2 = mpc.step(params.Ts, s1, INPUTS, params.Ts)
    get = lambda o, p: np.array([o[f"{p}{i}"] for i in range(1, 5)])  # noqa: E731
    return (get(o1, "w_d"), get(o1, "w_d_dot"), np.array([o1["du1"], o1["du2"], o1["du3"]]),
            get(o2, "w_d"), get(o2, "w_d_dot"))


def test_backward_from_the_first_sample():
    params = MPCParams()
    assert params.wd_dot_first == "backward"
    w_d0, w_d_dot0, du0, w_d1, w_d_dot1 = _first_two(params)
    # u(0) = u(-1) + du(0) = du(0): w_d(0) - w_d(-1) = J+ du(0)
    np.testing.assert_allclose(w_d0, J_PINV @ (V_L + du0), atol=1e-12)
    np.testing.assert_allclose(w_d_dot0, J_PINV @ du0 / params.Ts, atol=1e-9)
    assert np.abs(w_d_dot0).max() > 1.0  # the first increment is fed forward (about 0.8 rad/s over 0.1 s)
    np.testing.assert_allclose(w_d_dot1, (w_d1 - w_d0) / params.Ts, atol=1e-9)


def test_zero_variant_and_zero_rule():
    z = MPCParams(wd_dot_first="zero")
    w_d0, w_d_dot0, _, w_d1, w_d_dot1 = _first_two(z)
    assert np.all(w_d_dot0 == 0.0)
    np.testing.assert_allclose(w_d_dot1, (w_d1 - w_d0) / z.Ts, atol=1e-9)
    _, d0, _, _, d1 = _first_two(MPCParams(wd_dot="zero"))
    assert np.all(d0 == 0.0) and np.all(d1 == 0.0)


def test_wd_dot_first_is_validated():
    with pytest.raises(ParameterError, match="wd_dot_first = 'forward'"):
        dataclasses.replace(MPCParams(), wd_dot_first="forward")
