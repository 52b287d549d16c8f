"""A formation over processes: its followers split over N worker processes, each running the leader and its share
of the followers, the results put back together as one run's (:func:`run_split`).

The leader has no inputs, so a follower's chain (MPC, wheel controller, plant) depends on the leader and itself
only: a worker that runs the leader with some chains computes exactly what the one-process run computes for
them (every component steps in the same order relative to the others it reads, on the same inputs), and needs no
exchange with the other workers.  The merged result is the one-process run's, column for column and bit for bit
(``tests/orchestration/test_parallel.py``): its columns in the one-process order (the leader's from the first
worker), its metrics (the followers in order), its ``results.csv`` (each worker streams its part; the parts are
joined line by line into the file, written atomically).

A system splits when every component is the leader or in exactly one follower's chain and no connection joins
two chains or feeds the leader (:func:`split`).  Engines: ``fmpy`` and ``direct`` (our own loop).

How a split run ends: a worker's failure or divergence at step k ends the run there (the others are stopped:
their rows are cut at k; their followers' metrics may have seen a few more steps, which ``notes`` says); a
SIGINT/SIGTERM to the process (inside :func:`orchestration.interrupt.stop_on_signals`) is passed to the workers,
which end ``interrupted`` at their next communication point (the rows all of them reached are kept); a worker that
dies without a result fails the run, naming it and its exit code.
"""

from __future__ import annotations

import contextlib

import dataclasses
import os
import signal
import time
from pathlib import Path

import numpy as np

from orchestration import interrupt
from orchestration.atomic import atomic_file, temporary_pattern
from orchestration.loop.progress import Progress
from orchestration.results.result import RunResult
from orchestration.results.status import RunStatus
from orchestration.systems.chains import followers
from orchestration.systems.system import System

#: Engines whose runs split (our own loop, one column block per component in step order).
ENGINES = ("fmpy", "direct")
#: Seconds between two looks at the workers (their progress, a signal to pass on).
POLL_S = 0.1
#: Seconds a stopped worker has to send its result before it is killed.
STOP_GRACE_S = 30.0
#: Seconds a worker has to end after a SIGINT or SIGTERM was passed on to it (it stops at its next communication
#: point: milliseconds) before it is killed and the run fails naming it.
INTERRUPT_GRACE_S = 3.0
#: Seconds without any message from a worker that has started stepping (it reports its progress every
#: PROGRESS_EVERY_S) after which it counts as hung: killed, the run fails naming it.
STALL_S = 120.0


class SplitError(ValueError):
    """The system cannot be split over processes (the message says which component or connection)."""


def split(system: System, processes: int) -> list[System]:
    """The system as ``min(processes, followers)`` systems, each with the leader and a contiguous share of the
    followers (sizes differing by one at most), in the system's own component, connection and step order."""
    if not isinstance(processes, int) or isinstance(processes, bool) or processes < 1:
        raise SplitError(f"processes = {processes!r} is invalid: must be a whole number, at least 1")
    chains = followers(system)
    leaders = {f["leader"] for f in chains}
    if not chains or len(leaders) != 1 or None in leaders:
        raise SplitError(f"{system.name}: a system splits over processes when it has one leader and followers "
                         f"(found {len(chains)} follower chain(s), leaders {sorted(map(str, leaders))})")
    (leader,) = leaders
    owner: dict[str, int] = {leader: -1}
    for i, f in enumerate(chains):
        for role in ("mpc", "ctrl", "plant"):
            name = f[role]
            if name is None:
                continue
            if name in owner:
                raise SplitError(f"{system.name}: component {name} belongs to two follower chains")
            owner[name] = i
    for c in system.components:
        if c.name not in owner:
            raise SplitError(f"{system.name}: component {c.name} is neither the leader nor in a follower chain")
    for conn in system.connections:
        src, dst = owner[conn.src], owner[conn.dst]
        if dst == -1 or (src != -1 and src != dst):
            raise SplitError(f"{system.name}: connection {conn.src}.{conn.src_var} -> {conn.dst}.{conn.dst_var} joins "
                             f"two parts of the formation (a split run needs chains that read the leader only)")
    n = min(processes, len(chains))
    groups = np.array_split(np.arange(len(chains)), n)
    parts = []
    for g, members in enumerate(groups):
        chosen = set(members.tolist())
        names = {nm for nm, o in owner.items() if o == -1 or o in chosen}
        parts.append(dataclasses.replace(
            system, name=f"{system.name}[{g + 1} of {n}]",
            components=[c for c in system.components if c.name in names],
            connections=[c for c in system.connections if c.dst in names],
            order=[x for x in system.order if x in names] if system.order else None))
    return parts


