"""``mwmr compare``: the three controllers on one scenario, Tables 2-3 beside the paper's, Figs. 3-32."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from mwmr_blocks.params import CONVERGENCE_THRESHOLD
from orchestration.atomic import atomic_write_text
from orchestration.loop.master import prepare_archives, run
from orchestration.paper.values import (
    CONTROLLERS,
    TABLE2,
    TABLE2_CONTROLLERS,
    TABLE2_METRICS,
    TABLE3,
    TABLE3_METRICS,
)
from orchestration.results.files import write_run
from orchestration.results.summary import SHORT_REASONS
from orchestration.systems.chains import AFTER_SETTLING_KEY
from orchestration.systems.scenarios import PAPER_STOP, resolve

HEADER = ("controller", "metric", "wheel1", "wheel2", "wheel3", "wheel4")


def _write_table(path: Path, rows: list[tuple]) -> None:
    """One row per controller and metric; a value that is not available (NaN) is an empty cell.  Written
    through a temporary name (atomic)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(HEADER)
    for controller, metric, values in rows:
        w.writerow([controller, metric, *(repr(float(v)) if math.isfinite(v) else "" for v in values)])
    atomic_write_text(path, buf.getvalue())


def _value(v: float, reason: str | None = None) -> str:
    if math.isfinite(v):
        return f"{v:.3g}"
    return SHORT_REASONS.get(reason, "n/a")


