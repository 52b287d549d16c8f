"""System descriptions: TOML loading and the errors it reports."""


import pytest

from orchestration.systems.scenarios import BUILT_IN, resolve
from orchestration.systems.system import SystemError_, load

GOOD = """
[system]
name = "two"
stop_time = 1.0
step = 0.01
coupling = "jacobi"

[[components]]
name = "leader"
fmu = "MecanumLeader"

[[components]]
name = "mpc1"
fmu = "FormationMPC"
step = 0.1
parameters = { offset_2 = 0.3, qp = "dnn" }

[[components]]
name = "ctrl1"
fmu = "WheelController"
parameters = { controller = "smc" }

[[components]]
name = "plant1"
fmu = "MecanumPlant"

connections = [
  "leader.x -> mpc1.x_l", "leader.y -> mpc1.y_l", "leader.theta -> mpc1.theta_l",
  "leader.vx -> mpc1.vx_l", "leader.vy -> mpc1.vy_l", "leader.omega -> mpc1.omega_l",
  "plant1.x -> mpc1.x_f", "plant1.y -> mpc1.y_f", "plant1.theta -> mpc1.theta_f",
  "mpc1.w_d1 -> ctrl1.w_d1", "mpc1.w_d2 -> ctrl1.w_d2", "mpc1.w_d3 -> ctrl1.w_d3", "mpc1.w_d4 -> ctrl1.w_d4",
  "mpc1.w_d_dot1 -> ctrl1.w_d_dot1", "mpc1.w_d_dot2 -> ctrl1.w_d_dot2",
  "mpc1.w_d_dot3 -> ctrl1.w_d_dot3", "mpc1.w_d_dot4 -> ctrl1.w_d_dot4",
  "plant1.w1 -> ctrl1.w1", "plant1.w2 -> ctrl1.w2", "plant1.w3 -> ctrl1.w3", "plant1.w4 -> ctrl1.w4",
  "ctrl1.tau1 -> plant1.tau1", "ctrl1.tau2 -> plant1.tau2", "ctrl1.tau3 -> plant1.tau3", "ctrl1.tau4 -> plant1.tau4",
]
"""


def _write(tmp_path, text):
    # `connections` must be a top-level key: move it before the first table
    head, sep, conns = text.partition("connections = [")
    body = "connections = [" + conns if sep else ""
    path = tmp_path / "system.toml"
    path.write_text(body + "\n" + head if sep else text)
    return path


def test_good_file_loads(tmp_path):
    system = load(_write(tmp_path, GOOD))
    assert system.name == "two" and system.coupling == "jacobi"
    assert [c.name for c in system.step_order()] == ["mpc1", "ctrl1", "plant1", "leader"]
    assert system.component("mpc1").parameters == {"offset_2": 0.3, "qp": "dnn"}
    assert len(system.connections) == 25


@pytest.mark.parametrize("edit, expected", [
    (("fmu = \"MecanumPlant\"", "fmu = \"MecanumTruck\""), "component 'plant1'.fmu: 'MecanumTruck' is not one of"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"plant9.w4 -> ctrl1.w4\""), "unknown component 'plant9'"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"plant1.w5 -> ctrl1.w4\""), "has no variable 'w5'"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"plant1.x -> ctrl1.w4\""), "incompatible units: plant1.x is in m, ctrl1.w4 in rad/s"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"ctrl1.w4 -> plant1.w4\""), "ctrl1.w4 is a input, not an output"),
    (("coupling = \"jacobi\"", "coupling = \"sideways\""), "system.coupling: 'sideways' is not one of"),
    (("coupling = \"jacobi\"", "coupling = \"jacobi\"\nspeed = 3"), "system: unknown key(s) speed"),
    (("qp = \"dnn\"", "qp = 3"), "mpc1'.parameters.qp: 3 must be a string"),
    (("offset_2 = 0.3", "offset_2 = \"far\""), "mpc1'.parameters.offset_2: 'far' must be a number"),
    (("offset_2 = 0.3", "offset_9 = 0.3"), "FormationMPC has no parameter 'offset_9'"),
    (("step = 0.1", "step = 0.015"), "is not a whole multiple of the base step"),
    # the model's own step rules, before anything runs: the MPC's step must divide its sampling period
    (("step = 0.1", "step = 0.03"), "mpc1'.step: 0.03 s: step size dt = 0.03 is invalid: it must divide the sampling"),
    (("offset_2 = 0.3", "offset_2 = 0.3, Ts = 0.25"), "must divide the sampling period Ts = 0.25"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"plant1.w3 -> ctrl1.w3\""), "is already fed by"),
    (("\"plant1.w4 -> ctrl1.w4\"", "\"plant1.w4 ctrl1.w4\""), "is not of the form 'a.out -> b.in'"),
    (("name = \"ctrl1\"", "name = \"ctrl1\"\ncolour = \"red\""), "unknown key(s) colour"),
])
def test_errors_name_file_entry_and_problem(tmp_path, edit, expected):
    old, new = edit
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(SystemError_) as err:
        load(path)
    msg = str(err.value)
    assert str(path) in msg
    assert expected in msg, msg


