"""Sweeps on dask.distributed: expansion, failures, resume, determinism."""

import csv
import shutil

import pytest

from orchestration.campaigns.sweep import SpecError, expand, spec_from_dict, sweep

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_sweep")

SPEC = {
    "sweep": {"name": "t", "base": "paper", "samples": 1, "seed": 7, "engine": "fmpy", "stop_time": 0.5},
    # eight cases; the last mass (negative) is invalid: that case fails at initialisation
    "vary": {"mass_scale": [1.0, 1.1, 0.9, 1.2, 0.8, 1.05, 0.95, -1.0],
             "disturbance_scale": {"uniform": [0.5, 2.0]}},
}


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def fmu_dir(fmu_paths):
    return next(iter(fmu_paths.values())).parent


@pytest.fixture(scope="module")
def scheduler():
    """One dask cluster (two worker processes) for the module's sweeps after the first, which starts its own
    LocalCluster as ``mwmr sweep`` does by default: starting a cluster costs seconds, and a long-lived scheduler
    given by address (``--scheduler``) is the other way users run sweeps."""
    from dask.distributed import LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    yield cluster.scheduler_address
    cluster.close()


@pytest.fixture(scope="module")
def first_sweep(tmp_path_factory, fmu_dir, scheduler):
    out = tmp_path_factory.mktemp("sweep")
    spec = spec_from_dict(SPEC, "<test>")
    # first a part of the campaign, as if interrupted (its own LocalCluster) ...
    part = sweep(spec, out, workers=2, limit=5, fmu_dir=fmu_dir, progress=False, report=False)
    # ... then the whole of it into the same folder, on the running cluster: it resumes
    full = sweep(spec, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False)
    return out, part, full


def test_a_failing_case_is_recorded_and_the_others_finish(first_sweep):
    out, _, full = first_sweep
    rows = _rows(out / "summary.csv")
    assert len(rows) == 8
    failed = [r for r in rows if r["status"] != "ok"]
    assert len(failed) == 1 and float(failed[0]["mass_scale"]) == -1.0
    assert "parameter m" in failed[0]["error"]
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 7
    # a row holds its own case's metrics: rerun one case in-process (direct engine) and compare
    from orchestration.campaigns.sweep import case_system
    from orchestration.loop.master import run
    from orchestration.results.metrics import compute_metrics

    row = next(r for r in ok if float(r["mass_scale"]) == 1.1)
    case = {"mass_scale": 1.1, "disturbance_scale": float(row["disturbance_scale"]), "sample": 0}
    again = compute_metrics(run(case_system(spec_from_dict(SPEC, "<test>"), case), engine="direct",
                                progress=False))["followers"][0]
    assert float(row["IAVE_w1"]) == pytest.approx(again["table3"]["IAVE"][0], rel=1e-9)
    assert float(row["formation_error_final_m"]) == pytest.approx(again["formation_error_final_m"], rel=1e-9)
    assert full["failed_total"] == 1
    assert (out / "figures" / "metric_distributions.png").exists()


def test_resume_runs_only_the_missing_cases(first_sweep, fmu_dir, scheduler):
    out, part, full = first_sweep
    assert (part["ran"], part["skipped"]) == (5, 0)
    assert (full["ran"], full["skipped"]) == (3, 5)
    # a case lost (never written) is run again, and only that one
    victim = sorted((out / "cases").glob("*.json"))[2]
    victim.unlink()
    again = sweep(spec_from_dict(SPEC, "<test>"), out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False,
                  keep_failed=True, report=False)
    assert (again["ran"], again["skipped"]) == (1, 7)
    assert len(_rows(out / "summary.csv")) == 8
    # without --keep-failed the failed case is retried (and fails again, with its reason)
    retry = sweep(spec_from_dict(SPEC, "<test>"), out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False,
                  report=False)  # (the report of the full sweep is test_the_report_has_its_sections's)
    assert (retry["ran"], retry["skipped"], retry["failed_total"]) == (1, 7, 1)


