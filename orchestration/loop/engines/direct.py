"""The ``direct`` engine: every component is its :mod:`mwmr_blocks` block in-process, built from the same
parameters by the same model table as the FMU (:mod:`fmus.models`); equal results prove that the FMI layer
adds no math."""

from __future__ import annotations

import numpy as np

from orchestration.loop.engines.base import NUMERICAL_ERRORS, StepFailure
from orchestration.loop.engines.components import ComponentEngine, Runtime


class DirectRuntime(Runtime):
    """A component as its block, in-process."""

    def __init__(self, component, options: dict):
        from fmus.models import model

        super().__init__()
        self.name = component.name
        self.model = model(component.fmu)
        self.inputs = list(self.model.block.inputs)
        self.outputs = list(self.model.block.outputs)
        self.parameters = dict(component.parameters)
        self.block = None
        self.state = None

    def initialize(self, t0: float) -> np.ndarray:
        try:
            self.block = self.model.block_from_values(self.parameters)
        except ValueError as exc:
            raise StepFailure(self.name, "initialize", t0, str(exc)) from None
        self.state = self.block.initial_state()
        out = self.block.initial_outputs(self.state, t0)
        self._step = self.block.step_values
        return np.array([out[n] for n in self.outputs])

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        try:
            self.state, out, note = self._step(t, self.state, inputs.tolist(), h)
        except NUMERICAL_ERRORS as exc:
            raise StepFailure(self.name, "step", t, f"{type(exc).__name__}: {exc}", numerical=True) from None
        except Exception as exc:
            raise StepFailure(self.name, "step", t, str(exc)) from None
        if note is not None:  # the block's diagnostic (a failed QP's reason, say)
            self.note(t, note)
        return np.array(out)

    def close(self) -> None:
        pass


def engine(system, fmu_dir=None, archives=None, zero_initial_inputs: bool = False, workdir=None) -> ComponentEngine:
    return ComponentEngine("direct", system, DirectRuntime, {}, zero_initial_inputs)
