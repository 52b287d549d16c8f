"""Hosts that step every FMU at one rate: FormationMPC at h = Ts / 10 samples every Ts and holds in between,
so a single-rate run equals our multi-rate run with the matching coupling, and FMPy's simulate_ssp runs the
exported single-rate archive (before, the MPC refused h = 0.01 s at t = 0) with the results of our single-rate
Jacobi run whose first step sees every input at 0."""

import dataclasses

import numpy as np
import pytest

from orchestration.master import run
from orchestration.scenarios import paper
from orchestration.ssp import export_ssp

from ..helpers import EXCLUDED, comparable


def _single_rate(system):
    return dataclasses.replace(system, components=[dataclasses.replace(c, step=None) for c in system.components])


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
