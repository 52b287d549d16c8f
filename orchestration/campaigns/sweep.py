"""``mwmr sweep``: Monte Carlo and parameter sweeps of co-simulations on dask.distributed.

A spec (TOML) names a base scenario and the varied quantities, each either a grid (a list of values; the
grids are crossed) or a seeded distribution (a table ``{ uniform = [lo, hi] }``, ``{ normal = [mean, sd] }``
or ``{ choice = [...] }``, drawn once per sample)::

    [sweep]
    name = "robustness"
    base = "paper"            # a built-in scenario or a system file
    samples = 100             # draws of the distributions, each crossed with every grid point
    seed = 2021
    engine = "fmpy"           # or "direct"
    stop_time = 80.0          # optional

    [vary]
    controller = ["eso-asmc", "ratsmc", "smc"]
    mass_scale = { uniform = [0.7, 1.3] }

The same spec always expands to the same cases (sample s draws from a generator seeded with ``(seed, s)``, so
every grid point sees the same draws: paired comparisons).  Each case is an independent co-simulation run on
a dask.distributed cluster: a LocalCluster by default, or an existing scheduler by address.  Every finished
case is written at once to ``DIR/cases/<id>.json`` (atomically, by rename) and ``DIR/summary.csv`` is
rewritten from them (atomically too): an interrupted sweep loses no finished case, and a rerun into the same
DIR runs only the missing ones.  A case that fails (FMU error, exception, a worker that dies) is recorded
with its error and the sweep goes on.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import signal
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from orchestration.atomic import atomic_write_text
from orchestration.interrupt import in_main_thread
from orchestration.systems.chains import AFTER_SETTLING_KEY, SPEED_ERROR_AFTER_KEY
from orchestration.loop.progress import Progress


@dataclass(frozen=True)
class Quantity:
    """A quantity a sweep varies: its kind (real, string, integer), what it changes, and how: every component of
    model ``fmu`` gets the fields ``change(group, value)`` of its parameter group ``group`` (the model table's
    dataclass, :meth:`orchestration.systems.system.Component.with_params`).  A string quantity's values are the choices of
    the dataclass field ``field``."""

    kind: str
    doc: str
    fmu: str | None = None
    group: str | None = None
    change: Callable[[Any, Any], dict] | None = None
    field: str | None = None

    def choices(self) -> tuple[str, ...] | None:
        """The values a string quantity accepts, from its dataclass field (None: any)."""
        if self.field is None:
            return None
        from fmus.models import model

        cls = next(g.cls for g in model(self.fmu).groups if g.key == self.group)
        return next(f.metadata["choices"] for f in dataclasses.fields(cls) if f.name == self.field)


#: Varied quantities by name.  Scales multiply the true plant parameters of each plant (the controllers keep the
#: nominal ones: model mismatch); offsets add to the followers' initial state.
QUANTITIES = {
    "mass_scale": Quantity("real", "true robot mass m of every plant, times this", "MecanumPlant", "robot",
                           lambda r, v: {"m": r.m * v}),
    "inertia_scale": Quantity("real", "true yaw and wheel inertias Iz, Iw of every plant, times this", "MecanumPlant",
                              "robot", lambda r, v: {"Iz": r.Iz * v, "Iw": r.Iw * v}),
    "friction_scale": Quantity("real", "true viscous friction lambda of every plant, times this", "MecanumPlant",
                               "robot", lambda r, v: {"lam": r.lam * v}),
    "disturbance_scale": Quantity("real", "disturbance amplitude of every plant, times this (1 = the paper's)",
                                  "MecanumPlant", "disturbance", lambda d, v: {"amplitude": d.amplitude * v}),
    "disturbance_omega": Quantity("real", "disturbance angular frequency of every plant, rad/s (0.2 = the paper's)",
                                  "MecanumPlant", "disturbance", lambda d, v: {"omega": v}),
    "x0_offset": Quantity("real", "initial x of every follower, + this, m", "MecanumPlant", "plant",
                          lambda p, v: {"x0": p.x0 + v}),
    "y0_offset": Quantity("real", "initial y of every follower, + this, m", "MecanumPlant", "plant",
                          lambda p, v: {"y0": p.y0 + v}),
    "theta0": Quantity("real", "initial heading of every follower, rad", "MecanumPlant", "plant",
                       lambda p, v: {"theta0": v}),
    "w0_offset": Quantity("real", "initial wheel speeds of every follower, + this on each wheel, rad/s",
                          "MecanumPlant", "plant", lambda p, v: {"w0": tuple(w + v for w in p.w0)}),
    "controller": Quantity("string", "wheel controller", "WheelController", "controller",
                           lambda c, v: {"controller": v}, field="controller"),
    "qp": Quantity("string", "QP back end", "FormationMPC", "mpc", lambda m, v: {"qp": v}, field="qp"),
    "n_followers": Quantity("integer", "number of followers (the base becomes the formation scenario)"),
}
DISTRIBUTIONS = ("uniform", "normal", "choice")
_SWEEP_KEYS = {"name", "base", "samples", "seed", "engine", "stop_time"}


class SpecError(ValueError):
    """An invalid sweep spec; the message names the file, the entry and the problem."""


@dataclass
class SweepSpec:
    name: str
    base: str
    samples: int = 1
    seed: int = 0
    engine: str = "fmpy"
    stop_time: float | None = None
    grid: dict[str, list] = field(default_factory=dict)
    random: dict[str, dict] = field(default_factory=dict)
    source: str = "<spec>"
    #: the ``[requirements]`` table (:class:`orchestration.campaigns.robustness.Requirements`; defaults for the others)
    requirements: dict = field(default_factory=dict)

    def rules(self):
        from orchestration.campaigns.robustness import Requirements

        return Requirements(**self.requirements)


def load_spec(path: Path | str) -> SweepSpec:
    from orchestration.inputs import InputFileError, read_toml

    try:
        data = read_toml(path, "sweep spec")
    except InputFileError as exc:
        raise SpecError(str(exc)) from None
    return spec_from_dict(data, str(path))


def spec_from_dict(data: dict, source: str, resolve_base: bool = True) -> SweepSpec:
    def fail(entry, what):
        raise SpecError(f"{source}: {entry}: {what}")

    if not isinstance(data, dict):
        fail("top level", f"a {type(data).__name__}, not a table")
    unknown = set(data) - {"sweep", "vary", "requirements"}
    if unknown:
        fail("top level", f"unknown key(s) {', '.join(sorted(unknown))}")
    for table in ("sweep", "vary", "requirements"):
        if not isinstance(data.get(table, {}), dict):
            fail(table, f"{data[table]!r} must be a table")
    head = data.get("sweep", {})
    if "name" in head and not (isinstance(head["name"], str) and head["name"]):
        fail("sweep.name", f"{head['name']!r} must be a non-empty string")
    unknown = set(head) - _SWEEP_KEYS
    if unknown:
        fail("sweep", f"unknown key(s) {', '.join(sorted(unknown))}")
    if not isinstance(head.get("base"), str):
        fail("sweep.base", f"{head.get('base')!r} must be a scenario name or a system file")
    samples, seed = head.get("samples", 1), head.get("seed", 0)
    for key, v in (("samples", samples), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "samples" else 0):
            fail(f"sweep.{key}", f"{v!r} must be a {'positive' if key == 'samples' else 'non-negative'} integer")
    engine = head.get("engine", "fmpy")
    if engine not in ("fmpy", "direct"):
        fail("sweep.engine", f"{engine!r} must be fmpy or direct")
    stop = head.get("stop_time")
    if stop is not None and (isinstance(stop, bool) or not isinstance(stop, (int, float)) or stop <= 0):
        fail("sweep.stop_time", f"{stop!r} must be a positive number")
    grid, rand = {}, {}
    for name, value in data.get("vary", {}).items():
        if name not in QUANTITIES:
            fail(f"vary.{name}", f"unknown quantity; known: {', '.join(QUANTITIES)}")
        kind = QUANTITIES[name].kind
        if isinstance(value, list):
            if not value:
                fail(f"vary.{name}", "an empty grid")
            for v in value:
                _check_value(fail, f"vary.{name}", kind, v)
            grid[name] = list(value)
        elif isinstance(value, dict):
            if len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
                fail(f"vary.{name}", f"{value!r} must be one of {{ uniform = [lo, hi] }}, {{ normal = [mean, sd] }}, "
                                     "{ choice = [...] }")
            dist, args = next(iter(value.items()))
            if not isinstance(args, list) or (dist != "choice" and len(args) != 2) or not args:
                fail(f"vary.{name}.{dist}", f"{args!r} has the wrong number of values")
            if dist != "choice" and kind != "real":
                fail(f"vary.{name}", f"a {dist} distribution needs a real quantity, {name} is {kind}")
            for v in args:
                _check_value(fail, f"vary.{name}.{dist}", kind if dist == "choice" else "real", v)
            if dist == "uniform" and not args[0] < args[1]:
                fail(f"vary.{name}.uniform", f"{args!r}: lo must be below hi")
            if dist == "normal" and not args[1] >= 0:
                fail(f"vary.{name}.normal", f"{args!r}: the standard deviation must not be negative")
            rand[name] = {dist: list(args)}
        else:
            fail(f"vary.{name}", f"{value!r} must be a list (grid) or a table (distribution)")
    from orchestration.campaigns.robustness import Requirements
    from orchestration.systems.scenarios import resolve

    if resolve_base:
        try:
            resolve(head["base"])
        except ValueError as exc:
            fail("sweep.base", str(exc))
    req = data.get("requirements", {})
    if not isinstance(req, dict):
        fail("requirements", "must be a table")
    unknown = set(req) - {f.name for f in dataclasses.fields(Requirements)}
    if unknown:
        fail("requirements", f"unknown key(s) {', '.join(sorted(unknown))}; known: "
                             f"{', '.join(f.name for f in dataclasses.fields(Requirements))}")
    try:
        Requirements(**req)
    except (TypeError, ValueError) as exc:
        fail("requirements", str(exc))
    return SweepSpec(name=str(head.get("name", Path(source).stem)), base=head["base"], samples=samples, seed=seed,
                     engine=engine, stop_time=None if stop is None else float(stop), grid=grid, random=rand,
                     source=source, requirements=dict(req))


def _check_value(fail, entry, kind, v):
    name = entry.split(".")[1] if entry.startswith("vary.") else ""
    allowed = QUANTITIES[name].choices() if name in QUANTITIES else None
    if allowed is not None and isinstance(v, str) and v not in allowed:
        fail(entry, f"{v!r} is not one of {', '.join(allowed)}")
    if kind == "string" and not isinstance(v, str):
        fail(entry, f"{v!r} must be a string")
    if kind == "integer" and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
        fail(entry, f"{v!r} must be a positive integer")
    if kind == "real" and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
        fail(entry, f"{v!r} must be a finite number")


def context_hash(spec: SweepSpec) -> str:
    """What decides every case's result besides its own values: the base system's contents (components,
    parameters, connections, steps, coupling), the stop time, the engine and the source hash of the blocks and
    FMUs.  Part of every case id, so that a resume under other settings runs the cases again."""
    from fmus.build import source_hash
    from orchestration.systems.scenarios import resolve

    base = resolve(spec.base)
    stop = spec.stop_time if spec.stop_time is not None else base.stop_time
    text = json.dumps({"base": base.to_dict(), "stop_time": stop, "engine": spec.engine, "sources": source_hash()},
                      sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()


def expand(spec: SweepSpec, limit: int | None = None, context: str | None = None) -> Iterator[dict]:
    """The cases of a spec, in a fixed order, one at a time (``limit``: only the first ones are made):
    ``{"id": ..., "sample": s, <quantity>: value, ...}``; ``context``: the :func:`context_hash` their ids are made
    with (default: this spec's under these sources; a sweep folder records the one its cases were made with)."""
    names = sorted(spec.grid)
    context = context_hash(spec) if context is None else context
    n = 0
    for s in range(spec.samples):
        rng = np.random.default_rng([spec.seed, s])
        draws = {}
        for name in sorted(spec.random):
            dist, args = next(iter(spec.random[name].items()))
            if dist == "uniform":
                draws[name] = float(rng.uniform(args[0], args[1]))
            elif dist == "normal":
                draws[name] = float(rng.normal(args[0], args[1]))
            else:
                draws[name] = args[int(rng.integers(len(args)))]
        for combo in itertools.product(*(spec.grid[n_] for n_ in names)):
            if limit is not None and n >= limit:
                return
            values = {**dict(zip(names, combo)), **draws}
            key = json.dumps({"sample": s, **values, "context": context}, sort_keys=True)
            yield {"id": f"{n:0{CASE_NUMBER_DIGITS}d}-{hashlib.sha1(key.encode()).hexdigest()[:8]}", "sample": s,
                   **values}
            n += 1


# ------------------------------------------------------------------------------------------------
def case_system(spec: SweepSpec, case: dict):
    """The co-simulation system of one case: the base (or the formation scenario for ``n_followers``) with each
    varied quantity applied to the parameter dataclasses of its components (:class:`Quantity`)."""
    from orchestration.systems.scenarios import formation, resolve

    system = formation(int(case["n_followers"])) if "n_followers" in case else resolve(spec.base)
    for name, q in QUANTITIES.items():
        if name not in case or q.change is None:
            continue
        system.components = [c.with_params(q.group, **q.change(c.params()[q.group], case[name]))
                             if c.fmu == q.fmu else c for c in system.components]
    return system.with_overrides(stop_time=spec.stop_time)


def run_case(spec_dict: dict, case: dict, fmu_dir: str, workdir: str | None = None) -> dict:
    """Run one case and return its summary row; never raises (a failure is a row with its error).  ``workdir``:
    where its FMUs are extracted (the sweep's own folder, which the sweep removes however its workers end)."""
    start = time.perf_counter()
    row: dict[str, Any] = {"id": case["id"], **{k: v for k, v in case.items() if k != "id"}}
    try:
        from orchestration.loop.master import run
        from orchestration.results.metrics import compute_metrics

        spec = SweepSpec(**spec_dict)
        system = case_system(spec, case)
        # streamed like a run: the metrics accumulate at every communication point and only the first and last
        # rows stay in memory, so a worker's memory does not depend on the case's length
        result = run(system, engine=spec.engine, fmu_dir=fmu_dir, progress=False, keep_every=max(system.n_steps, 1),
                     workdir=Path(workdir) if workdir else None)
        if result.metrics is not None or len(result.data) > 1:
            row.update(row_metrics(result, compute_metrics(result)))
        st = result.status
        row["status"] = st.status  # ok, failed, diverged, interrupted
        row["error"] = "" if result.ok else (st.message if st.status != "failed" else
                                            f"{st.component}: {st.call} at t = {st.time}: {st.message}")
    except Exception as exc:  # anything: recorded, the sweep goes on
        row["status"] = "failed"
        row["error"] = f"{type(exc).__name__}: {exc}"
    apply_requirements(row, SweepSpec(**spec_dict))
    row["wall_time_s"] = time.perf_counter() - start
    return row


def row_metrics(result, metrics: dict) -> dict:
    """A case row's metrics from a run's ``metrics`` (``metrics.json``'s dict): Tables 3 and 2 of the first follower
    per wheel (``IAVE_w1`` ...) and the worst follower's values the requirements read
    (:attr:`orchestration.campaigns.robustness.Requirements.ROW_KEYS`)."""
    fs = metrics["followers"]
    if not fs:
        return {}
    out: dict[str, Any] = {}
    for table in ("table3", "table2"):
        for metric, values in fs[0][table].items():
            for w, v in enumerate(values, start=1):
                out[f"{metric}_w{w}"] = v
    out["formation_error_final_m"] = max(f.get("formation_error_final_m", math.nan) for f in fs)
    out["formation_error_after_settling_m"] = max(f.get(AFTER_SETTLING_KEY, math.nan) for f in fs)
    out["wheel_speed_error_after_settling_rad_s"] = max(f[SPEED_ERROR_AFTER_KEY] for f in fs)
    out["tau_max_abs"] = max(f["tau_commanded_max_abs"] for f in fs)
    out["tau_applied_max_abs"] = max(f["tau_applied_max_abs"] for f in fs)
    out["torque_ratio"] = max(f["tau_commanded_max_abs"] /
                              result.system.component(f["components"]["plant"]).params()["robot"].tau_max for f in fs)
    return out


def load_case(path: Path | str):
    """The sweep spec, the case row and the system of the case file ``DIR/cases/<id>.json`` (its sweep's
    ``DIR/spec.json`` says the rest), for ``mwmr run --case``; SpecError when either cannot be read, or when the
    row is not the case its folder's spec makes under its id (an edited id or value, a value of the wrong type,
    a case of another sweep): :func:`check_row`."""
    from orchestration.inputs import InputFileError, read_json

    path = Path(path)
    where = "DIR/cases/<id>.json beside DIR/spec.json"
    try:
        row = read_json(path, "case file", table=False)
    except InputFileError as exc:
        raise SpecError(f"{exc} (a case of a sweep folder: {where})") from None
    folder = path.parent.parent
    if not (folder / "spec.json").exists():
        raise SpecError(f"{path}: not a case of a sweep folder ({where}): no {folder / 'spec.json'}")
    spec = folder_spec(folder)
    problem = check_row(row, path, folder_cases(folder, spec))
    if problem:
        raise SpecError(problem)
    case = {k: v for k, v in row.items() if k == "id" or k == "sample" or k in QUANTITIES}
    return spec, row, case_system(spec, case)


#: The keys of a case row that are neither metrics nor varied quantities, with the types they must have.
_ROW_TEXT = ("id", "status", "error")
_ROW_FLAGS = ("success",)


def check_row(row, path: Path, cases: dict[str, dict] | None) -> str | None:
    """What is wrong with the case row ``row`` read from ``path`` (None: nothing): not a table, an id that is not
    its file's name, a status that is none of :data:`~orchestration.results.status.STATUSES`, a metric that is not
    a number; and, given the ``cases`` its folder's spec makes (by id; None: not known), an id that is none of them
    or a sample or varied value other than that case's (an edited file, or one of another sweep)."""
    from orchestration.results.status import STATUSES

    if not isinstance(row, dict):
        return f"{path}: no case row of mwmr sweep (a JSON {type(row).__name__}, not a table)"
    if row.get("id") != path.stem:
        return f"{path}: its id {row.get('id')!r} is not its file's name ({path.stem!r})"
    if row.get("status") not in STATUSES:
        return f"{path}: its status {row.get('status')!r} is none of {', '.join(STATUSES)}"
    for key, value in row.items():
        if key in _ROW_TEXT or key in QUANTITIES or key == "sample":
            continue
        if key in _ROW_FLAGS or key.startswith("req_"):
            ok = isinstance(value, bool) or value is None
        else:  # a metric: a number (NaN too), or null where there is none
            ok = value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))
        if not ok:
            return f"{path}: its {key} is {value!r}, not a {'flag' if key in _ROW_FLAGS else 'number'}"
    if not isinstance(row.get("error", ""), str):
        return f"{path}: its error is {row['error']!r}, not a text"
    if cases is None:
        return None
    case = cases.get(row["id"])
    if case is None:
        return (f"{path}: its id {row['id']!r} is none of the {len(cases)} cases its folder's spec.json makes (an "
                f"edited id, or a case of another sweep)")
    for key in sorted({k for k in row if k in QUANTITIES or k == "sample"} | set(case) - {"id"}):
        got, want = row.get(key, "<missing>"), case.get(key, "<none>")
        if type(got) is not type(want) or got != want:
            return (f"{path}: its {key} is {got!r}; case {row['id']} of its folder's spec.json has {want!r} (an "
                    f"edited value, or a case of another sweep)")
    return None


