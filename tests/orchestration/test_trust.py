"""Runs that cannot silently give a wrong answer: folder ownership, signals, input checks, bounded memory."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MWMR = [sys.executable, "-m", "orchestration.cli"]


def _fmu_dir(fmu_paths):
    return str(next(iter(fmu_paths.values())).parent)


def _wait_for(path: Path, timeout: float = 60.0):
    end = time.monotonic() + timeout
    while not path.exists():
        if time.monotonic() > end:
            raise AssertionError(f"{path} did not appear")
        time.sleep(0.05)


def _wait_for_rows(out: Path, timeout: float = 60.0):
    """Until the run in ``out`` has handed its first chunk of rows to the CSV writer (the temporary results.csv
    holds more than its header): the run is stepping."""
    end = time.monotonic() + timeout
    while not any(p.stat().st_size > 4096 for p in out.glob(".results.csv.*.tmp")):
        if time.monotonic() > end:
            raise AssertionError(f"no rows reached {out}/results.csv")
        time.sleep(0.05)


def test_a_second_run_into_a_folder_in_use_fails_at_once(tmp_path, fmu_paths):
    out = tmp_path / "out"
    # (long enough to be running still when the second one claims the folder: the paper's 80 s take under 1 s of
    # stepping now)
    first = subprocess.Popen([*MWMR, "run", "paper", "--stop-time", "900", "--out", str(out), "--fmu-dir",
                              _fmu_dir(fmu_paths), "--quiet", "--no-figures"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(out / ".mwmr-run.lock")
        second = subprocess.run([*MWMR, "run", "paper", "--stop-time", "1", "--out", str(out), "--fmu-dir",
                                 _fmu_dir(fmu_paths), "--quiet"], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        assert f"in use by another mwmr run (pid {first.pid}, which holds its lock)" in second.stderr
    finally:
        first_out, first_err = first.communicate(timeout=300)
    assert first.returncode == 0, first_err
    info = json.loads((out / "run.json").read_text())
    assert info["status"]["status"] == "ok" and info["system"]["stop_time"] == 900.0
    assert not (out / ".mwmr-run.lock").exists()
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 90001 and all(r.count(",") == rows[0].count(",") for r in rows)


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_run_keeps_a_partial_result_and_cleans_up(tmp_path, fmu_paths, signum, code):
    out = tmp_path / "out"
    work = tmp_path / "tmp"
    work.mkdir()
    proc = subprocess.Popen([*MWMR, "run", "paper", "--stop-time", "3600", "--out", str(out), "--fmu-dir",
                             _fmu_dir(fmu_paths)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(work)})
    _wait_for(out / ".mwmr-run.lock")
    _wait_for_rows(out)  # well into the simulated hour
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    info = json.loads((out / "run.json").read_text())
    assert info["status"]["status"] == "interrupted" and info["status"]["signal"] == signal.Signals(signum).name
    assert "Fatal" not in stderr and "KeyboardInterrupt" not in stderr
    assert 0 < info["status"]["steps_done"] < info["status"]["steps_planned"]
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 2 + info["status"]["steps_done"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["success"] is False and metrics["reason"].startswith("interrupted")
    assert metrics["run_id"] == info["run_id"]
    assert list(work.iterdir()) == []  # the extracted FMUs are gone


def test_a_corrupt_fmu_is_named_before_anything_runs(tmp_path, fmu_paths):
    bad = tmp_path / "fmus"
    bad.mkdir()
    for name, path in fmu_paths.items():
        (bad / path.name).write_bytes(path.read_bytes())
    target = bad / "MecanumPlant.fmu"
    with zipfile.ZipFile(target) as z:
        info = next(i for i in z.infolist() if i.filename.endswith("plant.py"))
    data = bytearray(target.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start:start + 16] = bytes(16)  # the member's compressed bytes: a CRC error on extraction
    target.write_bytes(bytes(data))
    proc = subprocess.run([*MWMR, "run", "paper", "--stop-time", "1", "--out", str(tmp_path / "o"), "--fmu-dir",
                           str(bad), "--quiet"], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert f"{target}: not a usable FMU" in proc.stderr and "Traceback" not in proc.stderr


def test_output_interval_decimates_and_must_be_a_multiple_of_h(tmp_path, fmu_paths):
    out = tmp_path / "o"
    proc = subprocess.run([*MWMR, "run", "paper", "--stop-time", "2", "--output-interval", "0.1", "--out", str(out),
                           "--fmu-dir", _fmu_dir(fmu_paths), "--quiet", "--no-figures"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    times = [float(r.split(",")[0]) for r in (out / "results.csv").read_text().splitlines()[1:]]
    assert times == pytest.approx([0.1 * k for k in range(21)])
    bad = subprocess.run([*MWMR, "run", "paper", "--output-interval", "0.015", "--out", str(tmp_path / "b"),
                          "--fmu-dir", _fmu_dir(fmu_paths)], capture_output=True, text=True)
    assert bad.returncode == 2 and "--output-interval 0.015 is invalid" in bad.stderr


def test_memory_does_not_grow_with_the_run_length(tmp_path, fmu_paths):
    """Peak RSS of a run 25 x as long (direct engine, so that the test stays short) within 1.3 x (the
    benchmark in BENCHMARKS.md measures 80 s, 1 h and 10 h through the FMUs).  Without figures: the loop and
    the record are what a longer run could make grow (the figures draw at most FIGURE_ROWS rows); a 250 s
    run keeping every row in memory (keep_every = 1) peaks at 1.47 x a 10 s one (82.5 against 56.0 MB, measured)."""
    peaks = {}
    short, long = 10, 250
    for stop in (short, long):
        proc = subprocess.run([sys.executable, "-m", "tests.orchestration.peak_rss", "run", "paper", "--engine",
                               "direct", "--stop-time", str(stop), "--out", str(tmp_path / f"r{stop}"), "--fmu-dir",
                               _fmu_dir(fmu_paths), "--quiet", "--no-figures"], capture_output=True, text=True,
                              cwd=ROOT)
        res = json.loads(proc.stdout.splitlines()[-1])
        assert res["exit"] == 0, proc.stderr
        peaks[stop] = res["peak_rss"]
    assert peaks[long] <= 1.3 * peaks[short], peaks


def test_ctrl_c_to_the_whole_process_group_keeps_every_recorded_row(tmp_path, fmu_paths):
    """A terminal's Ctrl-C reaches every process of the group (the results.csv writer runs in a session of its
    own, and ignores SIGINT besides): the run ends interrupted, and results.csv holds every row it recorded (the
    writer stops when the run closes its input). Once flaky (2 in 100: OSQP's own SIGINT handler took the signal);
    run 200 times in a row for issue 34."""
    out = tmp_path / "out"
    proc = subprocess.Popen([*MWMR, "run", "paper", "--stop-time", "3600", "--out", str(out), "--fmu-dir",
                             _fmu_dir(fmu_paths), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    _wait_for(out / ".mwmr-run.lock")
    _wait_for_rows(out)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    info = json.loads((out / "run.json").read_text())
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 2 + info["status"]["steps_done"]


@pytest.mark.parametrize("kill_at", [1, 2, 3])
def test_a_failed_csv_writer_loses_no_row_and_says_so(tmp_path, monkeypatch, kill_at):
    """The results.csv writer process dies during a run (at its first, second or third chunk): the run writes the
    rows it had not written itself and goes on; results.csv holds every recorded row (equal, byte for byte, to a
    run whose writer lived) although the run kept only every 10th row in memory; run.json says what happened."""
    from orchestration.loop.master import run
    from orchestration.results import record as R
    from orchestration.results.files import write_run
    from orchestration.systems.scenarios import paper

    system = paper().with_overrides(stop_time=25.0)  # 2,500 rows: three chunks
    ref_dir = tmp_path / "ref"
    ref_dir.mkdir()
    ref = run(system, engine="direct", progress=False, csv_path=ref_dir / "results.csv", keep_every=10)
    assert ref.ok
    original, calls = R.CSVWriter.write, {"n": 0}

    def dying(self, rows):
        calls["n"] += 1
        if calls["n"] == kill_at:
            self.proc.kill()
            self.proc.wait()
        return original(self, rows)

    monkeypatch.setattr(R.CSVWriter, "write", dying)
    out = tmp_path / "o"
    out.mkdir()
    r = run(system, engine="direct", progress=False, csv_path=out / "results.csv", keep_every=10)
    assert r.ok, r.status
    assert calls["n"] >= kill_at
    assert len(r.data) == 251 and r.csv_path == out / "results.csv"  # memory: every 10th row; the file: all
    got, want = ((d / "results.csv").read_text().splitlines() for d in (out, ref_dir))
    assert len(got) == len(want) == 1 + 2501 and got[0] == want[0]
    wall = want[0].split(",").index("mpc1.qp_solve_time")  # a wall-clock measurement: differs run to run
    strip = lambda line: [v for i, v in enumerate(line.split(",")) if i != wall]  # noqa: E731
    assert all(strip(g) == strip(w) for g, w in zip(got[1:], want[1:]))  # every other value, as text
    write_run(r, out, figures=False)
    notes = json.loads((out / "run.json").read_text())["notes"]
    assert len(notes) == 1 and "writer process failed" in notes[0] and "every recorded row" in notes[0]
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results.csv", "run.json"]


def test_a_full_disk_ends_the_run_failed_and_keeps_the_rows_written(tmp_path, monkeypatch):
    """The writer process dies and then the file cannot be written any more (ENOSPC, faked): the run ends
    `failed` naming results.csv, the reason and how many rows it kept; results.csv holds those rows, whole and
    readable; no temporary file is left."""
    import errno

    import numpy as np

    from orchestration.loop.master import run
    from orchestration.results import record as R
    from orchestration.systems.scenarios import paper

    original, calls = R.CSVWriter.write, {"n": 0, "fmt": 0}

    def dying(self, rows):
        calls["n"] += 1
        if calls["n"] == 2:
            self.proc.kill()
            self.proc.wait()
        return original(self, rows)

    real_format = R.format_rows

    def full(rows):
        calls["fmt"] += 1
        if calls["fmt"] == 3:  # the take-over's own rows are written, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_format(rows)

    monkeypatch.setattr(R.CSVWriter, "write", dying)
    monkeypatch.setattr(R, "format_rows", full)
    out = tmp_path / "o"
    out.mkdir()
    r = run(paper().with_overrides(stop_time=40.0), engine="direct", progress=False, csv_path=out / "results.csv")
    assert r.status.status == "failed" and r.status.component == "results.csv", r.status
    assert "No space left on device" in r.status.message and "rows" in r.status.message
    rows = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(rows) >= 1024 and np.all(np.diff(rows[:, 0]) > 0)
    np.testing.assert_array_equal(rows[:, 0], r.data[: len(rows), 0])
    assert f"after {len(rows)} rows" in r.status.message
    assert [p.name for p in out.iterdir()] == ["results.csv"]


def test_the_cli_says_in_one_line_when_the_run_files_cannot_be_written(tmp_path, monkeypatch, capsys):
    import errno

    from orchestration import cli
    from orchestration.results import files

    real = files.atomic_write_text

    def full(path, text):
        if path.name == "run.json":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, text)

    monkeypatch.setattr(files, "atomic_write_text", full)
    out = tmp_path / "o"
    code = cli.main(["run", "paper", "--engine", "direct", "--stop-time", "1", "--out", str(out), "--no-figures",
                     "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err
    assert "could not all be written: No space left on device" in err and "run.json" in err
    assert (out / "results.csv").exists() and (out / "metrics.json").exists() and not list(out.glob(".*.tmp"))


def test_a_later_run_removes_the_temporary_files_of_a_killed_one(tmp_path):
    from orchestration.results import outdir

    for name in (".results.csv.4242.tmp", ".run.json.4242.tmp", ".metrics.json.77.tmp"):
        (tmp_path / name).write_text("left by a killed run")
    (tmp_path / "notes.txt").write_text("the user's")
    with outdir.claim(tmp_path):
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def _cli_run(out, *extra):
    from orchestration import cli

    return cli.main(["run", "paper", "--engine", "direct", "--stop-time", "0.2", "--out", str(out), "--quiet",
                     *extra])


def test_a_folder_holding_a_users_files_under_the_run_names_is_refused(tmp_path, capsys):
    """`mwmr run --out .` in a folder with the user's own figures/ and metrics.json (no run.json): exit 2 naming
    them, and nothing of the user's is touched (it used to delete figures/ recursively)."""
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "mine.png").write_bytes(b"the user's figure")
    (tmp_path / "metrics.json").write_text('{"the": "user\'s"}')
    for extra in ((), ("--no-figures",)):
        assert _cli_run(tmp_path, *extra) == 2
        err = capsys.readouterr().err
        assert "metrics.json" in err and "figures/" in err and "no earlier mwmr run wrote" in err
    assert (tmp_path / "figures" / "mine.png").read_bytes() == b"the user's figure"
    assert json.loads((tmp_path / "metrics.json").read_text()) == {"the": "user's"}


