"""Figures from recorded runs, as matplotlib Figures saved to files and closed (the command line draws with the Agg
backend, chosen by :func:`orchestration.cli.main`; imported from a script or a notebook, this module leaves the
backend as the user has it).

- :func:`run_figures`: the figures of one run, for every follower (``mwmr run`` writes them to
  ``DIR/figures/``, ``mwmr plot DIR`` redraws them from the result files);
- :func:`all_figures`: Figs. 3-32 of the paper for the three controllers of ``mwmr compare`` (``runs`` maps
  controller -> RunResult, ``f`` names one follower's components).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from orchestration.atomic import atomic_file
from orchestration.systems.chains import (
    CONSTRAINT3,
    followers,
    formation_error,
    sampled,
)

COLORS = {"eso-asmc": "tab:red", "ratsmc": "tab:blue", "smc": "tab:green", "leader": "black"}
LABELS = {"eso-asmc": "ESO-ASMC", "ratsmc": "RATSMC", "smc": "SMC"}
#: Zoom windows of the paper, s.
ZOOM_CONSTRAINT = (3.0, 7.0)
ZOOM_TORQUE = (31.0, 41.0)
SIZE = (7.0, 4.2)
DPI = 110


def _fig(title, xlabel="t [s]", ylabel=""):
    fig, ax = plt.subplots(figsize=SIZE, layout="tight")
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _zoom(ax, window, t, series):
    """The paper's zoom window; a run too short for it keeps the whole time axis (and says so)."""
    mask = (t >= window[0]) & (t <= window[1])
    if not mask.any():
        ax.set_title(ax.get_title() + f" (the run ends before {window[0]:g} s: no zoom)", fontsize=9)
        mask = np.ones_like(t, dtype=bool)
    else:
        ax.set_xlim(*window)
    vals = np.concatenate([s[mask] for s in series]) if series else np.zeros(1)
    lo, hi = float(np.min(vals)), float(np.max(vals))
    pad = 0.05 * (hi - lo) or 0.1
    ax.set_ylim(lo - pad, hi + pad)


#: Half-width of Fig. 3's zoom around the place where the controllers' paths differ most, in units of
#: that largest difference (at least :data:`ZOOM_MIN_HALF_WIDTH`).
ZOOM_SPREAD = 4.0
ZOOM_MIN_HALF_WIDTH = 0.01
#: At most this many followers get a colour of their own in one axes (then the colour cycle repeats).
FOLLOWER_COLORS = plt.get_cmap("tab10")
STYLES = ("-", "--", ":", "-.")


def _path(ax, x, y, color, label, lw=1.0, ls="-"):
    """A path with its start (circle) and end (square) marked."""
    ax.plot(x, y, color=color, lw=lw, ls=ls, label=label)
    ax.plot(x[:1], y[:1], "o", color=color, ms=5, mfc="white")
    ax.plot(x[-1:], y[-1:], "s", color=color, ms=4)


def _leader_plant(f_list):
    return f_list[0]["leader"] if f_list and f_list[0].get("leader") else "leader"


def _widest_spread(runs, plant):
    """(x, y, spread): where the controllers' paths of ``plant`` are farthest apart, and how far."""
    paths = [np.column_stack([r[f"{plant}.x"], r[f"{plant}.y"]]) for r in runs.values()]
    n = min(len(p) for p in paths)
    paths = [p[:n] for p in paths]
    spread = np.max([np.hypot(*(a - b).T) for a in paths for b in paths], axis=0)
    k = int(np.argmax(spread))
    return paths[0][k, 0], paths[0][k, 1], float(spread[k])