def recorded_context(out: Path) -> str | None:
    """The context hash the cases of the sweep folder ``out`` were made with, as its spec.json records it (None: a
    folder of an earlier version records none)."""
    from orchestration.inputs import InputFileError, read_json

    try:
        recorded = read_json(Path(out) / "spec.json", "spec.json").get("context")
    except InputFileError:
        return None
    return recorded if isinstance(recorded, str) else None


def _current_context(spec: SweepSpec) -> str | None:
    """:func:`context_hash` of ``spec`` under these sources, or None where its base cannot be resolved from here (a
    system file given by a relative path)."""
    try:
        return context_hash(spec)
    except ValueError:
        return None


def folder_context(out: Path, spec: SweepSpec) -> tuple[str | None, bool]:
    """The context hash the cases of the sweep folder ``out`` were made with (:func:`recorded_context`; for an
    earlier version's folder, this spec's under these sources) and whether these sources and settings make the
    same one."""
    recorded, now = recorded_context(out), _current_context(spec)
    return (now, True) if recorded is None else (recorded, recorded == now)


def folder_cases(out: Path, spec: SweepSpec) -> dict[str, dict] | None:
    """The cases the spec of the sweep folder ``out`` makes, by id, with the context its cases were made with, as
    far as its case files go (a case's id starts with its number: an earlier run with a larger ``--limit`` left
    more than spec.json's count); None when it cannot be known (an earlier version's folder whose base cannot be
    resolved from here)."""
    context = recorded_context(out) or _current_context(spec)  # (the sources' own hash only where none is recorded)
    if context is None:
        return None
    numbers = [int(f.name[:CASE_NUMBER_DIGITS]) for f in (Path(out) / "cases").glob("*.json")
               if f.name[:CASE_NUMBER_DIGITS].isdigit()]
    return {c["id"]: c for c in expand(spec, max(numbers, default=-1) + 1, context)}


