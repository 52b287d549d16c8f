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
