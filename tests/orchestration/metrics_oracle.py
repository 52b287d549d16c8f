"""The metrics of a whole in-memory run computed at once with mwmr_blocks.metrics: the independent oracle of
the streaming accumulator (orchestration.results.metrics.MetricsAccumulator), which computes them chunk by chunk.
This is the array-based implementation the project used before the accumulator."""

import math

import numpy as np

from mwmr_blocks import metrics as M
from mwmr_blocks.params import CONVERGENCE_THRESHOLD
from orchestration.systems.chains import SETTLING_TIME, WHEELS, formation_error, sampled


def wheel_matrix(result, instance: str, prefix: str, sep: str = "", shift: bool = False) -> np.ndarray:
    get = (lambda c: sampled(result, c)) if shift else (lambda c: result[c])
    return np.column_stack([get(f"{instance}.{prefix}{sep}{i}") for i in WHEELS])


def follower_metrics(result, f: dict, threshold: float = CONVERGENCE_THRESHOLD) -> dict:
    t = result.time
    ctrl, plant, mpc = f["ctrl"], f["plant"], f["mpc"]
    e1 = wheel_matrix(result, ctrl, "e1", "_", shift=True)
    e2 = wheel_matrix(result, ctrl, "e2", "_", shift=True)
    f_true = wheel_matrix(result, plant, "f")
    f_hat = wheel_matrix(result, ctrl, "f_hat", shift=True)
    tau = wheel_matrix(result, ctrl, "tau", shift=True)[:-1]
    tau_sat = wheel_matrix(result, plant, "tau_sat")[1:]
    out = {"controller": f["controller"], "components": {k: f[k] for k in ("ctrl", "plant", "mpc")}}
    out["table3"] = {k: v.tolist() for k, v in M.table3(t, e1, e2).items()}
    out["table2"] = {k: v.tolist() for k, v in M.table2(t, f_true, f_hat, threshold).items()}
    out["convergence_threshold"] = threshold
    # every metric that is not a number says why (metrics.json writes NaN as null)
    not_available: dict[str, object] = {}
    reasons = M.convergence(t, f_true - f_hat, threshold)[1]
    if any(reasons):
        not_available["table2.convergence_time"] = reasons
    if mpc is not None:
        err = formation_error(result, f)
        after = t[:-1] >= SETTLING_TIME
        w_d = wheel_matrix(result, mpc, "w_d", shift=True)[:-1]
        out["formation_error_final_m"] = float(err[-1])
        out["formation_error_max_m"] = float(err.max())
        if after.any():
            out["formation_error_max_after_20s_m"] = float(err[after].max())
        else:
            out["formation_error_max_after_20s_m"] = math.nan
            not_available["formation_error_max_after_20s_m"] = (
                f"needs samples after {SETTLING_TIME:g} s; the run ends at {float(t[-1]):g} s")
        out["constraint3_desired_max"] = float(np.abs(w_d @ np.array([1.0, 1.0, -1.0, -1.0])).max())
        # one status per MPC sample: the value computed at each sample instant t0 + j Ts (the sampled series is
        # indexed by the step it was computed at; the MPC samples at every r-th step)
        r = result.system.ratio(result.system.component(mpc))
        status = sampled(result, f"{mpc}.qp_status")[:-1][::r]
        out["qp_failed_samples"] = int(np.sum(status == 2))
    settled = t[:-1] >= SETTLING_TIME
    key = f"wheel_speed_error_max_after_{SETTLING_TIME:g}s_rad_s"
    if settled.any():
        out[key] = float(np.abs(e1[:-1][settled]).max())
    else:
        out[key] = math.nan
        not_available[key] = f"needs samples after {SETTLING_TIME:g} s; the run ends at {float(t[-1]):g} s"
    w = wheel_matrix(result, plant, "w")
    out["constraint3_actual_max"] = float(np.abs(w @ np.array([1.0, 1.0, -1.0, -1.0])).max())
    out["tau_commanded_max_abs"] = float(np.abs(tau).max()) if tau.size else math.nan
    out["tau_applied_max_abs"] = float(np.abs(tau_sat).max()) if tau_sat.size else math.nan
    out["not_available"] = not_available
    return out
