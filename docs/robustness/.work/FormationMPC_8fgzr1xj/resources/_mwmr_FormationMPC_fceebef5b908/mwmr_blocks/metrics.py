"""Metrics of Tables 2 and 3 as pure functions of time series.

Integrals over the samples use the rule named by ``rule``: ``left`` (default), the left Riemann sum
``sum_k v_k (t_{k+1} - t_k)`` that a fixed-step forward-Euler integrator of the metric computes (this is
what reproduces Table 2 at h = 0.1 s: the initial error of wheels 3-4, |f(0) - f_hat(0)| = 1, weighs a full
step), or ``trapezoid``.  Every function takes the time vector ``t`` (N,) and a per-wheel series (N, 4) and
returns one value per wheel.
"""

from __future__ import annotations

import numpy as np

from .params import CONVERGENCE_THRESHOLD


def _series(t, values) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if v.shape[0] != t.shape[0]:
        raise ValueError(f"series has {v.shape[0]} samples but t has {t.shape[0]}")
    return t, v


RULES = ("left", "trapezoid")


def integral(t, values, rule: str = "left") -> np.ndarray:
    """``int v dt`` per column with the quadrature ``rule`` (see the module docstring)."""
    t, v = _series(t, values)
    if rule == "left":
        return np.diff(t) @ v[:-1]
    if rule == "trapezoid":
        return np.trapezoid(v, t, axis=0)
    raise ValueError(f"rule = {rule!r} is invalid: must be one of {', '.join(RULES)}")


def integral_abs(t, values, rule: str = "left") -> np.ndarray:
    """``int |v| dt`` per column."""
    return integral(t, np.abs(np.asarray(values, dtype=float)), rule)


def integral_square(t, values, rule: str = "left") -> np.ndarray:
    """``int v^2 dt`` per column."""
    return integral(t, np.asarray(values, dtype=float) ** 2, rule)


#: The metrics of Table 3.
TABLE3 = ("IAVE", "ISVE", "IAAE", "ISAE")


def table3(t, e1, e2, rule: str = "left") -> dict[str, np.ndarray]:
    """Table 3 per wheel: IAVE = int|e1|, ISVE = int e1^2, IAAE = int|e2|, ISAE = int e2^2."""
    return {
        "IAVE": integral_abs(t, e1, rule),
        "ISVE": integral_square(t, e1, rule),
        "IAAE": integral_abs(t, e2, rule),
        "ISAE": integral_square(t, e2, rule),
    }


#: Reasons a convergence time is not available (:func:`convergence`).
IN_BAND_FROM_START = "never left the band: |error| <= threshold at every sample"
NOT_CONVERGED = "not converged by the end of the run: |error| > threshold at the last sample"


def last_exceedance(t, error, threshold: float = CONVERGENCE_THRESHOLD) -> np.ndarray:
    """Per column, the last time at which ``|error|`` exceeds ``threshold`` (NaN if it never does)."""
    t, v = _series(t, error)
    above = np.abs(v) > threshold
    out = np.full(v.shape[1], np.nan)
    for i in range(v.shape[1]):
        idx = np.nonzero(above[:, i])[0]
        if idx.size:
            out[i] = t[idx[-1]]
    return out


def convergence_from(last_above, final_above) -> tuple[np.ndarray, list[str | None]]:
    """The convergence times and reasons of :func:`convergence` from the last exceedance before the final
    sample (:func:`last_exceedance`, NaN for none) and whether the final sample exceeds the threshold (so
    that a run's samples can be seen a chunk at a time)."""
    last_above = np.asarray(last_above, dtype=float)
    times = np.full(len(last_above), np.nan)
    reasons: list[str | None] = []
    for i, (last, final) in enumerate(zip(last_above, np.asarray(final_above, dtype=bool))):
        if final:
            reasons.append(NOT_CONVERGED)
        elif np.isnan(last):
            reasons.append(IN_BAND_FROM_START)
        else:
            times[i] = last
            reasons.append(None)
    return times, reasons


def convergence(t, error, threshold: float = CONVERGENCE_THRESHOLD) -> tuple[np.ndarray, list[str | None]]:
    """Convergence time of Table 2 per column: the last time at which ``|error|`` exceeds ``threshold``
    (the project's definition, PAPER.md section 5), and a reason where it is not defined.

    Returns ``(times, reasons)``: ``times[i]`` is NaN and ``reasons[i]`` one of :data:`IN_BAND_FROM_START`
    (the error never exceeds the threshold: there is no transient to time) or :data:`NOT_CONVERGED` (it still
    exceeds it at the last sample, so the run is too short to tell); otherwise ``reasons[i]`` is None."""
    t, v = _series(t, error)
    return convergence_from(last_exceedance(t[:-1], v[:-1], threshold), np.abs(v[-1]) > threshold)


def convergence_time(t, error, threshold: float = CONVERGENCE_THRESHOLD) -> np.ndarray:
    """The times of :func:`convergence` (NaN where not defined; the reasons say why)."""
    return convergence(t, error, threshold)[0]


#: The metrics of Table 2.
TABLE2 = ("convergence_time", "IAE", "ISE")


def table2(t, f, f_hat, threshold: float = CONVERGENCE_THRESHOLD, rule: str = "left") -> dict[str, np.ndarray]:
    """Table 2 per wheel: convergence time of ``f - f_hat``, IAE = int|f - f_hat|, ISE = int (f - f_hat)^2."""
    t, f = _series(t, f)
    _, f_hat = _series(t, f_hat)
    err = f - f_hat
    return {
        "convergence_time": convergence_time(t, err, threshold),
        "IAE": integral_abs(t, err, rule),
        "ISE": integral_square(t, err, rule),
    }


def formation_error(formation_state, offset) -> np.ndarray:
    """Euclidean distance of ``(lx, ly)`` from the desired ``(lx_d, ly_d)`` per sample."""
    x = np.asarray(formation_state, dtype=float)
    return np.hypot(x[:, 0] - offset[0], x[:, 1] - offset[1])