#: The digits of a case's number at the start of its id (``00042-1a2b3c4d``).
CASE_NUMBER_DIGITS = 5


#: How close a replay's metrics must be to its case row's, relative to max(1, |value|) (``mwmr run --case``).
REPLAY_TOLERANCE = 1e-12


def replay_difference(row: dict, again: dict) -> tuple[float, str]:
    """The largest relative difference (to max(1, |value|)) between a case row's metrics and a replay's ``again``,
    and the key it is at ("" when every value is equal; NaN equals NaN, a value missing from the row differs)."""
    worst, where = 0.0, ""
    for key, value in again.items():
        old = row.get(key)
        if not isinstance(old, (int, float)) or isinstance(old, bool):
            d = math.inf  # the row has no such number
        elif math.isnan(value) and math.isnan(old):
            d = 0.0
        elif math.isfinite(value) and math.isfinite(old):
            d = abs(value - old) / max(1.0, abs(old))
        else:
            d = 0.0 if value == old else math.inf
        if d > worst:
            worst, where = d, key
    return worst, where


def apply_requirements(row: dict, spec: SweepSpec) -> dict:
    """``row`` with its pass/fail per requirement of ``spec`` (``req_<name>``) and ``success`` (all pass)."""
    from orchestration.campaigns.robustness import apply

    return apply(row, spec.rules())


