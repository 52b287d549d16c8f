"""QP back ends against the cvxpy reference (written from the cost, not from the condensed matrices)."""

import numpy as np
import pytest

from mwmr_blocks import MPCParams, build_problem, make_backend
from mwmr_blocks.qp import STATUS_FAILED, STATUS_SOLVED, condensed_cost, inequality_rows

from .conftest import random_problems
from .oracle import objective

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_qp")

N_PROBLEMS = 200
#: maximum difference of the first move, relative to the increment bound (PAPER: "<= 1e-6 scaled")
TOL_SCALED = 1e-6


def _active(problem, du, tol=1e-7):
    """(increment bound active, input bound active) of a solution."""
    Np, nu = problem.Np, problem.nu
    inc = np.any(np.abs(du) > np.tile(problem.du_max, Np) - tol)
    u = np.tile(problem.u_prev, Np) + np.cumsum(du.reshape(Np, nu), axis=0).reshape(-1)
    inp = np.any(np.abs(u) > np.tile(problem.u_max, Np) - tol)
    return inc, inp


@pytest.fixture(scope="module")
def problems_and_reference(cvxpy_reference):
    problems = random_problems(N_PROBLEMS, seed=10)
    refs = [cvxpy_reference.solve(p, np.zeros(0), np.zeros(0)) for p in problems]
    assert all(r.status == STATUS_SOLVED for r in refs)
    return problems, refs


def test_random_problems_exercise_the_bounds(problems_and_reference):
    problems, refs = problems_and_reference
    flags = np.array([_active(p, r.du) for p, r in zip(problems, refs)])
    assert flags[:, 0].sum() >= 40, "too few problems with an active increment bound"
    assert flags[:, 1].sum() >= 20, "too few problems with an active input bound"
    assert (~flags.any(axis=1)).sum() >= 20, "too few unconstrained problems"


@pytest.mark.parametrize("name", ["osqp", "dnn", "daqp"])
def test_backend_matches_cvxpy(name, problems_and_reference):
    problems, refs = problems_and_reference
    backend = make_backend(name)
    worst = 0.0
    warm_x, warm_y = np.zeros(0), np.zeros(0)
    for p, ref in zip(problems, refs):
        res = backend.solve(p, warm_x, warm_y)
        assert res.status == STATUS_SOLVED, res.status_text
        scaled = np.abs(res.du[:3] - ref.du[:3]) / p.du_max
        worst = max(worst, scaled.max())
        # the reference is optimal: no back end finds a lower cost (23)
        assert objective(p, ref.du) <= objective(p, res.du) * (1 + 1e-8) + 1e-12
        warm_x, warm_y = res.primal, res.dual  # warm start from a neighbouring problem, as in use
    print(f"\n{name}: largest scaled first-move difference to cvxpy over {len(problems)} QPs: {worst:.3e}")
    assert worst <= TOL_SCALED


def test_condensed_cost_equals_simulated_cost():
    """1/2 dU'Y dU + gamma'dU + const equals the cost (23) evaluated by simulation."""
    p = random_problems(1, seed=3)[0]
    Y, gamma, x_free, _ = condensed_cost(p)
    rng = np.random.default_rng(0)
    X_ref = np.tile(p.x_ref, p.Np)
    const = float(np.sum(np.tile(p.q, p.Np) * (x_free - X_ref) ** 2))
    for _ in range(10):
        du = rng.normal(size=p.n_var)
        assert 0.5 * du @ Y @ du + gamma @ du + const == pytest.approx(objective(p, du), rel=1e-12)
    assert np.all(np.linalg.eigvalsh(Y) > 0)


@pytest.mark.parametrize("name", ["osqp", "dnn", "cvxpy", "daqp"])
def test_state_bounds(name, cvxpy_reference):
    """With a state bound that the unconstrained optimum violates, every back end respects it and agrees."""
    params = MPCParams(x_max=(np.inf, 0.19, np.inf))
    p = build_problem(params, np.array([0.0, 0.18, 0.0]), np.array([0.0, 0.05, 0.0]), np.array([0.04, 0.03, 0.0]))
    free = make_backend(name).solve(build_problem(MPCParams(), p.x0, p.u_prev, np.array([0.04, 0.03, 0.0])),
                                    np.zeros(0), np.zeros(0))
    res = make_backend(name).solve(p, np.zeros(0), np.zeros(0))
    ref = cvxpy_reference.solve(p, np.zeros(0), np.zeros(0))
    assert res.status == STATUS_SOLVED, res.status_text
    C, lo, hi = inequality_rows(p, *condensed_cost(p)[2:])
    assert np.all(C @ res.du <= hi + 1e-7)
    np.testing.assert_allclose(res.du[:3] / p.du_max, ref.du[:3] / p.du_max, atol=TOL_SCALED)
    assert not np.allclose(free.du, res.du, atol=1e-6), "the state bound should have been active"


@pytest.mark.parametrize("name", ["osqp", "dnn", "cvxpy", "daqp"])
def test_infeasible_problem_returns_fallback(name):
    """A QP with no solution returns status FAILED and the documented fallback du = 0, never raises."""
    params = MPCParams(x_min=(-np.inf, 5.0, -np.inf), dnn_max_iter=2000, max_iter=2000)
    p = build_problem(params, np.zeros(3), np.zeros(3), np.zeros(3))
    res = make_backend(name).solve(p, np.zeros(0), np.zeros(0)) if name != "dnn" else \
        make_backend(name, max_iter=2000).solve(p, np.zeros(0), np.zeros(0))
    assert res.status == STATUS_FAILED
    assert not res.ok
    np.testing.assert_array_equal(res.du, np.zeros(p.n_var))
    assert res.status_text


def test_unknown_backend_named_in_error():
    with pytest.raises(ValueError, match="qp = 'gurobi'"):
        make_backend("gurobi")


def test_cvxpy_backend_without_cvxpy_says_what_to_install(monkeypatch):
    """cvxpy is an extra (.[cvxpy], in .[test]): without it, asking for the reference back end is a clear error."""
    import sys

    monkeypatch.setitem(sys.modules, "cvxpy", None)  # `import cvxpy` raises ImportError
    with pytest.raises(ValueError, match=r"qp = 'cvxpy' needs the optional package cvxpy \(pip install"):
        make_backend("cvxpy")
