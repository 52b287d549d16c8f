"""The engine of our own master: every component as a runtime (its FMU instance or its block), stepped in a
fixed-step multi-rate loop with Gauss-Seidel, Jacobi or jacobi-early coupling.

Time is ``t_k = t0 + k h`` (never accumulated).  A component whose step is ``r h`` steps at every r-th
communication point and holds its outputs in between.  Gauss-Seidel steps the components in order on the
freshest values and publishes each one's outputs at once; Jacobi steps all on the values of the previous
communication point and publishes a component's outputs at the end of its step (``t + r h``), as libcosim
does; jacobi-early publishes them after the base step in which they were computed, as ecos does.
"""

from __future__ import annotations

import numpy as np

from orchestration.loop.engines.base import Engine


class Runtime:
    """One component: ``name``, ``inputs``, ``outputs``; ``initialize(t0)`` returns the outputs at ``t0``,
    ``step(t, h, inputs)`` the outputs at ``t + h`` (arrays in the order of ``outputs``), ``close()`` never
    raises.  Failures are :class:`~orchestration.loop.engines.base.StepFailure`."""

    name: str
    inputs: list[str]
    outputs: list[str]
    #: the outputs of an accepted step are always finite (the component checks them itself); a step whose outputs
    #: are not is then reported by setting ``alarm[0]`` (the engine's, shared), so that the loop checks them all
    outputs_checked: bool = False
    alarm: list | None = None

    def __init__(self):
        #: what the component reported while stepping (a failed QP's reason, say): the first :data:`MAX_NOTES`
        #: as (t, text), and how many in all
        self.notes: list[tuple[float, str]] = []
        self.n_notes = 0

    def initialize(self, t0: float) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def input_buffer(self) -> np.ndarray | None:
        """After ``initialize``: an array of the inputs' length that ``step`` reads its inputs from when it is given
        this very array (the FMU's bound input buffer), or None."""
        return None

    def note(self, t: float, text: str) -> None:
        """Keep ``text``, reported while stepping at ``t`` (see ``notes``)."""
        self.n_notes += 1
        if len(self.notes) < MAX_NOTES:
            self.notes.append((t, text))


#: Notes kept per component.
MAX_NOTES = 100


class ComponentEngine(Engine):
    """The system's components as runtimes of ``runtime_cls`` (``runtime_cls(component, options)``)."""

    def __init__(self, name: str, system, runtime_cls, options: dict, zero_initial_inputs: bool = False):
        self.name, self.system = name, system
        self.runtime_cls, self.options = runtime_cls, options
        self.zero_initial_inputs = zero_initial_inputs
        self.runtimes = []

    def open(self) -> None:
        system, runtime_cls, options = self.system, self.runtime_cls, self.options
        self.order = system.step_order()
        for c in self.order:  # (on a failure, close() frees the ones made)
            self.runtimes.append(runtime_cls(c, options))
        rts = self.runtimes
        index = {rt.name: i for i, rt in enumerate(rts)}
        self.offsets = np.cumsum([0] + [len(rt.outputs) for rt in rts])
        self.slices = [slice(int(self.offsets[i]), int(self.offsets[i + 1])) for i in range(len(rts))]
        self.columns = [f"{rt.name}.{o}" for rt in rts for o in rt.outputs]
        # wiring: for each runtime, (positions of its connected inputs, positions in the value vector)
        self.wiring = []
        for rt in rts:
            dst_pos, src_pos = [], []
            for conn in system.connections:
                if conn.dst == rt.name:
                    dst_pos.append(rt.inputs.index(conn.dst_var))
                    src = index[conn.src]
                    src_pos.append(self.offsets[src] + rts[src].outputs.index(conn.src_var))
            self.wiring.append((np.array(dst_pos, dtype=int), np.array(src_pos, dtype=int)))
        self.ratios = [system.ratio(c) for c in self.order]
        self.inputs = []
        for c, rt in zip(self.order, rts):
            vec = np.zeros(len(rt.inputs))
            for name, value in c.inputs.items():  # constant inputs (the others are connected)
                vec[rt.inputs.index(name)] = value
            self.inputs.append(vec)
        self.values = np.empty(len(self.columns))
        # the columns the loop checks for finiteness at every communication point: those of the components that do
        # not check their own outputs (a component that does raises the shared alarm when a step's are not)
        self.alarm = [False]
        for rt in rts:
            rt.alarm = self.alarm
        unchecked = [j for rt, sl in zip(rts, self.slices) if not rt.outputs_checked for j in range(sl.start, sl.stop)]
        self.finite_idx = None if len(unchecked) == len(self.columns) else np.array(unchecked, dtype=int)  # None: all
        self.jacobi = system.coupling in ("jacobi", "jacobi-early")
        self.early = system.coupling == "jacobi-early"
        self.pending: list = [None] * len(rts)
        # per runtime, what one base step needs, bound once: (ratio, step, slice, input vector, wiring)
        self._plan = [(r, rt.step, sl, vec, dst, src) for r, rt, sl, vec, (dst, src)
                      in zip(self.ratios, rts, self.slices, self.inputs, self.wiring)]

    def start(self) -> np.ndarray:
        t0 = self.system.start_time
        for i, (rt, sl) in enumerate(zip(self.runtimes, self.slices)):
            self.values[sl] = rt.initialize(t0)
            buffer = rt.input_buffer()
            if buffer is not None:  # the engine gathers the inputs into the runtime's own buffer: one copy less
                buffer[:] = self.inputs[i]  # (the constant inputs)
                self.inputs[i] = buffer
                r, step, sl_, _, dst, src = self._plan[i]
                self._plan[i] = (r, step, sl_, buffer, dst, src)
        return self.values

    def advance(self, k: int) -> np.ndarray:
        t = self.system.start_time + k * self.system.step
        h = self.system.step
        values = self.values
        jacobi = self.jacobi
        source = values.copy() if jacobi else values
        feed = k or not self.zero_initial_inputs
        for i, (r, step, sl, vec, dst, src) in enumerate(self._plan):
            if k % r:
                continue
            if feed:
                vec[dst] = source[src]
            out = step(t, r * h, vec)
            if jacobi:
                self.pending[i] = out.copy()  # (a runtime may hand back a buffer it reuses)
            else:
                values[sl] = out
        if jacobi:
            for i, (r, _, sl, *_rest) in enumerate(self._plan):
                out = self.pending[i]
                if out is not None and (self.early or (k + 1) % r == 0):
                    values[sl] = out
                    self.pending[i] = None
        return values

    def warnings(self) -> dict:
        """What the components reported while stepping (the block's notes; an FMU's logged warnings): how many,
        and the first :data:`WARNINGS_KEPT` by time with the component."""
        first = sorted(((t, rt.name, text) for rt in self.runtimes for t, text in rt.notes),
                       key=lambda w: w[0])[:WARNINGS_KEPT]
        return {"count": sum(rt.n_notes for rt in self.runtimes),
                "first": [{"time": t, "component": name, "message": text} for t, name, text in first]}

    def close(self) -> None:
        for rt in self.runtimes:
            rt.close()


#: Warnings a run records with their time and component (the others are counted).
WARNINGS_KEPT = 10
