"""The master: engines, coupling, time grid, recording, failures."""

import json
import subprocess
import sys

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.results.metrics import compute_metrics
from orchestration.systems.scenarios import paper
from orchestration.systems.system import Component

from ..helpers import comparable as _comparable

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_master")


@pytest.fixture(scope="module")
def runs(archives):
    out = {}
    for coupling in ("gauss-seidel", "jacobi"):
        system = paper().with_overrides(stop_time=5.0, coupling=coupling)
        for engine in ("fmpy", "direct"):
            out[(coupling, engine)] = run(system, engine=engine, archives=archives if engine == "fmpy" else None,
                                          progress=False)
    return out


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_fmpy_engine_equals_direct_engine(runs, coupling):
    a, b = runs[(coupling, "fmpy")], runs[(coupling, "direct")]
    assert a.ok and b.ok, (a.status, b.status)
    assert a.columns == b.columns
    assert np.max(np.abs(_comparable(a) - _comparable(b))) <= 1e-9


def test_time_grid_is_computed_not_accumulated(runs):
    r = runs[("gauss-seidel", "fmpy")]
    k = np.arange(len(r.time))
    np.testing.assert_array_equal(r.time, 0.0 + k * 0.01)
    assert len(r.time) == 501


def test_jacobi_delays_the_coupling_by_one_step(runs):
    gs, jac = runs[("gauss-seidel", "direct")], runs[("jacobi", "direct")]
    assert not np.allclose(gs["plant1.w3"], jac["plant1.w3"])
    # under Jacobi the plant's first step sees the controller's initial output (zero torque)
    assert jac["plant1.tau_sat1"][1] == 0.0
    assert gs["plant1.tau_sat1"][1] != 0.0


def test_multi_rate_holds_mpc_outputs(runs):
    r = runs[("gauss-seidel", "fmpy")]
    w_d = r["mpc1.w_d2"]
    # the MPC steps every 10 communication points: constant over rows 1..10, 11..20, ...
    for start in (1, 11, 21):
        assert np.all(w_d[start:start + 10] == w_d[start])
    assert w_d[11] != w_d[10]


def test_structured_array(runs):
    s = runs[("gauss-seidel", "direct")].to_structured()
    assert s.dtype.names[0] == "time" and "plant1.x" in s.dtype.names


def test_non_finite_signal_is_a_divergence_with_a_name(archives):
    # an absurd disturbance overflows the plant's wheel speeds in the first step
    system = paper().with_overrides(stop_time=20.0, parameters_by_fmu={"MecanumPlant": {"dist_amplitude": 1e308}})
    for engine in ("fmpy", "direct"):
        r = run(system, engine=engine, archives=archives if engine == "fmpy" else None, progress=False)
        assert not r.ok
        assert r.status.status == "diverged"
        assert r.status.quantity.startswith("plant1.") and not np.isfinite(r.status.value)
        assert r.status.time == pytest.approx(0.01)
        assert len(r.data) == 2 and np.all(np.isfinite(r.data[:, 0]))


@pytest.mark.parametrize("amplitude", [1e306, 1e300])
def test_a_blow_up_that_overflows_a_block_is_a_divergence_naming_the_signal(archives, amplitude):
    """A disturbance large but finite: the plant's outputs stay finite for a step, and the wheel controller's
    arithmetic overflows on them (Python's OverflowError, in the block or in its FMU): the run is diverged,
    naming the plant's signal that grew, with the same status in both engines, not a failed controller."""
    system = paper().with_overrides(stop_time=2.0, parameters_by_fmu={"MecanumPlant": {"dist_amplitude": amplitude}})
    statuses = []
    for engine in ("fmpy", "direct"):
        r = run(system, engine=engine, archives=archives if engine == "fmpy" else None, progress=False)
        assert r.status.status == "diverged", str(r.status)
        assert r.status.quantity.startswith("plant1.") and r.status.component == "plant1"
        assert "overflowed" in r.status.message and "OverflowError" in r.status.message
        row = r.data[-1, 1:]
        assert abs(r.status.value) == np.max(np.abs(row))  # the largest signal of the last row
        statuses.append((r.status.quantity, r.status.value, r.status.time, len(r.data)))
    assert statuses[0] == statuses[1]