def test_not_toml(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[system\nstep = ")
    with pytest.raises(SystemError_, match="not valid TOML"):
        load(path)


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_built_in_scenarios_are_valid(name):
    system = resolve(name)
    assert system.components and system.connections
    every_input = {(c.dst, c.dst_var) for c in system.connections}
    from orchestration.systems.system import interface

    for comp in system.components:
        for var, meta in interface(comp.fmu).items():
            if meta["causality"] == "input":
                assert (comp.name, var) in every_input, f"{comp.name}.{var} unconnected"


def test_unknown_scenario():
    with pytest.raises(ValueError, match="neither a built-in"):
        resolve("no-such-scenario")


def test_validating_a_system_needs_no_pythonfmu():
    """The model table (fmus.models) is free of pythonfmu: loading and validating a system, its interface
    included, imports neither pythonfmu nor the FMU adapters."""
    import subprocess
    import sys

    code = ("import sys; from orchestration.systems.scenarios import resolve; from orchestration.systems.system import interface;"
            "resolve('formation'); interface('FormationMPC');"
            "bad = [m for m in ('pythonfmu', 'fmus.adapter') if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_model_table_is_what_the_fmus_declare(fmu_paths):
    """One table: every FMU's modelDescription lists exactly the variables of fmus.models.interface, in order,
    with their causality, FMI type and unit."""
    import zipfile
    from xml.etree import ElementTree as ET

    from fmus.models import interface as model_interface

    for name, path in fmu_paths.items():
        with zipfile.ZipFile(path) as z:
            svs = ET.fromstring(z.read("modelDescription.xml")).find("ModelVariables").findall("ScalarVariable")
        table = list(model_interface(name).values())
        assert [sv.get("name") for sv in svs] == [v.name for v in table], name
        for sv, v in zip(svs, table):
            assert sv.get("causality") == v.causality, v.name
            typ = next(iter(sv)).tag
            assert typ == {"real": "Real", "integer": "Integer", "string": "String"}[v.kind], v.name
            if typ == "Real":
                assert next(iter(sv)).get("unit") == v.unit, v.name


@pytest.mark.parametrize("stop", [0.004, 2.0051, 0.015])
def test_a_stop_time_that_is_no_whole_number_of_steps_is_refused(stop):
    """Before anything runs (it used to be rounded: 0.004 s was a 0-step run reported ok)."""
    from orchestration.systems.scenarios import paper
    from orchestration.systems.system import validate

    with pytest.raises(SystemError_, match=rf"system.stop_time: {stop!r} is not a whole number of base steps h = 0.01"):
        validate(paper().with_overrides(stop_time=stop))
    validate(paper().with_overrides(stop_time=2.01))


def test_a_plant_step_beyond_its_stability_limit_is_refused_before_the_run():
    import dataclasses

    from orchestration.systems.scenarios import paper
    from orchestration.systems.system import validate

    system = paper()
    slow = dataclasses.replace(system, components=[dataclasses.replace(c, step=30.0) if c.fmu == "MecanumPlant" else c
                                                   for c in system.components])
    with pytest.raises(SystemError_, match=r"plant1'.step: 30.0 s: step 30.0 s in 1 sub-step\(s\) of rk4 is beyond"):
        validate(slow)


def test_building_and_validating_a_formation_is_linear_in_its_size():
    """formation(n) and its validation take time linear in n (they were quadratic: 34 s for 1,600 followers): the
    CPU time of 2,000 followers within 8 x that of 500 (linear: 4 x; quadratic: 16 x).  CPU time of this process,
    so that another process's load does not count."""
    import time

    from orchestration.systems.scenarios import formation

    formation(20)  # (imports and first-use caches out of the measurement)
    cpu = {}
    for n in (500, 2000):
        start = time.process_time()
        system = formation(n)
        cpu[n] = time.process_time() - start
        assert len(system.components) == 1 + 3 * n
    assert cpu[2000] < 8 * cpu[500], cpu
