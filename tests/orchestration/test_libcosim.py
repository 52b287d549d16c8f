"""Interop: the system exported as SSP runs in OSP libcosim with the same results as the FMPy master."""

import zipfile

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.systems.scenarios import paper, resolve
from orchestration.systems.ssp import export_ssp

pytest.importorskip("libcosimpy")

from ..helpers import comparable as _comparable

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_libcosim")


@pytest.fixture(scope="module")
def fmu_dir(fmu_paths):
    return next(iter(fmu_paths.values())).parent


def test_exported_archive_validates_against_the_ssp_schema(tmp_path, fmu_dir):
    from fmpy.ssp.ssd import read_ssd

    path = export_ssp(resolve("formation"), tmp_path / "formation.ssp", fmu_dir)
    ssd = read_ssd(str(path), validate=True)
    names = {c.name for c in ssd.system.elements}
    assert {"leader", "mpc1", "ctrl4", "plant4"} <= names
    assert len(ssd.system.connections) == len(resolve("formation").connections)
    with zipfile.ZipFile(path) as z:
        assert {"resources/MecanumPlant.fmu", "resources/FormationMPC.fmu", "resources/WheelController.fmu",
                "resources/MecanumLeader.fmu"} <= set(z.namelist())
        text = z.read("SystemStructure.ssd").decode()
    assert "osp:FixedStepAlgorithm" in text and "osp:StepSizeHint" in text


def test_libcosim_equals_fmpy_jacobi_on_the_paper_scenario(fmu_dir, archives):
    system = paper().with_overrides(stop_time=10.0, coupling="jacobi")
    ref = run(system, engine="fmpy", archives=archives, progress=False)
    got = run(system, engine="libcosim", fmu_dir=fmu_dir, progress=False)
    assert ref.ok and got.ok, (ref.status, got.status)
    assert got.columns == ref.columns
    assert got.data.shape == ref.data.shape
    diff = np.abs(_comparable(got) - _comparable(ref))
    assert np.max(diff) <= 1e-9, got.columns[int(np.argmax(diff.max(axis=0))) - 1]


def test_libcosim_runs_the_formation_scenario(fmu_dir):
    system = resolve("formation").with_overrides(stop_time=2.0)
    r = run(system, engine="libcosim", fmu_dir=fmu_dir, progress=False)
    assert r.ok, r.status
    assert np.all(np.isfinite(r.data))
    assert len(r.time) == 201


def test_libcosim_parameters_come_from_the_ssd(fmu_dir, archives):
    """The inline parameter bindings reach the FMUs (here: a string, a real and the MPC's offset)."""
    system = paper().with_overrides(stop_time=1.0, coupling="jacobi", parameters_by_fmu={
        "WheelController": {"controller": "smc"}, "MecanumPlant": {"m": 330.0}, "FormationMPC": {"offset_2": 0.3}})
    ref = run(system, engine="fmpy", archives=archives, progress=False)
    got = run(system, engine="libcosim", fmu_dir=fmu_dir, progress=False)
    assert got.ok, got.status
    assert np.max(np.abs(_comparable(got) - _comparable(ref))) <= 1e-9
    assert np.all(got["ctrl1.f_hat1"] == 0.0)  # SMC has no estimate: the string parameter arrived
