"""The ``fmpy`` engine: every component is an instance of its FMU (FMI 2.0 co-simulation through FMPy's
``FMU2Slave``, :mod:`orchestration.loop.fmu`), stepped by our own loop (:mod:`.components`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestration.loop.engines.base import NUMERICAL_ERRORS, StepFailure
from orchestration.loop.engines.components import ComponentEngine, Runtime
from orchestration.loop.fmu import ComponentError, FMUArchive, FMUComponent


class FMPyRuntime(Runtime):
    """A component as an FMU instance."""

    def __init__(self, component, options: dict):
        super().__init__()
        archive = options["archives"][component.fmu]
        self.name = component.name
        self.c = FMUComponent(archive, component.name)
        md_vars = archive.variables
        self.inputs = [v.name for v in archive.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in archive.md.modelVariables if v.causality == "output"]
        self.in_vrs = [md_vars[n].valueReference for n in self.inputs]
        # Real outputs are read first, Integer ones after; `order` puts them back in the outputs' order
        reals = [n for n in self.outputs if md_vars[n].type == "Real"]
        ints = [n for n in self.outputs if md_vars[n].type == "Integer"]
        self.out_vrs = [md_vars[n].valueReference for n in reals]
        self.int_vrs = [md_vars[n].valueReference for n in ints]
        read = reals + ints
        order = np.array([read.index(n) for n in self.outputs], dtype=int)
        self.order = None if np.array_equal(order, np.arange(len(order))) else order
        self.parameters = dict(component.parameters)
        self.initialized = False
        self.outputs_checked = archive.checks_outputs

    def input_buffer(self) -> np.ndarray | None:
        return self.c.input_buffer() if self.initialized else None

    def _failure(self, call: str, exc: Exception) -> StepFailure:
        if isinstance(exc, ComponentError):
            last = exc.messages[-1] if exc.messages else ""
            # (the FMU's log names the Python exception: "fmi2DoStep: OverflowError: ...")
            numerical = any(f" {e.__name__}:" in f" {last}" or f": {e.__name__}:" in last for e in NUMERICAL_ERRORS)
            return StepFailure(self.name, exc.call, exc.time, f"status {exc.status}" + (f": {last}" if last else ""),
                               numerical=numerical)
        return StepFailure(self.name, call, self.c.time, str(exc))

    def _guard(self, call, fn, *args):
        try:
            return fn(*args)
        except (ComponentError, KeyError) as exc:
            raise self._failure(call, exc) from None

    def initialize(self, t0: float) -> np.ndarray:
        self._guard("fmi2Instantiate", self.c.instantiate)
        self._guard("fmi2SetupExperiment", self.c.setup, t0)
        self._guard("fmi2EnterInitializationMode", self.c.enter_initialization)
        self._guard("fmi2SetReal/Integer/String", self.c.set_parameters, self.parameters)
        self._guard("fmi2ExitInitializationMode", self.c.exit_initialization)
        self.initialized = True
        self.c.bind_step(self.in_vrs, self.out_vrs, self.int_vrs)
        values = [*self._guard("fmi2GetReal", self.c.get_real, self.out_vrs),
                  *self._guard("fmi2GetInteger", self.c.get_integer, self.int_vrs)]
        out = np.array(values, dtype=float)
        return out if self.order is None else out[self.order]

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        seen = self.c._n_logged
        try:
            out = self.c.step(t, h, inputs)
            if self.c._n_logged != seen:
                self._note(t, seen)
        except ComponentError as exc:
            # an output that is not finite: the FMU refused the step (fmi2Error) and holds the values for
            # diagnostics; handed to the loop, its divergence monitor names the signal (status "diverged")
            out = self.c.diagnostic_outputs() if exc.call == "fmi2DoStep" else None
            if out is None or np.all(np.isfinite(out)):
                raise self._failure("fmi2DoStep", exc) from None
            if self.alarm is not None:
                self.alarm[0] = True  # the loop checks every column of this communication point
        return out if self.order is None else out[self.order]

    def _note(self, t: float, seen: int) -> None:
        new = self.c.messages[max(len(self.c.messages) - (self.c._n_logged - seen), 0):]
        for m in new:
            if m.startswith("[WARNING]"):  # the FMU's warnings (a failed QP's reason, say)
                self.note(t, m[len("[WARNING] "):])

    def close(self) -> None:
        try:
            if self.initialized:
                self.c.terminate()
        except Exception:
            pass
        finally:
            self.c.free()


def prepare_archives(system, fmu_dir: Path | str | None, workdir: Path | None = None) -> dict:
    """Build missing or stale FMUs in ``fmu_dir`` and extract the ones the system uses."""
    from fmus.build import BuildInterrupted, ensure_built
    from orchestration import interrupt
    from orchestration.results.status import Interrupted

    try:  # a Ctrl-C while the FMUs are built (inside stop_on_signals: a flag) stops the build between its stages
        paths = ensure_built(fmu_dir, should_stop=interrupt.pending)
    except BuildInterrupted as exc:
        raise Interrupted(exc.signum, system.start_time) from None
    archives: dict = {}
    try:
        for fmu in sorted({c.fmu for c in system.components}):
            archives[fmu] = FMUArchive(paths[fmu], workdir)
    except BaseException:  # a corrupt one (FMUArchiveError names it): the others extracted so far go too
        for a in archives.values():
            a.cleanup()
        raise
    return archives


class FMPyEngine(ComponentEngine):
    """The components as FMU instances; extracts (and removes at close) the archives unless given them."""

    def __init__(self, system, fmu_dir=None, archives=None, zero_initial_inputs: bool = False, workdir=None):
        self.own = archives is None
        self.archives = prepare_archives(system, fmu_dir, workdir) if self.own else archives
        super().__init__("fmpy", system, FMPyRuntime, {"archives": self.archives}, zero_initial_inputs)

    def _cleanup(self) -> None:
        if self.own:
            for a in self.archives.values():
                a.cleanup()

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._cleanup()


engine = FMPyEngine