class _ReportedProgress(Progress):
    """A worker's progress, sent to the parent as ``("progress", steps done)`` messages (every
    :data:`PROGRESS_EVERY_S` seconds at most)."""

    def __init__(self, total, label, send):
        super().__init__(total, label, "step", False)
        self._send, self._sent = send, time.monotonic()

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.monotonic()
        if now - self._sent >= PROGRESS_EVERY_S:
            self._sent = now
            self._send(("progress", self.done))


#: Seconds between two progress messages of a worker.
PROGRESS_EVERY_S = 0.25


def worker_main() -> int:
    """A worker process (``python -m orchestration.loop.parallel``): its job (a pickled dict) on stdin, its
    messages (pickled tuples: progress, then the result) on what was its stdout; anything else the run prints goes
    to stderr.  Runs its part inside stop_on_signals (a SIGINT or SIGTERM ends it ``interrupted``)."""
    import pickle

    channel = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # stray prints (a solver's, an FMU's) cannot break the message stream
    # stdin, read as a raw file descriptor (a thread blocked in a buffered reader would stop the interpreter's
    # exit): the job's length (8 bytes), the pickled job, then "stop K" lines (stop before step K: another
    # worker's part failed there)
    size = int.from_bytes(_read_exactly(0, JOB_LENGTH_BYTES), "little")
    job = pickle.loads(_read_exactly(0, size))
    stop_at = [job["part"].n_steps]

    def listen() -> None:
        pending = b""
        while True:
            data = os.read(0, 4096)
            if not data:
                return
            *lines, pending = (pending + data).split(b"\n")
            for line in lines:
                words = line.split()
                if len(words) == 2 and words[0] == b"stop":
                    stop_at[0] = min(stop_at[0], int(words[1]))

    import threading

    threading.Thread(target=listen, name="mwmr-run-stop", daemon=True).start()

    def send(message) -> None:
        pickle.dump(message, channel, protocol=pickle.HIGHEST_PROTOCOL)
        channel.flush()

    from orchestration.loop.master import run

    with interrupt.stop_on_signals():
        try:
            part = job["part"]
            r = run(part, engine=job["engine"], fmu_dir=job["fmu_dir"],
                    progress=_ReportedProgress(part.n_steps, part.name, send), csv_path=job["csv_path"],
                    output_every=job["output_every"], keep_every=job["keep_every"],
                    zero_initial_inputs=job["zero_initial_inputs"], workdir=job["workdir"], _stop_at=stop_at)
            payload = {"columns": r.columns, "data": r.data, "status": r.status, "metrics": r.metrics,
                       "csv": r.csv_path is not None, "loop_time": r.loop_time, "wall_time": r.wall_time,
                       "notes": r.notes, "warnings": r.warnings, "system": r.system}
        except BaseException as exc:  # an input error in the part (the parent checked the whole system first)
            payload = {"error": f"{type(exc).__name__}: {exc}"}
    send(("result", payload))
    channel.close()
    return 0


#: Bytes of the job's length before the pickled job on a worker's stdin.
JOB_LENGTH_BYTES = 8