def test_a_run_replaces_only_what_the_previous_run_recorded(tmp_path, capsys):
    out = tmp_path / "o"
    assert _cli_run(out) == 0
    first = json.loads((out / "run.json").read_text())
    assert _cli_run(out) == 0  # its own files: replaced
    assert json.loads((out / "run.json").read_text())["run_id"] != first["run_id"]
    (out / "figures" / "mine.png").write_bytes(b"added by the user")  # inside the run's figures/: not its own
    (out / "notes.txt").write_text("beside the run's files: untouched")
    assert _cli_run(out) == 2
    assert "figures/mine.png" in capsys.readouterr().err
    assert (out / "figures" / "mine.png").exists() and (out / "notes.txt").exists() and (out / "run.json").exists()


def test_a_comparison_folder_can_be_compared_into_again(tmp_path):
    from orchestration import cli

    out = tmp_path / "c"
    args = ["compare", "paper", "--engine", "direct", "--stop-time", "1", "--no-variant", "--no-figures", "--quiet",
            "--out", str(out)]
    assert cli.main(args) == 0
    assert set(json.loads((out / "compare.json").read_text())["files"]) >= {"table3.csv", "report.md", "smc/"}
    assert cli.main(args) == 0


def test_a_stalled_csv_writer_is_taken_over(tmp_path, monkeypatch):
    """The writer process stops reading (SIGSTOP): after WRITER_STALL_S without progress the run takes over,
    writes every row itself and ends ok, saying so (it used to wait for the writer forever, Ctrl-C included)."""
    import signal as _signal

    from orchestration.loop.master import run
    from orchestration.results import record as R
    from orchestration.systems.scenarios import paper

    monkeypatch.setattr(R, "WRITER_STALL_S", 1.0)
    original = R.CSVWriter.__init__

    def stalled(self, *args, **kwargs):
        original(self, *args, **kwargs)
        os.kill(self.proc.pid, _signal.SIGSTOP)

    monkeypatch.setattr(R.CSVWriter, "__init__", stalled)
    out = tmp_path / "o"
    out.mkdir()
    r = run(paper().with_overrides(stop_time=30.0), engine="direct", progress=False, csv_path=out / "results.csv",
            keep_every=10)
    assert r.ok, r.status
    assert len(r.notes) == 1 and "stalled" in r.notes[0]
    assert len((out / "results.csv").read_text().splitlines()) == 1 + 3001