def test_resume_under_other_settings_runs_the_cases_again(first_sweep, fmu_dir, tmp_path, scheduler):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(first_sweep[0], out)
    spec = spec_from_dict(SPEC, "<test>")
    other = sweep(spec, out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False, limit=2, stop_time=0.3,
                  report=False)
    assert (other["ran"], other["skipped"]) == (2, 0)
    rows = _rows(out / "summary.csv")
    assert len(rows) == 2  # the summary holds this campaign's cases only
    ids_05 = {c["id"] for c in expand(spec, 2)}
    import dataclasses

    ids_03 = {c["id"] for c in expand(dataclasses.replace(spec, stop_time=0.3), 2)}
    assert ids_05.isdisjoint(ids_03) and {r["id"] for r in rows} == ids_03


def test_same_seed_same_summary(first_sweep, tmp_path, fmu_dir, scheduler):
    """The same spec and seed on workers that already ran other cases: the same summary as the first campaign
    (whose cases ran partly on a fresh cluster)."""
    out, _, _ = first_sweep
    other = tmp_path / "again"
    sweep(spec_from_dict(SPEC, "<test>"), other, scheduler=scheduler, fmu_dir=fmu_dir, progress=False, report=False)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]  # noqa: E731
    assert strip(_rows(other / "summary.csv")) == strip(_rows(out / "summary.csv"))


def test_expansion_is_deterministic_and_paired():
    spec = spec_from_dict({"sweep": {"base": "paper", "samples": 3, "seed": 1},
                           "vary": {"controller": ["eso-asmc", "smc"], "mass_scale": {"uniform": [0.7, 1.3]}}}, "<t>")
    a, b = list(expand(spec)), list(expand(spec))
    assert a == b and len(a) == 6
    # every grid point sees the same draw of a sample
    by_sample = {}
    for c in a:
        by_sample.setdefault(c["sample"], set()).add(c["mass_scale"])
    assert all(len(v) == 1 for v in by_sample.values())
    other = list(expand(spec_from_dict({"sweep": {"base": "paper", "samples": 3, "seed": 2},
                                        "vary": {"controller": ["eso-asmc", "smc"],
                                                 "mass_scale": {"uniform": [0.7, 1.3]}}}, "<t>")))
    assert [c["mass_scale"] for c in other] != [c["mass_scale"] for c in a]


@pytest.mark.parametrize("data, expected", [
    ({"sweep": {"base": "paper"}, "vary": {"mass": [1.0]}}, "vary.mass: unknown quantity"),
    ({"sweep": {"base": "paper"}, "vary": {"mass_scale": {"gauss": [1, 2]}}}, "must be one of"),
    ({"sweep": {"base": "paper"}, "vary": {"controller": {"uniform": [0, 1]}}}, "needs a real quantity"),
    ({"sweep": {"base": "paper", "samples": 0}}, "sweep.samples"),
    ({"sweep": {}}, "sweep.base"),
    ({"sweep": {"base": "paper", "speed": 1}}, "unknown key(s) speed"),
    ({"sweep": {"base": "paper"}, "vary": {"controller": [3]}}, "must be a string"),
    ({"sweep": {"base": "paper"}, "vary": {"mass_scale": {"uniform": [1.3, 0.7]}}}, "lo must be below hi"),
    ({"sweep": {"base": "paper"}, "vary": {"mass_scale": {"normal": [1.0, -0.1]}}}, "must not be negative"),
    ({"sweep": {"base": "no-such-scenario"}}, "sweep.base: scenario 'no-such-scenario'"),
    ({"sweep": {"base": "paper"}, "vary": {"controller": ["eso-asmc", "pid"]}}, "'pid' is not one of"),
    ({"sweep": {"base": "paper"}, "vary": {"qp": {"choice": ["osqp", "gurobi"]}}}, "'gurobi' is not one of"),
])
def test_spec_errors_name_the_entry(data, expected):
    with pytest.raises(SpecError) as err:
        spec_from_dict(data, "spec.toml")
    assert "spec.toml" in str(err.value) and expected in str(err.value)


def test_example_spec_expands_to_300_cases():
    from pathlib import Path

    from orchestration.campaigns.sweep import load_spec

    spec = load_spec(Path(__file__).resolve().parents[2] / "examples" / "robustness.toml")
    cases = list(expand(spec))
    assert len(cases) == 300
    assert {c["controller"] for c in cases} == {"eso-asmc", "ratsmc", "smc"}
    assert all(0.7 <= c["mass_scale"] <= 1.3 and 0.5 <= c["disturbance_scale"] <= 2.0 for c in cases)


