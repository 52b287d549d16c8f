"""A formation over processes (orchestration.loop.parallel): the split, and a split run's results against the
one-process run's, bit for bit (every column but the wall-clock ``qp_solve_time``), through the API and
``mwmr run --processes``; a divergence in one worker, signals, a worker that dies."""

import csv
import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.loop.parallel import SplitError, split
from orchestration.systems.scenarios import formation
from orchestration.systems.system import Connection

ROOT = Path(__file__).resolve().parents[2]
#: the one output that is not a function of the state: the QP's wall-clock solve time
WALL_CLOCK = "qp_solve_time"


def _same_but_wall_clock(a, b):
    assert a.columns == b.columns
    keep = [0] + [1 + i for i, c in enumerate(a.columns) if not c.endswith(WALL_CLOCK)]
    assert a.data.shape == b.data.shape
    assert np.array_equal(a.data[:, keep], b.data[:, keep], equal_nan=True)


def test_a_formation_splits_into_contiguous_shares_each_with_the_leader():
    system = formation(5)
    parts = split(system, 2)
    names = [[c.name for c in p.components] for p in parts]
    assert names == [["leader", "mpc1", "ctrl1", "plant1", "mpc2", "ctrl2", "plant2", "mpc3", "ctrl3", "plant3"],
                     ["leader", "mpc4", "ctrl4", "plant4", "mpc5", "ctrl5", "plant5"]]
    for p in parts:
        inside = {c.name for c in p.components}
        assert all(c.src in inside and c.dst in inside for c in p.connections)
    assert sum(len(p.connections) for p in parts) == len(system.connections) + 0  # no connection lost or doubled
    assert len(split(system, 9)) == 5  # never more workers than followers
    assert len(split(system, 1)) == 1


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_process_count_that_is_not_a_positive_whole_number_is_refused(bad):
    with pytest.raises(SplitError, match=f"processes = {bad!r} is invalid"):
        split(formation(2), bad)


def test_a_formation_whose_chains_read_each_other_does_not_split():
    """Follower 2's MPC reading follower 1's plant (a chain of followers) cannot be cut between them: refused,
    naming the connection."""
    import dataclasses

    system = formation(2)
    conns = [c for c in system.connections if not (c.dst == "mpc2" and c.src == "leader" and c.dst_var == "x_l")]
    conns.append(Connection("plant1", "x", "mpc2", "x_l"))
    chained = dataclasses.replace(system, connections=conns)
    with pytest.raises(SplitError, match=r"one leader and followers .*leaders \['leader', 'plant1'\]"):
        split(chained, 2)
    # follower 2's controller measuring follower 1's wheel: the chains stay, the connection joins them
    crossed = [Connection("plant1", "w1", "ctrl2", "w1") if (c.dst, c.dst_var) == ("ctrl2", "w1") else c
               for c in system.connections]
    with pytest.raises(SplitError, match=r"connection plant1.w1 -> ctrl2.w1 joins two parts"):
        split(dataclasses.replace(system, connections=crossed), 2)


def test_a_system_without_followers_or_another_engine_is_refused():
    import dataclasses

    system = formation(2)
    lone = dataclasses.replace(system, components=[system.component("leader")], connections=[])
    with pytest.raises(SplitError, match="one leader and followers"):
        split(lone, 2)
    with pytest.raises(SplitError, match="engine = 'libcosim' cannot split"):
        run(system.with_overrides(stop_time=0.1), engine="libcosim", processes=2)


@pytest.mark.parametrize("engine, coupling", [("direct", "gauss-seidel"), ("fmpy", "gauss-seidel"),
                                              ("direct", "jacobi")])
def test_a_split_run_computes_the_one_process_run_bit_for_bit(engine, coupling, fmu_paths):
    """Three followers over two processes (2 + 1): the same rows, columns, metrics and warnings as one process."""
    fmu_dir = next(iter(fmu_paths.values())).parent
    system = formation(3).with_overrides(stop_time=1.5, coupling=coupling)
    one = run(system, engine=engine, fmu_dir=fmu_dir, progress=False)
    two = run(system, engine=engine, fmu_dir=fmu_dir, progress=False, processes=2)
    assert one.ok and two.ok, (one.status, two.status)
    _same_but_wall_clock(one, two)
    assert json.dumps(one.metrics, sort_keys=True) == json.dumps(two.metrics, sort_keys=True)
    assert one.warnings["count"] == two.warnings["count"]
    assert (two.status.steps_done, two.status.steps_planned) == (one.status.steps_done, one.status.steps_planned)
    assert two.loop_time > 0


