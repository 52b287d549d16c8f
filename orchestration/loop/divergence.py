"""Divergence is a failure with a name: the bounds a run is held to while it runs.

A run stops with status ``diverged`` (time, quantity, value) when any recorded signal becomes NaN or
infinite (checked at every communication point), or, checked at least every :data:`CHECK_PERIOD` seconds of
simulated time (every communication point when the base step is longer), when a follower's formation error (Eq. (14) from the leader's and the follower's poses) exceeds its
initial value by more than ``formation_error_rise``, or when a commanded torque stays above
``torque_factor`` x tau_max (the plant's torque limit) for ``torque_duration``.  The defaults are
:class:`Bounds`'; a system file sets others in its ``[divergence]`` table.
"""

from __future__ import annotations

import math

import numpy as np

from mwmr_blocks import metrics as M
from mwmr_blocks.controllers import TAU
from mwmr_blocks.formation import relative_state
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

    def __init__(self, system, columns: list[str], bounds: Bounds | None = None):
        self.bounds = bounds or Bounds()
        self.every = check_every(system.step)
        self.columns = columns
        index = {c: i for i, c in enumerate(columns)}
        self.chains = [f for f in followers(system) if f["leader"] and f["plant"] and f["mpc"]
                       and f"{f['leader']}.{POSE[0]}" in index and f"{f['plant']}.{POSE[0]}" in index]
        pose = lambda inst: [index[f"{inst}.{v}"] for v in POSE]  # noqa: E731
        self.leader_idx = np.array([pose(f["leader"]) for f in self.chains], dtype=int).reshape(-1, 3)
        self.plant_idx = np.array([pose(f["plant"]) for f in self.chains], dtype=int).reshape(-1, 3)
        params = {c.name: c.parameters for c in system.components}
        self.offset = np.array([formation_offset(params, f["mpc"]) for f in self.chains], dtype=float).reshape(-1, 2)
        ctrls = [f for f in followers(system) if f["plant"] and f"{f['ctrl']}.{TAU[0]}" in index]
        self.tau_idx = np.array([index[f"{f['ctrl']}.{tau}"] for f in ctrls for tau in TAU], dtype=int)
        plants = {f["plant"]: system.component(f["plant"]).params()["robot"] for f in ctrls}
        tau_max = [plants[f["plant"]].tau_max for f in ctrls for _ in TAU]
        self.tau_limit = self.bounds.torque_factor * np.array(tau_max, dtype=float)
        self.over_since = np.full(len(self.tau_idx), np.nan)
        self.error0: np.ndarray | None = None

    def _formation_error(self, values: np.ndarray) -> np.ndarray:
        """Eq. (14): every follower's position in its leader's frame, its distance from the desired offset."""
        lx, ly, _ = relative_state(values[self.leader_idx].T, values[self.plant_idx].T)  # one column each
        return M.formation_error(np.column_stack([lx, ly]), self.offset.T)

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
        self.check_finite(t, values)
        if k % self.every:
            return
        b = self.bounds
        if len(self.chains):
            err = self._formation_error(values)
            worst = int(np.argmax(err - self.error0))
            if err[worst] > self.error0[worst] + b.formation_error_rise:
                raise Diverged(t, f"formation error of {self.chains[worst]['plant']}", float(err[worst]),
                               f"initial {self.error0[worst]:.3g} m + bound {b.formation_error_rise:g} m")
        if len(self.tau_idx):
            tau = values[self.tau_idx]
            over = np.abs(tau) > self.tau_limit
            self.over_since = np.where(over, np.where(np.isnan(self.over_since), t, self.over_since), np.nan)
            held = np.where(over, t - self.over_since, -1.0)
            i = int(np.argmax(held))
            if held[i] >= b.torque_duration:
                raise Diverged(t, self.columns[self.tau_idx[i]], float(tau[i]),
                               f"|tau| above {b.torque_factor:g} x tau_max = {self.tau_limit[i]:g} N m for "
                               f"{b.torque_duration:g} s")