def _md_table(title: str, ours: dict, paper: dict | None, controllers, metric_names, notes: dict | None = None,
              beside: dict | None = None) -> list[str]:
    """Markdown table: ``ours / paper (ratio)`` per cell, ``ours`` alone without ``paper``, or
    ``ours / beside`` when ``beside`` (a variant) is given."""
    lines = [f"### {title}", "", "| controller | metric | wheel 1 | wheel 2 | wheel 3 | wheel 4 |", "|---|---|---|---|---|---|"]
    for c in controllers:
        if c not in ours:
            continue
        for m in metric_names:
            reasons = (notes or {}).get(c, {}).get(f"table2.{m}") or [None] * 4
            cells = []
            for w in range(4):
                o = ours[c][m][w]
                cell = _value(o, reasons[w])
                if beside is not None:
                    cell += " / " + (_value(beside[c][m][w]) if c in beside else "-")
                elif paper is not None:
                    p = paper[c][m][w]
                    cell += f" / {p:g}" + (f" ({o / p:.2f}x)" if p and math.isfinite(o) else "")
                cells.append(cell)
            lines.append(f"| {c} | {m} | " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def _run_all(system_of, out: Path, engine, fmu_dir, archives, progress, stop_time, coupling, figures: bool):
    """Each controller of :data:`CONTROLLERS` on the system ``system_of(controller)``; returns (results,
    first-follower metrics, statuses)."""
    runs, metrics, statuses = {}, {}, {}
    for c in CONTROLLERS:
        system = system_of(c).with_overrides(stop_time=stop_time, coupling=coupling)
        result = run(system, engine=engine, fmu_dir=fmu_dir, archives=archives, progress=progress)
        followers = write_run(result, out / c, figures=figures)["followers"]  # the metrics it wrote, computed once
        statuses[c] = result.status
        if result.status.status == "interrupted":
            break  # SIGINT/SIGTERM: no further run
        if followers:
            runs[c] = result
            metrics[c] = followers[0]
    return runs, metrics, statuses


#: The variant of the first-sample rule shown beside the adopted one (PAPER.md section 3).
FIRST_SAMPLE_VARIANT = "zero"


#: The manifest of a comparison's folder, and every name a comparison writes there (its run folders included).
COMPARE_MANIFEST = "compare.json"
COMPARE_FILES = ("table3.csv", "table2.csv", "report.md", f"table3_wd_dot_first_{FIRST_SAMPLE_VARIANT}.csv", "figures",
                 *CONTROLLERS, f"wd_dot_first-{FIRST_SAMPLE_VARIANT}")


def compare(scenario: str, out_dir: Path | str, engine: str = "fmpy", fmu_dir: Path | str | None = None,
            stop_time: float | None = None, qp: str | None = None, coupling: str | None = None,
            figures: bool = True, progress: bool | None = None, variant: bool = True) -> dict:
    """Run ``scenario`` with each controller, write the tables, the report and the figures.

    With ``variant`` the three runs are repeated with ``wd_dot_first = "zero"`` (the other reading of the
    first sample's ``w_d_dot``, PAPER.md section 3) and their Table 3 is shown beside the adopted one."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = resolve(scenario)
    t_end = base.stop_time if stop_time is None else stop_time
    comparable = base.start_time == 0.0 and t_end == PAPER_STOP
    archives = prepare_archives(base, fmu_dir) if engine == "fmpy" else None

    def system_of(c: str, **mpc):
        """The base with wheel controller ``c`` (and the MPC parameters ``mpc``, the QP back end ``qp``)."""
        system = base.with_params("WheelController", "controller", controller=c)
        if qp:
            mpc["qp"] = qp
        return system.with_params("FormationMPC", "mpc", **mpc) if mpc else system

    try:
        runs, metrics, statuses = _run_all(system_of, out, engine, fmu_dir, archives, progress, stop_time,
                                           coupling, figures)
        zero_metrics = {}
        if variant and not any(st.status == "interrupted" for st in statuses.values()):
            _, zero_metrics, zero_statuses = _run_all(
                lambda c: system_of(c, wd_dot_first=FIRST_SAMPLE_VARIANT), out / f"wd_dot_first-{FIRST_SAMPLE_VARIANT}",
                engine, fmu_dir, archives, progress, stop_time, coupling, figures=False)
            statuses.update({f"{c} (wd_dot_first = {FIRST_SAMPLE_VARIANT})": s for c, s in zero_statuses.items()})
    finally:
        for a in (archives or {}).values():
            a.cleanup()
    t3 = {c: m["table3"] for c, m in metrics.items()}
    t2 = {c: m["table2"] for c, m in metrics.items() if c in TABLE2_CONTROLLERS}
    notes = {c: m.get("not_available", {}) for c, m in metrics.items()}
    _write_table(out / "table3.csv", [(c, k, t3[c][k]) for c in CONTROLLERS if c in t3 for k in TABLE3_METRICS])
    _write_table(out / "table2.csv", [(c, k, t2[c][k]) for c in TABLE2_CONTROLLERS if c in t2 for k in TABLE2_METRICS])
    z3 = {c: m["table3"] for c, m in zero_metrics.items()}
    if variant:
        _write_table(out / f"table3_wd_dot_first_{FIRST_SAMPLE_VARIANT}.csv",
                     [(c, k, z3[c][k]) for c in CONTROLLERS if c in z3 for k in TABLE3_METRICS])
    threshold = next(iter(metrics.values()))["convergence_threshold"] if metrics else CONVERGENCE_THRESHOLD
    report = [f"# {base.name}: ESO-ASMC, RATSMC and SMC (engine {engine})", ""]
    if comparable:
        report += ["Each cell: ours / paper (ratio)."]
    else:
        report += [f"**Not comparable with the paper's tables**: this run covers {base.start_time:g} to {t_end:g} s, "
                   f"the paper's integrals cover 0 to {PAPER_STOP:g} s. Our values only; no ratio columns."]
    report[-1] += (" Metrics of the first follower; integrals by the left rule over the samples; convergence time = "
                   f"last time |f - f_hat| exceeds {threshold} rad/s^2 ('in band': it never did; 'not conv.': it still "
                   "did at the end).")
    report += ["", "First-sample rule (PAPER.md section 3, adopted): `w_d_dot` is the backward difference "
               "`(w_d(k) - w_d(k-1)) / Ts` from the first sample on, with `w_d(-1) = J+ (v_l(t0) + u(-1))`, "
               "`u(-1) = 0` as the increment model implies (`MPCParams.wd_dot_first = \"backward\"`).", ""]
    paper3, paper2 = (TABLE3, TABLE2) if comparable else (None, None)
    report += _md_table("Table 3: velocity and angle errors", t3, paper3, CONTROLLERS, TABLE3_METRICS)
    report += _md_table("Table 2: disturbance estimation", t2, paper2, TABLE2_CONTROLLERS, TABLE2_METRICS, notes)
    if variant:
        table = _md_table(f"What the first-sample rule decides: Table 3, backward / {FIRST_SAMPLE_VARIANT}", t3,
                          None, CONTROLLERS, TABLE3_METRICS, beside=z3)
        table[2:2] = [f"Each cell: adopted rule (`wd_dot_first = \"backward\"`) / `wd_dot_first = "
                      f"\"{FIRST_SAMPLE_VARIANT}\"` (`w_d_dot = 0` at the first sample; results in "
                      f"`wd_dot_first-{FIRST_SAMPLE_VARIANT}/`).", ""]
        report += table
    report += ["### Other checks", "", "| controller | formation error after 20 s (max) | max commanded torque | "
               "max applied torque | constraint (3) on w_d | QP failures | run status |", "|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        m = metrics.get(c)
        st = str(statuses[c]) if c in statuses else "not run"
        if m:
            after = m[AFTER_SETTLING_KEY]
            after = f"{after:.3g} m" if math.isfinite(after) else "n/a (" + m["not_available"].get(
                AFTER_SETTLING_KEY, "") + ")"
            report.append(f"| {c} | {after} | {m['tau_commanded_max_abs']:.3g} N m | "
                          f"{m['tau_applied_max_abs']:.3g} N m | {m['constraint3_desired_max']:.2g} rad/s | "
                          f"{m['qp_failed_samples']} | {st} |")
        else:
            report.append(f"| {c} | - | - | - | - | - | {st} |")
    report.append("")
    if figures and runs:
        from orchestration.results.figures import (
            all_figures,
            save_figures,
            write_figures,
        )
        from orchestration.systems.chains import followers

        chains = followers(next(iter(runs.values())).system)
        paths = write_figures(runs, chains[0], out / "figures", chains)
        report += ["### Figures", "", f"Figs. 3-4 draw every follower; Figs. 5-32 follower 1 ({chains[0]['mpc']}, "
                   f"{chains[0]['ctrl']}, {chains[0]['plant']})" + (", and `figures/follower<i>/` the others." if
                   len(chains) > 1 else "."), ""]
        report += [f"- [{p.stem}](figures/{p.name})" for p in paths]
        for i, g in enumerate(chains[1:], 2):
            sub = save_figures(all_figures(runs, g)[2:], out / "figures" / f"follower{i}")  # 3-4 drew them all
            report += [f"- follower {i}: {len(sub)} figures in [figures/follower{i}/](figures/follower{i}/)"]
        report += [""]
    atomic_write_text(out / "report.md", "\n".join(report))
    files = ["table3.csv", "table2.csv", "report.md"] + (["figures/"] if figures and runs else [])
    # the comparison's own files, for the next one into the folder (it removes only what is recorded here)
    written = [n for n in COMPARE_FILES if (out / n).exists()]
    atomic_write_text(out / COMPARE_MANIFEST, json.dumps({"files": [n + "/" if (out / n).is_dir() else n
                                                                    for n in written]}, indent=1))
    summary = [report[0], report[2], ""] + _md_table("Table 3", t3, paper3, CONTROLLERS, TABLE3_METRICS)[2:]
    summary += [f"{c}: {s}" for c, s in statuses.items()]
    summary += [f"wrote {out} ({', '.join(files)}; one folder per run)"]
    return {"summary": summary, "metrics": metrics, "metrics_wd_dot_first_zero": zero_metrics, "statuses": statuses,
            "comparable": comparable, "ok": all(s.ok for s in statuses.values())}
