"""The public Python API (orchestration.api): its names stay, each is documented, and what it returns agrees with
what the command line writes."""

import inspect
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from orchestration import api as mwmr

#: The public names a script may rely on; removing one is a breaking change (this list changes only by adding).
PUBLIC = {
    "SCENARIOS", "scenario", "load_system", "paper", "formation", "follower_chain", "System", "Component",
    "Connection", "Bounds", "validate", "SystemError_",
    "RobotParams", "PlantParams", "DisturbanceParams", "LeaderParams", "MPCParams", "ControllerParams", "ESOParams",
    "ESOASMCParams", "SMCParams", "RATSMCParams", "ParameterError", "MODELS", "model", "CONTROLLERS", "QP_BACKENDS",
    "ENGINES", "run", "RunResult", "RunStatus", "metrics", "summary", "write_run", "load_run", "figures", "animate",
    "SweepSpec", "sweep", "read_summary", "compare",
    "build_fmus", "fmu_dir",
}


def test_every_public_name_is_there_and_documented():
    assert PUBLIC <= set(mwmr.__all__), sorted(PUBLIC - set(mwmr.__all__))
    for name in mwmr.__all__:
        obj = getattr(mwmr, name)  # AttributeError: listed but gone
        if callable(obj):
            assert inspect.getdoc(obj), f"orchestration.api.{name} has no docstring"
    namespace: dict = {}
    exec("from orchestration.api import *", namespace)
    assert set(mwmr.__all__) <= set(namespace)


@pytest.fixture(scope="module")
def short_run():
    system = mwmr.scenario("paper").with_overrides(stop_time=2.0)
    plant = system.component("plant1")
    system = system.with_component(plant.with_params("robot", m=1.2 * plant.params()["robot"].m))
    return mwmr.run(system.with_controller("smc"), engine="direct", progress=False)


def test_a_script_changes_parameters_and_reads_results_every_way(short_run):
    r = short_run
    assert r.ok and r.status.status == "ok"
    assert r.system.component("ctrl1").params()["controller"].controller == "smc"
    assert r.system.component("plant1").params()["robot"].m == pytest.approx(360.0)
    data = r.to_numpy()
    assert data.shape == (201, 1 + len(r.columns)) and np.array_equal(data[:, 0], r.time)
    assert np.array_equal(r["plant1.x"], data[:, 1 + r.columns.index("plant1.x")])
    s = r.to_structured()
    assert s.dtype.names[0] == "time" and np.array_equal(s["plant1.x"], r["plant1.x"])
    frame = r.to_pandas()
    assert list(frame.columns) == r.columns and frame.index.name == "time"
    assert np.array_equal(frame.index.to_numpy(), r.time) and np.array_equal(frame["plant1.x"].to_numpy(), r["plant1.x"])
    m = mwmr.metrics(r)["followers"][0]
    assert m["controller"] == "smc" and len(m["table3"]["IAVE"]) == 4
    assert any("IAVE" in line for line in mwmr.summary(r))


def test_without_pandas_the_message_says_what_to_install(short_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError, match="pip install pandas"):
        short_run.to_pandas()
    with pytest.raises(ImportError, match="pip install pandas"):
        mwmr.read_summary(".", pandas=True)


def test_a_run_written_and_loaded_back_is_the_same(short_run, tmp_path):
    mwmr.write_run(short_run, tmp_path / "r", figures=False)
    back = mwmr.load_run(tmp_path / "r")
    assert back.columns == short_run.columns and np.array_equal(back.data, short_run.data)
    assert back.status == short_run.status


def test_a_system_built_in_code_from_the_dataclasses_validates_and_runs():
    comps, conns = mwmr.follower_chain(1, (0.0, -0.3), (-0.1, 0.0), 0.01, "rk4", controller="ratsmc")
    leader = mwmr.Component.of("leader", "MecanumLeader", 0.01, leader=mwmr.LeaderParams(a=0.5))
    system = mwmr.System("mine", [leader, *comps], conns, stop_time=1.0)
    mwmr.validate(system)
    r = mwmr.run(system, engine="direct", progress=False)
    assert r.ok and r.system.component("mpc1").params()["mpc"].offset[:2] == (0.0, -0.3)
    with pytest.raises(mwmr.ParameterError, match=r"LeaderParams.omega_ref = -1.0 \[rad/s\] is invalid"):
        mwmr.LeaderParams(omega_ref=-1.0)


def test_a_sweep_from_python_reads_back_as_rows_and_as_a_dataframe(tmp_path, fmu_paths):
    spec = {"sweep": {"name": "api", "base": "paper", "samples": 2, "seed": 3, "engine": "direct", "stop_time": 1.0},
            "vary": {"mass_scale": {"uniform": [0.9, 1.1]}}}
    res = mwmr.sweep(spec, tmp_path / "s", workers=1, fmu_dir=next(iter(fmu_paths.values())).parent, report=False)
    assert not (tmp_path / "s" / "report.md").exists()
    assert res["cases"] == 2 and res["failed_total"] == 0
    rows = mwmr.read_summary(tmp_path / "s")
    frame = mwmr.read_summary(tmp_path / "s", pandas=True)
    # (1 s is too short to settle: success, "final formation error below 1 mm", is False, as a bool)
    assert len(rows) == len(frame) == 2 and all(r["status"] == "ok" and r["success"] is False for r in rows)
    assert list(frame["IAVE_w1"]) == [r["IAVE_w1"] for r in rows]
    on_disk = [json.loads(p.read_text()) for p in sorted((tmp_path / "s" / "cases").glob("*.json"))]
    assert [r["IAVE_w1"] for r in on_disk] == [r["IAVE_w1"] for r in rows]


