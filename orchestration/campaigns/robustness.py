"""What a sweep says about robustness: requirements checked per case, success probabilities with confidence
intervals, degradation curves, 2-D success maps, the quantities' influence and the worst cases, as
``DIR/report.md`` and a self-contained ``DIR/report.html``.

- Requirements (a spec's ``[requirements]`` table, :class:`Requirements`): each case passes or fails each one from
  its row; ``success`` = every one passes.  A failed or diverged run fails ``no_divergence`` and every metric
  requirement it has no value for.
- Success probability: ``k`` successes of ``n`` cases with the **Wilson score interval** at 95 %
  (:func:`wilson`; Wilson, J. Am. Stat. Assoc. 22 (1927) 209), which keeps its coverage near 95 % for small ``n`` and
  for ``k`` near 0 or ``n``, where the normal (Wald) interval does not.
- Influence of a quantity on success: **Spearman's rank correlation** rho between the quantity's values and the
  cases' success (0/1) per controller (:func:`influence`, scipy.stats.spearmanr), with its p-value; the ranking
  is by |rho|.
- Uncertainty radius of a case: the largest normalised deviation of its varied quantities from the centre of
  their sampled ranges, ``max_i |q_i - c_i| / h_i`` (0 at the centre, 1 on the edge of the sampled box).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import math
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.atomic import atomic_file, atomic_write_text

#: Confidence level of every interval of a report.
CONFIDENCE = 0.95
#: Bins of a degradation curve (success against one quantity or the radius) and of a 2-D map's axes.
CURVE_BINS, MAP_BINS = 8, 6
#: Worst cases listed per controller (failed ones first, then the largest final formation errors).
WORST_CASES = 5


@dataclasses.dataclass(frozen=True)
class Requirements:
    """What a case must meet, every field in SI units; the defaults are the project's (adopted; the paper states
    none), set against the nominal runs of the paper's scenario (ESO-ASMC, SMC, RATSMC): final formation errors
    3.1e-5, 1.8e-4, 2.7e-5 m; after 20 s at most 3.3e-5, 7.9e-4, 9.0e-5 m; |e1| after 20 s at most 0.0049, 0.099,
    0.0105 rad/s; commanded torque peaks 1.33, 1.28, 2.03 x tau_max."""

    #: m: the final formation error (Eq. (14) against the offset) is at most this (the earlier sweeps' success rule)
    formation_error_final_m: float = 1e-3
    #: m: the largest formation error after the settling time (20 s) is at most this
    formation_error_after_settling_m: float = 1e-3
    #: the largest commanded torque, relative to the plant's tau_max (30), is at most this
    torque_ratio: float = 2.5
    #: rad/s: the largest wheel-speed error |e1| (37) of any wheel after the settling time is at most this
    wheel_speed_error_rad_s: float = 0.2
    #: the run ends at its stop time: no divergence, no failure
    no_divergence: bool = True

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.type in ("bool", bool):
                if not isinstance(v, bool):
                    raise ValueError(f"requirements.{f.name} = {v!r} is invalid: must be true or false")
            elif isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"requirements.{f.name} = {v!r} is invalid: must be a positive finite number")

    #: the row's value each metric requirement reads
    ROW_KEYS = {"formation_error_final_m": "formation_error_final_m",
                "formation_error_after_settling_m": "formation_error_after_settling_m",
                "torque_ratio": "torque_ratio", "wheel_speed_error_rad_s": "wheel_speed_error_after_settling_rad_s"}

    def check(self, row: dict) -> dict[str, bool]:
        """Pass (True) or fail of every requirement for one case row."""
        out = {}
        for name, key in self.ROW_KEYS.items():
            value = row.get(key)
            out[name] = isinstance(value, (int, float)) and math.isfinite(value) and value <= getattr(self, name)
        if self.no_divergence:
            out["no_divergence"] = row.get("status") == "ok"
        return out


def apply(row: dict, req: Requirements) -> dict:
    """``row`` with ``req_<name>`` per requirement and ``success`` (every one passes)."""
    checks = req.check(row)
    row.update({f"req_{k}": v for k, v in checks.items()})
    row["success"] = all(checks.values())
    return row


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``k / n`` at ``confidence``: ``(c - d, c + d)`` with
    ``c = (p + z^2 / 2n) / (1 + z^2 / n)``, ``d = z / (1 + z^2 / n) sqrt(p (1 - p) / n + z^2 / 4n^2)``."""
    if n <= 0:
        return (math.nan, math.nan)
    from scipy.stats import norm

    z = float(norm.ppf(0.5 + confidence / 2))
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def ranges(spec) -> dict[str, tuple[float, float]]:
    """The sampled range (lo, hi) of every real quantity a spec varies (a uniform's bounds, a normal's mean +- 2
    sd, a grid's extremes)."""
    out = {}
    for name, (dist, args) in ((n, next(iter(d.items()))) for n, d in spec.random.items()):
        if dist == "uniform":
            out[name] = (float(args[0]), float(args[1]))
        elif dist == "normal":
            out[name] = (float(args[0] - 2 * args[1]), float(args[0] + 2 * args[1]))
    for name, values in spec.grid.items():
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values) and len(values) > 1:
            out[name] = (float(min(values)), float(max(values)))
    return out