def finished_rows(out: Path, cases: dict[str, dict] | None = None, strict: bool = False) -> dict[str, dict]:
    """The case rows already in ``out/cases``, each checked (:func:`check_row`, against ``cases`` when given).
    A file that is none (unreadable, not JSON, or not a case of this sweep) is named on stderr and its case run
    again; with ``strict`` (a report, which runs nothing) it is refused: SpecError naming it and what is wrong."""
    from orchestration.inputs import InputFileError, read_json

    rows = {}
    for f in sorted((out / "cases").glob("*.json")):
        try:
            row = read_json(f, "case file", table=False)
            # (a resume checks the rows of its own cases against them; a row of a case it does not run, left by
            # a run with a larger --limit, is kept as it is: only a report, strict, needs every row to be one)
            own = cases is not None and (strict or (isinstance(row, dict) and row.get("id") in cases))
            problem = check_row(row, f, cases if own else None)
        except InputFileError as exc:
            problem = str(exc)
        if problem and strict:
            raise SpecError(f"{problem}: no report is made from it (remove the file, or run the sweep again into "
                            f"{out}: it runs that case again)")
        if problem:
            print(f"mwmr sweep: warning: {problem}; its case is run again", file=sys.stderr)
            continue
        rows[row["id"]] = row
    return rows