def test_a_divergence_in_one_worker_ends_the_split_run_as_it_ends_one_process():
    """Follower 3's plant with a torque limit so low that its commanded torque stays above the divergence bound: the
    run diverges there; split, the other worker is stopped, and status, time, quantity and rows are the
    one-process run's."""
    base = formation(3).with_overrides(stop_time=6.0)
    weak = base.with_component(base.component("plant3").with_params("robot", tau_max=1.0))
    one = run(weak, engine="direct", progress=False)
    two = run(weak, engine="direct", progress=False, processes=2)
    assert one.status.status == "diverged", one.status
    for key in ("status", "time", "quantity", "value", "component", "steps_done", "steps_planned"):
        assert getattr(two.status, key) == getattr(one.status, key), key
    _same_but_wall_clock(one, two)


def _cli(args, **kw):
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=600, **kw)


def _rows_without_wall_clock(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    keep = [i for i, c in enumerate(rows[0]) if not c.endswith(WALL_CLOCK)]
    return [[r[i] for i in keep] for r in rows]


def test_mwmr_run_processes_writes_the_same_results_csv(tmp_path, fmu_paths):
    fmu_dir = str(next(iter(fmu_paths.values())).parent)
    common = ["run", "formation", "--stop-time", "1", "--no-figures", "--quiet", "--fmu-dir", fmu_dir]
    a = _cli([*common, "--out", str(tmp_path / "one")])
    b = _cli([*common, "--out", str(tmp_path / "two"), "--processes", "3"])
    assert a.returncode == 0 and b.returncode == 0, b.stderr
    assert "Fatal Python error" not in b.stderr and "Traceback" not in b.stderr  # (the workers' stderr is the run's)
    assert _rows_without_wall_clock(tmp_path / "one" / "results.csv") == \
        _rows_without_wall_clock(tmp_path / "two" / "results.csv")
    run_json = json.loads((tmp_path / "two" / "run.json").read_text())
    assert run_json["status"]["status"] == "ok" and run_json["processes"] == 3
    assert sorted(p.name for p in (tmp_path / "two").iterdir()) == ["metrics.json", "results.csv", "run.json"]
    bad = _cli([*common, "--out", str(tmp_path / "bad"), "--processes", "two"])
    assert bad.returncode == 2 and "argument --processes: 'two' is not a whole number" in bad.stderr


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(x) for x in text.split()]