def radius(row: dict, box: dict[str, tuple[float, float]]) -> float:
    """The case's uncertainty radius: the largest ``|q - c| / h`` over the varied real quantities."""
    r = [abs(float(row[q]) - (lo + hi) / 2) / ((hi - lo) / 2) for q, (lo, hi) in box.items() if q in row and hi > lo]
    return max(r) if r else 0.0


def influence(rows: list[dict], quantities: list[str]) -> list[tuple[str, float, float]]:
    """Spearman's rho (and its p-value) between each quantity and success over ``rows``, by |rho| descending (a
    quantity that does not vary, or an outcome that does not, has rho NaN)."""
    from scipy.stats import spearmanr

    success = np.array([float(r["success"]) for r in rows])
    out = []
    for q in quantities:
        x = np.array([float(r[q]) for r in rows])
        if np.ptp(x) == 0 or np.ptp(success) == 0:
            out.append((q, math.nan, math.nan))
            continue
        res = spearmanr(x, success)
        out.append((q, float(res.statistic), float(res.pvalue)))
    return sorted(out, key=lambda t: -abs(t[1]) if math.isfinite(t[1]) else 0.0)


def _binned(x: np.ndarray, ok: np.ndarray, edges: np.ndarray) -> list[tuple[float, int, int]]:
    idx = np.clip(np.digitize(x, edges[1:-1]), 0, len(edges) - 2)
    return [((edges[i] + edges[i + 1]) / 2, int(ok[idx == i].sum()), int((idx == i).sum())) for i in range(len(edges) - 1)]


# ---------------------------------------------------------------------------------------------------------------
class _Doc:
    """The report's blocks, written both as Markdown and as HTML with the figures embedded."""

    def __init__(self):
        self.blocks: list[tuple[str, Any]] = []

    def h(self, level: int, text: str):
        self.blocks.append(("h", (level, text)))

    def p(self, text: str):
        self.blocks.append(("p", text))

    def table(self, header: list[str], rows: list[list[Any]]):
        self.blocks.append(("table", (header, rows)))

    def code(self, text: str):
        self.blocks.append(("code", text))

    def figure(self, fig, name: str, caption: str):
        self.blocks.append(("figure", (fig, name, caption)))

    def write(self, out: Path, title: str) -> tuple[Path, Path]:
        import matplotlib.pyplot as plt

        figures = out / "figures"
        figures.mkdir(parents=True, exist_ok=True)
        md, body = [], []
        for kind, data in self.blocks:
            if kind == "h":
                md += ["#" * data[0] + " " + data[1], ""]
                body.append(f"<h{data[0]}>{html.escape(data[1])}</h{data[0]}>")
            elif kind == "p":
                md += [data, ""]
                body.append(f"<p>{html.escape(data)}</p>")
            elif kind == "code":
                md += ["```", data, "```", ""]
                body.append(f"<pre>{html.escape(data)}</pre>")
            elif kind == "table":
                header, rows = data
                md += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                md += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows] + [""]
                cells = "".join(f"<th>{html.escape(h)}</th>" for h in header)
                trs = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
                body.append(f"<table><tr>{cells}</tr>{trs}</table>")
            else:
                fig, name, caption = data
                buf = io.BytesIO()
                fig.savefig(buf, format="png", dpi=100)
                plt.close(fig)
                png = buf.getvalue()
                with atomic_file(figures / name, "wb") as fh:
                    fh.write(png)
                md += [f"![{caption}](figures/{name})", "", f"*{caption}*", ""]
                body.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,'
                            f'{base64.b64encode(png).decode()}"><figcaption>{html.escape(caption)}</figcaption></figure>')
        page = ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + html.escape(title) + "</title><style>"
                "body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}table{border-collapse:"
                "collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}"
                "</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
        atomic_write_text(out / "report.md", "\n".join(md))
        atomic_write_text(out / "report.html", page)
        return out / "report.md", out / "report.html"


