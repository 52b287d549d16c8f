"""A run's folder: the files it writes (:data:`RUN_FILES`), how they are written (:func:`write_run`, atomically),
read back (:func:`load_run`), recognised as a run's own (:func:`foreign_files`) and cleared (:func:`clear_run`)."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import platform
import shutil
import uuid
import warnings
from pathlib import Path

import numpy as np

from orchestration.atomic import atomic_file, atomic_write_text, temporary_pattern
from orchestration.results.csvwriter import BATCH as CSV_BATCH
from orchestration.results.csvwriter import format_rows
from orchestration.results.metrics import compute_metrics
from orchestration.results.result import RunResult
from orchestration.results.status import RunStatus
from orchestration.systems.system import Component, Connection, System


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("mwmr-fmi", "numpy", "scipy", "osqp", "cvxpy", "clarabel", "fmpy", "pythonfmu"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def _json_safe(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "as_dict"):  # a RunStatus
        obj = obj.as_dict()
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.generic):
        return _json_safe(obj.item())
    return obj


def write_csv(result, path: Path) -> None:
    """``results.csv``: ``time``, then one column per ``instance.variable``; written to a temporary name and
    renamed into place, so the file is either the whole new one or not there."""
    with atomic_file(path, newline="") as fh:
        fh.write(",".join(["time", *result.columns]) + "\n")
        for start in range(0, len(result.data), CSV_BATCH):
            fh.write(format_rows(np.asarray(result.data[start:start + CSV_BATCH], dtype=float)))


#: The files one run writes into its folder (``figures`` is a folder of PNG files).
RUN_FILES = ("results.csv", "run.json", "metrics.json", "figures")


#: The temporary names under which a run writes its files (``.results.csv.<pid>.tmp`` ...): a killed run leaves them.
TEMPORARY = tuple(temporary_pattern(n) for n in RUN_FILES if n != "figures")  # (figures/ goes whole)


def recorded_files(manifest: Path) -> list[str] | None:
    """The files an earlier mwmr run or comparison recorded as its own in ``manifest`` (its ``files`` list), or
    None when there is no such manifest (missing, unreadable, or not one written by mwmr)."""
    from orchestration.inputs import InputFileError, read_json

    try:
        info = read_json(manifest, manifest.name, table=False)
    except InputFileError:
        return None
    files = info.get("files") if isinstance(info, dict) else None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return files


def foreign_files(out: Path, owned=RUN_FILES, manifest: str = "run.json") -> list[str]:
    """The entries of ``out`` under the names a run (or a comparison) writes that no earlier one recorded as its
    own: a folder holding them is refused, so that a run never removes a user's files."""
    present = [n for n in (manifest, *owned) if (out / n).exists() or (out / n).is_symlink()]
    if not present:
        return []
    recorded = recorded_files(out / manifest)
    if recorded is None:
        return [n + ("/" if (out / n).is_dir() else "") for n in present]
    whole = {f.rstrip("/") for f in recorded if "/" not in f.rstrip("/")}  # a file, or a folder written whole
    inside = {f for f in recorded if "/" in f.rstrip("/")}  # files inside a folder (run.json's figures/x.png)
    foreign = []
    for n in present:
        if n == manifest or n in whole:
            continue
        path = out / n
        listed = {f for f in inside if f.split("/", 1)[0] == n}
        if path.is_dir() and not path.is_symlink() and listed:
            foreign += [f"{n}/{q.relative_to(path).as_posix()}" for q in sorted(path.rglob("*"))
                        if q.is_file() and f"{n}/{q.relative_to(path).as_posix()}" not in listed]
        else:
            foreign.append(n + ("/" if path.is_dir() else ""))
    return foreign


def clear_run(out: Path, names=RUN_FILES) -> None:
    """Remove the previous run's files from ``out`` (``run.json`` first: a folder whose run.json is missing
    holds no complete run) and the temporary files of a run that was killed, so that a folder never mixes two
    runs' files."""
    for pattern in TEMPORARY:
        for tmp in out.glob(pattern):
            with contextlib.suppress(OSError):
                tmp.unlink()
    for name in sorted(names, key=lambda n: n != "run.json"):  # run.json first
        path = out / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()


