"""The fmi-cross-check tree of `mwmr build-fmus --cross-check`: valid by fmpy.cross_check's own rules, and each FMU
replayed on its _in.csv by a plain FMPy FMU2Slave loop (not the project's master) matches its _ref.csv to 1e-9:
the unit test per FMU that any tool can repeat."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from fmus import FMU_NAMES


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    """``mwmr build-fmus --out DIR --validate --cross-check TREE``, once for this module: the command line's build
    (into its own folder: not into the FMUs other tests are reading), FMPy's validation and the tree."""
    out = tmp_path_factory.mktemp("xc")
    fmu_dir = tmp_path_factory.mktemp("xc_fmus")
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "build-fmus", "--out", str(fmu_dir),
                           "--validate", "--cross-check", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc, fmu_dir, out


@pytest.fixture(scope="module")
def tree(build):
    proc, _, out = build
    assert "fmpy.cross_check validation: no problems found" in proc.stdout
    return out


def test_cli_build_fmus_validate(build):
    proc, fmu_dir, _ = build
    assert proc.stdout.count("fmpy validation: no problems found") == 4
    assert sorted(p.name for p in fmu_dir.glob("*.fmu")) == sorted(f"{n}.fmu" for n in FMU_NAMES)


def test_the_tree_validates(tree):
    from fmpy.cross_check.validate_vendor_repo import validate_repo

    fmus, _, problems = validate_repo(str(tree))
    assert fmus == len(FMU_NAMES) and problems == []


def _read(path):
    table = np.genfromtxt(path, delimiter=",", names=True, deletechars="")
    return list(table.dtype.names), np.array(table.tolist(), dtype=float).reshape(len(table), -1)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_each_fmu_replays_its_reference(tree, name, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    folder = next(tree.glob(f"fmus/2.0/cs/linux64/mwmr-fmi/*/{name}"))
    fmu = folder / f"{name}.fmu"
    opt = dict(line.split(",") for line in (folder / f"{name}_ref.opt").read_text().split())
    h, t0 = float(opt["StepSize"]), float(opt["StartTime"])
    ref_names, ref = _read(folder / f"{name}_ref.csv")
    in_path = folder / f"{name}_in.csv"
    in_names, inputs = _read(in_path) if in_path.exists() else (["time"], np.arange(ref.shape[0] - 1)[:, None] * h + t0)
    md = read_model_description(str(fmu))
    var = {v.name: v for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / "u")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="xc")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=t0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

        def read(t):
            row = [t]
            for n in ref_names[1:]:
                v = var[n]
                row.append(slave.getReal([v.valueReference])[0] if v.type == "Real"
                           else slave.getInteger([v.valueReference])[0])
            return row

        got = [read(t0)]
        in_vrs = [var[n].valueReference for n in in_names[1:]]
        for row in inputs:
            if in_vrs:
                slave.setReal(in_vrs, list(row[1:]))
            slave.doStep(currentCommunicationPoint=row[0], communicationStepSize=h)
            got.append(read(row[0] + h))
        slave.terminate()
    finally:
        slave.freeInstance()
    got = np.array(got)
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)


#: Where the FMU Compliance Checker is found: $MWMR_FMUCHECK, else fmuCheck.linux64 on PATH (built by hand from
#: modelica-tools/FMUComplianceChecker, see the README's "Use the FMUs in another tool"; it cannot be fetched in CI).
FMUCHECK_ENV = "MWMR_FMUCHECK"
#: Largest difference of the checker's outputs from _ref.csv, relative to max(1, |value|): it reads the inputs from
#: _in.csv and prints 17 digits; what it computes is the FMU's own arithmetic, so only the printing differs.
CHECKER_TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def fmucheck():
    import os
    import shutil

    exe = os.environ.get(FMUCHECK_ENV) or shutil.which("fmuCheck.linux64")
    if not exe:
        pytest.skip(f"the FMU Compliance Checker is not installed (set {FMUCHECK_ENV} or put fmuCheck.linux64 on "
                    f"PATH; the README's 'Use the FMUs in another tool' says how to build it): not run")
    return exe


@pytest.mark.parametrize("name", FMU_NAMES)
def test_the_compliance_checker_with_the_inputs_csv_runs_each_fmu_to_its_reference(fmucheck, tree, name, tmp_path):
    """The FMU Compliance Checker as the fmi-cross-check rules run it, ``-i <Model>_in.csv`` for an FMU with inputs
    (it sets them in the instantiated state: "Failed to initialize" before the layer took them there), in an empty
    environment: exit 0, no error, and its outputs equal _ref.csv at every common time."""
    folder = next(tree.glob(f"fmus/2.0/cs/linux64/mwmr-fmi/*/{name}"))
    opt = dict(line.split(",") for line in (folder / f"{name}_ref.opt").read_text().split())
    inputs = folder / f"{name}_in.csv"
    scratch = tmp_path / "unzip"
    scratch.mkdir()
    out = tmp_path / "out.csv"
    proc = subprocess.run([fmucheck, "-h", opt["StepSize"], "-s", opt["StopTime"],
                           *(["-i", str(inputs)] if inputs.exists() else []), "-o", str(out), "-l", "3", "-f",
                           "-t", str(scratch), str(folder / f"{name}.fmu")],
                          capture_output=True, text=True, timeout=600, env={"PATH": "/usr/bin:/bin"})
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "\t0 Error(s)" in log, log[-3000:]
    ref_names, ref = _read(folder / f"{name}_ref.csv")
    got_names, got = _read(out)
    got_t = got[:, got_names.index("time")]
    rows = [(i, int(np.argmin(np.abs(got_t - t)))) for i, t in enumerate(ref[:, 0])]
    rows = [(i, j) for i, j in rows if abs(got_t[j] - ref[i, 0]) < 1e-9]
    assert len(rows) >= len(got_t) - 1  # (every output point of the checker is a reference time)
    cols = [got_names.index(n) for n in ref_names]
    a, b = ref[[i for i, _ in rows]], got[[j for _, j in rows]][:, cols]
    assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))) <= CHECKER_TOLERANCE