def test_ctrl_c_while_the_csv_writer_is_stalled_stops_the_run_at_once(tmp_path, monkeypatch):
    """A pending SIGINT is seen while the run waits for a stalled writer: the run stops at once (not after the
    stall time), interrupted, with every row it recorded in results.csv."""
    import signal as _signal
    import threading
    import time as _time

    from orchestration import interrupt
    from orchestration.loop.master import run
    from orchestration.results import record as R
    from orchestration.systems.scenarios import paper

    monkeypatch.setattr(R, "WRITER_STALL_S", 60.0)
    original = R.CSVWriter.__init__

    def stalled(self, *args, **kwargs):
        original(self, *args, **kwargs)
        os.kill(self.proc.pid, _signal.SIGSTOP)
        threading.Timer(0.5, lambda: interrupt._received.append(_signal.SIGINT)).start()  # as the handler does

    monkeypatch.setattr(R.CSVWriter, "__init__", stalled)
    out = tmp_path / "o"
    out.mkdir()
    start = _time.monotonic()
    try:
        r = run(paper().with_overrides(stop_time=3600.0), engine="direct", progress=False,
                csv_path=out / "results.csv", keep_every=100)
    finally:
        interrupt._received.clear()
    assert _time.monotonic() - start < 30
    assert r.status.status == "interrupted", r.status
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 2 + r.status.steps_done


