"""End-to-end reproduction targets, with the FMU engine (issue: orchestration)."""

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.paper.compare import compare
from orchestration.paper.values import TABLE2, TABLE3
from orchestration.results.metrics import compute_metrics
from orchestration.systems.scenarios import resolve

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_paper")

WHEELS = range(4)


@pytest.fixture(scope="module")
def paper_runs(fmu_paths, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    fmu_dir = next(iter(fmu_paths.values())).parent
    summary = compare("paper", out, engine="fmpy", fmu_dir=fmu_dir, figures=True, progress=False)
    assert summary["ok"], summary["statuses"]
    assert summary["comparable"]
    assert summary["summary"][-1] == f"wrote {out} (table3.csv, table2.csv, report.md, figures/; one folder per run)"
    assert len(summary["summary"]) < 30  # the short summary, not the whole report
    return {**summary["metrics"], "zero": summary["metrics_wd_dot_first_zero"]}, out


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
        e, r, s = (m[c]["table3"][metric][w] for c in ("eso-asmc", "ratsmc", "smc"))
        assert e < r < s, (metric, w + 1, e, r, s)


@pytest.mark.xfail(strict=True, reason="unmet: ISVE of wheel 2 is 0.360 with ESO-ASMC against 0.295 with RATSMC "
                   "(paper: 1.03 < 1.82); both are the squared start-up transient, which ESO-ASMC's larger initial "
                   "torque demand shapes (wheels 1, 3, 4 keep the ordering)")
def test_ordering_isve_every_wheel(paper_runs):
    m, _ = paper_runs
    for w in WHEELS:
        e, r, s = (m[c]["table3"]["ISVE"][w] for c in ("eso-asmc", "ratsmc", "smc"))
        assert e < r < s, ("ISVE", w + 1, e, r, s)


@pytest.mark.parametrize("metric", ["IAAE", "ISAE"])
def test_smc_within_10_percent_of_the_paper(paper_runs, metric):
    m, _ = paper_runs
    for w in WHEELS:
        ours, theirs = m["smc"]["table3"][metric][w], TABLE3["smc"][metric][w]
        assert abs(ours / theirs - 1) <= 0.10, (metric, w + 1, ours, theirs)


def test_first_sample_rule_decides_wheel3(paper_runs):
    """The zero rule (w_d_dot = 0 at the first sample) is the one that misses the wheel-3 targets."""
    m, out = paper_runs
    z = m["zero"]
    assert z["eso-asmc"]["table3"]["ISAE"][2] > z["ratsmc"]["table3"]["ISAE"][2]
    assert abs(z["smc"]["table3"]["ISAE"][2] / TABLE3["smc"]["ISAE"][2] - 1) > 0.10
    report = (out / "report.md").read_text()
    assert "First-sample rule" in report and "backward / zero" in report
    rows = (out / "table3_wd_dot_first_zero.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 4
    eso_isae = next(r for r in rows if r.startswith("eso-asmc,ISAE,")).split(",")
    assert float(eso_isae[4]) == z["eso-asmc"]["table3"]["ISAE"][2]


def test_eso_asmc_formation_torque_and_constraint(paper_runs):
    m, _ = paper_runs
    e = m["eso-asmc"]
    assert e["formation_error_max_after_20s_m"] < 1e-3
    assert e["qp_failed_samples"] == 0


@pytest.mark.xfail(strict=True, reason="unmet: the commanded (pre-saturation) ESO-ASMC torque peaks at 66.7 N m "
                   "(86.5 with the zero first-sample rule) in the first samples, when the MPC ramps u at its "
                   "du_max bound; the plant applies at most 50 N m")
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


def test_paper_euler_ratsmc_is_bounded(archives):
    """RATSMC at h = 0.1 s forward Euler (it diverged with the zero first-sample rule)."""
    system = resolve("paper-euler").with_overrides(parameters_by_fmu={"WheelController": {"controller": "ratsmc"}})
    r = run(system, engine="fmpy", archives=archives, progress=False)
    assert r.ok, r.status
    f = compute_metrics(r)["followers"][0]
    assert f["formation_error_max_after_20s_m"] < 1e-3
    assert np.all(np.isfinite(f["table2"]["IAE"])) and max(f["table2"]["IAE"]) < 100.0


def test_formation_of_four_followers_converges(archives):
    r = run(resolve("formation"), engine="fmpy", archives=archives, progress=False)
    assert r.ok, r.status
    fs = compute_metrics(r)["followers"]
    assert len(fs) == 4
    for f in fs:
        assert f["formation_error_max_after_20s_m"] < 1e-3
    # distinct offsets: the followers end at distinct places
    ends = {(round(r[f"plant{i}.x"][-1], 2), round(r[f"plant{i}.y"][-1], 2)) for i in range(1, 5)}
    assert len(ends) == 4


def test_a_short_compare_is_declared_not_comparable_and_still_draws(archives, tmp_path, fmu_paths):
    """Stop time 2 s: no ratio columns, the report says why, and the zoom figures (31-41 s) still draw."""
    fmu_dir = next(iter(fmu_paths.values())).parent
    # the direct engine: what is tested is the report and the figures of a short run (the FMUs' numbers are the
    # same to the last bit, test_master.py)
    summary = compare("paper", tmp_path, engine="direct", fmu_dir=fmu_dir, stop_time=2.0, figures=True,
                      progress=False, variant=False)
    assert summary["ok"] and not summary["comparable"]
    report = (tmp_path / "report.md").read_text()
    assert "Not comparable with the paper's tables" in report and "x) |" not in report.split("### Table 2")[0]
    assert len(list((tmp_path / "figures").glob("fig*.png"))) == 30