def test_limit_never_expands_more_cases_than_it_runs():
    import itertools
    import time

    spec = spec_from_dict({"sweep": {"base": "paper", "samples": 5_000_000},
                           "vary": {"mass_scale": {"uniform": [0.7, 1.3]}}}, "<t>")
    start = time.perf_counter()
    cases = list(expand(spec, 2))
    assert len(cases) == 2 and time.perf_counter() - start < 30  # a bound that only a full expansion misses
    assert cases == list(itertools.islice(expand(spec), 2))


def test_cli_sweep_input_errors_exit_2_and_all_failed_exits_1(tmp_path, fmu_dir, scheduler):
    """Exit 2 for a bad spec, before any cluster; exit 1 when every case failed (on the running cluster, given
    by --scheduler: the first sweep above covers the LocalCluster a sweep starts by default)."""
    import subprocess
    import sys

    bad = tmp_path / "bad.toml"
    bad.write_text('[sweep]\nbase = "paper"\n[vary]\nmass_scale = { uniform = [1.3, 0.7] }\n')
    cmd = [sys.executable, "-m", "orchestration.cli", "sweep"]
    proc = subprocess.run([*cmd, str(bad), "--out", str(tmp_path / "o"), "--fmu-dir", str(fmu_dir)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "lo must be below hi" in proc.stderr
    failing = tmp_path / "failing.toml"
    failing.write_text('[sweep]\nbase = "paper"\nstop_time = 0.2\n[vary]\nmass_scale = [-1.0]\n')
    proc = subprocess.run([*cmd, str(failing), "--scheduler", scheduler, "--out", str(tmp_path / "f"), "--fmu-dir",
                           str(fmu_dir), "--quiet"], capture_output=True, text=True)
    assert proc.returncode == 1 and "every case failed" in proc.stderr


def test_cli_sweep_hands_its_options_to_the_sweep(tmp_path, monkeypatch, capsys):
    """Every option of `mwmr sweep` reaches sweep() as written (the runs themselves are tested above)."""
    from orchestration import cli
    from orchestration.campaigns import sweep as sweep_module

    seen = {}

    def fake(spec, out, **kwargs):
        seen.update(kwargs, out=out, name=spec.name)
        return {"cases": 1, "ran": 1, "skipped": 0, "failed_total": 0, "ok_total": 1, "wall_time_s": 0.0,
                "summary": str(out / "summary.csv")}

    monkeypatch.setattr(sweep_module, "sweep", fake)
    spec = tmp_path / "s.toml"
    spec.write_text('[sweep]\nname = "opts"\nbase = "paper"\n[vary]\nmass_scale = [1.0]\n')
    code = cli.main(["sweep", str(spec), "--workers", "3", "--limit", "4", "--stop-time", "0.5", "--keep-failed",
                     "--out", str(tmp_path / "o"), "--fmu-dir", str(tmp_path / "f"), "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert seen == {"scheduler": None, "workers": 3, "limit": 4, "stop_time": 0.5, "fmu_dir": str(tmp_path / "f"),
                    "progress": False, "keep_failed": True, "out": tmp_path / "o", "name": "opts"}


def test_a_huge_spec_is_refused_before_any_case_is_made(tmp_path):
    """2e8 cases: counted, not expanded (it used to end in MemoryError), and refused unless --limit is given."""
    import time as _time

    from orchestration.campaigns.sweep import (
        MAX_CASES,
        SpecError,
        case_count,
        spec_from_dict,
        sweep,
    )

    spec = spec_from_dict({"sweep": {"name": "huge", "base": "paper", "samples": 200_000_000},
                           "vary": {"mass_scale": {"uniform": [0.9, 1.1]}}}, "<test>")
    assert case_count(spec) == 200_000_000 > MAX_CASES
    start = _time.monotonic()
    with pytest.raises(SpecError, match="200,000,000 cases, more than 100,000: give --limit"):
        sweep(spec, tmp_path / "s")
    assert _time.monotonic() - start < 5


def test_a_sweep_folder_is_locked_like_a_run_folder(tmp_path):
    import os

    from orchestration.campaigns.sweep import SWEEP_LOCK, spec_from_dict, sweep
    from orchestration.results import outdir

    spec = spec_from_dict({"sweep": {"name": "locked", "base": "paper", "samples": 1},
                           "vary": {"mass_scale": {"uniform": [0.9, 1.1]}}}, "<test>")
    out = tmp_path / "s"
    out.mkdir()
    fd = outdir._take_lock(out, out / SWEEP_LOCK)  # another sweep holds it
    try:
        with pytest.raises(outdir.FolderInUse, match=f"pid {os.getpid()}"):
            sweep(spec, out)
    finally:
        os.close(fd)


def test_a_malformed_case_file_is_run_again_with_a_warning(tmp_path, capsys):
    from orchestration.campaigns.sweep import finished_rows

    cases = tmp_path / "cases"
    cases.mkdir()
    (cases / "00000-aaaaaaaa.json").write_text('{"id": "00000-aaaaaaaa", "status": "ok", "success": true}')
    (cases / "00001-bbbbbbbb.json").write_text("[]")  # valid JSON, no case
    (cases / "00002-cccccccc.json").write_text('{"id": "00009-zzzzzzzz", "status": "ok"}')  # another case's row
    (cases / "00003-dddddddd.json").write_text('{"id": "00003-ddd')  # cut short
    rows = finished_rows(tmp_path)
    assert list(rows) == ["00000-aaaaaaaa"]
    err = capsys.readouterr().err
    assert all(f"0000{i}-" in err for i in (1, 2, 3)) and err.count("run again") == 3


@pytest.mark.parametrize("signame, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_to_a_sweep_leaves_no_extracted_fmu_and_no_traceback(tmp_path, fmu_paths, signame, code):
    """Ctrl-C (to the whole process group, as a terminal sends it) or SIGTERM while cases run: exit 130/143 with one
    line, no traceback (the workers ignore SIGINT; the sweep closes its cluster), and nothing of the cases left in
    the temporary folder or the sweep folder (they extract into the sweep's folder, which it removes)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "spec.toml").write_text("[sweep]\nname = 'sig'\nbase = 'paper'\nsamples = 40\nseed = 1\n"
                                        "[vary]\nmass_scale = { uniform = [0.9, 1.1] }\n")
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = tmp_path / "out"
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "sweep", str(tmp_path / "spec.toml"), "--out",
                             str(out), "--workers", "2", "--quiet", "--fmu-dir", str(fmu_dir)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(tmpdir)},
                            start_new_session=True)
    end = time.monotonic() + 120
    while time.monotonic() < end and len(list((out / "cases").glob("*.json"))) < 1:
        time.sleep(0.1)
    os.killpg(proc.pid, getattr(signal, signame))
    stdout, err = proc.communicate(timeout=120)
    cases = len(list((out / "cases").glob("*.json")))
    # (seen once on a loaded machine: exit 0, stderr empty; the stdout and the case count say what happened then)
    assert proc.returncode == code, (stdout[-1000:], err[-2000:], f"{cases} case files")
    assert "Traceback" not in err and f"interrupted by {signame}" in err
    time.sleep(1)
    assert list(tmpdir.iterdir()) == []
    assert sorted(p.name for p in out.iterdir()) == ["cases", "spec.json", "summary.csv"]
    # the summary holds every finished case, also one whose file was written just before the signal
    assert len(_rows(out / "summary.csv")) == len(list((out / "cases").glob("*.json"))) >= 1


@pytest.mark.parametrize("where", ["write_summary", "update"])
def test_an_interruption_between_a_case_file_and_the_summary_loses_no_row(tmp_path, fmu_dir, scheduler, monkeypatch,
                                                                         where):
    """A signal unwinds from wherever the client is: just after a case's file was written, before the summary's
    rewrite (``write_summary``), or after it (the progress bar's ``update``). The sweep's summary is then made
    again from the case files: it holds each of them (seen in CI: a SIGTERM there left no summary.csv)."""
    import orchestration.campaigns.sweep as sweep_module

    calls = {"n": 0}
    if where == "write_summary":
        real = sweep_module.write_summary

        def interrupted(out, rows):
            calls["n"] += 1
            if calls["n"] == 2:  # the second case's rewrite, its file on disk
                raise KeyboardInterrupt
            return real(out, rows)

        monkeypatch.setattr(sweep_module, "write_summary", interrupted)
    else:
        real = sweep_module.Progress.update

        def interrupted(self, n=1):
            calls["n"] += 1
            if calls["n"] == 2:
                raise KeyboardInterrupt
            return real(self, n)

        monkeypatch.setattr(sweep_module.Progress, "update", interrupted)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        sweep(spec_from_dict(SPEC, "<test>"), out, scheduler=scheduler, fmu_dir=fmu_dir, progress=False, limit=4,
              report=False)
    files = sorted(p.stem for p in (out / "cases").glob("*.json"))
    assert len(files) == 2
    assert sorted(r["id"] for r in _rows(out / "summary.csv")) == files


def test_the_report_has_its_sections_and_the_html_holds_its_figures(first_sweep):
    out, _, _ = first_sweep
    report = (out / "report.md").read_text()
    for section in ("## Requirements", "## Success per controller", "95 % Wilson interval",
                    "## Influence of the quantities (Spearman's rho with success)", "## Degradation curves",
                    "## Success maps over pairs of quantities", "## Metric distributions",
                    "## Worst cases, with the command that replays each"):
        assert section in report, section
    assert f"mwmr run --case {out / 'cases'}" in report  # the failed case first
    for name in ("degradation.png", "map_eso-asmc.png", "distributions.png"):
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG" and f"figures/{name}" in report
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 3 and 'src="figures/' not in page  # self-contained


def test_the_report_is_rewritten_from_the_case_files_alone(first_sweep, tmp_path):
    import subprocess
    import sys

    out = tmp_path / "copy"
    shutil.copytree(first_sweep[0], out)
    (out / "report.md").unlink()
    (out / "report.html").unlink()
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "sweep", "--report", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "8 cases" in proc.stdout and (out / "report.md").is_file() and (out / "report.html").is_file()
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()} == before  # nothing ran
    bad = subprocess.run([sys.executable, "-m", "orchestration.cli", "sweep", "--report", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "not a sweep folder" in bad.stderr


def test_one_case_replays_exactly_and_a_changed_row_is_said(first_sweep, tmp_path, fmu_dir):
    import json
    import subprocess
    import sys

    out = tmp_path / "copy"
    shutil.copytree(first_sweep[0], out)
    case = next(p for p in sorted((out / "cases").glob("*.json")) if json.loads(p.read_text())["status"] == "ok")
    row = json.loads(case.read_text())
    cmd = [sys.executable, "-m", "orchestration.cli", "run", "--case", str(case), "--fmu-dir", str(fmu_dir), "--quiet"]
    proc = subprocess.run([*cmd, "--out", str(tmp_path / "replay")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert f"replay of case {row['id']}: its metrics equal the case's row" in proc.stdout
    metrics = json.loads((tmp_path / "replay" / "metrics.json").read_text())["followers"][0]
    for w in range(4):  # checked here too, against the row as the sweep wrote it
        assert abs(metrics["table3"]["IAVE"][w] - row[f"IAVE_w{w + 1}"]) <= 1e-12 * max(1.0, abs(row[f"IAVE_w{w + 1}"]))
    assert abs(metrics["formation_error_final_m"] - row["formation_error_final_m"]) <= 1e-12
    assert (tmp_path / "replay" / "figures" / "trajectories.png").is_file()
    # the case that failed (a negative mass) fails again as it did, before anything runs: exit 2 naming it
    failed = next(p for p in sorted((out / "cases").glob("*.json")) if json.loads(p.read_text())["status"] == "failed")
    proc = subprocess.run([*cmd[:5], str(failed), *cmd[6:], "--out", str(tmp_path / "rf")], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2 and "parameter m" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    case.write_text(json.dumps({**row, "IAVE_w1": row["IAVE_w1"] * (1 + 1e-9)}))
    proc = subprocess.run([*cmd, "--out", str(tmp_path / "r2")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "the replay differs from the case's row: IAVE_w1" in proc.stderr
