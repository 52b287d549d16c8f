"""``mwmr compare``: the three controllers on one scenario, Tables 2-3 beside the paper's, Figs. 3-32."""

from __future__ import annotations

import csv
from pathlib import Path

from .master import prepare_archives, run
from .paper_values import CONTROLLERS, TABLE2, TABLE2_CONTROLLERS, TABLE2_METRICS, TABLE3, TABLE3_METRICS
from .results import write_run
from .scenarios import resolve

HEADER = ("controller", "metric", "wheel1", "wheel2", "wheel3", "wheel4")


def _write_table(path: Path, rows: list[tuple]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(HEADER)
        for controller, metric, values in rows:
            w.writerow([controller, metric, *(repr(float(v)) for v in values)])


def _md_table(title: str, ours: dict, paper: dict, controllers, metric_names) -> list[str]:
    lines = [f"### {title}", "", "| controller | metric | wheel 1 | wheel 2 | wheel 3 | wheel 4 |", "|---|---|---|---|---|---|"]
    for c in controllers:
        if c not in ours:
            continue
        for m in metric_names:
            cells = []
            for w in range(4):
                o, p = ours[c][m][w], paper[c][m][w]
                cells.append(f"{o:.3g} / {p:g}" + (f" ({o / p:.2f}x)" if p else ""))
            lines.append(f"| {c} | {m} | " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def compare(scenario: str, out_dir: Path | str, engine: str = "fmpy", fmu_dir: Path | str = "build/fmus",
            stop_time: float | None = None, qp: str | None = None, coupling: str | None = None,
            figures: bool = True, progress: bool | None = None) -> dict:
    """Run ``scenario`` with each controller, write the tables, the report and the figures."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = resolve(scenario)
    archives = prepare_archives(base, fmu_dir) if engine == "fmpy" else None
    runs, metrics, statuses = {}, {}, {}
    try:
        for c in CONTROLLERS:
            overrides = {"WheelController": {"controller": c}}
            if qp:
                overrides["FormationMPC"] = {"qp": qp}
            system = base.with_overrides(stop_time=stop_time, coupling=coupling, parameters_by_fmu=overrides)
            result = run(system, engine=engine, fmu_dir=fmu_dir, archives=archives, progress=progress)
            followers = write_run(result, out / c)["followers"]  # the metrics it wrote, computed once
            statuses[c] = result.status
            if followers:
                runs[c] = result
                metrics[c] = followers[0]
    finally:
        for a in (archives or {}).values():
            a.cleanup()
    t3 = {c: m["table3"] for c, m in metrics.items()}
    t2 = {c: m["table2"] for c, m in metrics.items() if c in TABLE2_CONTROLLERS}
    _write_table(out / "table3.csv", [(c, k, t3[c][k]) for c in CONTROLLERS if c in t3 for k in TABLE3_METRICS])
    _write_table(out / "table2.csv", [(c, k, t2[c][k]) for c in TABLE2_CONTROLLERS if c in t2 for k in TABLE2_METRICS])
    report = [f"# {base.name}: ESO-ASMC, RATSMC and SMC (engine {engine})", "",
              "Each cell: ours / paper (ratio). Metrics of the first follower; integrals by the left rule over "
              "the samples; convergence time = last time |f - f_hat| exceeds "
              f"{next(iter(metrics.values()))['convergence_threshold'] if metrics else '?'} rad/s^2.", ""]
    report += _md_table("Table 3: velocity and angle errors", t3, TABLE3, CONTROLLERS, TABLE3_METRICS)
    report += _md_table("Table 2: disturbance estimation", t2, TABLE2, TABLE2_CONTROLLERS, TABLE2_METRICS)
    report += ["### Other checks", "", "| controller | formation error after 20 s (max) | max commanded torque | "
               "max applied torque | constraint (3) on w_d | QP failures | run status |", "|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        m = metrics.get(c)
        s = statuses.get(c, {})
        st = "ok" if s.get("ok") else f"FAILED: {s.get('component')} {s.get('call')} t={s.get('time')}: {s.get('message')}"
        if m:
            report.append(f"| {c} | {m['formation_error_max_after_20s_m']:.3g} m | {m['tau_commanded_max_abs']:.3g} N m | "
                          f"{m['tau_applied_max_abs']:.3g} N m | {m['constraint3_desired_max']:.2g} rad/s | "
                          f"{m['qp_failed_samples']} | {st} |")
        else:
            report.append(f"| {c} | - | - | - | - | - | {st} |")
    report.append("")
    if figures and runs:
        from .figures import write_figures
        from .results import followers

        paths = write_figures(runs, followers(next(iter(runs.values())).system)[0], out / "figures")
        report += ["### Figures", ""] + [f"- [{p.stem}](figures/{p.name})" for p in paths] + [""]
    (out / "report.md").write_text("\n".join(report))
    return {"metrics": metrics, "statuses": statuses, "ok": all(s.get("ok") for s in statuses.values())}
