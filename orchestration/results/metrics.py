"""Metrics of a run: pure functions of its recorded outputs, accumulated chunk by chunk while it runs.

Alignment of samples: the plant's and the leader's outputs recorded at ``t_k`` are their values at ``t_k``;
the samplers (wheel controller, MPC) hold what they computed from the inputs at ``t_k`` and it is recorded at
``t_{k+1}``.  :func:`sampled` shifts the sampler columns back onto their sample times, so that the metrics
integrate ``e1(t_k)``, ``f(t_k) - f_hat(t_k)`` over ``[t0, t_end]`` with the left rule (what a fixed-step
simulation of the paper sums; see :mod:`mwmr_blocks.metrics`).
"""

from __future__ import annotations

import math

import numpy as np

from mwmr_blocks import metrics as M
from mwmr_blocks.params import CONVERGENCE_THRESHOLD
from mwmr_blocks.qp import STATUS_FAILED
from orchestration.systems.chains import (
    AFTER_SETTLING_KEY,
    CONSTRAINT3,
    SETTLING_TIME,
    SPEED_ERROR_AFTER_KEY,
    WHEELS,
    followers,
    formation_offset,
)


class MetricsAccumulator:
    """The metrics of a run (Tables 2 and 3 per wheel, formation error, torques, constraint (3), QP failures),
    computed chunk by chunk from the rows ``[t, values...]`` of every communication point, so that their
    memory does not depend on the run's length.

    Alignment (see the module docstring): a plant's value recorded at ``t_k`` is its value at ``t_k``; a
    sampler's value recorded at ``t_{k+1}`` is the one it computed from the inputs at ``t_k``.  So each pair
    of consecutive rows ``(p, c)`` contributes the plant values of ``p`` and the sampler values of ``c`` at the
    time ``t_p`` over ``t_c - t_p``: the left rule of :mod:`mwmr_blocks.metrics`, whose functions compute
    every chunk's share (a chunk's first row is the previous chunk's last)."""

    def __init__(self, system, columns: list[str], parameters: dict, threshold: float = CONVERGENCE_THRESHOLD):
        self.threshold = threshold
        self.index = {c: i + 1 for i, c in enumerate(columns)}  # +1: time is column 0
        self.chains = [f for f in followers(system) if f["plant"] and f"{f['ctrl']}.e1_1" in self.index]
        self.parameters = parameters
        self.prev: np.ndarray | None = None
        self.k0 = 0  # the row index (0: the initial row) of the first row an add() works on
        # each MPC's steps per sample: a sample's outputs stand in r consecutive rows, exactly one of which has
        # an index = 1 modulo r (for Gauss-Seidel, the first); counting those counts each sample once
        self.sample_ratio = {f["mpc"]: system.ratio(system.component(f["mpc"])) for f in self.chains if f["mpc"]}
        self.acc = [self._empty(f) for f in self.chains]

    def _cols(self, inst: str, prefix: str, sep: str = "") -> list[int]:
        return [self.index[f"{inst}.{prefix}{sep}{w}"] for w in WHEELS]

    def _empty(self, f: dict) -> dict:
        a = {"t3": {k: np.zeros(4) for k in M.TABLE3}, "iae": np.zeros(4), "ise": np.zeros(4),
             "last_above": np.full(4, np.nan), "c3_actual": 0.0, "c3_desired": 0.0, "qp_failed": 0,
             "tau_cmd": math.nan, "tau_sat": math.nan, "err_final": math.nan, "err_max": -math.inf,
             "err_max_after": -math.inf, "e1_max_after": -math.inf}
        a["cols"] = {"e1": self._cols(f["ctrl"], "e1", "_"), "e2": self._cols(f["ctrl"], "e2", "_"),
                     "f": self._cols(f["plant"], "f"), "f_hat": self._cols(f["ctrl"], "f_hat"),
                     "tau": self._cols(f["ctrl"], "tau"), "tau_sat": self._cols(f["plant"], "tau_sat"),
                     "w": self._cols(f["plant"], "w")}
        if f["mpc"]:
            a["cols"].update(w_d=self._cols(f["mpc"], "w_d"), lx=self.index[f"{f['mpc']}.lx"],
                             ly=self.index[f"{f['mpc']}.ly"], qp=self.index[f"{f['mpc']}.qp_status"])
            a["offset"] = formation_offset(self.parameters, f["mpc"])
        return a

    def add(self, chunk: np.ndarray) -> None:
        """Take the next rows (in order; the first call's first row is the initial one)."""
        if not len(chunk):
            return
        rows = chunk if self.prev is None else np.vstack([self.prev[None, :], chunk])
        self.prev = rows[-1].copy()
        k0, self.k0 = self.k0, self.k0 + len(rows) - 1
        index = np.arange(k0 + 1, k0 + len(rows))  # the row indices of rows[1:]
        for f, a in zip(self.chains, self.acc):
            cols = a["cols"]
            a["c3_actual"] = max(a["c3_actual"], float(np.abs(rows[:, cols["w"]] @ CONSTRAINT3).max()))
            if len(rows) < 2:
                continue
            t, p, c = rows[:, 0], rows[:-1], rows[1:]
            shifted = lambda idx: np.vstack([c[:, idx], c[-1:, idx]])  # noqa: E731 - sampler values on t_p
            e1 = shifted(cols["e1"])
            for k, v in M.table3(t, e1, shifted(cols["e2"])).items():
                a["t3"][k] += v
            settled = p[:, 0] >= SETTLING_TIME  # the samples t_p after the settling time
            if settled.any():
                a["e1_max_after"] = max(a["e1_max_after"], float(np.abs(e1[:-1][settled]).max()))
            err = rows[:, cols["f"]] - shifted(cols["f_hat"])
            a["iae"] += M.integral_abs(t, err)
            a["ise"] += M.integral_square(t, err)
            last = M.last_exceedance(t[:-1], err[:-1], self.threshold)
            a["last_above"] = np.where(np.isnan(last), a["last_above"], last)
            tau, tau_sat = np.abs(c[:, cols["tau"]]).max(), np.abs(c[:, cols["tau_sat"]]).max()
            a["tau_cmd"] = float(tau) if math.isnan(a["tau_cmd"]) else max(a["tau_cmd"], float(tau))
            a["tau_sat"] = float(tau_sat) if math.isnan(a["tau_sat"]) else max(a["tau_sat"], float(tau_sat))
            if f["mpc"]:
                e = M.formation_error(c[:, [cols["lx"], cols["ly"]]], a["offset"])
                a["err_final"] = float(e[-1])
                a["err_max"] = max(a["err_max"], float(e.max()))
                after = p[:, 0] >= SETTLING_TIME
                if after.any():
                    a["err_max_after"] = max(a["err_max_after"], float(e[after].max()))
                a["c3_desired"] = max(a["c3_desired"], float(np.abs(c[:, cols["w_d"]] @ CONSTRAINT3).max()))
                at_sample = index % self.sample_ratio[f["mpc"]] == 1 % self.sample_ratio[f["mpc"]]
                a["qp_failed"] += int(np.sum(c[at_sample, cols["qp"]] == STATUS_FAILED))  # MPC samples, not rows

    def result(self, complete: bool) -> dict:
        """The metrics of every follower (the dict ``metrics.json`` holds)."""
        return {"followers": [self._follower(f, a) for f, a in zip(self.chains, self.acc)], "complete": complete}

    def _follower(self, f: dict, a: dict) -> dict:
        cols = a["cols"]
        last = self.prev
        out = {"controller": f["controller"], "components": {k: f[k] for k in ("ctrl", "plant", "mpc")},
               "table3": {k: v.tolist() for k, v in a["t3"].items()}}
        # the convergence time: the pairs' samples, then the last sample (its estimate is the last recorded)
        final_err = last[cols["f"]] - last[cols["f_hat"]]
        times, reasons = M.convergence_from(a["last_above"], np.abs(final_err) > self.threshold)
        out["table2"] = {"convergence_time": times.tolist(), "IAE": a["iae"].tolist(), "ISE": a["ise"].tolist()}
        out["convergence_threshold"] = self.threshold
        not_available: dict[str, object] = {}
        if any(reasons):
            not_available["table2.convergence_time"] = reasons
        if f["mpc"]:
            out["formation_error_final_m"] = a["err_final"]
            out["formation_error_max_m"] = a["err_max"]
            self._after_settling(out, not_available, AFTER_SETTLING_KEY, a["err_max_after"], last)
            out["constraint3_desired_max"] = a["c3_desired"]
            out["qp_failed_samples"] = a["qp_failed"]
        out["constraint3_actual_max"] = a["c3_actual"]
        self._after_settling(out, not_available, SPEED_ERROR_AFTER_KEY, a["e1_max_after"], last)
        out["tau_commanded_max_abs"] = a["tau_cmd"]
        out["tau_applied_max_abs"] = a["tau_sat"]
        out["not_available"] = not_available
        return out

    @staticmethod
    def _after_settling(out: dict, not_available: dict, key: str, worst: float, last: np.ndarray) -> None:
        """``out[key]`` = the largest value after the settling time, or NaN with its reason when the run has no
        sample after it (``worst`` is still -inf)."""
        if worst > -math.inf:
            out[key] = worst
        else:
            out[key] = math.nan
            not_available[key] = f"needs samples after {SETTLING_TIME:g} s; the run ends at {float(last[0]):g} s"


def compute_metrics(result, threshold: float = CONVERGENCE_THRESHOLD) -> dict:
    """The metrics of a run: those its master accumulated while it ran (at every communication point, whatever
    was kept in memory), else those of its recorded rows."""
    if getattr(result, "metrics", None) is not None and threshold == CONVERGENCE_THRESHOLD:
        return result.metrics
    acc = MetricsAccumulator(result.system, result.columns, result.parameters, threshold)
    acc.add(result.data)
    return acc.result(result.ok)
