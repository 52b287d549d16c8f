"""The built FMUs, driven through fmpy.fmi2.FMU2Slave, against their blocks and the FMI standard."""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from fmus import FMU_NAMES
from fmus.build import is_stale, private_package, source_hash
from fmus.models import model
from orchestration.loop.fmu import ComponentError

# (FMU, non-default parameters, step size, how to build the equivalent block)
CASES = {
    "MecanumLeader": ({"kind": "body-velocity", "v0_1": 0.1, "v_amp_2": 0.05, "v_omega": 0.3, "omega_ref": 0.2},
                      0.01),
    "MecanumPlant": ({"m": 320.0, "Iz": 190.0, "method": "rk4", "substeps": 2, "x0": 0.3, "w0_2": 1.2,
                      "dist_kind": "sinusoid", "dist_amplitudes_3": 0.7, "dist_phases_1": 0.4}, 0.01),
    "FormationMPC": ({"offset_2": 0.3, "q": 1000.0, "u_max_1": 0.2}, 0.1),
    "WheelController": ({"controller": "ratsmc", "ratsmc_K3": 4.0, "m": 310.0}, 0.01),
}

from ..helpers import EXCLUDED  # noqa: E402 - wall-clock time: the one output that is not a function of the state


def block_for(fmu, params):
    """The block the FMU wraps, built from the same parameters by the FMU class itself."""
    return model(fmu).block_from_values(params)


