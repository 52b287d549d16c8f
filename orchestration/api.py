"""The public Python API of mwmr-fmi: what an orchestration script imports.

Every name in :data:`__all__` is public and stable (a test fails when one disappears); everything else in the
package may move.  A script::

    from orchestration import api as mwmr

    system = mwmr.scenario("paper")                                   # or mwmr.load_system("my.toml")
    plant = system.component("plant1")
    system = system.with_component(plant.with_params("robot", m=1.2 * plant.params()["robot"].m))
    result = mwmr.run(system.with_controller("smc"), engine="direct")  # or "fmpy" (the FMUs), "libcosim", "ecos"
    print(result.status, result.ok)
    x = result["plant1.x"]                                             # a column, as numpy
    frame = result.to_pandas()                                         # pandas optional
    metrics = mwmr.metrics(result)["followers"][0]["table3"]           # Table 3 of the first follower

What it holds:

- **Systems**: :func:`scenario` (a built-in by name, or a TOML file), :data:`SCENARIOS`, :func:`load_system`,
  :func:`paper`, :func:`formation`, :func:`follower_chain`; in code: :class:`System`, :class:`Component`
  (``Component.of(name, fmu, step, robot=RobotParams(...))``), :class:`Connection`, :class:`Bounds`;
  changed with ``System.with_component`` / ``with_params`` / ``with_controller`` / ``with_qp`` / ``with_overrides`` and
  ``Component.params`` / ``with_params``; :func:`validate`; a bad one raises :class:`SystemError_`.
- **Parameters**: the model table's dataclasses (:class:`RobotParams`, :class:`PlantParams`, ...), each field with
  its unit, symbol and equation; :func:`model` and :data:`MODELS` (each FMU's groups, variables, step rules);
  :data:`CONTROLLERS` and :data:`QP_BACKENDS`; a bad value raises :class:`ParameterError` naming it.
- **Runs**: :func:`run` with any of :data:`ENGINES`; its :class:`RunResult` (columns, ``to_numpy``,
  ``to_structured``, ``to_pandas``, ``status``: a :class:`RunStatus`); :func:`metrics`, :func:`summary`;
  :func:`write_run` / :func:`load_run` (a run folder), :func:`figures`, :func:`animate`.
- **Campaigns**: :func:`sweep` (a spec file, a :class:`SweepSpec` or a dict) and :func:`read_summary`;
  :func:`compare` (the paper's Tables 2 and 3 side by side).
- **FMUs**: :func:`build_fmus` (built when missing or stale) and :func:`fmu_dir` (where they are).
"""

from __future__ import annotations

import csv
from pathlib import Path

from fmus.build import default_fmu_dir, ensure_built
from fmus.models import MODELS, model
from mwmr_blocks.params import (ControllerParams, DisturbanceParams, ESOASMCParams, ESOParams, LeaderParams, MPCParams,
                                ParameterError, PlantParams, RATSMCParams, RobotParams, SMCParams)
from mwmr_blocks.qp import BACKENDS
from mwmr_blocks.registry import CONTROL_LAWS
from orchestration import arguments as arg
from orchestration.campaigns.sweep import SweepSpec, load_spec, spec_from_dict
from orchestration.campaigns.sweep import sweep as run_sweep
from orchestration.loop.engines import ENGINES
from orchestration.loop.master import run
from orchestration.results.animation import animate
from orchestration.results.files import load_run, write_run
from orchestration.results.figures import write_run_figures
from orchestration.results.metrics import compute_metrics
from orchestration.results.result import RunResult
from orchestration.results.status import RunStatus
from orchestration.results.summary import summary_lines
from orchestration.systems.bounds import Bounds
from orchestration.systems.scenarios import BUILT_IN, follower_chain, formation, paper, resolve
from orchestration.systems.system import Component, Connection, System, SystemError_, load, validate

__all__ = [
    # systems
    "SCENARIOS", "scenario", "load_system", "paper", "formation", "follower_chain", "System", "Component",
    "Connection", "Bounds", "validate", "SystemError_",
    # parameters
    "RobotParams", "PlantParams", "DisturbanceParams", "LeaderParams", "MPCParams", "ControllerParams", "ESOParams",
    "ESOASMCParams", "SMCParams", "RATSMCParams", "ParameterError", "MODELS", "model", "CONTROLLERS", "QP_BACKENDS",
    # runs
    "ENGINES", "run", "RunResult", "RunStatus", "metrics", "summary", "write_run", "load_run", "figures", "animate",
    # campaigns
    "SweepSpec", "sweep", "read_summary", "compare",
    # FMUs
    "build_fmus", "fmu_dir",
]

