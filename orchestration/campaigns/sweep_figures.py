"""Figures of a sweep: metric distributions per controller, success rate against each varied quantity."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from orchestration.results.figures import save_png

#: Metrics shown as distributions (summed over the four wheels where per wheel).
METRICS = (("IAVE", "sum of IAVE over wheels"), ("ISAE", "sum of ISAE over wheels"),
           ("formation_error_final_m", "final formation error [m]"), ("tau_max_abs", "max commanded |tau| [N m]"))
#: Bins of the success-rate plots of real quantities.
BINS = 8


def _value(row: dict, metric: str) -> float:
    if metric in ("IAVE", "ISAE"):
        vals = [row.get(f"{metric}_w{w}") for w in (1, 2, 3, 4)]
        return float(sum(vals)) if all(isinstance(v, (int, float)) for v in vals) else math.nan
    v = row.get(metric)
    return float(v) if isinstance(v, (int, float)) else math.nan


def write_sweep_figures(spec, rows: list[dict], out: Path | str) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(str(r.get("controller", "eso-asmc")), []).append(r)
    fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 4), layout="tight")
    for ax, (metric, label) in zip(axes, METRICS):
        data, names = [], []
        for name, rs in groups.items():
            vals = [_value(r, metric) for r in rs if r.get("status") == "ok"]
            vals = [v for v in vals if math.isfinite(v)]
            if vals:
                data.append(vals)
                names.append(name)
        if data:
            ax.boxplot(data, tick_labels=names)
            if metric != "formation_error_final_m" and min(min(d) for d in data) > 0:
                ax.set_yscale("log")
        ax.set_title(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{spec.name}: metric distributions per controller ({len(rows)} cases)")
    paths.append(save_png(fig, out / "metric_distributions.png"))
    varied = [q for q in (*spec.grid, *spec.random) if q != "controller"]
    for q in varied:
        fig, ax = plt.subplots(figsize=(6, 4), layout="tight")
        for name, rs in groups.items():
            xs = [r.get(q) for r in rs]
            ok = np.array([r.get("success") in (True, "True") for r in rs], dtype=float)
            if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs) and len(set(xs)) > BINS:
                x = np.array(xs, dtype=float)
                edges = np.linspace(x.min(), x.max(), BINS + 1)
                idx = np.clip(np.digitize(x, edges) - 1, 0, BINS - 1)
                centers = 0.5 * (edges[:-1] + edges[1:])
                rate = [ok[idx == b].mean() if np.any(idx == b) else np.nan for b in range(BINS)]
                ax.plot(centers, rate, "o-", label=name)
            else:
                levels = sorted(set(map(str, xs)))
                rate = [ok[[str(x) == lv for x in xs]].mean() for lv in levels]
                ax.plot(levels, rate, "o-", label=name)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(q)
        ax.set_ylabel("success rate (ran to the end, final formation error < 1 mm)")
        ax.set_title(f"success rate against {q}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        paths.append(save_png(fig, out / f"success_rate_{q}.png"))
    return paths