class RunFilesError(ValueError):
    """A results folder that cannot be read (the message names the file and the problem)."""


def load_run(out_dir: Path | str, max_values: int | None = None):
    """The run recorded in ``out_dir`` (``results.csv`` and ``run.json``) as a RunResult, for figures and
    metrics after the fact.  The system is rebuilt from ``run.json`` as recorded (not validated again, so a
    folder written by an older version still reads).  ``max_values``: keep at most about so many values (rows x
    columns), every k-th row and the last (:func:`read_results`): for figures of a run of any length; metrics need
    every row."""

    from orchestration.inputs import InputFileError, read_json

    out = Path(out_dir)
    try:
        info = read_json(out / "run.json", "run.json")
    except InputFileError as exc:
        raise RunFilesError(f"{out}: not a readable run folder: {exc}") from None
    try:
        sd = info["system"]
        system = System(name=sd["name"], components=[Component(**c) for c in sd["components"]],
                        connections=[Connection.parse(c) for c in sd["connections"]], start_time=sd["start_time"],
                        stop_time=sd["stop_time"], step=sd["step"], coupling=sd["coupling"],
                        source=sd.get("source", "<recorded>"))
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise RunFilesError(f"{out / 'run.json'}: not the run.json of an mwmr run (its system cannot be read: "
                            f"{type(exc).__name__}: {exc})") from None
    stride, rows = 1, 0
    if max_values is not None:
        try:
            with open(out / "results.csv", newline="") as fh:
                width = max(len(fh.readline().split(",")), 1)
            rows = count_rows(out / "results.csv")
            stride = max(1, math.ceil(rows / max(max_values // width - 1, 1)))
        except (OSError, UnicodeDecodeError):
            pass  # (read_results says what is wrong with the file)
    header, data = read_results(out / "results.csv", stride)
    result = RunResult(system, info.get("engine", "?"), header[1:], data, RunStatus.from_dict(info.get("status", {})),
                       info.get("wall_time_s", math.nan), info.get("parameters", {}))
    if stride > 1:
        result.notes.append(f"{out / 'results.csv'} holds {rows:,} rows: {len(data):,} of them are read (one "
                            f"row in {stride} from the first, and the last)")
    return result


def count_rows(path: Path) -> int:
    """The rows of a results file below its header (its lines, a last one without a newline too), read in blocks
    of :data:`COUNT_BLOCK` bytes: memory that does not grow with the file."""
    lines, last = 0, b"\n"
    with open(path, "rb") as fh:
        while block := fh.read(COUNT_BLOCK):
            lines += block.count(b"\n")
            last = block[-1:]
    return max(lines + (last != b"\n") - 1, 0)


#: Bytes read at a time when counting the rows of a results file.
COUNT_BLOCK = 1 << 20


def read_results(path: Path, stride: int = 1) -> tuple[list[str], np.ndarray]:
    """The header and the rows of a ``results.csv``; RunFilesError naming the file and what is wrong: it cannot be
    read, it is empty, its first column is not ``time``, it has no rows, a value is not a number, a row has another
    number of columns, or its time does not increase from row to row.  ``stride``: keep every so many rows from the
    first, and the last one (what figures draw of a long run: the memory is that of the rows kept, whatever the
    file's length)."""
    from orchestration.inputs import InputFileError, reading

    try:
        with reading(path, "results file"), open(path, newline="") as fh:
            first = fh.readline()
            if not first:
                raise RunFilesError(f"{path}: empty (not even a header)")
            header = next(csv.reader([first]))
            if header[0] != "time":
                raise RunFilesError(f"{path}: its first column is {header[0]!r}, not time: not an mwmr results file")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # (numpy warns of a file without rows: said below, in one line)
                data = np.loadtxt(fh if stride == 1 else _every(fh, stride), delimiter=",", ndmin=2)
    except (RunFilesError, InputFileError) as exc:
        raise RunFilesError(str(exc)) from None
    except ValueError as exc:  # numpy names the row (0: the first after the header) and the column
        raise RunFilesError(f"{path}: {exc}") from None
    if data.size == 0:
        raise RunFilesError(f"{path}: a header and no rows")
    if data.shape[1] != len(header):
        raise RunFilesError(f"{path}: {len(header)} columns in the header, rows of {data.shape[1]}")
    steps = np.diff(data[:, 0])
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0])
        where = f"at line {i + 3}" if stride == 1 else f"between the rows read near line {i * stride + 2}"
        raise RunFilesError(f"{path}: time does not increase {where} (t = {float(data[i + 1, 0])!r} after "
                            f"{float(data[i, 0])!r})")
    return header, data


def _every(lines, stride: int):
    """Every ``stride``-th of ``lines`` from the first, and the last one."""
    last = None
    for i, line in enumerate(lines):
        if i % stride == 0:
            yield line
            last = None
        elif line.strip():
            last = line
    if last is not None:
        yield last


def write_run(result, out_dir: Path | str, extra: dict | None = None, figures: bool = True) -> dict:
    """Write ``results.csv``, ``metrics.json``, ``figures/`` (:func:`orchestration.results.figures.run_figures`) and,
    last, ``run.json`` into ``out_dir``, each under a temporary name renamed into place, after removing the
    previous run's files; ``run.json`` names the run (``run_id``) and the files that belong to it.  All of it under
    the folder's lock (:func:`orchestration.results.outdir.held`: a second writer into the same folder at the same
    time, another process or another thread, is refused with FolderInUse, so a folder never mixes two runs).
    Returns the metrics."""
    from orchestration.results import outdir

    with outdir.held(out_dir) as out:
        return _write_run(result, out, extra, figures)


def _write_run(result, out: Path, extra: dict | None, figures: bool) -> dict:
    clear_run(out, ("run.json", "metrics.json", "figures"))  # the previous run's (results.csv: replaced below)
    run_id = uuid.uuid4().hex
    if getattr(result, "csv_path", None) != out / "results.csv":  # not streamed there by the master
        write_csv(result, out / "results.csv")
    metrics = (compute_metrics(result) if result.metrics is not None or len(result.data) > 1 else
               {"followers": [], "complete": False, "not_available": "the run recorded no step: no metric"})
    metrics["success"] = bool(result.ok)
    if not result.ok:
        metrics["reason"] = f"{result.status.status}: {result.status.message}"
    metrics["run_id"] = run_id
    metrics["warnings"] = getattr(result, "warnings", {"count": 0, "first": []})
    atomic_write_text(out / "metrics.json", json.dumps(_json_safe(metrics), indent=2))
    files = ["results.csv", "metrics.json"]
    if figures and len(result.data) > 1:
        from orchestration.results.figures import write_run_figures

        files += [f"figures/{p.name}" for p in write_run_figures(result, out / "figures")]
    run_info = {
        "run_id": run_id,
        "scenario": result.system.name,
        "system": result.system.to_dict(),
        "parameters": result.parameters,
        "engine": result.engine,
        "coupling": result.system.coupling,
        "versions": versions(),
        "wall_time_s": result.wall_time,
        "status": result.status,
        "notes": list(getattr(result, "notes", [])),
        "warnings": getattr(result, "warnings", {"count": 0, "first": []}),
        "files": files,
        **(extra or {}),
    }
    atomic_write_text(out / "run.json", json.dumps(_json_safe(run_info), indent=2))
    return metrics


def record_files(out: Path, names: list[str]) -> None:
    """Add ``names`` (paths relative to the run folder ``out``) to the files its ``run.json`` lists as the run's
    own, atomically, so that a later run into the folder replaces them instead of refusing them as a user's files
    (nothing happens when ``out`` holds no readable run.json)."""
    from orchestration.inputs import InputFileError, read_json

    path = out / "run.json"
    try:
        info = read_json(path, "run.json")
    except InputFileError:
        return
    files = info.get("files")
    if isinstance(files, list) and not set(names) <= set(files):
        info["files"] = [*files, *(n for n in names if n not in files)]
        atomic_write_text(path, json.dumps(info, indent=2))
