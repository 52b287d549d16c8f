"""The run lock (orchestration.results.outdir.claim): one holder at a time whatever the timing, a killed run's lock taken
over and said so, a lock path that is no file refused without hanging."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import subprocess
import sys
import time

import pytest

from orchestration.results import outdir

#: Simultaneous claims per trial, and trials.
CLAIMS, TRIALS = 8, 5
#: Seconds each successful claim holds the folder (longer than it takes the others to try).
HOLD_S = 0.5


def _claim(folder: str, barrier, results) -> None:
    barrier.wait()
    try:
        with outdir.claim(folder):
            results.put(("held", os.getpid()))
            time.sleep(HOLD_S)
    except outdir.FolderInUse as exc:
        results.put(("in use", exc.pid))


def test_simultaneous_claims_hold_the_folder_once(tmp_path):
    ctx = mp.get_context("fork")
    for trial in range(TRIALS):
        folder = tmp_path / f"run{trial}"
        barrier, results = ctx.Barrier(CLAIMS), ctx.Queue()
        procs = [ctx.Process(target=_claim, args=(str(folder), barrier, results)) for _ in range(CLAIMS)]
        for p in procs:
            p.start()
        for p in procs:
            p.join(timeout=60)
        got = [results.get(timeout=10) for _ in procs]
        held = [pid for kind, pid in got if kind == "held"]
        assert len(held) == 1, got
        assert all(pid == held[0] for kind, pid in got if kind == "in use" and pid), got
        assert not (folder / outdir.LOCK_NAME).exists()


def test_the_lock_of_a_killed_run_is_taken_over_and_said_so(tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / outdir.LOCK_NAME).write_text(f"{dead.pid}\n")  # what a SIGKILLed run leaves (unlocked)
    with outdir.claim(tmp_path):
        assert (tmp_path / outdir.LOCK_NAME).read_text().strip() == str(os.getpid())
    err = capsys.readouterr().err
    assert f"took over the lock file of run {dead.pid}, which no longer runs" in err


def test_a_lock_file_naming_a_live_process_that_holds_no_lock_is_said_as_it_is(tmp_path, capsys):
    """A lock file (unlocked) whose pid is a live process that is not that run (a copied folder, a pid taken
    again): taken over, and not called killed."""
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / outdir.LOCK_NAME).write_text(f"{live.pid}\n")
        with outdir.claim(tmp_path):
            pass
    finally:
        live.kill()
        live.wait()
    err = capsys.readouterr().err
    assert f"run {live.pid}, which held no lock on it: pid {live.pid} is a process that runs" in err
    assert "killed" not in err


@pytest.mark.parametrize("kind", ["folder", "fifo"])
def test_a_lock_path_that_is_no_file_is_refused_at_once(tmp_path, kind):
    lock = tmp_path / outdir.LOCK_NAME
    lock.mkdir() if kind == "folder" else os.mkfifo(lock)
    start = time.monotonic()
    with pytest.raises(outdir.OutputFolderError, match="is not a file"):
        with outdir.claim(tmp_path):
            pass
    assert time.monotonic() - start < 5


def test_threads_writing_runs_into_one_folder_never_mix_them(tmp_path):
    """Eight threads call write_run into one folder at the same moment: each one either writes a whole run or is
    refused (FolderInUse), at least one wins, and what the folder holds is one run (run.json, metrics.json and
    results.csv of the same run); temporary names are unique per thread and call."""
    import threading

    from orchestration import api as mwmr
    from orchestration.atomic import temporary_name
    from orchestration.results.outdir import FolderInUse

    base = mwmr.run(mwmr.scenario("paper").with_overrides(stop_time=2.0), engine="direct", progress=False)
    results = []
    for k in range(8):  # eight distinct runs: the rows cut at a different length each
        r = mwmr.run(mwmr.scenario("paper").with_overrides(stop_time=0.5 + 0.1 * k), engine="direct", progress=False)
        results.append(r)
    out = tmp_path / "shared"
    barrier = threading.Barrier(len(results))
    outcome = [None] * len(results)

    def write(k):
        barrier.wait()
        try:
            mwmr.write_run(results[k], out, figures=False)
            outcome[k] = "wrote"
        except FolderInUse:
            outcome[k] = "refused"
        except Exception as exc:  # noqa: BLE001 - anything else is the failure this test looks for
            outcome[k] = f"{type(exc).__name__}: {exc}"

    threads = [threading.Thread(target=write, args=(k,)) for k in range(len(results))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert set(outcome) <= {"wrote", "refused"} and "wrote" in outcome, outcome
    run_json = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert run_json["run_id"] == metrics["run_id"]
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) - 1 == run_json["status"]["steps_done"] + 1  # the header, the initial row, one per step
    assert not list(out.glob(".*.tmp"))
    names = {temporary_name(out / "results.csv") for _ in range(3)}
    assert len(names) == 3 and base.status.ok