def test_the_fmus_are_built_and_found(fmu_paths):
    folder = next(iter(fmu_paths.values())).parent
    assert mwmr.build_fmus(folder) == fmu_paths  # present and fresh: found, not built again
    assert isinstance(mwmr.fmu_dir(), type(folder))


def test_the_api_imports_no_pythonfmu_and_no_dask():
    code = "import sys, orchestration.api; print(sorted(m for m in ('pythonfmu', 'dask') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_drawing_from_the_api_keeps_the_users_matplotlib_backend(tmp_path):
    """A notebook's inline backend (here: svg, chosen before the import) survives importing the API and drawing a
    run's figures and animation: the library never switches the backend (the command line chooses Agg itself)."""
    code = ("import matplotlib; matplotlib.use('svg'); from orchestration import api as mwmr; "
            "r = mwmr.run(mwmr.scenario('paper').with_overrides(stop_time=0.3), engine='direct', progress=False); "
            f"mwmr.animate(r, {str(tmp_path / 'a.gif')!r}, max_frames=3); mwmr.figures(r, {str(tmp_path / 'f')!r}); "
            "print(matplotlib.get_backend())")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "svg" and (tmp_path / "a.gif").is_file()
    assert len(list((tmp_path / "f").iterdir())) == 4


#: Wrong arguments to the API: (call, exception, the argument its message names). Each is refused at the door,
#: before anything runs, with a TypeError (a wrong type) or a ValueError (a value out of range).
_SHORT = {"stop_time": 0.1}
WRONG_ARGUMENTS = {
    "run of a name": (lambda api: api.run("paper"), TypeError, "system"),
    "run with processes=True": (lambda api: api.run(api.paper().with_overrides(**_SHORT), processes=True),
                                TypeError, "processes"),
    "run with processes=0": (lambda api: api.run(api.paper().with_overrides(**_SHORT), processes=0), ValueError,
                             "processes"),
    "run with output_every 0.5": (lambda api: api.run(api.paper().with_overrides(**_SHORT), output_every=0.5),
                                  TypeError, "output_every"),
    "run with engine None": (lambda api: api.run(api.paper().with_overrides(**_SHORT), engine=None), TypeError,
                             "engine"),
    "run with a csv_path number": (lambda api: api.run(api.paper().with_overrides(**_SHORT), csv_path=3),
                                   TypeError, "csv_path"),
    "run with progress 'yes'": (lambda api: api.run(api.paper().with_overrides(**_SHORT), progress="yes"),
                                TypeError, "progress"),
    "run with a csv_path in no folder": (lambda api: api.run(api.paper().with_overrides(**_SHORT),
                                                             csv_path="/proc/no-such-folder/results.csv"),
                                         ValueError, "csv_path"),
    "formation(0)": (lambda api: api.formation(0), ValueError, "n_followers"),
    "formation(-1)": (lambda api: api.formation(-1), ValueError, "n_followers"),
    "formation(2.5)": (lambda api: api.formation(2.5), TypeError, "n_followers"),
    "formation(True)": (lambda api: api.formation(True), TypeError, "n_followers"),
    "paper with a string step": (lambda api: api.paper(step="0.01"), TypeError, "step"),
    "paper with step 0": (lambda api: api.paper(step=0.0), ValueError, "step"),
    "scenario of a number": (lambda api: api.scenario(5), TypeError, "name_or_file"),
    "metrics of a dict": (lambda api: api.metrics({}), TypeError, "result"),
    "sweep with workers=True": (lambda api: api.sweep({"sweep": {"base": "paper"}}, "unused", workers=True),
                                TypeError, "workers"),
    "sweep with limit=0": (lambda api: api.sweep({"sweep": {"base": "paper"}}, "unused", limit=0), ValueError,
                           "limit"),
}


@pytest.mark.parametrize("case", list(WRONG_ARGUMENTS))
def test_wrong_arguments_are_refused_naming_them(case, tmp_path, monkeypatch):
    from orchestration import api

    monkeypatch.chdir(tmp_path)
    call, error, named = WRONG_ARGUMENTS[case]
    with pytest.raises(error) as info:
        call(api)
    assert type(info.value) is error and str(info.value).startswith(named), str(info.value)
    assert not any(tmp_path.iterdir())  # nothing ran, nothing was written


def test_a_results_file_that_cannot_be_created_fails_the_run_in_one_line():
    """A csv_path whose folder exists but where no file can be made (/proc): the run fails at once with one line
    naming the file, no traceback of the writer process."""
    from orchestration import api

    r = api.run(api.paper().with_overrides(**_SHORT), engine="direct", csv_path="/proc/self/results.csv",
                progress=False)
    assert r.status.status == "failed" and "/proc/self/results.csv" in r.status.message
    assert "Traceback" not in r.status.message and "\n" not in r.status.message