def _read_exactly(fd: int, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = os.read(fd, n - len(data))
        if not chunk:
            raise EOFError(f"the job ended after {len(data)} of {n} bytes")
        data += chunk
    return data


class _Worker:
    """One worker process and the thread that reads its messages."""

    def __init__(self, index: int, job: dict):
        import pickle
        import subprocess
        import sys
        import threading

        self.index, self.done, self.payload = index, 0, None
        self.last_seen, self.signalled_at = time.monotonic(), None
        self.proc = subprocess.Popen([sys.executable, "-m", "orchestration.loop.parallel"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE)
        data = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL)
        self.proc.stdin.write(len(data).to_bytes(JOB_LENGTH_BYTES, "little") + data)
        self.proc.stdin.flush()
        self._reader = threading.Thread(target=self._read, name=f"mwmr-run-worker-{index + 1}", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        import pickle

        try:
            while True:
                kind, value = pickle.load(self.proc.stdout)
                self.last_seen = time.monotonic()
                if kind == "progress":
                    self.done = value
                else:
                    self.payload = value
                    return
        except Exception:  # the stream ended (the process died) or is broken: said in finished()
            return

    def finished(self) -> bool:
        if self.payload is not None:
            return True
        if self._reader.is_alive():
            return False
        self.proc.wait()
        self.payload = {"error": f"worker process {self.index + 1} ended with exit code {self.proc.returncode} "
                                 f"before it sent its result"}
        return True

    def stop_before(self, step: int) -> None:
        """Ask the worker to stop before step ``step`` (it ends ``interrupted`` there, or at once if past it)."""
        if self.payload is None and self.proc.poll() is None:
            try:
                self.proc.stdin.write(f"stop {int(step)}\n".encode())
                self.proc.stdin.flush()
            except OSError:  # it has just ended
                pass

    def signal(self, signum: int) -> None:
        if self.payload is None and self.proc.poll() is None:
            self.signalled_at = time.monotonic()
            try:
                self.proc.send_signal(signum)
            except ProcessLookupError:  # pragma: no cover - it has just ended
                pass

    def why_stuck(self, now: float) -> str | None:
        """Why this worker, still running without its result, will not send it (None: it is working)."""
        if self.payload is not None or self.proc.poll() is not None:
            return None
        if _process_state(self.proc.pid) in ("T", "t"):
            return "was stopped (SIGSTOP, or a debugger) and made no progress"
        if self.signalled_at is not None and now - self.signalled_at > INTERRUPT_GRACE_S:
            return f"did not end within {INTERRUPT_GRACE_S:g} s of the signal passed on to it"
        if self.done and now - self.last_seen > STALL_S:
            return f"sent nothing for {STALL_S:g} s after step {self.done} (hung)"
        return None

    def kill(self, why: str) -> None:
        """End a stuck worker (SIGKILL ends a stopped process too); its result is the reason."""
        self.proc.kill()
        self.proc.wait()
        self.payload = {"error": f"worker process {self.index + 1} {why}: killed"}

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(STOP_GRACE_S)
        except Exception:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(STOP_GRACE_S)
        self.proc.stdout.close()


def run_split(system: System, processes: int, engine: str = "fmpy", fmu_dir=None, progress: bool | None = None,
              csv_path: Path | None = None, output_every: int = 1, keep_every: int | None = None,
              zero_initial_inputs: bool = False, workdir: Path | None = None) -> RunResult:
    """:func:`orchestration.loop.master.run` with the followers split over ``processes`` worker processes
    (:func:`split`); the result as the one-process run's.  Never raises for a failure of the run (see the module
    docstring); an input error (a system that does not split, an engine other than :data:`ENGINES`) raises
    ValueError before any worker starts.  The workers are fresh interpreters (``python -m
    orchestration.loop.parallel``): a script that calls this needs no ``if __name__ == "__main__"`` guard."""
    from orchestration.systems.system import validate

    if engine not in ENGINES:
        raise SplitError(f"engine = {engine!r} cannot split a run over processes: one of {', '.join(ENGINES)}")
    validate(system)
    parts = split(system, processes)
    start = time.perf_counter()
    part_csv = [None if csv_path is None else Path(csv_path).parent / f".{Path(csv_path).name}.part{i + 1}-"
                f"{os.getpid()}.csv" for i in range(len(parts))]
    workers = []
    bar = Progress(system.n_steps, system.name, "step", progress)
    forwarded = False
    try:
        for i, part in enumerate(parts):
            workers.append(_Worker(i, {"part": part, "engine": engine, "fmu_dir": None if fmu_dir is None else
                                       str(fmu_dir), "csv_path": part_csv[i], "output_every": output_every,
                                       "keep_every": keep_every, "zero_initial_inputs": zero_initial_inputs,
                                       "workdir": workdir}))
        pending = list(workers)
        keyboard = None
        while pending:
            signum = interrupt.pending() or keyboard
            if signum is not None and not forwarded:  # pass a SIGINT/SIGTERM on (a terminal's reached them too)
                forwarded = True
                for w in workers:
                    w.signal(signum)
            try:
                forwarded = _poll(workers, pending, bar, forwarded)
            except KeyboardInterrupt:  # outside stop_on_signals (the API): the workers end interrupted, as one run
                keyboard, forwarded = signal.SIGINT, False
    finally:
        bar.close()
        for w in workers:
            w.close()
    try:
        return _merge(system, engine, parts, [w.payload for w in workers], start, csv_path, part_csv)
    finally:
        for f in part_csv:  # the parts, and what a killed worker left of its part's stream
            if f is not None:
                for left in (f, *f.parent.glob(temporary_pattern(f.name))):
                    with contextlib.suppress(FileNotFoundError):
                        left.unlink()


def _poll(workers, pending, bar, forwarded: bool) -> bool:
    """One look at the workers: take the results that came (a failure or divergence stops the others before the
    same step; a worker that died stops them at once), show the slowest worker's progress, then wait a moment.
    Returns whether the others have been signalled."""
    now = time.monotonic()
    for w in list(pending):
        why = w.why_stuck(now)
        if why is not None:
            w.kill(why)
        if not w.finished():
            continue
        pending.remove(w)
        status = w.payload.get("status")
        if status is None and not forwarded:  # no result (the worker died): stop the others now
            forwarded = True
            for other in workers:
                other.signal(signal.SIGINT)
        elif status is not None and status.status in ("failed", "diverged"):
            # the run ends there: the others stop before the same step (their rows and metrics then end where the
            # one-process run's do)
            for other in workers:
                other.stop_before(status.steps_done)
    done = min(w.done for w in workers)
    if done > bar.done:
        bar.update(done - bar.done)
    if pending:
        time.sleep(POLL_S)
    return forwarded


def _process_state(pid: int) -> str | None:
    """The state letter of process ``pid`` (Linux's /proc/<pid>/stat: "R", "S", "T" stopped, ...), or None where it
    cannot be read."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read().decode("ascii", "replace")
    except OSError:
        return None
    after = text.rpartition(")")[2].split()  # (the command name may hold spaces and parentheses)
    return after[0] if after else None


def _merge(system, engine, parts, payloads, start, csv_path, part_csv) -> RunResult:
    parameters = {c.name: dict(c.parameters) for c in system.components}
    errors = [(i, p["error"]) for i, p in enumerate(payloads) if "error" in p]
    keep = [i for i, p in enumerate(payloads) if "error" not in p]  # the workers that reported
    if not keep:
        i, why = errors[0]
        status = RunStatus("failed", f"the run's worker process {i + 1} failed: {why}", steps_planned=system.n_steps)
        return RunResult(system, engine, [], np.empty((0, 1)), status, time.perf_counter() - start, parameters)
    # without the workers that failed to report (their columns are missing, said in notes); the workers are named
    # by their own numbers (1 = the first part) whichever reported
    numbers = [i + 1 for i in keep]
    present = {c.split(".", 1)[0] for i in keep for c in payloads[i]["columns"]}
    lost_notes = [f"the columns and metrics of {', '.join(c.name for c in parts[i].components if c.name not in present)}"
                  f" are missing (worker {i + 1}: {why})" for i, why in errors]
    payloads, part_csv = [payloads[i] for i in keep], [part_csv[i] for i in keep]
    # the columns in the one-process order: components in step order, each one's columns from the worker that ran
    # it (the leader's from the first)
    where: dict[str, tuple[int, list[int]]] = {}
    for w, p in enumerate(payloads):
        for j, col in enumerate(p["columns"]):
            comp = col.split(".", 1)[0]
            if comp not in where or where[comp][0] == w:
                where.setdefault(comp, (w, []))[1].append(j)
    run_system = dataclasses.replace(system, coupling=payloads[0]["system"].coupling)
    order = [c.name for c in run_system.step_order()]
    picks = [(where[c][0], j) for c in order if c in where for j in where[c][1]]
    columns = [payloads[w]["columns"][j] for w, j in picks]
    rows = min(len(p["data"]) for p in payloads)
    data = np.empty((rows, 1 + len(picks)))
    data[:, 0] = payloads[0]["data"][:rows, 0]
    for k, (w, j) in enumerate(picks):
        data[:, 1 + k] = payloads[w]["data"][:rows, 1 + j]
    status, notes = _status(system, payloads, numbers)
    if errors:
        i, why = errors[0]
        status = dataclasses.replace(status, status="failed", message=f"the run's worker process {i + 1} failed: {why}",
                                     component=None, call=None, quantity=None, value=None, signal=None)
        notes = lost_notes + notes
    result = RunResult(run_system, engine, columns, data, status, time.perf_counter() - start, parameters)
    result.loop_time = max(p["loop_time"] for p in payloads)  # (the workers' loops run at the same time)
    result.metrics = _metrics(payloads)
    result.notes = notes + [f"worker {numbers[w]}: {n}" for w, p in enumerate(payloads) for n in p["notes"]]
    first = sorted((x for p in payloads for x in p["warnings"]["first"]), key=lambda x: x["time"])
    result.warnings = {"count": sum(p["warnings"]["count"] for p in payloads), "first": first[:len(first) and 10]}
    if csv_path is not None and all(p["csv"] for p in payloads):
        _join_csv(csv_path, part_csv, [p["columns"] for p in payloads], picks)
        result.csv_path = csv_path
    return result


def _status(system, payloads, numbers: list[int]) -> tuple[RunStatus, list[str]]:
    """The run's status: the first (in time, then worker order) failure or divergence, else an interruption, else
    ok; the rows kept are those every worker has (``numbers``: each payload's worker, as notes name it)."""
    statuses = [p["status"] for p in payloads]
    done = min(s.steps_done for s in statuses)
    bad = [s for s in statuses if s.status in ("failed", "diverged")]
    notes = []
    if bad:
        s = min(bad, key=lambda s: (s.time if s.time is not None else -1.0))
    else:
        s = next((x for x in statuses if x.status == "interrupted"), statuses[0])
    ahead = [numbers[w] for w, x in enumerate(statuses) if x.steps_done > done]
    if ahead:  # (a worker that was past the step where the run ended when it was stopped)
        notes.append(f"the run was split over {len(payloads)} processes and ended at step {done}; worker(s) "
                     f"{', '.join(map(str, ahead))} had gone further: their rows are cut there, but their followers' "
                     f"metrics include the steps after it")
    return dataclasses.replace(s, steps_done=done, steps_planned=system.n_steps), notes


def _metrics(payloads) -> dict | None:
    if any(p["metrics"] is None for p in payloads):
        return None
    return {"followers": [f for p in payloads for f in p["metrics"]["followers"]],
            "complete": all(p["metrics"]["complete"] for p in payloads)}


def _join_csv(csv_path, part_csv, part_columns, picks) -> None:
    """``results.csv`` from the workers' parts, line by line (time from the first part, every column from its
    worker), cut at the rows every part has; written atomically."""
    files = [open(f, encoding="utf-8") for f in part_csv]
    try:
        with atomic_file(Path(csv_path), "w") as out:
            headers = [f.readline().rstrip("\n").split(",") for f in files]
            for w, cols in enumerate(part_columns):
                if headers[w][1:] != cols:  # pragma: no cover - the worker wrote its own columns
                    raise RuntimeError(f"part {w + 1} of results.csv has other columns than its run")
            out.write(",".join([headers[0][0], *(headers[w][1 + j] for w, j in picks)]) + "\n")
            for lines in zip(*files):
                if not all(line.endswith("\n") for line in lines):
                    break  # a part cut short (its worker stopped): the rows all parts have
                fields = [line.rstrip("\n").split(",") for line in lines]
                out.write(",".join([fields[0][0], *(fields[w][1 + j] for w, j in picks)]) + "\n")
    finally:
        for f in files:
            f.close()


if __name__ == "__main__":
    raise SystemExit(worker_main())
