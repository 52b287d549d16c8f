"""Metrics of a run (pure functions of its recorded outputs) and the result files.

Alignment of samples: the plant's and the leader's outputs recorded at ``t_k`` are their values at ``t_k``;
the samplers (wheel controller, MPC) hold what they computed from the inputs at ``t_k`` and it is recorded at
``t_{k+1}``.  :func:`sampled` shifts the sampler columns back onto their sample times, so that the metrics
integrate ``e1(t_k)``, ``f(t_k) - f_hat(t_k)`` over ``[t0, t_end]`` with the left rule (what a fixed-step
simulation of the paper sums; see :mod:`mwmr_blocks.metrics`).
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import platform
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mwmr_blocks import metrics as M
from mwmr_blocks.params import CONVERGENCE_THRESHOLD

from .chains import AFTER_SETTLING_KEY, CONSTRAINT3, SETTLING_TIME, WHEELS, followers, formation_offset
from .csvwriter import BATCH as CSV_BATCH
from .csvwriter import format_rows
from .atomic import atomic_file, atomic_write_text, temporary_pattern
from .status import RunStatus
from .system import Component, Connection, System


@dataclass
class RunResult:
    """Recorded outputs (``data[:, 0]`` is time) with the run's status."""

    system: System
    engine: str
    columns: list[str]
    data: np.ndarray
    status: RunStatus
    wall_time: float
    parameters: dict[str, dict] = field(default_factory=dict)
    #: the metrics accumulated at every communication point while the run went on (None: from ``data``)
    metrics: dict | None = None
    #: the results.csv the run streamed (None: not streamed)
    csv_path: Path | None = None
    #: wall time of the stepping loop alone, s (``wall_time`` less loading, initialisation and closing)
    loop_time: float = float("nan")
    #: what the run had to say about its files beside its status (run.json ``notes``), e.g. a writer take-over
    notes: list = field(default_factory=list)
    #: what the components reported while stepping (a failed QP's reason, an FMU's warnings): ``count`` and the
    #: ``first`` ones with ``time``, ``component``, ``message`` (run.json and metrics.json ``warnings``)
    warnings: dict = field(default_factory=lambda: {"count": 0, "first": []})

    @property
    def ok(self) -> bool:
        return self.status.ok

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


