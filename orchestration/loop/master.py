"""The co-simulation master: one loop over an engine (:mod:`orchestration.loop.engines`).

Engines run the same system description (see :mod:`orchestration.loop.engines`): ``fmpy`` (every component an FMU
instance in our own fixed-step multi-rate loop), ``direct`` (every component its block in-process, the same
loop), ``libcosim`` and ``ecos`` (the SSP export in those masters).  Whatever the engine, :func:`run` records
the outputs of every component at every communication point (streaming them to ``results.csv`` and the
metrics), checks for divergence, reports progress, stops at an interruption, and on a failure keeps the rows
it has, with a :class:`~orchestration.loop.engines.RunStatus` that names the component, the call and the time;
every instance is terminated and freed in all cases.
"""

from __future__ import annotations

import os
import signal
import time as _time
from pathlib import Path

import numpy as np

from orchestration import arguments as arg
from orchestration import interrupt
from orchestration.loop.divergence import Monitor
from orchestration.loop.engines import (
    ENGINES,
    Interrupted,
    RunStatus,
    StepFailure,
    make_engine,
)
from orchestration.loop.engines.fmi import prepare_archives
from orchestration.loop.progress import Progress
from orchestration.results.metrics import MetricsAccumulator
from orchestration.results.record import Record, WriterError
from orchestration.results.result import RunResult
from orchestration.results.status import Diverged
from orchestration.systems.system import (
    COUPLINGS,
    System,
    SystemError_,
    record_width,
    validate,
)

__all__ = ["ENGINES", "RunResult", "RunStatus", "StepFailure", "Interrupted", "prepare_archives", "run"]


#: A run that keeps its record in memory (the API's default) refuses to start when the record would need
#: more than this fraction of the memory available now (the command line streams to disk instead).
MEMORY_FRACTION = 0.5
#: The command line keeps at most about this many rows in memory for the figures (the CSV has them all).
FIGURE_ROWS = 20_000
#: Base steps between two progress updates.
PROGRESS_EVERY = 100


def _available_memory() -> int:
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not on Linux
        return 1 << 62


def blow_up(failure: StepFailure, columns: list[str], values: np.ndarray) -> Diverged:
    """A component whose numbers overflowed (``failure.numerical``) as the divergence it is: the signal of the last
    recorded row ``values`` that is largest in magnitude (a non-finite one first), named with the failure."""
    magnitude = np.where(np.isfinite(values), np.abs(values), np.inf)
    i = int(np.argmax(magnitude))
    return Diverged(failure.time if failure.time is not None else float("nan"), columns[i], float(values[i]),
                    f"the largest signal when {failure.component}'s {failure.call} overflowed: {failure.message}")


