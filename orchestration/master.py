"""The co-simulation master: a fixed-step, multi-rate loop over a :class:`~orchestration.system.System`.

Engines run the same system description:

- ``fmpy``: every component is an instance of its FMU, driven through ``fmpy.fmi2.FMU2Slave``;
- ``direct``: every component is its :mod:`mwmr_blocks` block in-process, built from the same parameters by
  the same adapter mapping (no FMU); equal results prove that the adapters add no math;
- ``libcosim``: the system exported as SSP and run by OSP libcosim (:func:`run_libcosim`; Jacobi only).

Time is ``t_k = t0 + k h`` (never accumulated).  A component whose step is ``r h`` steps at every r-th
communication point and holds its outputs in between.  Gauss-Seidel (the default) steps the components in
order on the freshest values and publishes each one's outputs at once; Jacobi steps all on the values of the
previous communication point and publishes a component's outputs at the end of its step (``t + r h``), as
libcosim does.  Outputs of every component are recorded at every
communication point.  On a failure the run stops, keeps the rows it has, and its status names the
component, the call and the time; every instance is terminated and freed in all cases.
"""

from __future__ import annotations

import os
import signal
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import interrupt
from .divergence import Diverged, Monitor
from .progress import Progress
from .record import Record, WriterError
from .results import MetricsAccumulator
from .system import COUPLINGS, System, SystemError_, interface, record_width, validate

ENGINES = ("fmpy", "direct", "libcosim", "ecos")
#: libcosim counts time in integer nanoseconds.
NS = 1_000_000_000
#: Samples requested from libcosim's time-series observer when reading the initial outputs.
LIBCOSIM_SAMPLE_WINDOW = 10_000


class StepFailure(RuntimeError):
    """A component failed: which one, in which call, at what time, and why."""

    def __init__(self, component: str, call: str, time: float | None, message: str):
        self.component, self.call, self.time, self.message = component, call, time, message
        where = "" if time is None else f" at t = {time:.6g} s"
        super().__init__(f"{component}: {call}{where}: {message}")


class Interrupted(RuntimeError):
    def __init__(self, signum: int, time: float):
        self.signum, self.time = signum, time
        super().__init__(f"interrupted by {signal.Signals(signum).name} at t = {time:.6g} s")


#: The kinds of run status: ``ok`` (ran to the stop time), ``failed`` (a component failed), ``diverged`` (a
#: signal became non-finite or passed a divergence bound), ``interrupted`` (SIGINT/SIGTERM).
STATUSES = ("ok", "failed", "diverged", "interrupted")


def failure_status(exc: BaseException) -> dict[str, Any]:
    """The run status of a run that stopped early: its kind (:data:`STATUSES`), component, call, time and
    message (None where unknown)."""
    if isinstance(exc, StepFailure):
        return {"ok": False, "status": "failed", "component": exc.component, "call": exc.call, "time": exc.time,
                "message": exc.message}
    if isinstance(exc, Diverged):
        return {"ok": False, "status": "diverged", "component": exc.quantity.split(".")[0], "call": None,
                "time": exc.time, "quantity": exc.quantity, "value": exc.value, "message": f"diverged: {exc}"}
    if isinstance(exc, Interrupted):
        return {"ok": False, "status": "interrupted", "component": None, "call": None, "time": exc.time,
                "signal": signal.Signals(exc.signum).name, "message": str(exc)}
    return {"ok": False, "status": "failed", "component": None, "call": None, "time": None,
            "message": f"{type(exc).__name__}: {exc}"}


# ------------------------------------------------------------------------------------------------
class DirectRuntime:
    """A component as its block, in-process."""

    def __init__(self, component, engine_options: dict):
        from fmus.models import model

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
        return np.array([out[n] for n in self.outputs])

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        try:
            self.state, out, note = self.block.step_values(t, self.state, inputs.tolist(), h)
        except Exception as exc:
            raise StepFailure(self.name, "step", t, str(exc)) from None
        return np.array(out)

    def close(self) -> None:
        pass


