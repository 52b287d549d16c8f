"""The metrics of a run as the lines the command line prints (``mwmr run``, ``mwmr plot``)."""

from __future__ import annotations

import math

from mwmr_blocks import metrics as M
from orchestration.systems.chains import AFTER_SETTLING_KEY, SETTLING_TIME, WHEELS

#: How a table cell names a convergence time that is not defined (the reason goes beside the table).
SHORT_REASONS = {M.IN_BAND_FROM_START: "in band", M.NOT_CONVERGED: "not conv."}


#: Units of the per-wheel metrics (e1 in rad/s, e2 in rad, f in rad/s^2, integrated over s).
METRIC_UNITS = {"IAVE": "rad", "ISVE": "rad^2/s", "IAAE": "rad s", "ISAE": "rad^2 s",
                "convergence_time": "s", "IAE": "rad/s", "ISE": "rad^2/s^3"}


def _cell(value, reason=None, unit="") -> str:
    if value is None or not math.isfinite(value):
        return "n/a" + (f" ({reason})" if reason else "")
    return f"{value:.3g}" + (f" {unit}" if unit else "")


def summary_lines(metrics: dict) -> list[str]:
    """A short, labelled table per follower (Table 3 and Table 2 per wheel, formation error, torque)."""
    lines = []
    for i, f in enumerate(metrics.get("followers", []), 1):
        na = f.get("not_available", {})
        comps = f["components"]
        parts = ", ".join(comps[k] or f"no {k.upper() if k == 'mpc' else k}" for k in ("mpc", "ctrl", "plant"))
        lines.append(f"follower {i} ({parts}; {f['controller']})")
        lines.append(f"  {'metric':<17}{'unit':<11}" + "".join(f"{'wheel ' + str(w):>11}" for w in WHEELS))
        rows = [(k, f["table3"][k], None) for k in f["table3"]]
        rows += [(k, f["table2"][k], na.get(f"table2.{k}")) for k in f["table2"]]
        short = SHORT_REASONS
        for key, values, reasons in rows:
            cells = []
            for w, v in enumerate(values):
                r = reasons[w] if reasons else None
                cells.append(f"{short.get(r, 'n/a') if r else _cell(v):>11}")
            lines.append(f"  {key:<17}{METRIC_UNITS[key]:<11}" + "".join(cells))
        for r in sorted({r for r in na.get("table2.convergence_time", []) if r}):
            lines.append(f"  ({short[r]}: {r})")
        if "formation_error_final_m" in f:
            lines.append(f"  formation error: final {_cell(f['formation_error_final_m'], unit='m')}, max "
                         f"{_cell(f['formation_error_max_m'], unit='m')}, max after {SETTLING_TIME:g} s "
                         f"{_cell(f[AFTER_SETTLING_KEY], na.get(AFTER_SETTLING_KEY), 'm')}")
        lines.append(f"  max applied torque {_cell(f['tau_applied_max_abs'], unit='N m')} "
                     f"(commanded {_cell(f['tau_commanded_max_abs'], unit='N m')})")
        if f.get("qp_failed_samples"):
            lines.append(f"  failed QP samples: {f['qp_failed_samples']} (the MPC held u(k-1) at each)")
    w = metrics.get("warnings") or {}
    if w.get("count"):
        first = w["first"][0]
        lines.append(f"warnings: {w['count']} (the first at t = {first['time']:.6g} s, {first['component']}: "
                     f"{first['message']}; the first {len(w['first'])} in run.json)")
    return lines