def _fmt(v, digits: int = 3) -> str:
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)


def write_report(spec, rows: list[dict], out: Path, req: Requirements, source: str) -> tuple[Path, Path]:
    """``out/report.md`` and ``out/report.html`` (and their figures in ``out/figures``) of the case ``rows``, each
    with its pass/fail under ``req`` already recorded (:func:`apply`: the sweep and :func:`report` do it)."""
    import matplotlib.pyplot as plt

    rows = [dict(r) for r in rows]  # (the radius is added below; the caller's rows stay as they are)
    by_ctrl: dict[str, list[dict]] = {}
    for r in rows:
        by_ctrl.setdefault(str(r.get("controller", "eso-asmc")), []).append(r)
    box = ranges(spec)
    quantities = [q for q in box if q != "controller"]
    for r in rows:
        r["radius"] = radius(r, box)
    names = list(req.check({}).keys())
    doc = _Doc()
    doc.h(1, f"Robustness of {spec.name}: {len(rows)} cases")
    stop = "the scenario's" if spec.stop_time is None else f"{spec.stop_time:g} s"
    doc.p(f"Base scenario {spec.base!r}, engine {spec.engine!r}, {spec.samples} seeded samples (seed {spec.seed}), "
          f"stop time {stop}; varied: "
          + ", ".join(f"{q} in [{lo:g}, {hi:g}]" for q, (lo, hi) in box.items()) + ". Source: " + source + ".")
    doc.h(2, "Requirements")
    doc.table(["requirement", "bound"], [[f.name, getattr(req, f.name)] for f in dataclasses.fields(req)])
    doc.p("A case succeeds when it meets every requirement. Intervals: Wilson score interval at "
          f"{100 * CONFIDENCE:g} % (Wilson 1927). Influence: Spearman's rank correlation rho of each quantity with "
          "success (0/1), per controller, with its p-value.")

    doc.h(2, "Success per controller")
    table = []
    for c, rs in by_ctrl.items():
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        fails = {n: sum(not r[f"req_{n}"] for r in rs) for n in names}
        table.append([c, len(rs), k, f"{k / len(rs):.3f}", f"[{lo:.3f}, {hi:.3f}]",
                      *(f"{v / len(rs):.3f}" for v in fails.values())])
    doc.table(["controller", "cases", "successes", "success rate", f"{100 * CONFIDENCE:g} % Wilson interval",
               *(f"failed {n}" for n in names)], table)

    doc.h(2, "Influence of the quantities (Spearman's rho with success)")
    infl_rows = []
    for c, rs in by_ctrl.items():
        for q, rho, pv in influence(rs, quantities):
            infl_rows.append([c, q, _fmt(rho), _fmt(pv, 2)])
    doc.table(["controller", "quantity", "rho", "p-value"], infl_rows)

    doc.h(2, "Degradation curves")
    axes_q = quantities + ["radius"]
    fig, axes = plt.subplots(1, len(axes_q), figsize=(3.2 * len(axes_q), 3.2), sharey=True, squeeze=False,
                             layout="tight")
    for ax, q in zip(axes[0], axes_q):
        lo, hi = (0.0, 1.0) if q == "radius" else box[q]
        edges = np.linspace(lo, hi, CURVE_BINS + 1)
        for c, rs in by_ctrl.items():
            pts = _binned(np.array([float(r[q]) for r in rs]), np.array([r["success"] for r in rs]), edges)
            xs = [x for x, _, n in pts if n]
            ps = [k / n for _, k, n in pts if n]
            band = [wilson(k, n) for _, k, n in pts if n]
            line, = ax.plot(xs, ps, "o-", label=c, ms=3)
            ax.fill_between(xs, [b[0] for b in band], [b[1] for b in band], color=line.get_color(), alpha=0.15)
        ax.set_xlabel(q if q != "radius" else "uncertainty radius")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("success probability")
    axes[0][-1].legend(fontsize="small")
    doc.figure(fig, "degradation.png", "Success probability against each varied quantity and against the "
                                       f"uncertainty radius ({CURVE_BINS} bins; bands: {100 * CONFIDENCE:g} % Wilson)")

    doc.h(2, "Success maps over pairs of quantities")
    pairs = list(combinations(quantities, 2))
    for c, rs in by_ctrl.items():
        if not pairs:
            break
        cols = min(len(pairs), 5)
        fig, axes = plt.subplots(math.ceil(len(pairs) / cols), cols, figsize=(3.0 * cols, 2.8 * math.ceil(len(pairs) / cols)),
                                 squeeze=False, layout="constrained")  # (a colour bar over several axes)
        for ax in axes.flat[len(pairs):]:
            ax.set_visible(False)
        for ax, (qa, qb) in zip(axes.flat, pairs):
            ea, eb = np.linspace(*box[qa], MAP_BINS + 1), np.linspace(*box[qb], MAP_BINS + 1)
            xa, xb = np.array([float(r[qa]) for r in rs]), np.array([float(r[qb]) for r in rs])
            ok = np.array([r["success"] for r in rs], dtype=float)
            n, _, _ = np.histogram2d(xa, xb, [ea, eb])
            k, _, _ = np.histogram2d(xa, xb, [ea, eb], weights=ok)
            with np.errstate(invalid="ignore", divide="ignore"):
                rate = np.where(n > 0, k / n, np.nan)
            im = ax.pcolormesh(ea, eb, rate.T, vmin=0, vmax=1, cmap="RdYlGn")
            ax.set_xlabel(qa, fontsize="small")
            ax.set_ylabel(qb, fontsize="small")
        fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label="success rate")
        fig.suptitle(f"{c}: success rate per cell ({MAP_BINS} x {MAP_BINS})")
        doc.figure(fig, f"map_{c}.png", f"{c}: success rate over every pair of varied quantities (grey: no case)")

    doc.h(2, "Metric distributions")
    metrics = [("formation_error_final_m", "final formation error [m]", True),
               ("wheel_speed_error_after_settling_rad_s", "|e1| after settling [rad/s]", True),
               ("torque_ratio", "max |tau| / tau_max", False)]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.2), squeeze=False, layout="tight")
    for ax, (key, label, log) in zip(axes[0], metrics):
        for c, rs in by_ctrl.items():
            v = np.array([r.get(key, math.nan) for r in rs], dtype=float)
            v = v[np.isfinite(v) & ((v > 0) if log else True)]
            if len(v):
                bins = np.logspace(np.log10(v.min()), np.log10(v.max()) + 1e-9, 30) if log else 30
                ax.hist(v, bins=bins, histtype="step", label=c)
        if log:
            ax.set_xscale("log")
        ax.axvline(getattr(req, {v: k for k, v in req.ROW_KEYS.items()}[key]), color="k", ls="--", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("cases")
    axes[0][-1].legend(fontsize="small")
    doc.figure(fig, "distributions.png", "Distributions of the metrics the requirements read (dashed: the bound)")

    doc.h(2, "Worst cases, with the command that replays each")
    for c, rs in by_ctrl.items():
        worst = sorted(rs, key=lambda r: (r["success"], -(r.get("formation_error_final_m") if
                                                         isinstance(r.get("formation_error_final_m"), float) and
                                                         math.isfinite(r["formation_error_final_m"]) else math.inf)))
        doc.h(3, c)
        doc.table(["case", "success", "status", "final formation error [m]", "torque ratio", *quantities],
                  [[r["id"], r["success"], r["status"], _fmt(r.get("formation_error_final_m", math.nan)),
                    _fmt(r.get("torque_ratio", math.nan)), *(_fmt(float(r[q])) for q in quantities)]
                   for r in worst[:WORST_CASES]])
        doc.code("\n".join(f"mwmr run --case {out / 'cases' / (r['id'] + '.json')}" for r in worst[:WORST_CASES]))
    return doc.write(out, f"Robustness of {spec.name}")