def run(system: System, engine: str = "fmpy", fmu_dir: Path | str | None = None, progress: bool | None = None,
        archives: dict | None = None, csv_path: Path | None = None, output_every: int = 1,
        keep_every: int | None = None, zero_initial_inputs: bool = False, workdir: Path | None = None,
        processes: int = 1, _stop_at: list[int] | None = None) -> RunResult:
    """Run ``system`` with ``engine``; never raises for a component failure, a divergence or an interruption
    (see ``RunResult.status``).  The system is validated first (parameter ranges, unconnected inputs): an
    invalid one raises ``SystemError_`` before any FMU is instantiated.

    ``csv_path``: stream ``results.csv`` there while running (every ``output_every``-th communication point
    and the last).  ``keep_every``: keep every so many rows in memory (default ``output_every``; the metrics
    always see every communication point).  ``zero_initial_inputs``: the first step sees every connected
    input at 0 instead of the initial outputs (what hosts that skip the initial exchange do, FMPy's
    ``simulate_ssp`` among them).  Interruption: inside :func:`orchestration.interrupt.stop_on_signals`
    a SIGINT or SIGTERM ends the run at the next communication point with status ``interrupted``.
    ``workdir``: where extracted FMUs and SSP exports go (default: the system's temporary folder).
    ``processes``: split the followers over so many worker processes, each with its own leader
    (:mod:`orchestration.loop.parallel`; the same result, bit for bit; engines ``fmpy`` and ``direct``).
    ``progress`` may also be a :class:`~orchestration.loop.progress.Progress` to report to."""
    arg.instance("system", system, System, " (api.scenario('paper'), api.load_system(FILE), api.formation(n))")
    arg.text("engine", engine)
    arg.path("fmu_dir", fmu_dir)
    arg.path("csv_path", csv_path)
    if csv_path is not None:  # refused before anything runs, not a failed run after its first step
        if not Path(csv_path).parent.is_dir():
            raise ValueError(f"csv_path = {str(csv_path)!r} is invalid: its folder {Path(csv_path).parent} does not "
                             f"exist")
        if Path(csv_path).is_dir():
            raise ValueError(f"csv_path = {str(csv_path)!r} is invalid: it is a folder")
    arg.path("workdir", workdir)
    processes = arg.whole("processes", processes)
    output_every = arg.whole("output_every", output_every)
    if keep_every is not None:
        keep_every = arg.whole("keep_every", keep_every)
    arg.flag("zero_initial_inputs", zero_initial_inputs)
    if progress is not None and not isinstance(progress, (bool, Progress)):
        raise TypeError(f"progress must be True, False, None or a Progress, not {type(progress).__name__} "
                        f"{progress!r}")
    if archives is not None and not isinstance(archives, dict):
        raise TypeError(f"archives must be a dict of FMUArchive by model name, not {type(archives).__name__}")
    engine_name = engine
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is invalid: must be one of {', '.join(ENGINES)}")
    if processes != 1:
        from orchestration.loop.parallel import run_split

        if archives is not None:
            raise ValueError("archives cannot be shared with worker processes: give fmu_dir (each worker extracts)")
        return run_split(system, processes, engine, fmu_dir, progress, csv_path, output_every, keep_every,
                         zero_initial_inputs, workdir)
    if system.coupling not in COUPLINGS:
        raise ValueError(f"coupling = {system.coupling!r} is invalid: must be one of {', '.join(COUPLINGS)}")
    validate(system)
    start = _time.perf_counter()
    t0, h = system.start_time, system.step
    n_steps = system.n_steps
    keep_every = output_every if keep_every is None else keep_every
    need = 8 * record_width(system) * (n_steps // keep_every + 2)
    if need > MEMORY_FRACTION * _available_memory():
        raise SystemError_(f"{system.source}: {system.name}: {n_steps} steps would keep {need / 2**30:.1f} GiB in "
                           f"memory; record fewer rows (keep_every, or --output-interval on the command line)")
    parameters = {c.name: dict(c.parameters) for c in system.components}
    status = RunStatus()
    columns: list[str] = []
    record = acc = bar = values = None
    k = 0
    loop_time = float("nan")
    # input errors (a corrupt FMU archive, a missing package) raise here, before anything runs
    try:
        engine = make_engine(engine_name, system, fmu_dir=fmu_dir, archives=archives,
                             zero_initial_inputs=zero_initial_inputs, workdir=workdir)
    except Interrupted as exc:  # a Ctrl-C while the FMUs were built: nothing ran, nothing recorded
        return RunResult(system, engine_name, [], np.empty((0, 1)),
                         RunStatus.from_exception(exc).with_counts(0, n_steps), _time.perf_counter() - start,
                         parameters)
    try:
        engine.open()
        run_system, columns = engine.system, engine.columns
        acc = MetricsAccumulator(run_system, columns, parameters)
        record = Record(columns, every=output_every, csv_path=csv_path, accumulator=acc, keep_every=keep_every)
        monitor = Monitor(run_system, columns, run_system.divergence, getattr(engine, "finite_idx", None),
                          getattr(engine, "alarm", None))
        initial = engine.start()
        early: list[np.ndarray] = []  # rows of the steps before the initial values are known (libcosim)
        try:
            while initial is None and k < n_steps:
                early.append(engine.advance(k).copy())
                k += 1
                initial = engine.initial_values()
        except BaseException:  # keep what was stepped: the initial row as far as known, then those rows
            record.append(t0, engine.initial_values(final=True))
            for j, values in enumerate(early):
                record.append(t0 + (j + 1) * h, values)
            raise
        complete = initial is not None
        if not complete:  # the run ended before every component had stepped: NaN where still unknown
            initial = engine.initial_values(final=True)
        record.append(t0, initial)
        values = initial  # (the last row recorded: what a blow-up is read from)
        monitor.start(t0, initial, check=complete)
        for j, values in enumerate(early):
            record.append(t0 + (j + 1) * h, values)
            monitor.check(j + 1, t0 + (j + 1) * h, values)
        bar = progress if isinstance(progress, Progress) else Progress(n_steps, system.name, "step", progress)
        advance, append, check, pending = engine.advance, record.append, monitor.check, interrupt.pending
        # a split run's worker is asked to stop before step _stop_at[0] (where another worker's part failed), so
        # that its rows and metrics end where the one-process run's would (orchestration.loop.parallel)
        stop_at = _stop_at if _stop_at is not None else [n_steps]
        loop_start = _time.perf_counter()
        for k in range(k, n_steps):
            signum = pending()
            if signum is not None or k >= stop_at[0]:
                raise Interrupted(signum or signal.SIGINT, t0 + k * h)
            values = advance(k)
            t_next = t0 + (k + 1) * h
            append(t_next, values)
            check(k + 1, t_next, values)
            if k % PROGRESS_EVERY == 0:
                bar.update(min(PROGRESS_EVERY, n_steps - k))
        loop_time = _time.perf_counter() - loop_start
    except Exception as exc:  # a failure, a divergence, an interruption: still a readable partial result
        if isinstance(exc, StepFailure) and exc.numerical and values is not None:
            exc = blow_up(exc, columns, values)
        status = RunStatus.from_exception(exc)
    except KeyboardInterrupt:  # outside stop_on_signals
        status = RunStatus.from_exception(Interrupted(signal.SIGINT, t0 + k * h))
    finally:
        if bar is not None:
            bar.close()
        engine.close()
        if record is not None:
            try:
                record.close()
            except WriterError as exc:
                if status.ok:
                    status = RunStatus.from_exception(StepFailure("results.csv", "write", None, str(exc)))
    rows = record.rows if record is not None else 0
    status = status.with_counts(max(rows - 1, 0), n_steps)
    result = RunResult(engine.system, engine_name, columns,
                       record.data if record is not None else np.empty((0, 1)), status,
                       _time.perf_counter() - start, parameters)
    result.metrics = acc.result(result.ok) if acc is not None and rows > 1 else None
    result.csv_path = csv_path if record is not None and record.committed else None
    result.notes = list(record.notes) if record is not None else []
    result.warnings = engine.warnings() if hasattr(engine, "warnings") else {"count": 0, "first": []}
    result.loop_time = loop_time
    return result