def _connect(client_cls, address: str):
    """A client of the scheduler at ``address``, or TimeoutError when it does not answer within dask's connect
    timeout (``distributed.comm.timeouts.connect``): a socket that accepts and stays silent would otherwise hold
    the sweep for ever (dask's own timeout covers the connection, not its handshake)."""
    import threading

    import dask
    from dask.utils import parse_timedelta

    timeout = parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"))
    got: dict = {}

    def connect():
        try:
            got["client"] = client_cls(address, timeout=timeout)
        except BaseException as exc:  # handed to the caller
            got["error"] = exc

    thread = threading.Thread(target=connect, daemon=True)
    thread.start()
    thread.join(timeout + min(CONNECT_GRACE_S, timeout))  # the handshake: at most as long again as the connect
    if thread.is_alive():
        raise TimeoutError(f"no answer from the scheduler within {timeout:g} s (it accepted the connection and "
                           f"stayed silent: is it a dask scheduler?)")
    if "error" in got:
        raise got["error"]
    return got["client"]


#: Seconds beyond dask's connect timeout that a scheduler's handshake may take (at most the connect timeout again).
CONNECT_GRACE_S = 5.0


def case_count(spec: SweepSpec) -> int:
    """How many cases the spec makes (samples x the grid's combinations), computed without making them."""
    return spec.samples * math.prod(len(v) for v in spec.grid.values())


