"""Divergence is a failure with a name: the bounds a run is held to while it runs.

A run stops with status ``diverged`` (time, quantity, value) when any recorded signal becomes NaN or
infinite (checked at every communication point: by the loop, or, for the columns of an FMU whose native layer
refuses non-finite outputs, by that FMU, whose refused step makes the loop check every column), or, checked at
least every :data:`CHECK_PERIOD` seconds of simulated time (every communication point when the base step is
longer), when a follower's formation error (Eq. (14) from the leader's and the follower's poses) exceeds its
initial value by more than ``formation_error_rise``, or when a commanded torque stays above
``torque_factor`` x tau_max (the plant's torque limit) for ``torque_duration``.  The defaults are
:class:`Bounds`'; a system file sets others in its ``[divergence]`` table.
"""

from __future__ import annotations

import math

import numpy as np

from mwmr_blocks.controllers import TAU
from mwmr_blocks.formation import relative_position
from mwmr_blocks.plant import POSE
from orchestration.results.status import Diverged
from orchestration.systems.bounds import Bounds
from orchestration.systems.chains import followers, formation_offset

__all__ = ["Bounds", "CHECK_PERIOD", "Diverged", "Monitor", "check_every"]

#: Simulated seconds between two checks of the formation and torque bounds at the most (the non-finite check runs
#: at every communication point), as the README states.
CHECK_PERIOD = 0.1


def check_every(h: float) -> int:
    """Communication points between two bound checks for base step ``h``: the most that span no more than
    :data:`CHECK_PERIOD` (at least 1)."""
    return max(1, int(math.floor(CHECK_PERIOD / h * (1.0 + 1e-9))))


class Monitor:
    """Checks the vector of recorded values (``columns`` order) at each communication point."""

    def __init__(self, system, columns: list[str], bounds: Bounds | None = None, finite_idx: np.ndarray | None = None,
                 alarm: list | None = None):
        """``finite_idx``: the columns to check for finiteness at every communication point (None: all; the others
        are checked by their components, which raise ``alarm[0]`` when a step's outputs are not finite: then all
        are checked)."""
        self.finite_idx = finite_idx
        self.alarm = alarm if alarm is not None else [False]
        self.bounds = bounds or Bounds()
        self.every = check_every(system.step)
        self.columns = columns
        index = {c: i for i, c in enumerate(columns)}
        self.chains = [f for f in followers(system) if f["leader"] and f["plant"] and f["mpc"]
                       and f"{f['leader']}.{POSE[0]}" in index and f"{f['plant']}.{POSE[0]}" in index]
        # per chain, the leader's pose then the follower's: six positions in the value vector
        self.pose_idx = np.array([index[f"{inst}.{v}"] for f in self.chains for inst in (f["leader"], f["plant"])
                                  for v in POSE], dtype=int)
        params = {c.name: c.parameters for c in system.components}
        self.offset = [tuple(formation_offset(params, f["mpc"])) for f in self.chains]
        ctrls = [f for f in followers(system) if f["plant"] and f"{f['ctrl']}.{TAU[0]}" in index]
        self.tau_idx = np.array([index[f"{f['ctrl']}.{tau}"] for f in ctrls for tau in TAU], dtype=int)
        plants = {f["plant"]: system.component(f["plant"]).params()["robot"] for f in ctrls}
        self.tau_limit = [self.bounds.torque_factor * plants[f["plant"]].tau_max for f in ctrls for _ in TAU]
        #: per torque, the time since which it is above its limit (None: it is not)
        self.over_since: list[float | None] = [None] * len(self.tau_idx)
        self.error0: list[float] | None = None

    def _formation_error(self, values: np.ndarray) -> list[float]:
        """Eq. (14): every follower's position in its leader's frame, its distance from the desired offset (floats:
        a check of a few chains costs microseconds, not the tens of small numpy calls it took)."""
        v = values.take(self.pose_idx).tolist()
        out = []
        for i, (ox, oy) in enumerate(self.offset):
            lx, ly, _ = relative_position(v[6 * i:6 * i + 3], v[6 * i + 3:6 * i + 6])
            out.append(math.hypot(lx - ox, ly - oy))
        return out

    def start(self, t: float, values: np.ndarray, check: bool = True) -> None:
        """The values at the start; ``check=False``: an initial row an outside master could not complete (it
        holds NaN where a component had not yet stepped), recorded as it is."""
        if check:
            self.check_finite(t, values)
        self.error0 = self._formation_error(values)

    def check_finite(self, t: float, values: np.ndarray) -> None:
        if not np.isfinite(values).all():
            i = int(np.argmin(np.isfinite(values)))
            raise Diverged(t, self.columns[i], float(values[i]), "not a finite number")

    def check(self, k: int, t: float, values: np.ndarray) -> None:
        """Raise :class:`Diverged` if a bound is passed at communication point ``k`` (time ``t``)."""
        # every value finite: so is their sum, unless a value is not (or the sum overflows, for values near 1e308:
        # then the exact check decides); one reduction instead of isfinite's array and its all()
        idx = self.finite_idx
        if idx is None:
            if not math.isfinite(values.sum()):
                self.check_finite(t, values)
        elif self.alarm[0] or (len(idx) and not math.isfinite(values.take(idx).sum())):
            self.check_finite(t, values)
        if k % self.every:
            return
        b = self.bounds
        if self.chains:
            err = self._formation_error(values)
            rise = [e - e0 for e, e0 in zip(err, self.error0)]
            worst = max(range(len(rise)), key=rise.__getitem__)
            if err[worst] > self.error0[worst] + b.formation_error_rise:
                raise Diverged(t, f"formation error of {self.chains[worst]['plant']}", float(err[worst]),
                               f"initial {self.error0[worst]:.3g} m + bound {b.formation_error_rise:g} m")
        if len(self.tau_idx):
            since, worst, held_worst = self.over_since, -1, -1.0
            for i, (tau, limit) in enumerate(zip(values.take(self.tau_idx).tolist(), self.tau_limit)):
                if abs(tau) > limit:
                    if since[i] is None:
                        since[i] = t
                    if t - since[i] > held_worst:
                        worst, held_worst = i, t - since[i]
                else:
                    since[i] = None
            if worst >= 0 and held_worst >= b.torque_duration:
                tau = float(values[self.tau_idx[worst]])
                raise Diverged(t, self.columns[self.tau_idx[worst]], tau,
                               f"|tau| above {b.torque_factor:g} x tau_max = {self.tau_limit[worst]:g} N m for "
                               f"{b.torque_duration:g} s")