class MetricsAccumulator:
    """The metrics of a run (Tables 2 and 3 per wheel, formation error, torques, constraint (3), QP failures),
    computed chunk by chunk from the rows ``[t, values...]`` of every communication point, so that their
    memory does not depend on the run's length.

    Alignment (see the module docstring): a plant's value recorded at ``t_k`` is its value at ``t_k``; a
    sampler's value recorded at ``t_{k+1}`` is the one it computed from the inputs at ``t_k``.  So each pair
    of consecutive rows ``(p, c)`` contributes the plant values of ``p`` and the sampler values of ``c`` at the
    time ``t_p`` over ``t_c - t_p``: the left rule of :mod:`mwmr_blocks.metrics`, whose functions compute
    every chunk's share (a chunk's first row is the previous chunk's last)."""

    def __init__(self, system, columns: list[str], parameters: dict, threshold: float = CONVERGENCE_THRESHOLD):
        self.threshold = threshold
        self.index = {c: i + 1 for i, c in enumerate(columns)}  # +1: time is column 0
        self.chains = [f for f in followers(system) if f["plant"] and f"{f['ctrl']}.e1_1" in self.index]
        self.parameters = parameters
        self.prev: np.ndarray | None = None
        self.k0 = 0  # the row index (0: the initial row) of the first row an add() works on
        # each MPC's steps per sample: a sample's outputs stand in r consecutive rows, exactly one of which has
        # an index = 1 modulo r (for Gauss-Seidel, the first); counting those counts each sample once
        self.sample_ratio = {f["mpc"]: system.ratio(system.component(f["mpc"])) for f in self.chains if f["mpc"]}
        self.acc = [self._empty(f) for f in self.chains]

    def _cols(self, inst: str, prefix: str, sep: str = "") -> list[int]:
        return [self.index[f"{inst}.{prefix}{sep}{w}"] for w in WHEELS]

    def _empty(self, f: dict) -> dict:
        a = {"t3": {k: np.zeros(4) for k in M.TABLE3}, "iae": np.zeros(4), "ise": np.zeros(4),
             "last_above": np.full(4, np.nan), "c3_actual": 0.0, "c3_desired": 0.0, "qp_failed": 0,
             "tau_cmd": math.nan, "tau_sat": math.nan, "err_final": math.nan, "err_max": -math.inf,
             "err_max_after": -math.inf}
        a["cols"] = {"e1": self._cols(f["ctrl"], "e1", "_"), "e2": self._cols(f["ctrl"], "e2", "_"),
                     "f": self._cols(f["plant"], "f"), "f_hat": self._cols(f["ctrl"], "f_hat"),
                     "tau": self._cols(f["ctrl"], "tau"), "tau_sat": self._cols(f["plant"], "tau_sat"),
                     "w": self._cols(f["plant"], "w")}
        if f["mpc"]:
            a["cols"].update(w_d=self._cols(f["mpc"], "w_d"), lx=self.index[f"{f['mpc']}.lx"],
                             ly=self.index[f"{f['mpc']}.ly"], qp=self.index[f"{f['mpc']}.qp_status"])
            a["offset"] = formation_offset(self.parameters, f["mpc"])
        return a

    def add(self, chunk: np.ndarray) -> None:
        """Take the next rows (in order; the first call's first row is the initial one)."""
        if not len(chunk):
            return
        rows = chunk if self.prev is None else np.vstack([self.prev[None, :], chunk])
        self.prev = rows[-1].copy()
        k0, self.k0 = self.k0, self.k0 + len(rows) - 1
        index = np.arange(k0 + 1, k0 + len(rows))  # the row indices of rows[1:]
        for f, a in zip(self.chains, self.acc):
            cols = a["cols"]
            a["c3_actual"] = max(a["c3_actual"], float(np.abs(rows[:, cols["w"]] @ CONSTRAINT3).max()))
            if len(rows) < 2:
                continue
            t, p, c = rows[:, 0], rows[:-1], rows[1:]
            shifted = lambda idx: np.vstack([c[:, idx], c[-1:, idx]])  # noqa: E731 - sampler values on t_p
            for k, v in M.table3(t, shifted(cols["e1"]), shifted(cols["e2"])).items():
                a["t3"][k] += v
            err = rows[:, cols["f"]] - shifted(cols["f_hat"])
            a["iae"] += M.integral_abs(t, err)
            a["ise"] += M.integral_square(t, err)
            last = M.last_exceedance(t[:-1], err[:-1], self.threshold)
            a["last_above"] = np.where(np.isnan(last), a["last_above"], last)
            tau, tau_sat = np.abs(c[:, cols["tau"]]).max(), np.abs(c[:, cols["tau_sat"]]).max()
            a["tau_cmd"] = float(tau) if math.isnan(a["tau_cmd"]) else max(a["tau_cmd"], float(tau))
            a["tau_sat"] = float(tau_sat) if math.isnan(a["tau_sat"]) else max(a["tau_sat"], float(tau_sat))
            if f["mpc"]:
                e = M.formation_error(c[:, [cols["lx"], cols["ly"]]], a["offset"])
                a["err_final"] = float(e[-1])
                a["err_max"] = max(a["err_max"], float(e.max()))
                after = p[:, 0] >= SETTLING_TIME
                if after.any():
                    a["err_max_after"] = max(a["err_max_after"], float(e[after].max()))
                a["c3_desired"] = max(a["c3_desired"], float(np.abs(c[:, cols["w_d"]] @ CONSTRAINT3).max()))
                at_sample = index % self.sample_ratio[f["mpc"]] == 1 % self.sample_ratio[f["mpc"]]
                a["qp_failed"] += int(np.sum(c[at_sample, cols["qp"]] == 2))  # MPC samples, not rows

    def result(self, complete: bool) -> dict:
        """The metrics of every follower (the dict ``metrics.json`` holds)."""
        return {"followers": [self._follower(f, a) for f, a in zip(self.chains, self.acc)], "complete": complete}

    def _follower(self, f: dict, a: dict) -> dict:
        cols = a["cols"]
        last = self.prev
        out = {"controller": f["controller"], "components": {k: f[k] for k in ("ctrl", "plant", "mpc")},
               "table3": {k: v.tolist() for k, v in a["t3"].items()}}
        # the convergence time: the pairs' samples, then the last sample (its estimate is the last recorded)
        final_err = last[cols["f"]] - last[cols["f_hat"]]
        times, reasons = M.convergence_from(a["last_above"], np.abs(final_err) > self.threshold)
        out["table2"] = {"convergence_time": times.tolist(), "IAE": a["iae"].tolist(), "ISE": a["ise"].tolist()}
        out["convergence_threshold"] = self.threshold
        not_available: dict[str, object] = {}
        if any(reasons):
            not_available["table2.convergence_time"] = reasons
        if f["mpc"]:
            out["formation_error_final_m"] = a["err_final"]
            out["formation_error_max_m"] = a["err_max"]
            if a["err_max_after"] > -math.inf:
                out[AFTER_SETTLING_KEY] = a["err_max_after"]
            else:
                out[AFTER_SETTLING_KEY] = math.nan
                not_available[AFTER_SETTLING_KEY] = (
                    f"needs samples after {SETTLING_TIME:g} s; the run ends at {float(last[0]):g} s")
            out["constraint3_desired_max"] = a["c3_desired"]
            out["qp_failed_samples"] = a["qp_failed"]
        out["constraint3_actual_max"] = a["c3_actual"]
        out["tau_commanded_max_abs"] = a["tau_cmd"]
        out["tau_applied_max_abs"] = a["tau_sat"]
        out["not_available"] = not_available
        return out


