"""A Ctrl-C that arrives while third-party code runs is honoured: inside an OSQP solve (whose own SIGINT listener
takes the signal and returns "interrupted") the run still ends interrupted, with every recorded row as an
uninterrupted run has it, never a failed-QP sample and exit 0.  The signal is placed inside a solve
deterministically: for OSQP by an LD_PRELOAD shim that raises SIGINT when OSQP installs its listener for the k-th
time (tests/blocks/csrc/sigint_in_solve.c); for every back end by a stand-in that raises it inside the solve."""

from __future__ import annotations

import csv
import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mwmr_blocks import qp as qp_module
from orchestration import api as mwmr
from orchestration import interrupt

from ..helpers import EXCLUDED

ROOT = Path(__file__).resolve().parents[2]
SHIM = ROOT / "tests" / "blocks" / "csrc" / "sigint_in_solve.c"
#: The solve (counted over the run's MPCs) inside which the signal arrives, and the run's length (the paper's one MPC
#: solves every 0.1 s); the same for the stand-in.
AT_SOLVE, STOP_TIME = 25, 4.0
STAND_IN_AT_SOLVE, STAND_IN_STOP_TIME = 5, 1.0


@pytest.fixture(scope="module")
def shim(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("gcc is not installed: the shim cannot be compiled")
    out = tmp_path_factory.mktemp("shim") / "libsigint_in_solve.so"
    subprocess.run([gcc, "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-o", str(out), str(SHIM), "-ldl"],
                   check=True, capture_output=True, text=True)
    return out


def _rows(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    keep = [i for i, c in enumerate(rows[0]) if not c.endswith(EXCLUDED)]
    return [rows[0][i] for i in keep], np.array([[float(r[i]) for i in keep] for r in rows[1:]])


def _cli(engine, out, fmu_dir, env=None):
    cmd = [sys.executable, "-m", "orchestration.cli", "run", "paper", "--engine", engine, "--stop-time",
           str(STOP_TIME), "--no-figures", "--quiet", "--out", str(out), "--fmu-dir", str(fmu_dir)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600, env=env)


@pytest.mark.parametrize("engine", ["direct", "fmpy"])
def test_a_sigint_inside_an_osqp_solve_interrupts_the_run(shim, engine, fmu_paths, tmp_path):
    import os

    fmu_dir = next(iter(fmu_paths.values())).parent
    reference = _cli(engine, tmp_path / "reference", fmu_dir)
    assert reference.returncode == 0, reference.stderr[-2000:]
    env = {**os.environ, "LD_PRELOAD": str(shim), "MWMR_SIGINT_AT_SOLVE": str(AT_SOLVE)}
    proc = _cli(engine, tmp_path / "interrupted", fmu_dir, env)
    assert proc.returncode == 130, (proc.returncode, proc.stdout[-1000:], proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and "Solver interrupted" not in proc.stdout
    status = json.loads((tmp_path / "interrupted" / "run.json").read_text())["status"]
    assert status["status"] == "interrupted" and status["signal"] == "SIGINT", status
    names, got = _rows(tmp_path / "interrupted" / "results.csv")
    ref_names, ref = _rows(tmp_path / "reference" / "results.csv")
    assert names == ref_names and 1 < len(got) < len(ref)
    assert np.array_equal(got, ref[:len(got)])  # every recorded row as the uninterrupted run has it
    if "qp_status" in " ".join(names):  # and no sample fell back to a failed QP's du = 0
        cols = [i for i, n in enumerate(names) if n.endswith("qp_status")]
        assert (got[:, cols] != qp_module.STATUS_FAILED).all()


@pytest.mark.parametrize("backend", list(qp_module.BACKENDS))
def test_a_sigint_inside_any_back_ends_solve_interrupts_the_run(backend, monkeypatch):
    """The stand-in: the back end's solve raises SIGINT inside itself at its STAND_IN_AT_SOLVE-th call, within the run's
    stop request (as the command line runs); the run ends interrupted with the rows of an uninterrupted run."""
    pytest.importorskip({"cvxpy": "cvxpy", "daqp": "daqp"}.get(backend, "numpy"))
    system = mwmr.scenario("paper").with_qp(backend).with_overrides(stop_time=STAND_IN_STOP_TIME)
    reference = mwmr.run(system, engine="direct", progress=False)
    assert reference.status.ok, reference.status.message
    cls = qp_module.BACKENDS[backend]
    original, calls = cls.solve, [0]

    def solve(self, *args, **kwargs):
        calls[0] += 1
        if calls[0] == STAND_IN_AT_SOLVE:
            signal.raise_signal(signal.SIGINT)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cls, "solve", solve)
    with interrupt.stop_on_signals():
        result = mwmr.run(system, engine="direct", progress=False)
    assert result.status.status == "interrupted", result.status.message
    got, ref = result.to_numpy(), reference.to_numpy()
    keep = [0] + [1 + i for i, c in enumerate(result.columns) if not c.endswith(EXCLUDED)]
    assert 1 < len(got) < len(ref) and np.array_equal(got[:, keep], ref[:len(got)][:, keep])


STARTUP_HOOK = """
import os, signal, sys

class _SignalAtImport:  # raises the signal when the command line first imports {module} (its start-up)
    done = False
    def find_spec(self, name, path=None, target=None):
        if name == "{module}" and not self.done:
            self.done = True
            os.kill(os.getpid(), signal.{name})
        return None

sys.meta_path.insert(0, _SignalAtImport())
"""


@pytest.mark.parametrize("name, code", [("SIGINT", 130), ("SIGTERM", 143)])
@pytest.mark.parametrize("module, figures", [("numpy", ["--no-figures"]), ("matplotlib", [])],
                         ids=["first-numpy-import", "matplotlib-for-figures"])
def test_a_signal_during_the_start_up_imports_ends_the_command_cleanly(name, code, module, figures, tmp_path):
    """Numpy's first import comes with the parser (the QP back ends' names); matplotlib's only for a command that
    draws (--no-figures imports none of it): a signal during either is honoured, nothing run."""
    import os

    (tmp_path / "sitecustomize.py").write_text(STARTUP_HOOK.replace("{name}", name).replace("{module}", module))
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), str(ROOT), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", "paper", "--stop-time", "0.1",
                           *figures, "--quiet", "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=300)
    assert proc.returncode == code, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and f"interrupted by {name} while starting" in proc.stderr
    assert not (tmp_path / "out" / "run.json").exists()


def test_a_ctrl_c_while_the_fmus_are_built_stops_the_build(tmp_path):
    """`mwmr run` into an empty FMU folder builds the four FMUs first; a SIGINT once the first is there stops the
    build between its stages (the run's handler only records the signal): not all four are built, the run is
    interrupted (exit 130, run.json says so), and every FMU that is there is whole."""
    import os
    import time
    import zipfile

    fmu_dir, out = tmp_path / "fmus", tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "run", "paper", "--stop-time", "1",
                             "--no-figures", "--quiet", "--out", str(out), "--fmu-dir", str(fmu_dir)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not list(fmu_dir.glob("*.fmu")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err[-2000:]
    built = sorted(fmu_dir.glob("*.fmu"))
    assert 1 <= len(built) < 4, built
    for path in built:
        assert zipfile.ZipFile(path).testzip() is None
    status = json.loads((out / "run.json").read_text())["status"]
    assert status["status"] == "interrupted" and status["steps_done"] == 0, status
    assert not list(fmu_dir.glob(".*.tmp")) and "Traceback" not in err
