"""End-to-end reproduction targets, with the FMU engine (issue: orchestration)."""

import numpy as np
import pytest

from orchestration.compare import compare
from orchestration.master import run
from orchestration.paper_values import TABLE2, TABLE3
from orchestration.results import compute_metrics
from orchestration.scenarios import resolve

WHEELS = range(4)


@pytest.fixture(scope="module")
def paper_runs(fmu_paths, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    fmu_dir = next(iter(fmu_paths.values())).parent
    summary = compare("paper", out, engine="fmpy", fmu_dir=fmu_dir, figures=True, progress=False)
    assert summary["ok"], summary["statuses"]
    return summary["metrics"], out


def test_compare_writes_tables_report_and_figures(paper_runs):
    _, out = paper_runs
    t3 = (out / "table3.csv").read_text().splitlines()
    t2 = (out / "table2.csv").read_text().splitlines()
    assert t3[0] == t2[0] == "controller,metric,wheel1,wheel2,wheel3,wheel4"
    assert len(t3) == 1 + 3 * 4 and len(t2) == 1 + 2 * 3
    assert {r.split(",")[0] for r in t3[1:]} == {"eso-asmc", "ratsmc", "smc"}
    assert {r.split(",")[1] for r in t2[1:]} == {"convergence_time", "IAE", "ISE"}
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert [f[:5] for f in figs] == [f"fig{n:02d}" for n in range(3, 33)]
    assert "ours / paper" in (out / "report.md").read_text()


@pytest.mark.parametrize("metric", ["IAVE", "IAAE", "ISAE"])
def test_ordering_eso_asmc_ratsmc_smc(paper_runs, metric):
    m, _ = paper_runs
    for w in WHEELS:
        if metric == "ISAE" and w == 2:
            continue  # see test_ordering_isae_wheel3_known_gap
        e, r, s = (m[c]["table3"][metric][w] for c in ("eso-asmc", "ratsmc", "smc"))
        assert e < r < s, (metric, w + 1, e, r, s)


@pytest.mark.xfail(strict=True, reason="known gap: with the adopted u_max = 0.16, du_max = 0.02 and tau_max = 50 "
                   "the saturated start-up transient of wheel 3 gives ESO-ASMC ISAE 0.76 against RATSMC 0.58 "
                   "(paper: 0.28 < 0.38); du_max = 0.015 restores the ordering (see the issue note)")
def test_ordering_isae_wheel3_known_gap(paper_runs):
    m, _ = paper_runs
    assert m["eso-asmc"]["table3"]["ISAE"][2] < m["ratsmc"]["table3"]["ISAE"][2]


@pytest.mark.parametrize("metric", ["IAAE", "ISAE"])
def test_smc_within_10_percent_of_the_paper(paper_runs, metric):
    m, _ = paper_runs
    for w in WHEELS:
        if metric == "ISAE" and w == 2:
            continue  # see test_smc_isae_wheel3_known_gap
        ours, theirs = m["smc"]["table3"][metric][w], TABLE3["smc"][metric][w]
        assert abs(ours / theirs - 1) <= 0.10, (metric, w + 1, ours, theirs)


@pytest.mark.xfail(strict=True, reason="known gap: SMC ISAE of wheel 3 is 8.69 against 7.78 (+11.7%), the same "
                   "saturated start-up transient; u_max = 0.12 brings it within 3%")
def test_smc_isae_wheel3_known_gap(paper_runs):
    m, _ = paper_runs
    assert abs(m["smc"]["table3"]["ISAE"][2] / TABLE3["smc"]["ISAE"][2] - 1) <= 0.10


def test_eso_asmc_formation_torque_and_constraint(paper_runs):
    m, _ = paper_runs
    e = m["eso-asmc"]
    assert e["formation_error_max_after_20s_m"] < 1e-3
    assert e["tau_applied_max_abs"] <= 50.0 + 1e-12
    assert e["constraint3_desired_max"] <= 1e-9
    assert e["qp_failed_samples"] == 0


@pytest.mark.xfail(strict=True, reason="known gap: the commanded (pre-saturation) ESO-ASMC torque peaks at 86.5 N m "
                   "during the start-up ramp (the plant applies at most 50 N m)")
def test_eso_asmc_commanded_torque_within_50(paper_runs):
    m, _ = paper_runs
    assert m["eso-asmc"]["tau_commanded_max_abs"] <= 50.0


def test_paper_euler_reproduces_table2(archives):
    r = run(resolve("paper-euler"), engine="fmpy", archives=archives, progress=False)
    assert r.ok, r.status
    t2 = compute_metrics(r)["followers"][0]["table2"]
    for metric in ("IAE", "ISE"):
        for w in WHEELS:
            ours, theirs = t2[metric][w], TABLE2["eso-asmc"][metric][w]
            assert abs(ours / theirs - 1) <= 0.05, (metric, w + 1, ours, theirs)


def test_formation_of_four_followers_converges(archives):
    r = run(resolve("formation"), engine="fmpy", archives=archives, progress=False)
    assert r.ok, r.status
    fs = compute_metrics(r)["followers"]
    assert len(fs) == 4
    for f in fs:
        assert f["formation_error_max_after_20s_m"] < 1e-3
        assert f["tau_applied_max_abs"] <= 50.0 + 1e-12
        assert f["constraint3_desired_max"] <= 1e-9
    # distinct offsets: the followers end at distinct places
    ends = {(round(r[f"plant{i}.x"][-1], 2), round(r[f"plant{i}.y"][-1], 2)) for i in range(1, 5)}
    assert len(ends) == 4
