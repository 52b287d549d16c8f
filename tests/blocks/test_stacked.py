"""The stacked n-follower QP (17) equals n per-follower QPs."""

import numpy as np
import pytest

from mwmr_blocks import FormationMPC, MPCParams, StackedFormationMPC, make_backend
from mwmr_blocks.formation import relative_state
from mwmr_blocks.mpc import build_problem


@pytest.mark.parametrize("name", ["osqp", "cvxpy"])
def test_stacked_equals_per_follower(name):
    rng = np.random.default_rng(5)
    n = 4
    params = MPCParams()
    leader_pose, v_l = np.array([1.0, 0.5, 0.3]), np.array([0.04, 0.03, 0.05])
    followers = [leader_pose + rng.normal(scale=0.3, size=3) for _ in range(n)]
    u_prev = rng.uniform(-0.16, 0.16, size=(n, 3))
    stacked = StackedFormationMPC(n, params, make_backend(name)).solve(leader_pose, v_l, followers, u_prev)
    assert stacked.ok
    first = stacked.du[: 3 * n].reshape(n, 3)
    single = make_backend(name)
    for i in range(n):
        x = relative_state(leader_pose, followers[i])
        res = single.solve(build_problem(params, x, u_prev[i], v_l), np.zeros(0), np.zeros(0))
        np.testing.assert_allclose(first[i] / params.du_max, res.du[:3] / params.du_max, atol=1e-6)


def test_stacked_one_follower_is_the_block_problem():
    params = MPCParams()
    mpc = FormationMPC(params)
    inputs = dict(x_l=0.0, y_l=0.0, theta_l=0.0, vx_l=0.04375, vy_l=0.03125, omega_l=0.0,
                  x_f=-0.2, y_f=0.0, theta_f=0.0)
    _, out = mpc.step(0.0, mpc.initial_state(), inputs, params.Ts)
    stacked = StackedFormationMPC(1, params).solve(np.zeros(3), np.array([0.04375, 0.03125, 0.0]),
                                                   [np.array([-0.2, 0.0, 0.0])], np.zeros((1, 3)))
    np.testing.assert_allclose([out["du1"], out["du2"], out["du3"]], stacked.du[:3], atol=1e-9)
