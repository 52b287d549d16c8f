"""Random MPC problems of the paper's shape, for the QP back-end tests."""

import numpy as np
import pytest

from mwmr_blocks import MPCParams, build_problem


def random_problems(count, seed, params=None, n_followers=1):
    """QPs of the paper scenario's shape: random formation states (near and far from the offset),
    random previous inputs within the bounds (often on them) and random leader velocities, so that
    the input and increment bounds are active in many of them."""
    params = params or MPCParams()
    rng = np.random.default_rng(seed)
    problems = []
    u_max = np.tile(params.u_max, n_followers)
    for i in range(count):
        case = i % 5
        # formation error and previous-input scale: near the optimum (unconstrained), moderate, far
        scale, u_scale = [(1e-4, 1e-3), (1e-3, 1e-2), (0.02, 0.5), (0.2, 1.0), (1.0, 1.0)][case]
        x = np.tile(params.offset, n_followers) + rng.normal(scale=scale, size=3 * n_followers)
        u_prev = rng.uniform(-1, 1, size=3 * n_followers) * u_max * u_scale
        if case == 4:  # on the input bound
            u_prev = np.sign(u_prev) * u_max
        v_l = rng.normal(scale=[0.05, 0.05, 0.2])
        problems.append(build_problem(params, x, u_prev, v_l, n_followers))
    return problems


@pytest.fixture(scope="session")
def cvxpy_reference():
    from mwmr_blocks.qp import CVXPYBackend

    return CVXPYBackend()