def write_summary(out: Path, rows: list[dict]) -> Path:
    rows = sorted(rows, key=lambda r: r["id"])  # the same rows give the same file, whatever the finishing order
    columns: list[str] = []
    for r in rows:
        for k in r:
            if k not in columns:
                columns.append(k)
    # status, error and wall time last
    columns = [c for c in columns if c not in ("status", "error", "wall_time_s")] + ["status", "error", "wall_time_s"]
    from io import StringIO

    buf = StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    path = out / "summary.csv"
    atomic_write_text(path, buf.getvalue())
    return path


#: The most cases a spec may make without ``--limit`` (each is expanded in memory before the sweep starts).
MAX_CASES = 100_000
#: The lock of a sweep folder (as a run's: an exclusive flock, see orchestration.results.outdir).
SWEEP_LOCK = ".mwmr-sweep.lock"


def sweep(spec: SweepSpec, out: Path | str, scheduler: str | None = None, workers: int | None = None,
          limit: int | None = None, stop_time: float | None = None, fmu_dir: Path | str | None = None,
          progress: bool | None = None, keep_failed: bool = False, report: bool = True) -> dict:
    """Run the spec's cases that ``out`` does not hold yet (made under the same settings: see
    :func:`context_hash`), and again those that failed unless ``keep_failed``; return counts and the summary
    path (and ``cases_wall_time_s``, the cases' share of ``wall_time_s``).  ``report=False``: no figures and no
    report at the end (:func:`report` writes them later from the case files)."""
    import dataclasses

    try:
        import dask.distributed  # noqa: F401 - only whether it is there: _run_cases uses it
    except ImportError as exc:
        raise SpecError(f"mwmr sweep needs dask.distributed: pip install \".[sweep]\" ({exc})") from None

    if stop_time is not None:
        spec = dataclasses.replace(spec, stop_time=float(stop_time))
    _check_base(spec)
    out = Path(out)
    total = case_count(spec)
    if total > MAX_CASES and limit is None:
        raise SpecError(f"the spec makes {total:,} cases, more than {MAX_CASES:,}: give --limit N to run the first N "
                        f"(or make fewer samples or grid points)")
    (out / "cases").mkdir(parents=True, exist_ok=True)
    from orchestration.results.outdir import locked

    with locked(out, SWEEP_LOCK):  # one sweep per folder (FolderInUse names the other one)
        return _sweep_locked(spec, out, scheduler, workers, limit, fmu_dir, progress, keep_failed, report)