#: The built-in scenarios by name (``paper``, ``paper-euler``, ``formation``).
SCENARIOS: tuple[str, ...] = tuple(BUILT_IN)
#: The wheel control laws (``eso-asmc``, ``smc``, ``ratsmc``).
CONTROLLERS: tuple[str, ...] = CONTROL_LAWS
#: The MPC's QP back ends (``osqp``, ``dnn``, ``cvxpy``, ``daqp``).
QP_BACKENDS: tuple[str, ...] = tuple(BACKENDS)


def scenario(name_or_file: str | Path) -> System:
    """A built-in scenario by name (:data:`SCENARIOS`) or a system file (TOML) by path, validated."""
    return resolve(str(arg.path("name_or_file", name_or_file, optional=False)))


def load_system(path: str | Path) -> System:
    """The system of a TOML file, validated (:class:`SystemError_` names the file, the entry and the problem)."""
    return load(arg.path("path", path, optional=False))


def metrics(result: RunResult) -> dict:
    """The metrics of a run (what ``metrics.json`` holds): per follower Table 3 (``table3``), Table 2 (``table2``),
    the formation error, the torques, constraint (3) and the QP failures."""
    return compute_metrics(arg.instance("result", result, RunResult, " (what run returns)"))


def summary(result: RunResult) -> list[str]:
    """The lines ``mwmr run`` prints for a run (its metrics, per follower)."""
    return summary_lines(metrics(result))


def figures(result: RunResult, out_dir: str | Path) -> list[Path]:
    """Draw a run's figures (trajectories, formation error, torques, QP) into ``out_dir``; their paths."""
    arg.instance("result", result, RunResult, " (what run returns)")
    return write_run_figures(result, Path(arg.path("out_dir", out_dir, optional=False)))


def sweep(spec, out_dir: str | Path, *, scheduler: str | None = None, workers: int | None = None,
          limit: int | None = None, stop_time: float | None = None, fmu_dir: str | Path | None = None,
          progress: bool | None = False, keep_failed: bool = False, report: bool = True) -> dict:
    """Run a sweep (``mwmr sweep``): ``spec`` a spec file (TOML), a :class:`SweepSpec` or the spec as a dict (its
    ``[sweep]`` and ``[vary]`` tables).  Returns the counts (``cases``, ``ran``, ``failed_total``, ...) and the
    path of ``summary.csv`` (``summary``); :func:`read_summary` reads it back.  ``scheduler``: the address of an
    existing dask scheduler (default: a local cluster of ``workers`` processes).  ``report``: write its robustness
    report and figures at the end (``report.md``, ``report.html``)."""
    if isinstance(spec, dict):
        spec = spec_from_dict(spec, "<api>")
    elif not isinstance(spec, SweepSpec):
        spec = load_spec(arg.path("spec", spec, optional=False))
    arg.path("out_dir", out_dir, optional=False)
    arg.path("fmu_dir", fmu_dir)
    for name, value in (("workers", workers), ("limit", limit)):
        if value is not None:
            arg.whole(name, value)
    if stop_time is not None:
        arg.positive("stop_time", stop_time)
    if scheduler is not None:
        arg.text("scheduler", scheduler)
    for name, value in (("keep_failed", keep_failed), ("report", report)):
        arg.flag(name, value)
    return run_sweep(spec, Path(out_dir), scheduler=scheduler, workers=workers, limit=limit, stop_time=stop_time,
                     fmu_dir=fmu_dir, progress=progress, keep_failed=keep_failed, report=report)


def read_summary(out_dir: str | Path, pandas: bool = False):
    """A sweep's ``summary.csv``: one dict per case (numbers as float, ``success`` as bool), or with ``pandas`` a
    DataFrame (pandas optional: ImportError says what to install)."""
    path = Path(out_dir) / "summary.csv"
    if pandas:
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("read_summary(..., pandas=True) needs pandas: pip install pandas") from None
        return pd.read_csv(path, keep_default_na=False, na_values=[""])
    with open(path, newline="") as fh:
        return [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _value(text: str):
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def compare(scenario: str = "paper", out_dir: str | Path = "out/compare", **options) -> dict:
    """The three controllers on one scenario, their Tables 2 and 3 beside the paper's (``mwmr compare``); the
    options of :func:`orchestration.paper.compare.compare` (engine, stop_time, qp, figures, ...)."""
    from orchestration.paper.compare import compare as run_compare

    return run_compare(scenario, out_dir, **options)


def build_fmus(out_dir: str | Path | None = None) -> dict[str, Path]:
    """The four FMUs in ``out_dir`` (default: :func:`fmu_dir`), built where missing or stale; name -> path."""
    return ensure_built(out_dir)


def fmu_dir() -> Path:
    """Where the FMUs are built and found unless a folder is named (``$MWMR_FMU_DIR``, else a per-user cache)."""
    return default_fmu_dir()
