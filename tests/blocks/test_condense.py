"""The MPC's compiled condensing (mwmr_blocks/csrc/mwmr_condense.c) against the numpy formulation of (19)-(24)
(mwmr_blocks.qp, the oracle) and against the cost (23) simulated step by step; the C alone under valgrind; the
numpy fallback where no compiled library can be had."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mwmr_blocks import condense
from mwmr_blocks.formation import discrete_model, discretize, linear_model
from mwmr_blocks.params import MPCParams
from mwmr_blocks.qp import MPCProblem, condensed_cost, inequality_rows, make_backend, repeated

from . import oracle

RTOL = 1e-12
ROOT = Path(__file__).resolve().parents[2]
DRIVER = Path(__file__).resolve().parent / "csrc" / "condense_driver.c"

#: (nx, nu, Np, state bounds): the paper's shape, a longer horizon, a stacked problem of two followers, a
#: non-square B, and each with state bounds
SHAPES = [(3, 3, 3, False), (3, 3, 8, False), (6, 6, 4, False), (4, 2, 5, False), (3, 3, 3, True), (4, 2, 5, True)]


def random_problem(nx, nu, Np, state_bounds, seed):
    rng = np.random.default_rng(seed)
    inf = np.full(nx, np.inf)
    return MPCProblem(
        A_d=np.eye(nx) + 0.1 * rng.normal(size=(nx, nx)), B_d=0.1 * rng.normal(size=(nx, nu)) + 0.1 * np.eye(nx, nu),
        x0=rng.normal(size=nx), u_prev=rng.normal(scale=0.1, size=nu), x_ref=rng.normal(size=nx), Np=Np,
        q=rng.uniform(1, 1000, size=nx), p=rng.uniform(1, 300, size=nu), u_max=rng.uniform(0.1, 1, size=nu),
        du_max=rng.uniform(0.01, 0.1, size=nu),
        x_min=-rng.uniform(0.5, 2, size=nx) if state_bounds else -inf,
        x_max=rng.uniform(0.5, 2, size=nx) if state_bounds else inf)


@pytest.fixture(scope="module")
def compiled():
    if condense.library() is None:
        pytest.fail(f"the compiled condensing is not available: {condense.UNAVAILABLE}")
    return condense


def upper_csc(Y):
    """The upper triangle of Y column by column, rows ascending (OSQP's P_x of a dense upper pattern)."""
    n = Y.shape[0]
    return np.array([Y[i, j] for j in range(n) for i in range(j + 1)])


@pytest.mark.parametrize("shape", SHAPES, ids=[f"{nx}x{nu}-Np{Np}{'-bounds' if b else ''}" for nx, nu, Np, b in SHAPES])
@pytest.mark.parametrize("seed", range(4))
def test_compiled_condensing_equals_the_numpy_formulation(compiled, shape, seed):
    problem = random_problem(*shape, seed)
    inf_value = 1e30
    c = compiled.condenser(problem, inf_value)
    got = c.qp_data(problem, repeated(problem))
    Y, gamma, x_free, Phi = condensed_cost(problem)
    _, lo, hi = inequality_rows(problem, x_free, Phi)
    r = repeated(problem)
    expected = {"Y": Y, "gamma": gamma, "x_free": x_free, "Phi": Phi, "P_x": upper_csc(Y),
                "l": np.maximum(np.concatenate([r.neg_du_max, lo]), -inf_value),
                "u": np.minimum(np.concatenate([r.du_max, hi]), inf_value)}
    for (name, want), have in zip(expected.items(), got):
        assert have.shape == want.shape, name
        np.testing.assert_allclose(have, want, rtol=RTOL, atol=RTOL * np.abs(want).max(), err_msg=name)
    assert np.array_equal(got[0], got[0].T)  # Y exactly symmetric


@pytest.mark.parametrize("seed", range(3))
def test_compiled_cost_is_the_simulated_cost(compiled, seed):
    """``1/2 dU' Y dU + gamma' dU`` differs from the cost (23), simulated step by step, by a constant only: the
    same for every dU (an independent truth, not the numpy condensing)."""
    problem = random_problem(3, 3, 6, False, seed)
    Y, gamma = (a.copy() for a in compiled.condenser(problem).qp_data(problem, repeated(problem))[:2])
    rng = np.random.default_rng(100 + seed)
    offsets = [oracle.objective(problem, du) - (0.5 * du @ Y @ du + gamma @ du)
               for du in rng.normal(scale=0.05, size=(8, problem.n_var))]
    np.testing.assert_allclose(offsets, offsets[0], rtol=1e-10, atol=1e-10)


def test_a_condenser_copies_new_weights_and_keeps_no_stale_ones(compiled):
    """The weights and bounds are copied into the condenser when they are another set: a problem of other weights
    after a first one is condensed with its own."""
    first, second = random_problem(3, 3, 3, False, 1), random_problem(3, 3, 3, False, 2)
    c = compiled.condenser(first)
    c.qp_data(first, repeated(first))
    np.testing.assert_allclose(c.qp_data(second, repeated(second))[0], condensed_cost(second)[0], rtol=RTOL)


def test_the_one_follower_model_equals_i_plus_ts_a_bit_for_bit():
    rng = np.random.default_rng(0)
    for v in [*rng.normal(size=(20, 3)), np.zeros(3), np.array([0.0, -0.0, 1.0])]:
        for Ts in (0.1, 0.05, 0.37):
            assert np.array_equal(discrete_model(v, Ts), discretize(linear_model(v), Ts)[0])


def test_the_backends_solve_the_paper_qps_alike_with_and_without_the_compiled_condensing(monkeypatch):
    """OSQP and DAQP on QPs of the paper's shape: the same increments with the compiled condensing as with numpy."""
    from mwmr_blocks.mpc import build_problem

    params = MPCParams()
    rng = np.random.default_rng(4)
    problems = [build_problem(params, rng.normal(scale=0.1, size=3), rng.normal(scale=0.05, size=3),
                              rng.normal(scale=0.2, size=3)) for _ in range(10)]
    results = {}
    for mode in ("compiled", "numpy"):
        if mode == "numpy":
            monkeypatch.setattr(condense, "_LIBRARY", None)
        for name in ("osqp", "daqp"):
            backend = make_backend(name)
            assert (getattr(backend, "_condenser", None) is None) or mode == "compiled"
            results[mode, name] = [backend.solve(p, np.zeros(0), np.zeros(0)).du for p in problems]
            if mode == "compiled":
                assert backend._condenser is not None, name
            else:
                assert backend._condenser is None, name
    for name in ("osqp", "daqp"):
        np.testing.assert_allclose(results["compiled", name], results["numpy", name], rtol=0, atol=1e-9, err_msg=name)


def test_without_a_compiler_or_a_cache_the_numpy_condensing_is_used_and_said(tmp_path):
    """No C compiler (CC names none) and an empty cache: the library cannot be had; UNAVAILABLE says why, and the
    MPC still solves (numpy condenses)."""
    code = ("from mwmr_blocks import condense, mpc; import numpy as np; "
            "m = mpc.FormationMPC(); s, v, note = m.step_values(0.0, m.initial_state(), [0.0] * 9, 0.1); "
            "print(condense.library() is None, '|', condense.UNAVAILABLE, '|', v[0])")
    env = {**os.environ, "CC": "no-such-compiler-mwmr", condense.CACHE_ENV: str(tmp_path / "cache")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    missing, reason, value = proc.stdout.strip().split(" | ")
    assert missing == "True" and "no C compiler: no-such-compiler-mwmr" in reason
    assert np.isfinite(float(value))


def test_turned_off_by_its_variable(tmp_path):
    code = "from mwmr_blocks import condense; print(condense.library() is None, condense.UNAVAILABLE)"
    env = {**os.environ, condense.DISABLE_ENV: "1"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=60)
    assert proc.stdout.strip() == f"True turned off by {condense.DISABLE_ENV}", proc.stderr


def test_an_fmu_carries_its_compiled_condensing(fmu_paths, tmp_path):
    """The FormationMPC FMU holds the library, built with it: its private copy of the package loads that one
    without a compiler or a cache."""
    import zipfile

    with zipfile.ZipFile(fmu_paths["FormationMPC"]) as z:
        names = z.namelist()
        z.extractall(tmp_path / "fmu")
    (lib,) = [n for n in names if n.endswith("mwmr_blocks/_condense.so")]
    package = lib.split("/")[1]
    code = (f"import sys; sys.path.insert(0, {str(tmp_path / 'fmu' / 'resources')!r}); "
            f"from {package}.mwmr_blocks import condense; print(condense.library() is not None, condense.PREBUILT)")
    env = {**os.environ, "CC": "no-such-compiler-mwmr", condense.CACHE_ENV: str(tmp_path / "empty")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] == "True" and proc.stdout.split()[1].endswith(lib.split("/", 1)[1])
    assert not (tmp_path / "empty").exists()


def _driver_input(problem, inf_value):
    r = repeated(problem)
    head = f"{problem.nx} {problem.nu} {problem.Np} {int(problem.has_state_bounds)} {inf_value!r}"
    vectors = [problem.A_d, problem.B_d, problem.x0, problem.u_prev, r.q2, r.p2, r.x_ref, r.u_max, r.du_max,
               r.x_min, r.x_max]
    return "\n".join([head, *(" ".join(repr(float(x)) for x in np.ravel(v)) for v in vectors)]) + "\n"


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    from mwmr_blocks.toolchain import CFLAGS, compiler

    exe = tmp_path_factory.mktemp("condense") / "condense_driver"
    flags = [f for f in CFLAGS if f not in ("-shared", "-fvisibility=hidden")]  # an executable, the same warnings
    subprocess.run([*compiler(), *flags, "-g", f"-I{condense.CSRC}", str(DRIVER), str(condense.SOURCE), "-o", str(exe)],
                   check=True, capture_output=True, text=True)
    return exe


@pytest.mark.parametrize("shape", [(3, 3, 3, False), (4, 2, 5, True)])
def test_the_c_alone_under_valgrind_reads_and_writes_only_its_buffers(driver, shape, tmp_path):
    """The condensing compiled (warnings as errors) into a driver that gives it buffers of their exact sizes, under
    memcheck with definedness tracking: no invalid access, no use of an undefined value; the results equal the
    numpy formulation."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (apt-get install -y valgrind)")
    problem = random_problem(*shape, 7)
    inf_value = 1e30
    log = tmp_path / "memcheck.log"
    proc = subprocess.run([valgrind, "--tool=memcheck", "--error-exitcode=99", "--track-origins=yes",
                           f"--log-file={log}", str(driver)], input=_driver_input(problem, inf_value),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, log.read_text()[-3000:]
    assert "ERROR SUMMARY: 0 errors" in log.read_text()
    lines = proc.stdout.splitlines()
    assert lines[0] == "0"
    got = [np.array(line.split(), dtype=float) for line in lines[1:]]
    Y, gamma, x_free, Phi = condensed_cost(problem)
    _, lo, hi = inequality_rows(problem, x_free, Phi)
    r = repeated(problem)
    expected = [Y.ravel(), upper_csc(Y), gamma, x_free, Phi.ravel(),
                np.maximum(np.concatenate([r.neg_du_max, lo]), -inf_value),
                np.minimum(np.concatenate([r.du_max, hi]), inf_value)]
    for have, want in zip(got, expected):
        np.testing.assert_allclose(have, want, rtol=RTOL, atol=RTOL * np.abs(want).max())


def test_a_dimension_that_is_not_positive_is_refused(driver):
    proc = subprocess.run([str(driver)], input="0 3 3 0 1e30\n" + "0 " * 100, capture_output=True, text=True,
                          timeout=30)
    assert proc.stdout.splitlines() == ["-1"]
