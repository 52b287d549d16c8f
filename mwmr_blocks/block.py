"""The protocol shared by every block (plant, leader, MPC, wheel controller).

A block is a discrete-time system with explicit state::

    state = block.initial_state()
    outputs = block.initial_outputs(state, t0)                 # outputs at the start time, by name
    state, outputs = block.step(t, state, inputs, dt)          # advance from t to t + dt, by name
    state, values, note = block.step_values(t, state, u, dt)   # the same on values in block order

``step_values`` is the one entry point: it checks the inputs (finite, named when not) and the step, then
calls the block's ``update``; ``step`` is its by-name form (dicts of flat scalar names ``x``, ``w1``,
``tau3`` ...).  ``values`` are the outputs at ``t + dt`` in the order of ``block.outputs``; ``note`` is None or
a diagnostic for the host (why a QP failed, say), which comes back from the step, never from an attribute.
``state`` holds *all* memory of the block, so that saving and restoring it reproduces a run bit for bit: a
flat tuple of floats for the blocks with a fixed layout (leader, plant, wheel controller: ``state_layout``
names its parts, :meth:`Block.state_dict` shows it by name), a dict for the MPC (tuples and floats, and the
warm start's arrays, which have a variable length; restored from JSON every entry is an array, which the MPC
reads alike).  No block keeps mutable memory outside its state (solver objects are caches whose answer depends
only on their arguments; so is the last step size a block accepted).  No output depends on the inputs of the
same instant (samplers hold what they computed from the inputs at ``t``), so coupled blocks never form an
algebraic loop.

The arithmetic inside ``update`` is plain Python floats (the blocks work on 3- and 4-vectors, where numpy's
per-call overhead is most of the cost); the numpy formulations of the same equations are the tests' oracle.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

#: A block's state: a flat tuple of floats (a fixed layout, ``Block.state_layout``) or a dict (the MPC's).
State = "tuple[float, ...] | dict[str, np.ndarray]"
#: What ``update`` returns: the new state, the outputs in block order, a note for the host (or None).
StepOut = tuple[State, Sequence[float], "str | None"]


def names(prefix: str, count: int, start: int = 1, sep: str = "") -> tuple[str, ...]:
    """``names('w', 4) == ('w1', 'w2', 'w3', 'w4')``."""
    return tuple(f"{prefix}{sep}{i}" for i in range(start, start + count))


def check_finite(inputs: Mapping[str, float], keys: Sequence[str]) -> None:
    """Raise ValueError naming the first input in ``keys`` that is missing, NaN or infinite."""
    try:
        if all(map(math.isfinite, (inputs[k] for k in keys))):
            return
    except (KeyError, TypeError):
        pass
    for k in keys:  # find and name the culprit
        if k not in inputs:
            raise ValueError(f"input {k!r} is missing")
        v = inputs[k]
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
            raise ValueError(f"input {k} = {v!r} is invalid: must be a finite number")


def state_to_json(state: State) -> "dict | list":
    """JSON-safe copy of a state (floats round-trip exactly through ``repr``): a list for a flat state, a dict of
    lists for a dict of arrays."""
    if isinstance(state, tuple):
        return [float(v) for v in state]
    return {k: np.asarray(v).tolist() for k, v in state.items()}


def state_from_json(data: "Mapping | Sequence") -> State:
    """The state :func:`state_to_json` made (a list: a flat state; a dict: a dict of arrays)."""
    if isinstance(data, Mapping):
        return {k: np.array(v, dtype=float) for k, v in data.items()}
    values = tuple(float(v) for v in data)
    if not all(map(math.isfinite, values)):
        raise ValueError("a state holds a value that is not finite")
    return values


class Block:
    """Base class: subclasses set ``inputs`` and ``outputs`` and implement ``initial_state``,
    ``initial_outputs`` and ``update``."""

    #: names of the inputs, in a stable order
    inputs: tuple[str, ...] = ()
    #: names of the outputs, in a stable order
    outputs: tuple[str, ...] = ()
    #: the parts of a flat state, ``(name, length)`` in order (empty: the state is a dict of arrays)
    state_layout: tuple[tuple[str, int], ...] = ()
    #: the step size last accepted by :meth:`check_step` (a cache: the rule depends on the step and the
    #: parameters only)
    _checked_dt: float | None = None

    def initial_state(self) -> State:  # pragma: no cover - interface
        raise NotImplementedError

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        """Advance from ``t`` to ``t + dt`` on checked inputs ``u`` (floats, in the order of ``inputs``)."""
        raise NotImplementedError  # pragma: no cover - interface

    def step_values(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        """The one entry point: check ``u`` (finite numbers, one per input) and ``dt``, then :meth:`update`."""
        try:
            # (a Python float equal to the step size accepted last: its rule holds; anything else is checked)
            ok = (len(u) == len(self.inputs) and all(map(math.isfinite, u)) and type(dt) is float
                  and dt == self._checked_dt)
        except TypeError:
            ok = False
        if not ok:
            self._check_call(u, dt)
        return self.update(t, state, u, dt)

    def _check_call(self, u: Sequence[float], dt: float) -> None:
        """Raise the ValueError that names what is wrong with ``u`` or ``dt``; else accept ``dt`` (cached)."""
        try:
            ok = len(u) == len(self.inputs) and all(map(math.isfinite, u))
        except TypeError:
            ok = False
        if not ok:
            check_finite(dict(zip(self.inputs, u)), self.inputs)  # raises, naming the input
            raise ValueError(f"inputs {list(u)!r} are invalid: expected {len(self.inputs)} finite numbers "
                             f"({', '.join(self.inputs)})")
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"step size dt = {dt!r} is invalid: must be a positive finite number")
        self.check_step(dt)
        self._checked_dt = dt

    def state_dict(self, state: State) -> dict[str, np.ndarray]:
        """A flat state by name (``state_layout``), as numpy arrays; a dict state as it is."""
        if not isinstance(state, tuple):
            return dict(state)
        out, i = {}, 0
        for name, n in self.state_layout:
            out[name] = np.array(state[i:i + n])
            i += n
        return out

    def state_from_dict(self, parts: Mapping[str, Sequence[float]]) -> State:
        """The flat state of the parts by name (every part of ``state_layout``, of its length)."""
        if not self.state_layout:
            return {k: np.array(v, dtype=float) for k, v in parts.items()}
        values: list[float] = []
        for name, n in self.state_layout:
            v = np.ravel(np.asarray(parts[name], dtype=float)).tolist()
            if len(v) != n:
                raise ValueError(f"state part {name} has {len(v)} values, expected {n}")
            values.extend(v)
        return tuple(values)

    def check_step(self, dt: float) -> None:
        """The block's own rule on its communication step ``dt`` (a ValueError that says why); none here.
        :meth:`step_values` applies it at every step, and system validation before a run."""

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        """:meth:`step_values` by name: ``inputs`` and the returned outputs are dicts."""
        check_finite(inputs, self.inputs)
        new, values, _ = self.step_values(t, state, [float(inputs[k]) for k in self.inputs], dt)
        return new, dict(zip(self.outputs, values))


class Sampler(Block):
    """A block that samples its inputs at a call, computes its outputs there and holds them (state ``held``)
    until its next sample; so none of its outputs depends on the inputs of the same instant.

    ``period``: None samples at every call; a period ``Ts`` samples at the first call (time ``t0``) and at the
    times ``t0 + n Ts`` after it, by time, holding between: state ``t0``, ``n`` (the samples taken) and ``dt``, the
    communication step of its first call, which every later call must keep (``dt`` divides ``Ts``; a sampler with
    a period takes no varying step: its FMU declares canHandleVariableCommunicationStepSize = false, and a step
    that differs from the first is refused, naming both).  Subclasses implement ``initial_sampler_state`` and
    ``sample``."""

    #: sampling period, s (None: every call)
    period: float | None = None
    #: Relative tolerance on ``period / dt`` being a whole number.
    DT_RTOL = 1e-9

    def initial_sampler_state(self) -> State:  # pragma: no cover - interface
        raise NotImplementedError

    def sample(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        """The outputs computed at a sample (held from ``t`` on) and the state after ``[t, t + dt)``."""
        raise NotImplementedError  # pragma: no cover - interface

    def initial_state(self) -> State:
        state = self.initial_sampler_state()
        state["held"] = (0.0,) * len(self.outputs)  # (tuples and floats; a state restored from JSON holds arrays)
        if self.period is not None:
            state.update(t0=0.0, n=0.0, dt=0.0)  # (no sample yet: n = 0)
        return state

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:
        return dict(zip(self.outputs, map(float, state["held"])))

    def check_step(self, dt: float) -> None:
        """``dt`` must divide the sampling period (Ts / dt a whole number)."""
        if self.period is not None:
            ratio = self.period / dt
            r = round(ratio)
            if r < 1 or not math.isclose(ratio, r, rel_tol=self.DT_RTOL):
                raise ValueError(f"step size dt = {dt!r} is invalid: it must divide the sampling period Ts = "
                                 f"{self.period!r} s (Ts / dt a whole number)")

    def update(self, t: float, state: State, u: Sequence[float], dt: float) -> StepOut:
        if self.period is None:
            new, values, note = self.sample(t, state, u, dt)
        else:
            first, n = float(state["dt"]), float(state["n"])
            if first and not math.isclose(dt, first, rel_tol=self.DT_RTOL):
                raise ValueError(f"step size dt = {dt!r} is invalid: it differs from this sampler's first step "
                                 f"{first!r} s (its communication step is fixed: canHandleVariableCommunicationStepSize "
                                 f"= false)")
            t0 = float(state["t0"]) if n else t
            if n and t < t0 + n * self.period - 0.5 * dt:  # between two samples (by time): hold
                return state, [float(v) for v in state["held"]], None
            new, values, note = self.sample(t, state, u, dt)
            new.update(t0=t0, n=n + 1.0, dt=first or float(dt))
        new["held"] = tuple(values)
        return new, values, note
