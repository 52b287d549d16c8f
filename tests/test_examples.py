"""Every example of examples/ runs and makes what it says (each well under a minute); the notebook is executed
where its runner is installed (nbclient and ipykernel: the test extra has them)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
#: Seconds an example may take (the issue's bound), far above what each needs.
EXAMPLE_TIMEOUT = 60


def _run(script: str, *args: str):
    return subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=EXAMPLE_TIMEOUT)


def _fmu_dir(fmu_paths) -> str:
    return str(next(iter(fmu_paths.values())).parent)


def test_every_script_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == ["heavier_robot.py", "one_fmu_with_fmpy.py",
                                                               "sweep_to_pandas.py"]


def test_the_paper_run_with_a_heavier_robot_plots_both(tmp_path, fmu_paths):
    proc = subprocess.run([sys.executable, str(EXAMPLES / "heavier_robot.py"), "--out", str(tmp_path), "--stop-time",
                           "10"], capture_output=True, text=True, cwd=ROOT, timeout=EXAMPLE_TIMEOUT,
                          env={**os.environ, "MWMR_FMU_DIR": _fmu_dir(fmu_paths)})  # the FMUs the tests built
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("nominal: IAVE per wheel") and lines[1].startswith("1.3 x mass and inertia: IAVE")
    png = tmp_path / "heavier_robot.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_sweep_reads_back_into_pandas(tmp_path):
    proc = _run("sweep_to_pandas.py", "--out", str(tmp_path / "s"), "--samples", "2", "--stop-time", "1", "--workers",
                "1")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "4 cases, 4 run now, 0 failed" in proc.stdout
    assert "eso-asmc" in proc.stdout and "smc" in proc.stdout and (tmp_path / "s" / "summary.csv").is_file()


def test_one_fmu_alone_with_fmpy_meets_the_closed_form(fmu_paths):
    proc = _run("one_fmu_with_fmpy.py", "--fmu-dir", _fmu_dir(fmu_paths))
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert "w1..w4: largest difference from the closed form" in proc.stdout


def test_the_notebook_executes(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(EXAMPLES / "formation.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=EXAMPLE_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    # the notebook's own plot shows inline: importing the API left the kernel's backend alone
    images = [c for c in nb.cells if c.cell_type == "code" and ".plot(" in c.source
              and any("image/png" in o.get("data", {}) for o in c.outputs)]
    assert images, "the pandas plot of the notebook drew no inline image"
    assert (tmp_path / "out" / "example-notebook" / "formation.gif").is_file()