def test_the_loop_leaves_the_finiteness_of_checked_outputs_to_their_fmus(archives, tmp_path):
    """Our FMUs refuse a step whose outputs are not finite (the native layer): the loop's per-step check leaves their
    columns out, and checks all of them when one raises the alarm (the test above: such a step still ends the run
    diverged, naming the signal).  An FMU without that layer (no build record) has its columns checked; the direct
    engine's blocks all."""
    import shutil
    import zipfile

    from fmus.build import BUILD_INFO
    from orchestration.loop.divergence import Diverged, Monitor
    from orchestration.loop.engines import make_engine
    from orchestration.loop.fmu import FMUArchive

    system = paper()
    for name, expected in (("fmpy", 0), ("direct", None)):
        engine = make_engine(name, system, archives=archives if name == "fmpy" else None)
        engine.open()
        try:
            idx = engine.finite_idx
            assert (idx is None) if expected is None else (len(idx) == expected), (name, idx)
        finally:
            engine.close()
    # an FMU without the build record: not known to check its outputs
    plain = tmp_path / "MecanumPlant.fmu"
    with zipfile.ZipFile(archives["MecanumPlant"].path) as src, zipfile.ZipFile(plain, "w") as dst:
        for item in src.infolist():
            if item.filename != BUILD_INFO:
                dst.writestr(item, src.read(item.filename))
    archive = FMUArchive(plain)
    try:
        assert archive.checks_outputs is False and archives["MecanumPlant"].checks_outputs is True
    finally:
        archive.cleanup()
        shutil.rmtree(tmp_path, ignore_errors=True)
    # the monitor's contract: only finite_idx every point, everything when the alarm is up
    columns = [f"c{i}" for i in range(6)]
    values = np.array([0.0, 1.0, 2.0, 3.0, 4.0, np.nan])
    alarm = [False]
    monitor = Monitor(system, columns, finite_idx=np.array([0, 1]), alarm=alarm)
    monitor.check(1, 0.01, values)  # column 5 is its component's to check
    alarm[0] = True
    with pytest.raises(Diverged, match="c5"):
        monitor.check(2, 0.02, values)
    alarm[0] = False
    with pytest.raises(Diverged, match="c1"):
        monitor.check(3, 0.03, np.array([0.0, np.inf, 2.0, 3.0, 4.0, 5.0]))


def test_unstable_loop_ends_diverged_not_ok(archives):
    """True Iz and Iw 3x nominal: the loop is unstable (commanded torques ~1e8 N m, formation error of metres);
    the run stops with status diverged, naming the bound."""
    system = paper().with_overrides(stop_time=80.0, parameters_by_fmu={"MecanumPlant": {"Iz": 600.0, "Iw": 15.0}})
    r = run(system, engine="fmpy", archives=archives, progress=False)
    assert r.status.status == "diverged", r.status
    assert ("formation error of plant1" in r.status.quantity or r.status.quantity.startswith("ctrl1.tau")
            or not np.isfinite(r.status.value)), r.status
    assert r.status.time < 80.0
    m = compute_metrics(r)
    assert m["complete"] is False


def test_divergence_bounds_are_configurable(tmp_path):
    from orchestration.loop.divergence import Bounds
    from orchestration.systems.system import SystemError_, load

    spec = tmp_path / "s.toml"
    body = ('[system]\nstop_time = 1.0\n\n[divergence]\nBOUNDS\n\n[[components]]\nname = "p"\nfmu = "MecanumPlant"\n'
            'inputs = { tau1 = 0.0, tau2 = 0.0, tau3 = 0.0, tau4 = 0.0 }\n')
    spec.write_text(body.replace("BOUNDS", "formation_error_rise = 0.5\ntorque_factor = 10.0"))
    assert load(spec).divergence == Bounds(formation_error_rise=0.5, torque_factor=10.0)
    spec.write_text(body.replace("BOUNDS", "torque_factor = -1.0"))
    with pytest.raises(SystemError_, match="torque_factor = -1.0"):
        load(spec)


def test_bad_parameters_and_loose_inputs_are_refused_before_any_fmu(monkeypatch):
    from orchestration.loop import fmu as fmu_module
    from orchestration.systems.system import SystemError_

    def never(*args, **kwargs):
        raise AssertionError("an FMU was instantiated")

    monkeypatch.setattr(fmu_module.FMUComponent, "instantiate", never)
    system = paper().with_overrides(stop_time=1.0)
    system.components.append(Component("extra", "MecanumPlant", {"m": -5.0}))
    with pytest.raises(SystemError_, match=r"component 'extra'.parameters: parameter m: .*m = -5.0"):
        run(system, engine="fmpy", progress=False)
    system.components[-1] = Component("extra", "MecanumPlant", {})
    with pytest.raises(SystemError_, match=r"component 'extra': input\(s\) tau1, tau2, tau3, tau4 are not connected"):
        run(system, engine="fmpy", progress=False)
    system.components[-1] = Component("extra", "MecanumPlant", {}, inputs={n: 1.0 for n in ("tau1", "tau2", "tau3",
                                                                                               "tau4")})
    r = run(system, engine="direct", progress=False)  # constant inputs: it runs (direct: no FMU here)
    assert r.ok and r["extra.w1"][-1] > r["extra.w1"][0]


