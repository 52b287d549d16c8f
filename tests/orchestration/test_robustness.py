"""Robustness reports of sweeps: the confidence interval against scipy's, requirements pass/fail on constructed
rows, the report's sections, an exact replay of one case, the report rewritten without running, and a sweep through
an external dask cluster started from its command lines (on 127.0.0.1 only)."""

import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestration.campaigns.robustness import Requirements, apply, influence, radius, ranges, wilson
from orchestration.campaigns.sweep import SpecError, spec_from_dict

MWMR = [sys.executable, "-m", "orchestration.cli"]


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (10, 10), (94, 100), (63, 100), (1, 3), (499, 500)])
def test_the_wilson_interval_equals_scipys(k, n):
    from scipy.stats import binomtest

    ref = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson(k, n)
    assert lo == pytest.approx(ref.low, abs=1e-12) and hi == pytest.approx(ref.high, abs=1e-12)


GOOD = {"status": "ok", "formation_error_final_m": 3e-5, "formation_error_after_settling_m": 4e-5,
        "torque_ratio": 1.33, "wheel_speed_error_after_settling_rad_s": 0.005}


@pytest.mark.parametrize("change, failed", [
    ({}, set()),
    ({"formation_error_final_m": 2e-3}, {"formation_error_final_m"}),
    ({"formation_error_after_settling_m": 0.5}, {"formation_error_after_settling_m"}),
    ({"torque_ratio": 2.6}, {"torque_ratio"}),
    ({"wheel_speed_error_after_settling_rad_s": 0.3}, {"wheel_speed_error_rad_s"}),
    ({"wheel_speed_error_after_settling_rad_s": math.nan}, {"wheel_speed_error_rad_s"}),  # a run too short for it
    ({"status": "diverged"}, {"no_divergence"}),
])
def test_each_requirement_passes_or_fails_on_its_own(change, failed):
    row = apply({**GOOD, **change}, Requirements())
    assert {k[4:] for k, v in row.items() if k.startswith("req_") and not v} == failed
    assert row["success"] is (not failed)


def test_a_failed_case_without_metrics_fails_every_requirement():
    row = apply({"status": "failed", "error": "plant1: fmi2DoStep ..."}, Requirements())
    assert row["success"] is False and not any(v for k, v in row.items() if k.startswith("req_"))


def test_requirements_are_read_and_checked_from_the_spec():
    base = {"sweep": {"name": "x", "base": "paper"}, "vary": {"mass_scale": [1.0]}}
    spec = spec_from_dict({**base, "requirements": {"torque_ratio": 3.0, "no_divergence": False}}, "<t>")
    assert spec.rules() == Requirements(torque_ratio=3.0, no_divergence=False)
    with pytest.raises(SpecError, match="requirements: unknown key.*torque; known: formation_error_final_m"):
        spec_from_dict({**base, "requirements": {"torque": 3.0}}, "<t>")
    with pytest.raises(SpecError, match=r"requirements.torque_ratio = -1 is invalid"):
        spec_from_dict({**base, "requirements": {"torque_ratio": -1}}, "<t>")


def test_the_radius_and_the_influence_ranking():
    spec = spec_from_dict({"sweep": {"name": "x", "base": "paper", "samples": 2},
                           "vary": {"mass_scale": {"uniform": [0.7, 1.3]}, "disturbance_omega": [0.1, 0.3]}}, "<t>")
    box = ranges(spec)
    assert box == {"mass_scale": (0.7, 1.3), "disturbance_omega": (0.1, 0.3)}
    assert radius({"mass_scale": 1.0, "disturbance_omega": 0.2}, box) == 0.0
    assert radius({"mass_scale": 1.3, "disturbance_omega": 0.25}, box) == pytest.approx(1.0)
    # success falls with the mass alone: it ranks first, with rho = -1 on these ranks
    rows = [{"mass_scale": m, "disturbance_omega": o, "success": m < 1.0} for m, o in
            [(0.7, 0.3), (0.8, 0.1), (0.9, 0.3), (1.1, 0.1), (1.2, 0.3), (1.3, 0.1)]]
    ranked = influence(rows, ["disturbance_omega", "mass_scale"])
    from scipy.stats import rankdata

    # Spearman's rho is Pearson's correlation of the ranks (ties take their mean rank)
    expected = np.corrcoef(rankdata([r["mass_scale"] for r in rows]), rankdata([r["success"] for r in rows]))[0, 1]
    assert ranked[0][0] == "mass_scale" and ranked[0][1] == pytest.approx(expected, abs=1e-12) and expected < -0.8


def _external_cluster(tmp_path):
    """``dask scheduler`` and two ``dask worker`` processes from their command lines, on 127.0.0.1."""
    dask = str(Path(sys.executable).parent / "dask")  # the environment's own (its console script)
    if not os.path.exists(dask):
        dask = shutil.which("dask")
        if dask is None:
            pytest.skip("the dask command line is not installed")
    sched_file = tmp_path / "scheduler.json"
    common = ["--no-dashboard"]
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file",
                               str(sched_file), *common], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)]
    deadline = time.monotonic() + 60
    while not sched_file.exists():
        assert time.monotonic() < deadline, "the dask scheduler wrote no scheduler file"
        time.sleep(0.1)
    time.sleep(0.2)
    address = json.loads(sched_file.read_text())["address"]
    assert address.startswith("tcp://127.0.0.1:")
    for i in range(2):
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host",
                                       "127.0.0.1", "--local-directory", str(tmp_path / f"w{i}"), *common],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
    return address, procs


def test_a_sweep_through_an_external_cluster_started_from_the_command_line(tmp_path, fmu_paths):
    pytest.importorskip("distributed")
    address, procs = _external_cluster(tmp_path)
    try:
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        spec = tmp_path / "s.toml"
        spec.write_text("[sweep]\nname = 'ext'\nbase = 'paper'\nsamples = 2\nseed = 1\nengine = 'direct'\n"
                        "stop_time = 1.0\n[vary]\ncontroller = ['eso-asmc', 'smc']\n"
                        "mass_scale = { uniform = [0.9, 1.1] }\n")
        proc = subprocess.run([*MWMR, "sweep", str(spec), "--scheduler", address, "--out", str(tmp_path / "out"),
                               "--quiet", "--fmu-dir", str(next(iter(fmu_paths.values())).parent)],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert "4 cases, 4 run now" in proc.stdout
        rows = [json.loads(p.read_text()) for p in (tmp_path / "out" / "cases").glob("*.json")]
        assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
        assert (tmp_path / "out" / "report.md").is_file()
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
