"""Figures 3-32 of the paper from recorded runs: each function takes the runs (controller -> RunResult) and
the follower's component names and returns a matplotlib Figure.  matplotlib is used with the Agg backend
(files only, no screen)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .results import sampled  # noqa: E402

COLORS = {"eso-asmc": "tab:red", "ratsmc": "tab:blue", "smc": "tab:green", "leader": "black"}
LABELS = {"eso-asmc": "ESO-ASMC", "ratsmc": "RATSMC", "smc": "SMC"}
#: Zoom windows of the paper, s.
ZOOM_CONSTRAINT = (3.0, 7.0)
ZOOM_TORQUE = (31.0, 41.0)
SIZE = (7.0, 4.2)
DPI = 110


def _fig(title, xlabel="t [s]", ylabel=""):
    fig, ax = plt.subplots(figsize=SIZE, constrained_layout=True)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _zoom(ax, window, t, series):
    ax.set_xlim(*window)
    mask = (t >= window[0]) & (t <= window[1])
    vals = np.concatenate([s[mask] for s in series]) if series else np.zeros(1)
    lo, hi = float(np.min(vals)), float(np.max(vals))
    pad = 0.05 * (hi - lo) or 0.1
    ax.set_ylim(lo - pad, hi + pad)


def trajectories(runs, f):
    fig, ax = _fig("Fig. 3  Formation trajectory", "x [m]", "y [m]")
    any_run = next(iter(runs.values()))
    ax.plot(any_run["leader.x"], any_run["leader.y"], color=COLORS["leader"], lw=2, label="leader RL")
    for c, r in runs.items():
        ax.plot(r[f"{f['plant']}.x"], r[f"{f['plant']}.y"], color=COLORS[c], lw=1, label=f"follower RF, {LABELS[c]}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    return fig


def formation_states(runs, f):
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True, constrained_layout=True)
    fig.suptitle("Fig. 4  States of the formation system")
    for ax, var, unit in zip(axes, ("lx", "ly", "theta_e"), ("m", "m", "rad")):
        for c, r in runs.items():
            ax.plot(r.time[:-1], sampled(r, f"{f['mpc']}.{var}")[:-1], color=COLORS[c], label=LABELS[c])
        ax.set_ylabel(f"{var} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return fig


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
    return w @ np.array([1.0, 1.0, -1.0, -1.0])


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


def all_figures(runs, f):
    """(file name, function making the Figure) for Figs. 3-32 (made one at a time by write_figures)."""
    out = [("fig03_trajectories", lambda: trajectories(runs, f)),
           ("fig04_formation_states", lambda: formation_states(runs, f)),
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


def write_figures(runs, f, out_dir: Path | str) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in all_figures(runs, f):
        path = out / f"{name}.png"
        fig = make()
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
        paths.append(path)
    return paths