class FMPyRuntime:
    """A component as an FMU instance (FMI 2.0 co-simulation through FMPy)."""

    def __init__(self, component, engine_options: dict):
        from .fmu import FMUComponent

        archive = engine_options["archives"][component.fmu]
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
        self.order = np.array([read.index(n) for n in self.outputs], dtype=int)
        self.parameters = dict(component.parameters)
        self.initialized = False

    def _guard(self, call, fn, *args):
        from .fmu import ComponentError

        try:
            return fn(*args)
        except ComponentError as exc:
            raise StepFailure(self.name, exc.call, exc.time, f"status {exc.status}"
                              + (f": {exc.messages[-1]}" if exc.messages else "")) from None
        except KeyError as exc:
            raise StepFailure(self.name, call, self.c.time, str(exc)) from None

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
        return np.array(values, dtype=float)[self.order]

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        return self._guard("fmi2DoStep", self.c.step, t, h, inputs)[self.order]

    def close(self) -> None:
        try:
            if self.initialized:
                self.c.terminate()
        except Exception:
            pass
        finally:
            self.c.free()


# ------------------------------------------------------------------------------------------------
@dataclass
class RunResult:
    """Recorded outputs (``data[:, 0]`` is time) with the run's status."""

    system: System
    engine: str
    columns: list[str]
    data: np.ndarray
    status: dict[str, Any]
    wall_time: float
    parameters: dict[str, dict] = field(default_factory=dict)
    #: the metrics accumulated at every communication point while the run went on (None: from ``data``)
    metrics: dict | None = None
    #: the results.csv the run streamed (None: not streamed)
    csv_path: Path | None = None

    @property
    def ok(self) -> bool:
        return self.status.get("ok", False)

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.data[:, 1 + self.columns.index(column)]
        except ValueError:
            raise KeyError(f"no recorded column {column!r}") from None

    def to_structured(self) -> np.ndarray:
        """FMPy-style structured array: ``time`` first, then one field per ``instance.variable``."""
        dtype = [("time", float)] + [(c, float) for c in self.columns]
        out = np.empty(len(self.data), dtype=dtype)
        for i, name in enumerate(["time", *self.columns]):
            out[name] = self.data[:, i]
        return out


def prepare_archives(system: System, fmu_dir: Path | str, workdir: Path | None = None) -> dict:
    """Build missing or stale FMUs in ``fmu_dir`` and extract the ones the system uses."""
    from fmus.build import ensure_built

    from .fmu import FMUArchive

    paths = ensure_built(fmu_dir)
    archives: dict = {}
    try:
        for fmu in sorted({c.fmu for c in system.components}):
            archives[fmu] = FMUArchive(paths[fmu], workdir)
    except BaseException:  # a corrupt one (FMUArchiveError names it): the others extracted so far go too
        for a in archives.values():
            a.cleanup()
        raise
    return archives


#: A run that keeps its record in memory (the API's default) refuses to start when the record would need
#: more than this fraction of the memory available now (the command line streams to disk instead).
MEMORY_FRACTION = 0.5
#: The command line keeps at most about this many rows in memory for the figures (the CSV has them all).
FIGURE_ROWS = 20_000


def _available_memory() -> int:
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not on Linux
        return 1 << 62


