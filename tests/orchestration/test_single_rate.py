"""Hosts that step every FMU at one rate: FormationMPC at h = Ts / 10 samples every Ts and holds in between,
so a single-rate run equals our multi-rate run with the matching coupling, and FMPy's simulate_ssp runs the
exported single-rate archive (before, the MPC refused h = 0.01 s at t = 0) with the results of our single-rate
Jacobi run whose first step sees every input at 0."""

import dataclasses
import re
from types import SimpleNamespace

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.systems.scenarios import paper
from orchestration.systems.ssp import export_ssp

from ..helpers import EXCLUDED, comparable


def _single_rate(system):
    return system.single_rate()


@pytest.mark.parametrize("single, multi", [("gauss-seidel", "gauss-seidel"), ("jacobi", "jacobi-early")])
def test_single_rate_equals_multi_rate(archives, single, multi):
    system = paper().with_overrides(stop_time=5.0)
    one = run(_single_rate(system).with_overrides(coupling=single), engine="fmpy", archives=archives, progress=False)
    two = run(system.with_overrides(coupling=multi), engine="fmpy", archives=archives, progress=False)
    assert one.ok and two.ok
    np.testing.assert_array_equal(comparable(one), comparable(two))


def test_fmpy_simulate_ssp_runs_the_single_rate_archive(tmp_path, fmu_paths):
    from fmpy.ssp.simulation import simulate_ssp

    fmu_dir = next(iter(fmu_paths.values())).parent
    system = paper().with_overrides(stop_time=2.0)
    # simulate_ssp ignores the inline bindings: the archive's components keep their defaults
    defaults = dataclasses.replace(_single_rate(system),
                                   components=[dataclasses.replace(c, step=None, parameters={}) for c in system.components])
    path = export_ssp(defaults, tmp_path / "single.ssp", fmu_dir)
    res = simulate_ssp(str(path), stop_time=2.0, step_size=0.01)
    assert len(res) == 200 and all(np.all(np.isfinite(res[n])) for n in res.dtype.names)
    # simulate_ssp couples Jacobi-style and starts every input at 0 (no initial exchange); its row i holds the
    # values after the step from t_i (ours: row i + 1)
    ours = run(defaults.with_overrides(coupling="jacobi"), engine="fmpy", fmu_dir=fmu_dir, progress=False,
               zero_initial_inputs=True)
    assert ours.ok
    for name in (c for c in ours.columns if not c.endswith(EXCLUDED)):
        np.testing.assert_allclose(res[name], ours[name][1:], rtol=0, atol=1e-9, err_msg=name)
    assert np.all(res["mpc1.w_d1"][:10] == res["mpc1.w_d1"][0])  # held between samples


def test_cli_single_rate_export_runs_in_simulate_ssp(tmp_path, fmu_paths):
    """`mwmr export-ssp --single-rate`: every StepSizeHint is the base step, and simulate_ssp runs it (with the
    bindings passed by hand, since it ignores the SSD's) with our single-rate Jacobi run's numbers to 1e-9."""
    import subprocess
    import sys
    import zipfile

    from fmpy.ssp.simulation import simulate_ssp

    fmu_dir = next(iter(fmu_paths.values())).parent
    out = tmp_path / "paper-single.ssp"
    system = paper().with_overrides(stop_time=2.0, parameters_by_fmu={"MecanumPlant": {"m": 330.0}})
    export_ssp(system.single_rate(), out, fmu_dir)  # what the CLI does with --single-rate (checked below too)
    cli = tmp_path / "cli.ssp"
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "export-ssp", "paper", "--single-rate", "--out",
                           str(cli), "--fmu-dir", str(fmu_dir)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    for path in (cli, out):
        with zipfile.ZipFile(path) as z:
            ssd = z.read("SystemStructure.ssd").decode()
        assert set(re.findall(r'StepSizeHint value="([^"]+)"', ssd)) == {"0.01"}
    # simulate_ssp ignores the SSD's bindings: they are passed as its parameter_set (Real and Integer only)
    bindings = SimpleNamespace(parameters=[SimpleNamespace(name=f"{c.name}.{k}", value=v) for c in system.components
                                           for k, v in c.parameters.items() if not isinstance(v, str)])
    res = simulate_ssp(str(out), stop_time=2.0, step_size=0.01, parameter_set=bindings)
    ours = run(system.single_rate().with_overrides(coupling="jacobi"), engine="fmpy", fmu_dir=fmu_dir,
               progress=False, zero_initial_inputs=True)
    assert ours.ok
    for name in (c for c in ours.columns if not c.endswith(EXCLUDED)):
        np.testing.assert_allclose(res[name], ours[name][1:], rtol=0, atol=1e-9, err_msg=name)


def test_export_ssp_never_leaves_a_truncated_archive(tmp_path, fmu_paths, monkeypatch):
    """A write that fails half-way (a full disk) keeps the archive that was there, whole, and no temporary file."""
    import zipfile

    fmu_dir = next(iter(fmu_paths.values())).parent
    out = tmp_path / "paper.ssp"
    export_ssp(paper(), out, fmu_dir)
    before = out.read_bytes()
    real_writestr = zipfile.ZipFile.writestr

    def full_disk(self, info, data, *args, **kwargs):
        if str(getattr(info, "filename", info)).endswith("WheelController.fmu"):
            raise OSError(28, "No space left on device")
        return real_writestr(self, info, data, *args, **kwargs)

    monkeypatch.setattr(zipfile.ZipFile, "writestr", full_disk)
    with pytest.raises(OSError, match="No space left"):
        export_ssp(paper().with_overrides(stop_time=5.0), out, fmu_dir)
    assert out.read_bytes() == before and zipfile.ZipFile(out).testzip() is None
    assert [p.name for p in tmp_path.iterdir()] == ["paper.ssp"]
