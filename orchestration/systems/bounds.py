"""What counts as divergence in a system (its ``[divergence]`` table): the bounds the loop's monitor
(:mod:`orchestration.loop.divergence`) holds a run to."""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Bounds:
    """What counts as divergence; every field in SI units."""

    #: m: a follower's formation error may exceed its initial value by this much.
    formation_error_rise: float = 1.0
    #: a commanded torque above this many times the plant's tau_max ...
    torque_factor: float = 100.0
    #: s: ... for this long is divergence.
    torque_duration: float = 1.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"divergence.{f.name} = {v!r} is invalid: must be a positive finite number")