#: How a table cell names a convergence time that is not defined (the reason goes beside the table).
SHORT_REASONS = {M.IN_BAND_FROM_START: "in band", M.NOT_CONVERGED: "not conv."}

#: Units of the per-wheel metrics (e1 in rad/s, e2 in rad, f in rad/s^2, integrated over s).
METRIC_UNITS = {"IAVE": "rad", "ISVE": "rad^2/s", "IAAE": "rad s", "ISAE": "rad^2 s",
                "convergence_time": "s", "IAE": "rad/s", "ISE": "rad^2/s^3"}


def _cell(value, reason=None, unit="") -> str:
    if value is None or not math.isfinite(value):
        return "n/a" + (f" ({reason})" if reason else "")
    return f"{value:.3g}" + (f" {unit}" if unit else "")


def summary_lines(metrics: dict) -> list[str]:
    """A short, labelled table per follower (Table 3 and Table 2 per wheel, formation error, torque)."""
    lines = []
    for i, f in enumerate(metrics.get("followers", []), 1):
        na = f.get("not_available", {})
        comps = f["components"]
        lines.append(f"follower {i} ({comps['mpc']}, {comps['ctrl']}, {comps['plant']}; {f['controller']})")
        lines.append(f"  {'metric':<17}{'unit':<11}" + "".join(f"{'wheel ' + str(w):>11}" for w in WHEELS))
        rows = [(k, f["table3"][k], None) for k in f["table3"]]
        rows += [(k, f["table2"][k], na.get(f"table2.{k}")) for k in f["table2"]]
        short = SHORT_REASONS
        for key, values, reasons in rows:
            cells = []
            for w, v in enumerate(values):
                r = reasons[w] if reasons else None
                cells.append(f"{short.get(r, 'n/a') if r else _cell(v):>11}")
            lines.append(f"  {key:<17}{METRIC_UNITS[key]:<11}" + "".join(cells))
        for r in sorted({r for r in na.get("table2.convergence_time", []) if r}):
            lines.append(f"  ({short[r]}: {r})")
        if "formation_error_final_m" in f:
            lines.append(f"  formation error: final {_cell(f['formation_error_final_m'], unit='m')}, max "
                         f"{_cell(f['formation_error_max_m'], unit='m')}, max after {SETTLING_TIME:g} s "
                         f"{_cell(f[AFTER_SETTLING_KEY], na.get(AFTER_SETTLING_KEY), 'm')}")
        lines.append(f"  max applied torque {_cell(f['tau_applied_max_abs'], unit='N m')} "
                     f"(commanded {_cell(f['tau_commanded_max_abs'], unit='N m')})")
        if f.get("qp_failed_samples"):
            lines.append(f"  failed QP samples: {f['qp_failed_samples']} (the MPC held u(k-1) at each)")
    w = metrics.get("warnings") or {}
    if w.get("count"):
        first = w["first"][0]
        lines.append(f"warnings: {w['count']} (the first at t = {first['time']:.6g} s, {first['component']}: "
                     f"{first['message']}; the first {len(w['first'])} in run.json)")
    return lines