def trajectories(runs, f, all_followers=None):
    """Fig. 3: leader and follower paths (start o, end square) for each controller (top); where the paths
    overlap, a zoom around the place they differ most (bottom left) and each follower's distance from its
    desired place over time, log scale (bottom right), tell the controllers apart."""
    chains = all_followers or [f]
    fig = plt.figure(figsize=(8.0, 7.0), layout="tight")
    grid = fig.add_gridspec(2, 2, height_ratios=(1.3, 1.0))
    ax, zoom, err = fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    fig.suptitle("Fig. 3  Formation trajectory (o start, square end)")
    any_run = next(iter(runs.values()))
    leader = _leader_plant(chains)
    for a in (ax, zoom):
        _path(a, any_run[f"{leader}.x"], any_run[f"{leader}.y"], COLORS["leader"], "leader RL", lw=2)
    for c, r in runs.items():
        for i, g in enumerate(chains):
            label = f"follower RF, {LABELS[c]}" if len(chains) == 1 else f"{g['plant']}, {LABELS[c]}"
            for a in (ax, zoom):
                _path(a, r[f"{g['plant']}.x"], r[f"{g['plant']}.y"], COLORS[c], label, ls=STYLES[i % len(STYLES)])
            err.semilogy(r.time[:-1], formation_error(r, g), color=COLORS[c], lw=0.8, ls=STYLES[i % len(STYLES)],
                         label=label)
    x0, y0, spread = _widest_spread(runs, f["plant"])
    half = max(ZOOM_SPREAD * spread, ZOOM_MIN_HALF_WIDTH)
    zoom.set_xlim(x0 - half, x0 + half)
    zoom.set_ylim(y0 - half, y0 + half)
    zoom.set_title(f"zoom where the paths differ most ({spread:.2g} m apart)", fontsize=8)
    ax.indicate_inset_zoom(zoom, edgecolor="gray")
    for a, (xl, yl) in ((ax, ("x [m]", "y [m]")), (zoom, ("x [m]", "y [m]")), (err, ("t [s]", "formation error [m]"))):
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.grid(True, alpha=0.3)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="upper left")
    err.set_title("|(lx, ly) - (lx_d, ly_d)|", fontsize=8)
    return fig


def formation_states(runs, f, all_followers=None):
    """Fig. 4: lx, ly, theta_e; one column of small multiples per controller, so overlapping curves of the
    three controllers stay readable; every follower of the scenario in each."""
    chains = all_followers or [f]
    fig, axes = plt.subplots(3, len(runs), figsize=(3.2 * len(runs) + 1, 6), sharex=True, sharey="row",
                             layout="tight", squeeze=False)
    fig.suptitle("Fig. 4  States of the formation system")
    for col, (c, r) in enumerate(runs.items()):
        axes[0, col].set_title(LABELS[c], color=COLORS[c])
        for row, (var, unit) in enumerate(zip(("lx", "ly", "theta_e"), ("m", "m", "rad"))):
            ax = axes[row, col]
            for i, g in enumerate(chains):
                color = COLORS[c] if len(chains) == 1 else FOLLOWER_COLORS(i % 10)
                ax.plot(r.time[:-1], sampled(r, f"{g['mpc']}.{var}")[:-1], color=color, lw=1, label=g["mpc"])
            if col == 0:
                ax.set_ylabel(f"{var} [{unit}]")
            ax.grid(True, alpha=0.3)
        axes[-1, col].set_xlabel("t [s]")
    if len(chains) > 1:
        axes[0, 0].legend(fontsize=7)
    return fig