def _wait_for_workers(proc, n, timeout=120):
    """The pids of the split run's n worker processes (python -m orchestration.loop.parallel), once they step."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        workers = [c for c in _children(proc.pid)
                   if b"orchestration.loop.parallel" in Path(f"/proc/{c}/cmdline").read_bytes()]
        if len(workers) == n:
            time.sleep(3.0)  # (extracted, initialised, stepping)
            return workers
        time.sleep(0.1)
    raise AssertionError("the workers did not start")


@pytest.mark.parametrize("how, code", [("group-SIGINT", 130), ("parent-SIGTERM", 143)])
def test_a_signal_to_a_split_run_leaves_a_readable_partial_result(tmp_path, fmu_paths, how, code):
    """Ctrl-C to the process group (every worker sees it) or SIGTERM to the parent alone (it passes it on): exit
    130/143, no traceback, run.json says interrupted, results.csv holds complete rows only, no part files left."""
    fmu_dir = str(next(iter(fmu_paths.values())).parent)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "run", "formation", "--no-figures", "--quiet",
                             "--fmu-dir", fmu_dir, "--out", str(out), "--processes", "2", "--stop-time", "900"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _wait_for_workers(proc, 2)
    if how == "group-SIGINT":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err[-2000:]
    assert "Traceback" not in err and "Fatal Python error" not in err
    status = json.loads((out / "run.json").read_text())["status"]
    assert status["status"] == "interrupted" and 0 < status["steps_done"] < status["steps_planned"]
    rows = _rows_without_wall_clock(out / "results.csv")
    assert len(rows) == status["steps_done"] + 2  # the header, the initial row, one per step done
    assert all(len(r) == len(rows[0]) for r in rows)
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results.csv", "run.json"]


def test_a_worker_that_dies_fails_the_run_and_says_which(tmp_path, fmu_paths):
    fmu_dir = str(next(iter(fmu_paths.values())).parent)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "run", "formation", "--no-figures", "--quiet",
                             "--fmu-dir", fmu_dir, "--out", str(out), "--processes", "2", "--stop-time", "900"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    workers = _wait_for_workers(proc, 2)
    os.kill(workers[1], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err[-2000:]
    assert "Traceback" not in err
    status = json.loads((out / "run.json").read_text())["status"]
    assert status["status"] == "failed" and "worker process 2" in status["message"] and "-9" in status["message"]
    run_json = json.loads((out / "run.json").read_text())
    missing = [n for n in run_json["notes"] if "missing" in n]
    assert len(missing) == 1 and "mpc3" in missing[0] and "worker 2" in missing[0]  # the dead worker's followers,
    assert "leader" not in missing[0]  # and only theirs: the leader's columns come from worker 1
    assert not any(n.startswith("worker 2:") for n in run_json["notes"])  # the survivor is worker 1
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results.csv", "run.json"]  # no part file
    rows = _rows_without_wall_clock(out / "results.csv")  # the others' rows, readable
    assert len(rows) > 2 and "leader.x" in rows[0] and not any(c.startswith("mpc3.") for c in rows[0])


def test_a_script_without_a_main_guard_runs_a_split_formation(tmp_path):
    """The workers are fresh interpreters (python -m orchestration.loop.parallel), not multiprocessing's spawn,
    which would run an unguarded script again in every worker."""
    script = tmp_path / "script.py"
    script.write_text("from orchestration import api as mwmr\n"
                      "print('started')\n"
                      "r = mwmr.run(mwmr.formation(2).with_overrides(stop_time=0.3), engine='direct', progress=False,"
                      " processes=2)\n"
                      "print(r.status.status, len(r.columns))\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[:2] == ["started", "ok 126"], proc.stdout  # (2 x 58 + the leader's 10 columns)


def test_ctrl_c_to_a_script_running_a_split_formation_returns_its_partial_result(tmp_path):
    """Through the API, outside stop_on_signals, as one-process runs do: a Ctrl-C (to the process group) ends the
    split run with status interrupted and its rows, not with a KeyboardInterrupt."""
    script = tmp_path / "script.py"
    script.write_text("from orchestration import api as mwmr\n"
                      "r = mwmr.run(mwmr.formation(2).with_overrides(stop_time=600.0), engine='direct', progress=False,"
                      " processes=2)\n"
                      "print(r.status.status, r.status.signal, r.status.steps_done, len(r.data) - 1, flush=True)\n")
    proc = subprocess.Popen([sys.executable, str(script)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    _wait_for_workers(proc, 2)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    status, name, done, rows = out.split()
    assert (status, name) == ("interrupted", "SIGINT") and 0 < int(done) == int(rows), out


@pytest.mark.parametrize("then", ["nothing", "SIGINT"])
def test_a_stopped_worker_fails_the_split_run_naming_it(tmp_path, then):
    """A worker stopped by SIGSTOP (and not continued) makes no progress: the run does not hang, also through a
    SIGINT to the parent; it fails within seconds naming the worker and why, the others' rows readable."""
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "run", "formation", "--engine", "direct",
                             "--no-figures", "--quiet", "--out", str(out), "--processes", "2", "--stop-time", "900"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    workers = _wait_for_workers(proc, 2)
    end = time.monotonic() + 120
    while len([f for f in out.iterdir() if ".part" in f.name and f.stat().st_size > 4096]) < 2:  # both stepping
        assert time.monotonic() < end and proc.poll() is None, "the workers did not step"
        time.sleep(0.1)
    os.kill(workers[1], signal.SIGSTOP)
    if then == "SIGINT":
        os.kill(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)  # (900 s of simulated time: far longer if it waited for the worker)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(workers[1], signal.SIGKILL)
    # (with the SIGINT: 130, as the command line answers a signal that came while it ended)
    assert proc.returncode == (1 if then == "nothing" else 130) and "Traceback" not in err, err[-2000:]
    status = json.loads((out / "run.json").read_text())["status"]
    assert status["status"] == "failed" and "worker process 2 was stopped" in status["message"], status
    rows = _rows_without_wall_clock(out / "results.csv")
    assert len(rows) > 2 and "leader.x" in rows[0]
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "results.csv", "run.json"]  # no part left
