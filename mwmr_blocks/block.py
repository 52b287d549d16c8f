"""The protocol shared by every block (plant, leader, MPC, wheel controller).

A block is a discrete-time system with explicit state::

    state = block.initial_state()
    outputs = block.initial_outputs(state, t0)        # outputs at the start time
    state, outputs = block.step(t, state, inputs, dt) # advance from t to t + dt

``inputs`` and ``outputs`` are dicts of flat scalar names (``x``, ``w1``, ``tau3`` ...).  ``state`` is a
dict of numpy arrays holding *all* memory of the block, so that saving and restoring it reproduces a
run bit for bit.  No block keeps mutable memory outside its state (solver objects are caches that are
re-seeded from the state on every call).  The outputs returned by ``step`` are the outputs at
``t + dt``; none of them depends on the inputs of the same instant (samplers hold what they computed
from the inputs at ``t``), so coupled blocks never form an algebraic loop.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

State = dict[str, np.ndarray]


def names(prefix: str, count: int, start: int = 1, sep: str = "") -> tuple[str, ...]:
    """``names('w', 4) == ('w1', 'w2', 'w3', 'w4')``."""
    return tuple(f"{prefix}{sep}{i}" for i in range(start, start + count))


def vector(values: Mapping[str, float], keys: Sequence[str]) -> np.ndarray:
    """The entries ``keys`` of ``values`` as a float vector."""
    return np.array([values[k] for k in keys], dtype=float)


def scatter(out: dict, keys: Sequence[str], vec) -> None:
    """Write the entries of ``vec`` into ``out`` under ``keys`` as Python floats."""
    out.update(zip(keys, np.asarray(vec, dtype=float).tolist()))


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


def state_to_json(state: State) -> dict:
    """JSON-safe copy of a state (floats round-trip exactly through ``repr``)."""
    return {k: np.asarray(v).tolist() for k, v in state.items()}


def state_from_json(data: Mapping) -> State:
    return {k: np.array(v, dtype=float) for k, v in data.items()}


class Block:
    """Base class: subclasses set ``inputs``, ``outputs`` and implement the three methods."""

    #: names of the inputs, in a stable order
    inputs: tuple[str, ...] = ()
    #: names of the outputs, in a stable order
    outputs: tuple[str, ...] = ()

    def initial_state(self) -> State:  # pragma: no cover - interface
        raise NotImplementedError

    def initial_outputs(self, state: State, t: float = 0.0) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    def step(self, t: float, state: State, inputs: Mapping[str, float], dt: float) -> tuple[State, dict]:
        raise NotImplementedError  # pragma: no cover - interface

    def _check_step(self, inputs: Mapping[str, float], dt: float) -> None:
        check_finite(inputs, self.inputs)
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"step size dt = {dt!r} is invalid: must be a positive finite number")