def run(system: System, engine: str = "fmpy", fmu_dir: Path | str | None = None, progress: bool | None = None,
        archives: dict | None = None, csv_path: Path | None = None, output_every: int = 1,
        keep_every: int | None = None, zero_initial_inputs: bool = False) -> RunResult:
    """Run ``system`` with ``engine``; never raises for a component failure, a divergence or an interruption
    (see ``RunResult.status``).  The system is validated first (parameter ranges, unconnected inputs): an
    invalid one raises ``SystemError_`` before any FMU is instantiated.

    ``csv_path``: stream ``results.csv`` there while running (every ``output_every``-th communication point
    and the last).  ``keep_every``: keep every so many rows in memory (default ``output_every``; the metrics
    always see every communication point).  ``zero_initial_inputs``: the first step sees every connected
    input at 0 instead of the initial outputs (what hosts that skip the initial exchange do, FMPy's
    ``simulate_ssp`` among them).  Interruption: inside :func:`orchestration.interrupt.stop_on_signals`
    a SIGINT or SIGTERM ends the run at the next communication point with status ``interrupted``."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is invalid: must be one of {', '.join(ENGINES)}")
    if system.coupling not in COUPLINGS:
        raise ValueError(f"coupling = {system.coupling!r} is invalid: must be one of {', '.join(COUPLINGS)}")
    validate(system)
    if engine == "libcosim":
        return run_libcosim(system, fmu_dir, progress)
    if engine == "ecos":
        return run_ecos(system, fmu_dir, progress)
    start = _time.perf_counter()
    t0, h = system.start_time, system.step
    n_steps = int(round((system.stop_time - t0) / h))
    keep_every = output_every if keep_every is None else keep_every
    need = 8 * record_width(system) * (n_steps // keep_every + 2)
    if need > MEMORY_FRACTION * _available_memory():
        raise SystemError_(f"{system.source}: {system.name}: {n_steps} steps would keep {need / 2**30:.1f} GiB in "
                           f"memory; record fewer rows (keep_every, or --output-interval on the command line)")
    order = system.step_order()
    own_archives = engine == "fmpy" and archives is None
    if own_archives:
        archives = prepare_archives(system, fmu_dir)
    runtime_cls = FMPyRuntime if engine == "fmpy" else DirectRuntime
    parameters = {c.name: dict(c.parameters) for c in system.components}
    runtimes = []
    status: dict[str, Any] = {"ok": True, "status": "ok"}
    columns: list[str] = []
    record = None
    acc = None
    bar = None
    k = 0
    try:
        runtimes = [runtime_cls(c, {"archives": archives}) for c in order]
        index = {rt.name: i for i, rt in enumerate(runtimes)}
        offsets = np.cumsum([0] + [len(rt.outputs) for rt in runtimes])
        columns = [f"{rt.name}.{o}" for rt in runtimes for o in rt.outputs]
        # wiring: for each runtime, (positions of its connected inputs, positions in the value vector)
        wiring = []
        for rt in runtimes:
            dst_pos, src_pos = [], []
            for conn in system.connections:
                if conn.dst == rt.name:
                    dst_pos.append(rt.inputs.index(conn.dst_var))
                    src_rt = runtimes[index[conn.src]]
                    src_pos.append(offsets[index[conn.src]] + src_rt.outputs.index(conn.src_var))
            wiring.append((np.array(dst_pos, dtype=int), np.array(src_pos, dtype=int)))
        ratios = [int(round(system.component_step(c) / h)) for c in order]
        acc = MetricsAccumulator(system, columns, parameters)
        record = Record(columns, every=output_every, csv_path=csv_path, accumulator=acc, keep_every=keep_every)
        monitor = Monitor(system, columns, system.divergence)
        values = np.empty(len(columns))
        inputs = []
        for c, rt in zip(order, runtimes):
            vec = np.zeros(len(rt.inputs))
            for name, value in c.inputs.items():  # constant inputs (the others are connected)
                vec[rt.inputs.index(name)] = value
            inputs.append(vec)
        for i, rt in enumerate(runtimes):
            values[offsets[i]:offsets[i + 1]] = rt.initialize(t0)
        record.append(t0, values)
        monitor.start(t0, values)
        jacobi = system.coupling in ("jacobi", "jacobi-early")
        # Jacobi: outputs of a step from t to t + r h are published at t + r h (pending until then, as OSP
        # libcosim does); jacobi-early: at t + h, after the base step in which they were computed (as ecos does)
        early = system.coupling == "jacobi-early"
        pending: list = [None] * len(runtimes)
        bar = Progress(n_steps, system.name, "step", progress)
        for k in range(n_steps):
            signum = interrupt.pending()
            if signum is not None:
                raise Interrupted(signum, t0 + k * h)
            t = t0 + k * h
            source = values.copy() if jacobi else values
            for i, rt in enumerate(runtimes):
                if k % ratios[i]:
                    continue
                dst_pos, src_pos = wiring[i]
                if k or not zero_initial_inputs:
                    inputs[i][dst_pos] = source[src_pos]
                out = rt.step(t, ratios[i] * h, inputs[i])
                if jacobi:
                    pending[i] = out
                else:
                    values[offsets[i]:offsets[i + 1]] = out
            if jacobi:
                for i in range(len(runtimes)):
                    if pending[i] is not None and (early or (k + 1) % ratios[i] == 0):
                        values[offsets[i]:offsets[i + 1]] = pending[i]
                        pending[i] = None
            t_next = t0 + (k + 1) * h
            record.append(t_next, values)
            monitor.check(k + 1, t_next, values)
            if k % 100 == 0:
                bar.update(min(100, n_steps - k))
    except Exception as exc:  # a failure, a divergence, an interruption: still a readable partial result
        status = failure_status(exc)
    except KeyboardInterrupt:  # outside stop_on_signals
        status = failure_status(Interrupted(signal.SIGINT, t0 + k * h))
    finally:
        if bar is not None:
            bar.close()
        for rt in runtimes:
            rt.close()
        if own_archives:
            for a in archives.values():
                a.cleanup()
        if record is not None:
            try:
                record.close()
            except WriterError as exc:
                if status["ok"]:
                    status = failure_status(StepFailure("results.csv", "write", None, str(exc)))
    rows = record.rows if record is not None else 0
    status.setdefault("steps_done", max(rows - 1, 0))
    status.setdefault("steps_planned", n_steps)
    result = RunResult(system, engine, columns, record.data if record is not None else np.empty((0, 1)), status,
                       _time.perf_counter() - start, parameters)
    result.metrics = acc.result(result.ok) if acc is not None and rows > 1 else None
    result.csv_path = csv_path if record is not None and record.committed else None
    return result


# ------------------------------------------------------------------------------------------------
def _external_run(system: System, coupling: str):
    """What a run in an outside master needs: the system with the coupling that master has, the step order,
    each component's outputs, the record's columns, the number of base steps and an empty record."""
    import dataclasses

    system = dataclasses.replace(system, coupling=coupling)
    order = system.step_order()
    outputs = {c.name: [n for n, m in interface(c.fmu).items() if m["causality"] == "output"] for c in order}
    columns = [f"{c.name}.{o}" for c in order for o in outputs[c.name]]
    n_steps = int(round((system.stop_time - system.start_time) / system.step))
    return system, order, outputs, columns, n_steps, np.full((n_steps + 1, 1 + len(columns)), np.nan)


def _external_result(system, engine, columns, data, rows, status, n_steps, start) -> RunResult:
    """The RunResult of a run in an outside master: the rows it recorded, its status with the step counts."""
    status.setdefault("steps_done", max(rows - 1, 0))
    status.setdefault("steps_planned", n_steps)
    return RunResult(system, engine, columns, data[:rows], status, _time.perf_counter() - start,
                     {c.name: dict(c.parameters) for c in system.components})


def run_libcosim(system: System, fmu_dir: Path | str | None = None, progress: bool | None = None,
                 workdir: Path | None = None) -> RunResult:
    """Run ``system`` in OSP libcosim (libcosimpy): export it as SSP, load the archive, step it at the base
    step and read every output after every step through a last-value observer.  libcosim couples
    Jacobi-style whatever ``system.coupling`` says (the result's system records ``jacobi``)."""
    import tempfile

    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    from .ssp import export_ssp

    start = _time.perf_counter()
    system, order, outputs, columns, n_steps, data = _external_run(system, "jacobi")
    t0, h = system.start_time, system.step
    status: dict[str, Any] = {"ok": True, "status": "ok"}
    rows = 0
    bar = None
    log_output_level(CosimLogLevel.WARNING)
    with tempfile.TemporaryDirectory(prefix="mwmr_libcosim_", dir=workdir) as tmp:
        try:
            ssp = export_ssp(system, Path(tmp) / f"{system.name}.ssp", fmu_dir)
            execution = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=int(round(h * NS)))
            observer = CosimObserver.create_last_value()
            initial = CosimObserver.create_time_series()
            execution.add_observer(observer)
            execution.add_observer(initial)
            # per component and FMI type: (slave index, type, value references, their columns)
            reads = []
            pending = []
            col = 1
            for c in order:
                index = execution.slave_index_from_instance_name(c.name)
                refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
                kinds = interface(c.fmu)
                for kind in ("real", "integer"):
                    names = [o for o in outputs[c.name] if kinds[o]["kind"] == kind]
                    cols = [col + outputs[c.name].index(o) for o in names]
                    vtype = CosimVariableType.REAL if kind == "real" else CosimVariableType.INTEGER
                    reads.append((index, kind, [refs[o] for o in names], np.array(cols, dtype=int)))
                    for o, cc in zip(names, cols):
                        initial.start_time_series(index, refs[o], vtype)
                        pending.append((index, refs[o], cc, vtype))
                col += len(outputs[c.name])

            def record(row: int, t: float) -> None:
                data[row, 0] = t
                for index, kind, refs, cols in reads:
                    if refs:
                        last = observer.last_real_values if kind == "real" else observer.last_integer_values
                        data[row, cols] = last(index, refs)
            bar = Progress(n_steps, system.name, "step", progress)
            for k in range(n_steps):
                if not execution.step(1):
                    raise StepFailure("libcosim", "step", t0 + k * h, _libcosim_error())
                if pending:
                    # libcosim initialises the FMUs in the first step; the time-series observer holds each
                    # initial output (sample 0) once its slave has completed a step: copy it, stop its series
                    data[0, 0] = t0
                    for item in list(pending):
                        index, ref, col, vtype = item
                        # (libcosimpy returns nothing when asked for fewer samples than the slave's
                        # decimation spans, so ask for a generous count)
                        series = (initial.time_series_real_samples if vtype == CosimVariableType.REAL
                                  else initial.time_series_integer_samples)
                        samples = series(index, ref, from_step=0, sample_count=LIBCOSIM_SAMPLE_WINDOW)
                        if samples[1] and samples[1][0] == 0:
                            data[0, col] = samples[2][0]
                            initial.stop_time_series(index, ref, vtype)
                            pending.remove(item)
                record(k + 1, t0 + (k + 1) * h)
                rows = k + 2
                if bar is not None and k % 100 == 0:
                    bar.update(min(100, n_steps - k))
        except Exception as exc:
            status = failure_status(exc)
        finally:
            if bar is not None:
                bar.close()
            execution = observer = initial = None  # noqa: F841 - free libcosim's FMU instances now
    return _external_result(system, "libcosim", columns, data, rows, status, n_steps, start)