def test_cli_run_writes_result_files(tmp_path, fmu_paths):
    out = tmp_path / "run"
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", "paper", "--stop-time", "1",
                           "--controller", "smc", "--qp", "dnn", "--out", str(out), "--fmu-dir", str(fmu_dir)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and "plant1.w1" in header and "ctrl1.tau1" in header
    info = json.loads((out / "run.json").read_text())
    for key in ("scenario", "parameters", "versions", "engine", "wall_time_s", "status"):
        assert key in info
    assert info["status"]["ok"] is True
    assert info["parameters"]["ctrl1"]["controller"] == "smc"
    assert info["parameters"]["mpc1"]["qp"] == "dnn"
    metrics = json.loads((out / "metrics.json").read_text())
    f = metrics["followers"][0]
    assert set(f["table3"]) == {"IAVE", "ISVE", "IAAE", "ISAE"}
    # a 1 s run: no nan printed; every null in metrics.json is explained under not_available
    assert "nan" not in proc.stdout.lower()
    assert "formation error: final" in proc.stdout and "wheel 4" in proc.stdout
    assert f["formation_error_max_after_20s_m"] is None
    assert "run ends at 1 s" in f["not_available"]["formation_error_max_after_20s_m"]
    assert isinstance(f["formation_error_final_m"], float)
    for k, reason in zip(f["table2"]["convergence_time"], f["not_available"].get("table2.convergence_time", [None] * 4)):
        assert (k is None) == (reason is not None), (k, reason)
    nulls = [k for k, v in f.items() if v is None]
    assert set(nulls) <= set(f["not_available"]), nulls


def test_convergence_time_says_why_it_is_missing():
    from mwmr_blocks import metrics as M

    t = np.linspace(0.0, 1.0, 11)
    err = np.column_stack([np.zeros(11), np.ones(11), np.r_[np.ones(5), np.zeros(6)]])
    times, reasons = M.convergence(t, err, 0.5)
    assert reasons == [M.IN_BAND_FROM_START, M.NOT_CONVERGED, None]
    assert np.isnan(times[:2]).all() and times[2] == pytest.approx(0.4)