def input_sequence(block, n, seed):
    rng = np.random.default_rng(seed)
    base = {"vx_l": 0.04375, "vy_l": 0.03, "x_f": -0.2}
    return [{name: base.get(name, 0.0) + float(rng.normal(scale=0.1)) for name in block.inputs} for _ in range(n)]


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_outputs_equal_block_outputs(fmu, drive):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    inst = drive(fmu, params=params)
    outputs = [o for o in block.outputs if o not in EXCLUDED]
    state = block.initial_state()
    expected0 = block.initial_outputs(state, 0.0)
    got0 = inst.get(outputs)
    assert max(abs(got0[k] - expected0[k]) for k in outputs) == 0.0
    worst = 0.0
    for k, inputs in enumerate(input_sequence(block, 100, seed=1)):
        t = k * h
        state, expected = block.step(t, state, inputs, h)
        inst.step(t, h, inputs)
        got = inst.get(outputs)
        worst = max(worst, max(abs(got[n] - expected[n]) for n in outputs))
    assert worst <= 1e-12


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_state_restore_and_serialization(fmu, drive):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    seq = input_sequence(block, 120, seed=2)
    outputs = [o for o in block.outputs if o not in EXCLUDED]
    inst = drive(fmu, "a", params)
    for k in range(20):
        inst.step(k * h, h, seq[k])
    saved = inst.c.get_state()
    blob = inst.c.serialize_state(saved)

    def run():
        res = []
        for k in range(20, 120):
            inst.step(k * h, h, seq[k])
            res.append(inst.get(outputs))
        return res

    first = run()
    inst.c.set_state(saved)
    assert run() == first
    inst.c.set_state(inst.c.deserialize_state(blob))
    assert run() == first
    # into a fresh instance: the serialized state carries all of the block's memory
    other = drive(fmu, "b", params)
    other.c.set_state(other.c.deserialize_state(blob))
    res = []
    for k in range(20, 120):
        other.step(k * h, h, seq[k])
        res.append(other.get(outputs))
    assert res == first
    inst.c.free_state(saved)


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_reset_returns_to_initial_state(fmu, drive):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    seq = input_sequence(block, 30, seed=3)
    outputs = [o for o in block.outputs if o not in EXCLUDED]
    inst = drive(fmu, params=params)

    def run():
        res = []
        for k, inputs in enumerate(seq):
            inst.step(k * h, h, inputs)
            res.append(inst.get(outputs))
        return res

    first = run()
    inst.c.reset()
    inst.init()
    assert run() == first


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_two_instances_are_independent(fmu, drive):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    seq_a, seq_b = input_sequence(block, 40, seed=4), input_sequence(block, 40, seed=5)
    outputs = [o for o in block.outputs if o not in EXCLUDED]
    # the leader has no inputs: its second instance differs by a parameter
    b_params = {**params, "x0": 1.0} if fmu == "MecanumLeader" else params
    a, b = drive(fmu, "a", params), drive(fmu, "b", b_params)
    res_a, res_b = [], []
    for k in range(40):  # interleaved
        a.step(k * h, h, seq_a[k])
        b.step(k * h, h, seq_b[k])
        res_a.append(a.get(outputs))
        res_b.append(b.get(outputs))
    alone = drive(fmu, "alone", params)
    res_alone = []
    for k in range(40):
        alone.step(k * h, h, seq_a[k])
        res_alone.append(alone.get(outputs))
    assert res_a == res_alone
    assert res_a != res_b


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_validation_clean(fmu, fmu_paths):
    assert validate_fmu(str(fmu_paths[fmu])) == []


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_model_description_complete(fmu, fmu_paths):
    with zipfile.ZipFile(fmu_paths[fmu]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
    assert "resources/requirements.txt" in names
    package = private_package(fmu, source_hash())
    assert f"resources/{package}/mwmr_blocks/plant.py" in names and f"resources/{package}/fmus/adapter.py" in names
    assert not any(n.startswith(("resources/mwmr_blocks/", "resources/fmus/")) for n in names)
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    svs = root.find("ModelVariables").findall("ScalarVariable")
    for sv in svs:
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in units, sv.get("name")
            # no infinite default anywhere (hosts count an infinite fmi2GetReal as an error: OMSimulator)
            assert real.get("start") is None or math.isfinite(float(real.get("start"))), sv.get("name")
    outputs = root.find("ModelStructure/Outputs")
    assert all(u.get("dependencies") == "" for u in outputs)
    n_out = sum(sv.get("causality") == "output" for sv in svs)
    initial = root.find("ModelStructure/InitialUnknowns")
    assert len(outputs) == n_out == len(initial)
    # an initial unknown depends on parameters only, each listed: never on an input (no algebraic loop in a host
    # that reads them: OMSimulator took a missing attribute for "every known, the inputs too")
    parameters = {str(i) for i, sv in enumerate(svs, start=1) if sv.get("causality") == "parameter"}
    for u in initial:
        assert u.get("dependencies") is not None and set(u.get("dependencies").split()) <= parameters
    assert root.find("DefaultExperiment").get("stepSize") in ("0.01", "0.1")
    assert not is_stale(fmu_paths[fmu])


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_nan_input_is_an_error_status_naming_the_variable(fmu, drive):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    inst = drive(fmu, params=params)
    inputs = input_sequence(block, 1, seed=6)[0]
    if not inputs:
        pytest.skip("no inputs")
    bad = block.inputs[-1]
    for value in (math.nan, math.inf, -math.inf):
        with pytest.raises(ComponentError) as err:  # refused by fmi2SetReal, the instance unchanged
            inst.step(0.0, h, {**inputs, bad: value})
        assert err.value.status == "ERROR" and err.value.call == "fmi2SetReal"
        assert f"input {bad}" in err.value.messages[-1] and "not a finite number" in err.value.messages[-1]
    inst.step(0.0, h, inputs)  # the instance still works


@pytest.mark.parametrize("fmu, name, value", [
    ("MecanumPlant", "m", -3.0), ("MecanumPlant", "w0_3", math.nan), ("MecanumPlant", "method", "midpoint"),
    ("FormationMPC", "qp", "gurobi"), ("FormationMPC", "Np", 0), ("WheelController", "controller", "pid"),
    ("WheelController", "eso_kz1", -20.0), ("MecanumLeader", "kind", "circle"),
    ("WheelController", "max_substep", 0.2),  # (beyond the forward-Euler limit of the ESO (33), 0.134 s)
])
def test_bad_parameter_fails_initialisation_naming_it(fmu, name, value, archives):
    from orchestration.loop.fmu import FMUComponent

    c = FMUComponent(archives[fmu], "bad")
    c.instantiate()
    try:
        c.setup(0.0)
        c.enter_initialization()
        c.set_parameters({name: value})
        with pytest.raises(ComponentError) as err:
            c.exit_initialization()
        assert err.value.call == "fmi2ExitInitializationMode"
        assert any(f"parameter {name}" in m for m in err.value.messages)
        # the host lives and the instance refuses to step
        with pytest.raises(ComponentError):
            c.do_step(0.0, 0.1)
    finally:
        c.free()


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_out_of_order_calls_get_error_statuses(fmu, archives):
    from orchestration.loop.fmu import FMUComponent

    c = FMUComponent(archives[fmu], "early")
    c.instantiate()
    try:
        with pytest.raises(ComponentError) as err:
            c.do_step(0.0, 0.1)  # before initialisation
        assert "fmi2DoStep is not allowed in state instantiated" in err.value.messages[-1]
        with pytest.raises(ComponentError):
            c.set_state(c.deserialize_state(b"not a state"))
        c.setup(0.0)
        c.enter_initialization()
        # a wrongly typed call: fmi2SetReal on a String parameter (or on the first parameter)
        string_vars = [v for v in archives[fmu].md.modelVariables if v.type == "String"]
        with pytest.raises(ComponentError):
            c.set_real([string_vars[0].valueReference], [1.0])
        c.exit_initialization()
        real_param = next(v for v in archives[fmu].md.modelVariables if v.type == "Real" and v.causality == "parameter")
        with pytest.raises(ComponentError):  # a fixed parameter after initialisation
            c.set_real([real_param.valueReference], [1.0])
        c.terminate()
        with pytest.raises(ComponentError):
            c.do_step(0.0, 0.1)  # after terminate
    finally:
        c.free()


def test_failed_qp_logs_a_warning_and_uses_the_fallback(drive):
    # a state bound that no input can meet: the QP is infeasible
    params = {"x_min_2": 5.0}
    inst = drive("FormationMPC", params=params)
    inputs = dict(x_l=0.0, y_l=0.0, theta_l=0.0, vx_l=0.04, vy_l=0.03, omega_l=0.0, x_f=-0.2, y_f=0.0, theta_f=0.0)
    inst.step(0.0, 0.1, inputs)
    out = inst.get(["qp_status", "du1", "du2", "du3"])
    assert out == {"qp_status": 2.0, "du1": 0.0, "du2": 0.0, "du3": 0.0}
    assert any("[WARNING]" in m and "QP failed" in m for m in inst.c.messages)


def test_log_messages_reach_the_instance_that_sent_them(archives):
    """Each instance logs through the callbacks it was instantiated with, under its own name."""
    from orchestration.loop.fmu import FMUComponent

    ctrl = FMUComponent(archives["WheelController"], "routing_ctrl")
    leader = FMUComponent(archives["MecanumLeader"], "routing_leader")
    try:
        for c in (ctrl, leader):  # the leader is instantiated last
            c.instantiate()
            c.setup(0.0)
            c.enter_initialization()
            c.exit_initialization()
        with pytest.raises(ComponentError) as err:
            ctrl.set_real(ctrl.vrs(["w2"]), [math.nan])
        assert "input w2" in err.value.messages[-1]
        assert not leader.messages
    finally:
        ctrl.free()
        leader.free()


def test_fmu_runs_its_own_embedded_code(drive, monkeypatch):
    """In a process that has imported mwmr_blocks, an FMU still runs the copy it ships (its private package):
    breaking the host's copy changes nothing in the FMU."""
    import sys

    import mwmr_blocks.plant

    def broken(*args, **kwargs):
        raise AssertionError("the FMU ran the host's mwmr_blocks")

    monkeypatch.setattr(mwmr_blocks.plant.Plant, "step", broken)
    d = drive("MecanumPlant", "own-code")
    d.step(0.0, 0.01, {"tau1": 1.0, "tau2": 1.0, "tau3": 1.0, "tau4": 1.0})
    assert math.isfinite(d.get(["w1"])["w1"])
    # the class the native layer instantiated comes from the FMU's private package, imported by its path
    assert f"{private_package('MecanumPlant', source_hash())}.fmus.MecanumPlant" in sys.modules


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_model_description_is_honest(fmu, fmu_paths):
    """Flat names, only parameters the FMU uses, the step-size capability it really has."""
    with zipfile.ZipFile(fmu_paths[fmu]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.get("variableNamingConvention") == "flat"
    names = {sv.get("name") for sv in root.find("ModelVariables").findall("ScalarVariable")}
    dynamics = {"m", "Iz", "Iw", "lam", "tau_max"}
    if fmu in ("MecanumLeader", "FormationMPC"):
        assert not names & dynamics and {"R", "L", "l"} <= names
    else:
        assert dynamics <= names
    variable = root.find("CoSimulation").get("canHandleVariableCommunicationStepSize")
    assert variable == ("false" if fmu == "FormationMPC" else "true")
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        if sv.get("name") in ("qp_status", "qp_iterations"):  # counts and codes: discrete Integers
            assert sv.find("Integer") is not None and sv.get("variability") == "discrete", sv.get("name")
    if fmu == "FormationMPC":
        assert {"qp_status", "qp_iterations"} <= names


def test_errors_reach_a_host_that_switched_logging_off(archives):
    """FMPy's `fmpy simulate` instantiates with loggingOn = false: a refused call still says why."""
    from orchestration.loop.fmu import FMUComponent

    c = FMUComponent(archives["FormationMPC"], "quiet-host")
    c.instantiate(logging_on=False)
    try:
        c.setup(0.0)
        c.enter_initialization()
        c.exit_initialization()
        with pytest.raises(ComponentError) as err:
            c.do_step(0.0, 0.03)  # does not divide Ts: refused
        assert err.value.status == "DISCARD"
        assert any("must divide the sampling period" in m and "[ERROR]" in m for m in c.messages), c.messages
    finally:
        c.free()


def test_the_compliance_checkers_default_step(drive):
    """The FMU Compliance Checker's default run steps every FMU at h = 0.16 s for 80 s: the wheel controller
    stays bounded (sub-steps), the MPC refuses the step with a message (0.16 does not divide Ts)."""
    ctrl = drive("WheelController", "checker-ctrl")
    inputs = {**{f"w_d{i}": 1.0 for i in range(1, 5)}, **{f"w_d_dot{i}": 0.0 for i in range(1, 5)},
              **{f"w{i}": 1.0 + 0.1 * i for i in range(1, 5)}}
    for k in range(500):
        ctrl.step(0.16 * k, 0.16, inputs)
    f_hat = ctrl.get([f"f_hat{i}" for i in range(1, 5)])  # the ESO's estimate (one Euler step of 0.16 s: ~1e50)
    assert all(abs(v) < 1e3 for v in f_hat.values()), f_hat
    tau = ctrl.get([f"tau{i}" for i in range(1, 5)])  # open loop (no plant): large, growing with e2, finite
    assert all(math.isfinite(v) for v in tau.values()), tau
    mpc = drive("FormationMPC", "checker-mpc")
    with pytest.raises(ComponentError) as err:
        mpc.step(0.0, 0.16, {})
    assert err.value.status == "DISCARD" and any("must divide the sampling period" in m for m in mpc.c.messages)


def test_fmu_requirements_come_from_the_project(fmu_paths):
    """One source for the requirements: the FMUs' requirements.txt holds pyproject.toml's lines of the packages
    the FMU code imports."""
    import tomllib
    from pathlib import Path

    from fmus.build import FMU_RUNTIME_PACKAGES, fmu_requirements

    deps = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())["project"]["dependencies"]
    # pyproject's lines of those packages, their specifiers sorted (the form the installed metadata writes)
    lines = [d.split("#")[0].strip() for d in deps if d.split(">")[0].split("=")[0].split("<")[0] in FMU_RUNTIME_PACKAGES]
    expected = [re.match(r"[A-Za-z0-9_.-]+", d).group(0) + ",".join(sorted(re.sub(r"^[A-Za-z0-9_.-]+", "", d).split(",")))
                for d in lines]
    assert fmu_requirements() == expected and len(expected) == len(FMU_RUNTIME_PACKAGES)
    with zipfile.ZipFile(next(iter(fmu_paths.values()))) as z:
        assert z.read("resources/requirements.txt").decode().split() == expected


def test_a_checkout_and_an_installed_copy_make_the_same_source_hash(monkeypatch):
    """The requirement lines, read from pyproject.toml (a checkout) or from the installed metadata (pip install .),
    are the same: so is the source hash, and an installed copy does not take a checkout's FMUs for stale (it
    rebuilt them under another package name while other tests read them)."""
    from importlib.metadata import PackageNotFoundError, requires

    import fmus.build as build

    try:
        requires("mwmr-fmi")
    except PackageNotFoundError:
        pytest.skip("mwmr-fmi is not installed: no metadata to compare with")
    from_checkout, hash_checkout = build.fmu_requirements(), build.source_hash()
    monkeypatch.setattr(build, "ROOT", Path("/nonexistent-checkout"))
    assert build.fmu_requirements() == from_checkout
    assert build.source_hash() == hash_checkout


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_fmu_bytecode_matches_its_sources(fmu, fmu_paths):
    """Every module of the private package comes with a checked-hash pyc of the source beside it (the header's
    hash is importlib's hash of that very source), so an instantiation loads and never compiles it."""
    import importlib.util
    import sys

    package = private_package(fmu, source_hash())
    tag = sys.implementation.cache_tag
    with zipfile.ZipFile(fmu_paths[fmu]) as z:
        names = set(z.namelist())
        sources = sorted(n for n in names if n.startswith(f"resources/{package}/") and n.endswith(".py"))
        assert len(sources) >= 10, sources
        for src in sources:
            head, base = src.rsplit("/", 1)
            pyc = f"{head}/__pycache__/{base[:-3]}.{tag}.pyc"
            assert pyc in names, f"{fmu}: {pyc} is missing"
            data = z.read(pyc)
            assert data[:4] == importlib.util.MAGIC_NUMBER, pyc
            assert int.from_bytes(data[4:8], "little") == 0b11, f"{pyc} is not a checked-hash pyc"
            assert data[8:16] == importlib.util.source_hash(z.read(src)), f"{pyc} was compiled from another source"


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_ranges_and_display_units_are_declared(fmu, fmu_paths):
    """Every parameter whose dataclass field has a range declares it as min/max (read here from the field
    metadata itself, the one source of the checks); angles and angular speeds offer deg, deg/s and rpm."""
    import dataclasses

    from fmus.models import MODELS

    with zipfile.ZipFile(fmu_paths[fmu]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    ranges = {}
    for g in MODELS[fmu].groups:
        for f in dataclasses.fields(g.cls):
            if f.metadata and not f.metadata["choices"]:
                names = ([f"{g.prefix}{f.name}_{i + 1}" for i in range(f.metadata["length"])]
                         if f.metadata["length"] else [f"{g.prefix}{f.name}"])
                for n in names:
                    ranges[n] = (f.metadata["lo"], f.metadata["hi"])
    checked = 0
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        typed = sv.find("Real") if sv.find("Real") is not None else sv.find("Integer")
        if sv.get("causality") != "parameter" or typed is None or sv.get("name") not in ranges:
            continue
        lo, hi = ranges[sv.get("name")]
        for attr, bound in (("min", lo), ("max", hi)):
            got = typed.get(attr)
            assert (got is None) == (bound is None), (sv.get("name"), attr, got, bound)
            if bound is not None:
                assert float(got) == float(bound)
                checked += 1
    assert checked > 0
    units = {u.get("name"): {d.get("name"): float(d.get("factor")) for d in u.findall("DisplayUnit")}
             for u in root.find("UnitDefinitions").findall("Unit")}
    if "rad" in units:
        assert units["rad"]["deg"] == pytest.approx(math.degrees(1.0), rel=1e-15)
    if "rad/s" in units:
        assert units["rad/s"]["rpm"] == pytest.approx(60.0 / (2.0 * math.pi), rel=1e-15)
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        real = sv.find("Real")
        if real is not None and real.get("displayUnit"):
            assert real.get("displayUnit") in units[real.get("unit")]


def test_a_default_wheel_controller_run_alone_is_quiet(drive):
    """Its inputs start at its observer's initial estimate w_hat(0) (w_d = w, w_d_dot = 0): every error is 0 and it
    commands only the friction compensation lambda w of (9) (the nominal H_n w), not a start-up torque."""
    from mwmr_blocks.params import ControllerParams, RobotParams

    d = drive("WheelController", "quiet")
    taus = [f"tau{i + 1}" for i in range(4)]
    for k in range(10):
        d.c.do_step(k * 0.01, 0.01)
        out = d.get([*taus, "e1_1", "f_hat1"])
        assert out["e1_1"] == 0.0 and abs(out["f_hat1"]) < 1e-12
    expected = [RobotParams().lam * w for w in ControllerParams().w_hat0]
    assert [d.get([t])[t] for t in taus] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_fmus_document_themselves(fmu, fmu_paths):
    """documentation/index.html (well-formed XHTML naming every variable with its unit and the paper's equations),
    the project's license, and model.png (a PNG of the declared size)."""
    import io
    from pathlib import Path

    import matplotlib.image

    from fmus.documentation import PICTOGRAM_PX
    from fmus.models import interface

    with zipfile.ZipFile(fmu_paths[fmu]) as z:
        page = z.read("documentation/index.html").decode("utf-8")
        license_text = z.read("documentation/licenses/LICENSE.txt").decode("utf-8")
        png = z.read("model.png")
    root = ET.fromstring(page)  # XHTML: parses as XML
    ns = {"h": "http://www.w3.org/1999/xhtml"}
    cells = [[(td.text or "") for td in tr.findall("h:td", ns)] for tr in root.iter("{http://www.w3.org/1999/xhtml}tr")]
    rows = {c[0]: c for c in cells if c}
    for v in interface(fmu).values():
        assert v.name in rows, v.name
        assert rows[v.name][1] == v.causality and rows[v.name][3] == v.unit
    assert re.search(r"\(\d+\)", page) and "simulate_fmu" in page
    assert license_text == (Path(__file__).resolve().parents[2] / "LICENSE").read_text()
    image = matplotlib.image.imread(io.BytesIO(png), format="png")
    assert image.shape[:2] == (PICTOGRAM_PX, PICTOGRAM_PX)


def test_a_python_exception_in_a_step_is_an_error_status_with_its_message(drive, monkeypatch):
    """Not a refusal (fmi2Discard) but a failure of the computation: fmi2Error with the exception's text, and the
    instance in the error state (4.2.4), from which fmi2Reset brings it back."""
    import sys

    d = drive("MecanumPlant", "boom")
    plant = sys.modules[f"{private_package('MecanumPlant', source_hash())}.mwmr_blocks.plant"].Plant

    def boom(*args, **kwargs):
        raise RuntimeError("injected failure (test)")

    monkeypatch.setattr(plant, "update", boom)
    with pytest.raises(ComponentError) as err:
        d.c.do_step(0.0, 0.01)
    assert err.value.status == "ERROR" and "RuntimeError: injected failure (test)" in err.value.messages[-1]
    with pytest.raises(ComponentError) as err:
        d.c.do_step(0.0, 0.01)
    assert "not allowed in state error" in err.value.messages[-1]
    monkeypatch.undo()
    d.c.reset()
    d.c.setup(0.0)
    d.c.enter_initialization()
    d.c.exit_initialization()
    d.c.do_step(0.0, 0.01)


def test_the_mpc_refuses_a_step_other_than_its_first_with_discard(drive):
    """canHandleVariableCommunicationStepSize = false, kept: FormationMPC stepped at 0.05 s then asked for 0.1 s
    returns fmi2Discard naming both steps (it once counted calls: steps 0.05, 0.1, 0.05 made it sample at 0, 0.15
    and 0.25)."""
    d = drive("FormationMPC", "fixed-step")
    d.c.do_step(0.0, 0.05)
    d.c.do_step(0.05, 0.05)
    with pytest.raises(ComponentError) as err:
        d.c.do_step(0.1, 0.1)
    assert err.value.status == "DISCARD"
    assert any("dt = 0.1 is invalid: it differs from this sampler's first step 0.05 s" in m for m in err.value.messages)


def test_the_leader_refuses_a_step_beyond_its_accuracy_bound_with_discard(drive):
    """MecanumLeader asked for one step of 1000 s (one RK4 step put it 43,750 m away): fmi2Discard naming the
    accuracy bound, refused before anything moved (4.2.4: stepFailed, then terminate or reset)."""
    d = drive("MecanumLeader", "far")
    with pytest.raises(ComponentError) as info:
        d.c.do_step(0.0, 1000.0)
    assert info.value.status == "DISCARD" and "accuracy bound" in info.value.messages[-1]
    assert d.get(["x"]) == {"x": 0.0}