def run_ecos(system: System, fmu_dir: Path | str | None = None, progress: bool | None = None,
             workdir: Path | None = None) -> RunResult:
    """Run ``system`` in ecos (ecospy): export it as SSP, load the archive with the base step, apply the inline
    parameter sets (:data:`orchestration.ssp.PARAMETER_SET`) and read every output after every base step.
    ecos couples Jacobi-style and makes a decimated component's outputs visible after the next base step, so
    the result's system records ``jacobi-early``, the coupling of our own loop that equals it."""
    import tempfile

    from .ssp import PARAMETER_SET, export_ssp

    try:
        from ecospy import EcosSimulation
    except (ImportError, OSError) as exc:  # ecospy missing, or its native library's libtbb12
        raise ValueError(f"--engine ecos needs ecospy and Debian's libtbb12 (pip install ecospy; apt-get install "
                         f"libtbb12): {exc}") from None
    start = _time.perf_counter()
    system, order, outputs, columns, n_steps, data = _external_run(system, "jacobi-early")
    kinds = [interface(c.fmu)[o]["kind"] for c in order for o in outputs[c.name]]
    idents = [f"{c.name}::{o}" for c in order for o in outputs[c.name]]
    t0, h = system.start_time, system.step
    status: dict[str, Any] = {"ok": True, "status": "ok"}
    rows = 0
    bar = None
    sim = None
    with tempfile.TemporaryDirectory(prefix="mwmr_ecos_", dir=workdir) as tmp:
        try:
            ssp = export_ssp(system, Path(tmp) / f"{system.name}.ssp", fmu_dir)
            sim = EcosSimulation(step_size=h, ssp_path=str(ssp))
            sim.init(start_time=t0, parameter_set=PARAMETER_SET)

            def record(row: int, t: float) -> None:
                data[row, 0] = t
                data[row, 1:] = [sim.get_integer(i) if k == "integer" else sim.get_real(i)
                                 for i, k in zip(idents, kinds)]

            record(0, t0)
            rows = 1
            bar = Progress(n_steps, system.name, "step", progress)
            for k in range(n_steps):
                signum = interrupt.pending()
                if signum is not None:
                    raise Interrupted(signum, t0 + k * h)
                sim.step(1)
                record(k + 1, t0 + (k + 1) * h)  # computed, not ecos's accumulated time
                rows = k + 2
                if k % 100 == 0:
                    bar.update(min(100, n_steps - k))
        except Exception as exc:
            status = failure_status(exc)
        finally:
            if bar is not None:
                bar.close()
            if sim is not None:
                sim.terminate()
                sim.free()
    return _external_result(system, "ecos", columns, data, rows, status, n_steps, start)


def _libcosim_error() -> str:
    from libcosimpy._internal import get_last_error_message

    msg = get_last_error_message()
    return msg.decode() if isinstance(msg, bytes) else str(msg)