def compute_metrics(result, threshold: float = CONVERGENCE_THRESHOLD) -> dict:
    """The metrics of a run: those its master accumulated while it ran (at every communication point, whatever
    was kept in memory), else those of its recorded rows."""
    if getattr(result, "metrics", None) is not None and threshold == CONVERGENCE_THRESHOLD:
        return result.metrics
    acc = MetricsAccumulator(result.system, result.columns, result.parameters, threshold)
    acc.add(result.data)
    return acc.result(result.ok)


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


def _recorded_files(manifest: Path) -> list[str] | None:
    """The files an earlier mwmr run or comparison recorded as its own in ``manifest`` (its ``files`` list), or
    None when there is no such manifest (missing, unreadable, or not one written by mwmr)."""
    try:
        info = json.loads(manifest.read_text())
    except (OSError, ValueError):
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
    recorded = _recorded_files(out / manifest)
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


def load_run(out_dir: Path | str):
    """The run recorded in ``out_dir`` (``results.csv`` and ``run.json``) as a RunResult, for figures and
    metrics after the fact.  The system is rebuilt from ``run.json`` as recorded (not validated again, so a
    folder written by an older version still reads)."""

    out = Path(out_dir)
    try:
        info = json.loads((out / "run.json").read_text())
        sd = info["system"]
        system = System(name=sd["name"], components=[Component(**c) for c in sd["components"]],
                        connections=[Connection.parse(c) for c in sd["connections"]], start_time=sd["start_time"],
                        stop_time=sd["stop_time"], step=sd["step"], coupling=sd["coupling"],
                        source=sd.get("source", "<recorded>"))
        with open(out / "results.csv", newline="") as fh:
            header = next(csv.reader(fh))
        data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError, KeyError, TypeError, StopIteration) as exc:
        raise RunFilesError(f"{out}: not a readable run folder (results.csv, run.json): {type(exc).__name__}: {exc}") \
            from None
    if header[0] != "time" or data.shape[1] != len(header):
        raise RunFilesError(f"{out / 'results.csv'}: {len(header)} columns in the header, rows of {data.shape[1]}")
    return RunResult(system, info.get("engine", "?"), header[1:], data, RunStatus.from_dict(info.get("status", {})),
                     info.get("wall_time_s", math.nan), info.get("parameters", {}))


def write_run(result, out_dir: Path | str, extra: dict | None = None, figures: bool = True) -> dict:
    """Write ``results.csv``, ``metrics.json``, ``figures/`` (:func:`orchestration.figures.run_figures`) and,
    last, ``run.json`` into ``out_dir``, each under a temporary name renamed into place, after removing the
    previous run's files; ``run.json`` names the run (``run_id``) and the files that belong to it.  Returns
    the metrics."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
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
        from .figures import write_run_figures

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
