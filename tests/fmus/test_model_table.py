"""The model table converts both ways (FMU values <-> the parameter dataclasses) and owns the parameter vocabulary:
the lists of QP back ends and control laws shown anywhere are the registries'."""

import dataclasses
import itertools

import pytest

from fmus.models import MODELS, interface, model
from mwmr_blocks import qp
from mwmr_blocks.params import UNBOUNDED, MPCParams, ParameterError, RobotParams


def _non_default_values(name):
    """One value per parameter of model ``name`` that differs from its default and is valid (a choice's other
    value, a number moved inside its range)."""
    out = {}
    for v in interface(name).values():
        p = v.parameter
        if p is None:
            continue
        if p.kind == "string":
            choices = [c.strip("'") for c in p.valid.removeprefix("one of ").split(", ")]
            out[p.name] = next(c for c in choices if c != p.default)
        elif p.kind == "integer":
            out[p.name] = p.default + 1 if p.hi is None or p.default + 1 <= p.hi else p.default - 1
        elif abs(p.default) >= UNBOUNDED:
            continue  # an unbounded state bound: a finite one would have to respect x_min < x_max
        else:
            out[p.name] = p.default * 0.5 if p.default and (p.lo is None or p.default * 0.5 > p.lo) else 0.25
    return out


@pytest.mark.parametrize("name", list(MODELS))
def test_values_and_dataclasses_convert_both_ways(name):
    m = model(name)
    assert m.values(m.params({})) == {}  # the defaults are no value to give
    given = _non_default_values(name)
    params = m.params(given)
    assert m.values(params) == given
    # every given value reached its dataclass field (not only the round trip)
    for n, value in given.items():
        p = interface(name)[n].parameter
        got = getattr(params[p.group], p.field)
        assert (got if p.index is None else got[p.index]) == value, n


def test_replace_changes_one_field_through_the_dataclass_and_keeps_the_given_names():
    plant = model("MecanumPlant")
    values = {"x0": -0.2, "dist_amplitude": 2.0}  # x0 at its default, but given: it stays given
    out = plant.replace(values, "robot", m=RobotParams().m * 1.1)
    assert out == {"x0": -0.2, "dist_amplitude": 2.0, "m": pytest.approx(330.0)}
    mpc = model("FormationMPC").replace({}, "mpc", offset=(0.1, -0.3, 0.0))
    assert mpc == {"offset_1": 0.1, "offset_2": -0.3}


def test_a_bad_replacement_names_the_fmu_variable():
    with pytest.raises(ParameterError, match=r"parameter m: RobotParams.m = -1"):
        model("MecanumPlant").replace({}, "robot", m=-1.0)
    with pytest.raises(ParameterError, match=r"parameter offset_1, offset_2, offset_3"):
        model("FormationMPC").replace({}, "mpc", offset=(0.0, 0.2))
    with pytest.raises(KeyError, match="no parameter group 'mpc'"):
        model("MecanumPlant").replace({}, "mpc", qp="dnn")


def test_the_back_end_list_is_the_registrys_everywhere():
    names = tuple(qp.BACKENDS)
    field = next(f for f in dataclasses.fields(MPCParams) if f.name == "qp")
    assert field.metadata["choices"] == names
    assert all(cls.name == n and cls.title for n, cls in qp.BACKENDS.items())
    description = model("FormationMPC").description
    assert all(cls.title in description for cls in qp.BACKENDS.values())
    from orchestration.campaigns.bench import BACKENDS as bench_rows
    from orchestration.campaigns.sweep import QUANTITIES
    from orchestration.cli import make_parser

    assert {qp.bench_variants()[row][0] for row in bench_rows} == set(names)
    assert QUANTITIES["qp"].choices() == names
    qp_action = next(a for a in make_parser()._subparsers._group_actions[0].choices["run"]._actions
                     if a.dest == "qp")
    assert tuple(qp_action.choices) == names


@pytest.mark.parametrize("name", list(qp.BACKENDS))
def test_each_back_end_takes_its_options_from_the_mpc_parameters(name):
    params = MPCParams(qp=name)
    options = qp.backend_options(name, params)
    assert set(options) == set(qp.BACKENDS[name].options)
    assert all(options[k] == getattr(params, f) for k, f in qp.BACKENDS[name].options.items())


def test_the_mpc_period_has_one_source():
    from orchestration.systems.scenarios import MPC_PERIOD, paper

    assert MPC_PERIOD == MPCParams().Ts == model("FormationMPC").step_size
    system = paper()
    assert system.component_step(system.component("mpc1")) == MPCParams().Ts
    for ts, h in itertools.product((0.1, 0.2), (0.05, 0.1)):
        model("FormationMPC").check({"Ts": ts}, h)  # a whole number of steps per sample: accepted


def test_a_system_changes_parameters_through_the_dataclasses():
    from orchestration.systems.scenarios import formation
    from orchestration.systems.system import Component

    system = formation(2)
    by_name = system.with_params("WheelController", "controller", controller="smc")
    raw = system.with_overrides(parameters_by_fmu={"WheelController": {"controller": "smc"}})
    assert [c.parameters for c in by_name.components] == [c.parameters for c in raw.components]
    assert system.component("ctrl1").params()["controller"].controller == "eso-asmc"  # the original is unchanged
    plant = system.component("plant2")
    heavier = plant.with_params("robot", m=plant.params()["robot"].m * 1.2)
    assert heavier.parameters == {**plant.parameters, "m": pytest.approx(360.0)}
    made = Component.of("p", "MecanumPlant", 0.01, robot=RobotParams(m=360.0), plant=plant.params()["plant"])
    assert made.params() == heavier.params()


def test_a_group_of_another_model_or_class_is_refused():
    from orchestration.systems.system import Component

    with pytest.raises(KeyError, match="MecanumPlant has no parameter group 'mpc'"):
        Component.of("p", "MecanumPlant", mpc=MPCParams())
    with pytest.raises(TypeError, match="group 'robot' takes a RobotParams, not MPCParams"):
        Component.of("p", "MecanumPlant", robot=MPCParams())