# -- the figures of one run (every follower) ----------------------------------------------------------
def run_trajectories(result):
    """Leader and every follower in the world frame, start (o) and end (square) marked."""
    fs = followers(result.system)
    fig, ax = _fig(f"{result.system.name}: trajectories (o start, square end)", "x [m]", "y [m]")
    leader = _leader_plant(fs)
    if f"{leader}.x" in result.columns:
        _path(ax, result[f"{leader}.x"], result[f"{leader}.y"], COLORS["leader"], leader, lw=2)
    for i, g in enumerate(fs):
        _path(ax, result[f"{g['plant']}.x"], result[f"{g['plant']}.y"], FOLLOWER_COLORS(i % 10),
              f"{g['plant']} ({g['controller']})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    return fig


def run_formation_error(result):
    """Every follower's formation error |(lx, ly) - (lx_d, ly_d)| over time (log scale)."""
    fs = [g for g in followers(result.system) if g["mpc"]]
    fig, ax = _fig(f"{result.system.name}: formation error", ylabel="|(lx, ly) - (lx_d, ly_d)| [m]")
    for i, g in enumerate(fs):
        ax.semilogy(result.time[:-1], formation_error(result, g), color=FOLLOWER_COLORS(i % 10), lw=1,
                    label=g["mpc"])
    ax.legend(fontsize=7)
    return fig


def run_torques(result):
    """Applied (saturated) torques, one panel per wheel, every follower."""
    fs = followers(result.system)
    fig, axes = plt.subplots(4, 1, figsize=(7, 7), sharex=True, layout="tight")
    fig.suptitle(f"{result.system.name}: applied torques")
    for w, ax in zip((1, 2, 3, 4), axes):
        for i, g in enumerate(fs):
            ax.plot(result.time[1:], result[f"{g['plant']}.tau_sat{w}"][1:], color=FOLLOWER_COLORS(i % 10),
                    lw=0.8, label=g["plant"])
        ax.set_ylabel(f"tau{w} [N m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4)
    axes[-1].set_xlabel("t [s]")
    return fig


def run_qp(result):
    """QP status (0 solved, 1 inaccurate, 2 failed) and iterations of every MPC at its samples."""
    fs = [g for g in followers(result.system) if g["mpc"]]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="tight")
    fig.suptitle(f"{result.system.name}: QP status and iterations")
    for i, g in enumerate(fs):
        color = FOLLOWER_COLORS(i % 10)
        axes[0].step(result.time[:-1], sampled(result, f"{g['mpc']}.qp_status")[:-1], where="post", color=color,
                     lw=1, label=g["mpc"])
        axes[1].step(result.time[:-1], sampled(result, f"{g['mpc']}.qp_iterations")[:-1], where="post",
                     color=color, lw=1, label=g["mpc"])
    axes[0].set_ylabel("qp_status")
    axes[0].set_yticks([0, 1, 2])
    axes[1].set_ylabel("qp_iterations")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    return fig


#: The figures of one run: file name -> function of the run.
RUN_FIGURES = {"trajectories": run_trajectories, "formation_error": run_formation_error,
               "torques": run_torques, "qp": run_qp}


def run_figures(result) -> list[tuple[str, object]]:
    """(file name, function making the Figure) of the figures of one run that its components allow."""
    fs = followers(result.system)
    has_mpc = any(g["mpc"] for g in fs)
    return [(name, (lambda fn=fn: fn(result))) for name, fn in RUN_FIGURES.items()
            if fs and (has_mpc or name in ("trajectories", "torques"))]


def mpc_increments(runs, f):
    r = runs.get("eso-asmc", next(iter(runs.values())))
    fig, ax = _fig("Fig. 5  Optimal input increments du of the MPC", ylabel="du [m/s, m/s, rad/s]")
    for i, lab in zip((1, 2, 3), ("du_x", "du_y", "du_theta")):
        ax.step(r.time[:-1], sampled(r, f"{f['mpc']}.du{i}")[:-1], where="post", label=lab)
    ax.legend(fontsize=8)
    return fig


def _constraint(r, inst, prefix, shift):
    get = (lambda c: sampled(r, c)[:-1]) if shift else (lambda c: r[c][:-1])
    w = np.column_stack([get(f"{inst}.{prefix}{i}") for i in (1, 2, 3, 4)])
    return w @ CONSTRAINT3


def constraint(runs, f, zoom=None):
    num = 7 if zoom else 6
    fig, ax = _fig(f"Fig. {num}  Velocity constraint (3): w1 + w2 - w3 - w4" + (" (3 <= t <= 7)" if zoom else ""),
                   ylabel="[rad/s]")
    series = []
    for c, r in runs.items():
        actual = _constraint(r, f["plant"], "w", False)
        desired = _constraint(r, f["mpc"], "w_d", True)
        ax.plot(r.time[:-1], actual, color=COLORS[c], label=f"actual, {LABELS[c]}")
        ax.plot(r.time[:-1], desired, color=COLORS[c], ls="--", lw=0.8, label=f"desired, {LABELS[c]}")
        series += [actual, desired]
    if zoom:
        _zoom(ax, ZOOM_CONSTRAINT, r.time[:-1], series)
    ax.legend(fontsize=7, ncol=2)
    return fig


def torques_eso(runs, f):
    r = runs["eso-asmc"]
    fig, ax = _fig("Fig. 8  Control torques of ESO-ASMC (applied, saturated)", ylabel="tau [N m]")
    for i in (1, 2, 3, 4):
        ax.plot(r.time[1:], r[f"{f['plant']}.tau_sat{i}"][1:], lw=0.8, label=f"tau{i}")
    ax.legend(fontsize=8)
    return fig


def torque_wheel(runs, f, wheel, num, zoom=False):
    fig, ax = _fig(f"Fig. {num}  Control torque of wheel {wheel}" + (" (31 <= t <= 41)" if zoom else ""),
                   ylabel="tau [N m]")
    series = []
    for c, r in runs.items():
        v = r[f"{f['plant']}.tau_sat{wheel}"][1:]
        ax.plot(r.time[1:], v, color=COLORS[c], lw=0.8, label=LABELS[c])
        series.append(v)
    if zoom:
        _zoom(ax, ZOOM_TORQUE, r.time[1:], series)
    ax.legend(fontsize=8)
    return fig


def disturbance(runs, f, wheel, num):
    fig, ax = _fig(f"Fig. {num}  Disturbance estimation of wheel {wheel}", ylabel="[rad/s^2]")
    any_run = next(iter(runs.values()))
    ax.plot(any_run.time, any_run[f"{f['plant']}.f{wheel}"], color="black", lw=2, label="f_dis (true)")
    for c in ("eso-asmc", "ratsmc"):
        if c in runs:
            r = runs[c]
            ax.plot(r.time[:-1], sampled(r, f"{f['ctrl']}.f_hat{wheel}")[:-1], color=COLORS[c], lw=1,
                    label=f"estimate, {LABELS[c]}")
    ax.legend(fontsize=8)
    return fig


def wheel_signal(runs, f, wheel, num, var, what, unit):
    fig, ax = _fig(f"Fig. {num}  {what} of wheel {wheel}", ylabel=f"[{unit}]")
    for c, r in runs.items():
        ax.plot(r.time[:-1], sampled(r, f"{f['ctrl']}.{var}")[:-1], color=COLORS[c], lw=0.8, label=LABELS[c])
    ax.legend(fontsize=8)
    return fig


def all_figures(runs, f, all_followers=None):
    """(file name, function making the Figure) for Figs. 3-32 (made one at a time by write_figures); Figs. 3
    and 4 draw ``all_followers`` (default: ``f`` alone)."""
    out = [("fig03_trajectories", lambda: trajectories(runs, f, all_followers)),
           ("fig04_formation_states", lambda: formation_states(runs, f, all_followers)),
           ("fig05_mpc_increments", lambda: mpc_increments(runs, f)),
           ("fig06_constraint3", lambda: constraint(runs, f)),
           ("fig07_constraint3_zoom", lambda: constraint(runs, f, zoom=True))]
    if "eso-asmc" in runs:
        out.append(("fig08_torques_eso_asmc", lambda: torques_eso(runs, f)))
    for w in (1, 2, 3, 4):
        n = 9 + 2 * (w - 1)
        out.append((f"fig{n:02d}_torque_wheel{w}", lambda w=w, n=n: torque_wheel(runs, f, w, n)))
        out.append((f"fig{n + 1:02d}_torque_wheel{w}_zoom", lambda w=w, n=n: torque_wheel(runs, f, w, n + 1, zoom=True)))
    for w in (1, 2, 3, 4):
        out.append((f"fig{16 + w:02d}_disturbance_wheel{w}", lambda w=w: disturbance(runs, f, w, 16 + w)))
    for base, var, what, unit in ((20, "e1_", "Velocity error e1", "rad/s"), (24, "e2_", "Angle error e2", "rad"),
                                  (28, "s", "Sliding surface s", "rad/s")):
        kind = "surface" if var == "s" else "error"
        for w in (1, 2, 3, 4):
            out.append((f"fig{base + w:02d}_{what.split()[0].lower()}_{kind}_wheel{w}",
                        lambda w=w, base=base, var=var, what=what, unit=unit:
                        wheel_signal(runs, f, w, base + w, f"{var}{w}", what, unit)))
    return out


def save_png(fig, path: Path, dpi: int = DPI) -> Path:
    """Save ``fig`` as PNG atomically (:func:`orchestration.atomic.atomic_file`) and close it."""
    try:
        with atomic_file(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return path


def save_figures(makers, out_dir: Path | str) -> list[Path]:
    """Make, save (PNG, atomically) and close each figure in turn."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [save_png(make(), out / f"{name}.png") for name, make in makers]


def write_figures(runs, f, out_dir: Path | str, all_followers=None) -> list[Path]:
    """Figs. 3-32 of ``runs`` for follower ``f`` (Figs. 3-4 for ``all_followers``)."""
    return save_figures(all_figures(runs, f, all_followers), out_dir)


def write_run_figures(result, out_dir: Path | str) -> list[Path]:
    """The figures of one run (:func:`run_figures`)."""
    return save_figures(run_figures(result), out_dir)