SIGINTS_AT_WRITER_START = textwrap.dedent("""
    import os, signal, sys, time
    import numpy as np
    from orchestration.results.record import CSVWriter

    got = []
    signal.signal(signal.SIGINT, lambda *a: got.append(1))  # the run's flag-only handler (reset in the child)
    writer = CSVWriter(sys.argv[1], ["time", "x"])
    for _ in range(2):  # two Ctrl-Cs to the terminal's process group while the writer's Python starts
        os.killpg(os.getpgrp(), signal.SIGINT)
        time.sleep(0.005)
    writer.write(np.array([[0.0, 1.0], [0.5, 2.0]]))
    writer.close()
    print(len(got), open(sys.argv[1]).read().replace(chr(10), "|"))
""")


@pytest.mark.parametrize("trial", range(3))
def test_ctrl_c_to_the_process_group_while_the_writer_starts_does_not_end_it(tmp_path, trial):
    """The CSV writer process runs in a session of its own: two SIGINTs to the run's process group as it starts
    (before its Python could ignore them) reach the run, not the writer, and the file is whole."""
    path = tmp_path / "results.csv"
    proc = subprocess.run([sys.executable, "-c", SIGINTS_AT_WRITER_START, str(path)], capture_output=True,
                          text=True, timeout=60, start_new_session=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["2", "time,x|0.0,1.0|0.5,2.0|"]