def _check_base(spec: SweepSpec) -> None:
    """Refuse, before any cluster starts, a sweep whose base system cannot run with its stop time (infinite, or
    not a whole number of base steps): every case would fail alike. (A varied value that is out of range fails
    its own cases only, each recorded.)"""
    from orchestration.systems.scenarios import resolve
    from orchestration.systems.system import validate

    try:
        validate(resolve(spec.base).with_overrides(stop_time=spec.stop_time))
    except ValueError as exc:
        raise SpecError(f"{spec.source}: no case can run: {exc}") from None


def _run_cases(spec, spec_dict, todo, done, out, scheduler, workers, fmu_dir, progress, work, scratch) -> int:
    """Run the cases ``todo`` on a cluster (an existing scheduler's, else a LocalCluster made here), writing each
    one's row as it finishes; the number that failed and the seconds from the first case's submission to the last
    one's row (the cluster up: its start is not in it)."""
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    failures = 0
    if scheduler:
        client = _connect(Client, scheduler)
    else:
        # the dashboard on a free port: dashboard_address=None does not turn it off (dask/distributed#8136),
        # and a second cluster on the machine would warn that port 8787 is taken
        # its workers start with SIGINT ignored (a process that starts so keeps it): a Ctrl-C to the terminal's
        # process group then reaches this process alone, which closes the cluster in order (no worker
        # traceback, every case's FMUs removed by its own run); dask's scratch space goes with the cluster
        import dask

        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main_thread() else None
        try:
            with dask.config.set({"temporary-directory": scratch}):
                # silence_logs: the workers' own log lines (at the cluster's close, heartbeats that find the
                # scheduler gone print tracebacks); a case's failure is in its row, not in a log
                cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                       processes=True, dashboard_address=":0", local_directory=scratch,
                                       silence_logs=logging.CRITICAL)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        client = Client(cluster)
    try:
        # a LocalCluster's workers extract into the sweep's folder (removed below however they end); the
        # workers of an existing scheduler, maybe on other machines, into their own temporary folder
        where = None if scheduler else str(work)
        submitted = time.perf_counter()
        futures = {client.submit(run_case, spec_dict, c, fmu_dir, where, key=f"case-{c['id']}", pure=False): c
                   for c in todo}
        bar = Progress(len(todo), spec.name, "case", progress)
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker died or the task could not run
                row = {"id": case["id"], **{k: v for k, v in case.items() if k != "id"}, "status": "failed",
                       "success": False, "error": f"{type(exc).__name__}: {exc}", "wall_time_s": math.nan}
            failures += row["status"] != "ok"
            atomic_write_text(out / "cases" / f"{row['id']}.json", json.dumps(row))
            done[row["id"]] = row
            write_summary(out, list(done.values()))
            bar.update(1)
        bar.close()
        elapsed = time.perf_counter() - submitted
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return failures, elapsed