def test_cli_run_input_errors_exit_2_before_running(tmp_path, fmu_paths):
    spec = tmp_path / "bad.toml"
    spec.write_text('[system]\nstop_time = 1.0\n\n[[components]]\nname = "p"\nfmu = "MecanumPlant"\n'
                    'parameters = { substeps = 0 }\ninputs = { tau1 = 0.0, tau2 = 0.0, tau3 = 0.0, tau4 = 0.0 }\n')
    fmu_dir = next(iter(fmu_paths.values())).parent
    cmd = [sys.executable, "-m", "orchestration.cli", "run"]
    proc = subprocess.run([*cmd, str(spec), "--out", str(tmp_path / "o"), "--fmu-dir", str(fmu_dir)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "component 'p'.parameters: parameter substeps" in proc.stderr
    assert not (tmp_path / "o" / "run.json").exists()
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    proc = subprocess.run([*cmd, str(binary), "--fmu-dir", str(fmu_dir)], capture_output=True, text=True)
    assert proc.returncode == 2 and f"{binary}: not a text file" in proc.stderr
    afile = tmp_path / "a-file"
    afile.write_text("x")
    proc = subprocess.run([*cmd, "paper", "--out", str(afile), "--fmu-dir", str(fmu_dir)], capture_output=True,
                          text=True)
    assert proc.returncode == 2 and "is a file, not a folder" in proc.stderr


def test_interrupt_keeps_the_partial_result(monkeypatch):
    from orchestration.loop.engines import direct

    calls = {"n": 0}
    original = direct.DirectRuntime.step

    def step(self, t, h, inputs):
        calls["n"] += 1
        if calls["n"] > 40:
            raise KeyboardInterrupt
        return original(self, t, h, inputs)

    monkeypatch.setattr(direct.DirectRuntime, "step", step)
    r = run(paper().with_overrides(stop_time=1.0), engine="direct", progress=False)
    assert not r.ok and r.status.status == "interrupted" and r.status.signal == "SIGINT"
    assert 2 <= len(r.data) < 101 and np.all(np.isfinite(r.data))


def test_an_engine_that_fails_before_its_initial_values_keeps_the_rows_it_stepped(monkeypatch):
    """An outside master that knows the initial values only after some steps (libcosim with a decimated slave)
    and fails before: the partial result still has the initial row (NaN where unknown) and every row stepped."""
    import dataclasses

    from orchestration.loop import master
    from orchestration.loop.engines import Engine, StepFailure

    system = paper().with_overrides(stop_time=1.0)

    class Late(Engine):
        name = "late"

        def __init__(self, *args, **kwargs):
            self.system = dataclasses.replace(system, coupling="jacobi")
            self.columns = ["leader.x", "mpc1.u1"]

        def open(self):
            pass

        def start(self):
            return None

        def advance(self, k):
            if k == 2:
                raise StepFailure("late", "step", k * 0.01, "gone")
            return np.array([0.01 * (k + 1), 0.5])

        def initial_values(self, final=False):
            return np.array([0.0, np.nan]) if final else None

    monkeypatch.setattr(master, "make_engine", lambda *a, **k: Late())
    r = run(system, engine="direct", progress=False)
    assert r.status.status == "failed" and r.status.message == "gone" and r.status.steps_done == 2
    np.testing.assert_array_equal(r.data[:, 0], [0.0, 0.01, 0.02])
    assert np.isnan(r.data[0, 2]) and r.data[2, 1] == 0.02


@pytest.mark.parametrize("h, every", [(0.01, 10), (0.02, 5), (0.05, 2), (0.03, 3), (0.1, 1), (0.2, 1)])
def test_the_bounds_are_checked_at_least_every_tenth_of_a_second(h, every):
    """The README's rate: at most 0.1 s of simulated time between two checks of the formation and torque bounds,
    whatever the base step (it was every 10 communication points: 1 s at h = 0.1 s)."""
    from orchestration.loop.divergence import CHECK_PERIOD, check_every

    assert check_every(h) == every
    assert every * h <= CHECK_PERIOD * (1 + 1e-9) or every == 1
    assert (every + 1) * h > CHECK_PERIOD * (1 + 1e-9)


def test_qp_failed_samples_counts_mpc_samples_not_rows():
    """An MPC whose QP is infeasible at every sample (a state bound no input can meet): 10 s at h = 0.01 s with
    Ts = 0.1 s is exactly 100 failed samples (it counted 1000 rows)."""
    from orchestration.systems.scenarios import paper

    system = paper().with_overrides(stop_time=10.0, parameters_by_fmu={"FormationMPC": {"x_min_2": 5.0}})
    r = run(system, engine="direct", progress=False)
    assert r.ok, r.status
    assert np.all(r["mpc1.qp_status"][1:] == 2)
    assert r.metrics["followers"][0]["qp_failed_samples"] == 100


@pytest.mark.parametrize("engine", ["direct", "fmpy"])
def test_failed_qp_reasons_reach_the_run_files_and_the_summary(engine, archives, tmp_path):
    """The reasons of failed QP samples (and an FMU's warnings) with their times: counted, the first ones kept in
    run.json and metrics.json, and the summary says so."""
    import json

    from orchestration.results.files import write_run
    from orchestration.results.summary import summary_lines
    from orchestration.systems.scenarios import paper

    system = paper().with_overrides(stop_time=1.0, parameters_by_fmu={"FormationMPC": {"x_min_2": 5.0}})
    r = run(system, engine=engine, archives=archives if engine == "fmpy" else None, progress=False)
    assert r.ok
    assert r.warnings["count"] == 10 and len(r.warnings["first"]) == 10  # one per MPC sample of 1 s
    first = r.warnings["first"][0]
    assert first["time"] == 0.0 and first["component"] == "mpc1" and "QP failed" in first["message"]
    metrics = write_run(r, tmp_path, figures=False)
    for name in ("run.json", "metrics.json"):
        assert json.loads((tmp_path / name).read_text())["warnings"]["count"] == 10
    text = "\n".join(summary_lines(metrics))
    assert "failed QP samples: 10" in text and "warnings: 10 (the first at t = 0 s, mpc1: " in text


def test_a_run_status_is_read_by_attribute_and_round_trips_through_its_mapping():
    from orchestration.results.status import Diverged, RunStatus

    st = RunStatus.from_exception(Diverged(1.5, "plant1.x", float("inf"), "not a finite number")).with_counts(150, 8000)
    assert (st.status, st.component, st.quantity, st.time, st.steps_done) == ("diverged", "plant1", "plant1.x", 1.5, 150)
    with pytest.raises(TypeError):
        st["status"]  # the mapping is run.json's form only (as_dict), not the status itself
    assert RunStatus.from_dict(st.as_dict()) == st
    assert st.as_dict()["status"] == "diverged" and "signal" not in st.as_dict()