def _sweep_locked(spec, out, scheduler, workers, limit, fmu_dir, progress, keep_failed, report=True) -> dict:
    import dataclasses

    from fmus.build import ensure_built, resolve_fmu_dir

    context = context_hash(spec)
    cases = list(expand(spec, limit, context))
    done = finished_rows(out, {c["id"]: c for c in cases})
    todo = [c for c in cases if c["id"] not in done or (done[c["id"]]["status"] != "ok" and not keep_failed)]
    atomic_write_text(out / "spec.json", json.dumps({**dataclasses.asdict(spec), "cases": len(cases),
                                                     "context": context}, indent=2))

    fmu_dir = str(resolve_fmu_dir(fmu_dir).resolve())
    if spec.engine == "fmpy":
        ensure_built(fmu_dir)  # once, here: the workers only read them
    spec_dict = dataclasses.asdict(spec)
    start = time.perf_counter()
    failures, cases_wall = 0, 0.0
    if todo:
        # where a LocalCluster's cases extract their FMUs: absolute (FMPy makes a file URI of it; a relative --out
        # failed every case at fmi2Instantiate)
        work = (out / ".work").resolve()
        work.mkdir(exist_ok=True)
        scratch = tempfile.mkdtemp(prefix="mwmr-dask-")
        try:
            failures, cases_wall = _run_cases(spec, spec_dict, todo, done, out, scheduler, workers, fmu_dir,
                                              progress, work, scratch)
        except BaseException:
            # interrupted (a signal unwinds from anywhere, also between a case's file and the summary's rewrite)
            # or failed: summary.csv is made again from the case files, so that it holds every finished case
            finished = finished_rows(out)
            rows = [apply_requirements(finished[c["id"]], spec) for c in cases if c["id"] in finished]
            if rows:
                write_summary(out, rows)
            raise
        finally:  # the cases' extracted FMUs and dask's scratch space, also of workers a signal ended abruptly
            shutil.rmtree(work, ignore_errors=True)
            shutil.rmtree(scratch, ignore_errors=True)
    rows = [apply_requirements(done[c["id"]], spec) for c in cases if c["id"] in done]  # (this spec's requirements)
    summary = write_summary(out, rows)
    if rows and report:
        write_outputs(spec, rows, out)
    return {"cases": len(cases), "ran": len(todo), "skipped": len(cases) - len(todo), "failed_now": failures,
            "failed_total": sum(r["status"] != "ok" for r in rows), "ok_total": sum(r["status"] == "ok" for r in rows),
            "wall_time_s": time.perf_counter() - start, "cases_wall_time_s": cases_wall, "summary": str(summary)}


def write_outputs(spec: SweepSpec, rows: list[dict], out: Path) -> None:
    """The sweep's figures and its robustness report (``report.md``, ``report.html``) from its case rows."""
    from orchestration.campaigns.robustness import write_report
    from orchestration.campaigns.sweep_figures import write_sweep_figures

    write_sweep_figures(spec, rows, out / "figures")
    write_report(spec, rows, out, spec.rules(), f"{len(rows)} case files in {out / 'cases'}")


def folder_spec(out: Path) -> SweepSpec:
    """The spec a sweep folder was made with, from its ``spec.json`` (what :func:`sweep` writes there: the spec's
    fields, the case count and the context of its ids), checked as a spec file is (:func:`spec_from_dict`, the
    base not resolved: a report is made where the folder is); SpecError naming the field when it is not one."""
    from orchestration.inputs import InputFileError, read_json

    path = Path(out) / "spec.json"
    try:
        data = read_json(path, "spec.json")
    except InputFileError as exc:
        raise SpecError(f"{out}: not a sweep folder: {exc}") from None
    fields = {f.name for f in dataclasses.fields(SweepSpec)}
    unknown = set(data) - fields - {"cases", "context"}
    if unknown:
        raise SpecError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}: not the spec.json of mwmr sweep")
    for key in ("grid", "random", "requirements"):
        if not isinstance(data.get(key, {}), dict):
            raise SpecError(f"{path}: its {key} is {data[key]!r}, not a table")
    both = set(data.get("grid", {})) & set(data.get("random", {}))
    if both:
        raise SpecError(f"{path}: {', '.join(sorted(both))} both in grid and random")
    cases = data.get("cases", 0)
    if isinstance(cases, bool) or not isinstance(cases, int) or cases < 0:
        raise SpecError(f"{path}: its cases is {cases!r}, not a case count")
    if not isinstance(data.get("context", ""), str) or not isinstance(data.get("source", ""), str):
        raise SpecError(f"{path}: its context and source must be texts")
    head = {k: data[k] for k in _SWEEP_KEYS if data.get(k) is not None}
    spec = spec_from_dict({"sweep": head, "vary": {**data.get("grid", {}), **data.get("random", {})},
                           "requirements": data.get("requirements", {})}, str(path), resolve_base=False)
    spec.source = data.get("source", spec.source)
    return spec


def report(out: Path | str) -> dict:
    """Rewrite ``summary.csv``, the figures and the report of the sweep folder ``out`` from its case files and its
    ``spec.json``, running nothing (``mwmr sweep --report DIR``)."""
    out = Path(out)
    spec = folder_spec(out)
    rows = [apply_requirements(r, spec) for r in finished_rows(out, folder_cases(out, spec), strict=True).values()]
    if not rows:
        raise SpecError(f"{out}: no case file in {out / 'cases'}")
    summary = write_summary(out, rows)
    write_outputs(spec, rows, out)
    return {"cases": len(rows), "summary": str(summary), "report": str(out / "report.md"),
            "ok_total": sum(r["status"] == "ok" for r in rows), "successes": sum(r["success"] for r in rows)}