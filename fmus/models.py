"""The four models' interfaces, once, free of pythonfmu: the table that the FMU adapters, the build, system
validation, the SSP export and the in-process ``direct`` engine all read.

A :class:`Model` names its parameter groups (dataclasses of :mod:`mwmr_blocks.params`), its block, how the block
is made from the groups, its description and communication-step facts.  :func:`interface` derives every
variable (name, causality, FMI type, unit, description; parameters with their group, field and default) once per
model: parameters from the dataclass fields (vectors as ``name_1..n``; choices as String, integers as Integer),
inputs and outputs from the block's names with :data:`fmus.variables.SIGNALS`.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Callable, Iterable

from mwmr_blocks.block import Block
from mwmr_blocks.controllers import WheelController as WheelControllerBlock
from mwmr_blocks.leader import Leader
from mwmr_blocks.mpc import FormationMPC as FormationMPCBlock
from mwmr_blocks.params import (ControllerParams, DisturbanceParams, ESOASMCParams, ESOParams, LeaderParams,
                                MPCParams, ParameterError, Params, PlantParams, RATSMCParams, RobotParams,
                                SMCParams, range_text)
from mwmr_blocks.plant import Plant
from mwmr_blocks.qp import BACKENDS as QP_BACKENDS

from . import FMU_NAMES
from .variables import INTEGER_SIGNALS, SIGNALS, element_units


class StepError(ValueError):
    """A communication step the model cannot take with these parameters (:meth:`Model.check`)."""


@dataclasses.dataclass(frozen=True)
class ParamVar:
    """One FMU parameter: element ``index`` (or the whole scalar) of field ``field`` of group ``group``."""

    name: str
    group: str
    field: str
    index: int | None
    kind: str  # "real", "integer" or "string"
    default: Any
    unit: str
    description: str
    #: the dataclass range (None: unbounded); declared as min/max in modelDescription.xml
    lo: float | None = None
    hi: float | None = None
    #: the allowed values as the initialisation check words them ("a number in (0, inf)", "one of 'osqp', ...")
    valid: str = ""


@dataclasses.dataclass(frozen=True)
class Group:
    """A parameter dataclass exposed with ``prefix`` on its field names, known as ``key`` to the FMU."""

    key: str
    cls: type
    prefix: str = ""
    #: the fields the FMU uses (None: all); the others keep their defaults and are not FMU parameters
    only: tuple[str, ...] | None = None


#: The robot parameters the kinematics (1)-(2) use: the FMUs that need no dynamics expose only these.
KINEMATIC_ROBOT = ("R", "L", "l")


@functools.lru_cache(maxsize=None)
def parameter_vars(groups: tuple[Group, ...]) -> tuple[ParamVar, ...]:
    """The FMU parameters of ``groups``, in a stable order (made once per model: a formation's validation asks
    for them per component)."""
    out: list[ParamVar] = []
    for g in groups:
        for f in dataclasses.fields(g.cls):
            meta = f.metadata
            if not meta or (g.only is not None and f.name not in g.only):
                continue  # nested parameter sets are groups of their own; unused fields are no parameter
            default = f.default
            doc = f"{meta['doc']} [{meta['symbol'] or f.name}, {meta['eq']}]" if meta["eq"] else meta["doc"]
            kind = "string" if meta["choices"] else "integer" if meta["integer"] else "real"
            if meta["length"]:
                units = element_units(meta["unit"], meta["length"])
                for i in range(meta["length"]):
                    out.append(ParamVar(f"{g.prefix}{f.name}_{i + 1}", g.key, f.name, i, kind, default[i],
                                        units[i], f"{doc}, component {i + 1}", meta["lo"], meta["hi"],
                                        range_text(meta)))
            else:
                unit = "" if kind == "string" else (meta["unit"] or "1")
                out.append(ParamVar(f"{g.prefix}{f.name}", g.key, f.name, None, kind, default, unit, doc,
                                    meta["lo"], meta["hi"], range_text(meta)))
    return tuple(out)


def group_params(groups: tuple[Group, ...], values: dict[str, Any]) -> dict[str, Params]:
    """Validated parameter dataclasses, one per group, from FMU parameter values by name (missing names
    take their defaults).  A bad value raises ParameterError naming the FMU variable."""
    pvars = parameter_vars(groups)
    known = {p.name for p in pvars}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}", unknown[0], values[unknown[0]])
    kwargs: dict[str, dict[str, Any]] = {g.key: {} for g in groups}
    for p in pvars:
        value = values.get(p.name, p.default)
        if p.index is None:
            kwargs[p.group][p.field] = value
        else:
            kwargs[p.group].setdefault(p.field, []).append(value)
    out = {}
    for g in groups:
        try:
            out[g.key] = _validated(g.cls, tuple((k, _typed(v)) for k, v in kwargs[g.key].items()))
        except ParameterError as exc:
            raise named_error(pvars, g.key, exc) from None
        except TypeError:  # an unhashable value: validated without the cache (and named by it)
            try:
                out[g.key] = g.cls(**kwargs[g.key])
            except ParameterError as exc:
                raise named_error(pvars, g.key, exc) from None
    return out


#: Distinct parameter sets kept validated (a formation of thousands of followers repeats most of its groups).
VALIDATED_CACHE = 4096


def _typed(value):
    """A hashable key of a parameter value that tells 1 from 1.0 and True (each element of a vector too)."""
    if isinstance(value, list):
        return ("list", tuple(_typed(v) for v in value))
    return (type(value).__name__, value)


def _untyped(key):
    kind, value = key
    return [_untyped(v) for v in value] if kind == "list" else value


@functools.lru_cache(maxsize=VALIDATED_CACHE)
def _validated(cls: type, items: tuple) -> Params:
    """``cls(**values)``, validated once per distinct value (the dataclasses are frozen: one instance serves every
    component that has those values)."""
    return cls(**{k: _untyped(v) for k, v in items})


def named_error(pvars: list[ParamVar], group: str, exc: ParameterError) -> ParameterError:
    """``exc`` (a dataclass field's error) with the FMU variable(s) of that field in group ``group`` named."""
    names = [p.name for p in pvars if p.group == group and p.field == exc.field
             and (exc.index is None or p.index == exc.index)]
    return ParameterError(f"parameter {', '.join(names)}: {exc}", exc.field, exc.value, exc.index)


@dataclasses.dataclass(frozen=True)
class Variable:
    """One FMU variable: ``causality`` parameter / input / output, ``kind`` real / integer / string."""

    name: str
    causality: str
    kind: str
    unit: str
    description: str
    parameter: ParamVar | None = None


@dataclasses.dataclass(frozen=True)
class Model:
    """One FMU model: its parameter groups, block, the block's construction from the groups' dataclasses, its
    description, default communication step and whether it accepts a varying step."""

    name: str
    description: str
    groups: tuple[Group, ...]
    block: type[Block]
    make: Callable[[dict[str, Params]], Block]
    step_size: float = 0.01
    variable_step: bool = True
    stop_time: float = 80.0
    #: start values of inputs other than 0, from the parameter defaults (the value before any fmi2SetReal)
    input_start: Callable[[], dict[str, float]] = dict
    #: how the FMU is wired into a formation (its documentation page says it)
    connect: str = ""

    def params(self, values: dict[str, Any]) -> dict[str, Params]:
        """FMU parameter values by name -> the validated dataclasses, one per group key (``"robot"``, ``"mpc"``,
        ...); names not given take their defaults.  A bad value raises ParameterError naming the variable."""
        return group_params(self.groups, values)

    def values(self, params: dict[str, Params], keep: Iterable[str] = ()) -> dict[str, Any]:
        """The dataclasses -> FMU parameter values by name (the inverse of :meth:`params`): every parameter whose
        value differs from its default, and every one named in ``keep`` (a component's explicit values stay
        explicit).  Groups not in ``params`` keep their defaults."""
        keep = set(keep)
        classes = {g.key: g.cls for g in self.groups}
        for key, value in params.items():  # a group of another model, or another dataclass, is no silent no-op
            if key not in classes:
                raise KeyError(f"{self.name} has no parameter group {key!r}: one of {', '.join(classes)}")
            if not isinstance(value, classes[key]):
                raise TypeError(f"{self.name} parameter group {key!r} takes a {classes[key].__name__}, not "
                                f"{type(value).__name__}")
        out: dict[str, Any] = {}
        for p in parameter_vars(self.groups):
            group = params.get(p.group)
            if group is None:
                value = p.default  # an element's default, for a vector
            else:
                value = getattr(group, p.field)
                value = value if p.index is None else value[p.index]
            if p.kind == "integer":
                value = int(value)
            if p.name in keep or value != p.default:
                out[p.name] = value
        return out

    def replace(self, values: dict[str, Any], group: str, **changes: Any) -> dict[str, Any]:
        """FMU parameter ``values`` with fields of one group replaced (``replace(v, "robot", m=330.0)``), through
        the dataclass (validated by :func:`dataclasses.replace`); the names of ``values`` stay given."""
        params = self.params(values)
        if group not in params:
            raise KeyError(f"{self.name} has no parameter group {group!r}: one of {', '.join(params)}")
        try:
            params[group] = dataclasses.replace(params[group], **changes)
        except ParameterError as exc:
            raise named_error(parameter_vars(self.groups), group, exc) from None
        return self.values(params, keep=values)

    def check(self, values: dict[str, Any], step: float) -> None:
        """The rules that relate the parameters ``values`` to a communication ``step`` (the block's
        ``check_step``: the MPC's Ts / h, the plant's stability limit, the controller's sub-step bound), before
        anything runs: a :class:`StepError` says which.  Parameters the block cannot be made from raise their own
        ValueError (ParameterError naming the variable; a QP back end whose package is missing)."""
        block = self.block_from_values(values)
        try:
            block.check_step(step)
        except ValueError as exc:
            raise StepError(str(exc)) from None

    def block_from_values(self, values: dict[str, Any]) -> Block:
        """The block for FMU parameter ``values`` by name (defaults for the others): the adapter and the
        ``direct`` engine build the same block this way.  A bad value raises ParameterError naming it."""
        return self.make(group_params(self.groups, values))


def _controller(params: dict[str, Params]) -> Block:
    p = dataclasses.replace(params["controller"], eso=params["eso"], asmc=params["asmc"], smc=params["smc"],
                            ratsmc=params["ratsmc"], robot=params["robot"])
    return WheelControllerBlock(p)


def _controller_input_start() -> dict[str, float]:
    """The wheel controller's inputs start where its observer does (w_d = w = w_hat(0), the paper's w(0); w_d_dot
    = 0): run alone with its defaults, every error and the observer's is 0 and it commands only the friction
    compensation H_n w (9) of its default speeds (below 1 N m) instead of the start-up torque of an observer
    that is off by w_hat(0)."""
    w0 = ControllerParams().w_hat0
    return {**{f"w_d{i + 1}": float(v) for i, v in enumerate(w0)}, **{f"w{i + 1}": float(v) for i, v in enumerate(w0)}}


def _qp_titles() -> str:
    """The QP back ends as the FormationMPC's description names them, from the registry."""
    titles = [cls.title for cls in QP_BACKENDS.values()]
    return ", ".join(titles[:-1]) + " or " + titles[-1]


MODELS: dict[str, Model] = {m.name: m for m in (
    Model("MecanumLeader",
          "Leader robot of Wang et al. 2021: wheel speeds (47) or a body-velocity profile; outputs pose, body "
          "velocity and wheel speeds. Any communication step: the pose (4) is integrated by method (euler / rk4) "
          "in substeps equal sub-steps",
          (Group("leader", LeaderParams), Group("robot", RobotParams, only=KINEMATIC_ROBOT)), Leader,
          lambda p: Leader(p["leader"], p["robot"]),
          connect="No inputs. Its pose x, y, theta and body velocity vx, vy, omega feed x_l, y_l, theta_l, vx_l, vy_l, "
                  "omega_l of every follower's FormationMPC (one leader for any number of followers)."),
    Model("MecanumPlant",
          "Mecanum robot of Wang et al. 2021: wheel dynamics (29) with torque saturation (30), disturbance f_dis "
          "and world kinematics (4); true parameters may differ from nominal. Any communication step: integrated "
          "by method (euler / rk4) in substeps equal sub-steps",
          (Group("robot", RobotParams), Group("plant", PlantParams), Group("disturbance", DisturbanceParams, "dist_")),
          Plant, lambda p: Plant(p["robot"], p["plant"], p["disturbance"]),
          connect="Inputs tau1..tau4 from the WheelController's tau1..tau4 (the plant saturates them at tau_max). Its "
                  "pose x, y, theta feeds the FormationMPC's x_f, y_f, theta_f, and its wheel speeds w1..w4 the "
                  "WheelController's w1..w4."),
    Model("FormationMPC",
          "Formation MPC of Wang et al. 2021 for one follower (the stacked problem (17) is separable): linear model "
          f"(16)-(18), increments, bounds (20), QP (24) by {_qp_titles()} (parameter qp). "
          "Communication step: a fixed h with Ts / h a whole number (h = Ts, or h = Ts / r in a host that steps "
          "every FMU at one rate: it samples every Ts and holds its outputs in between); any other step is refused "
          "(fmi2Discard, with a message)",
          (Group("mpc", MPCParams), Group("robot", RobotParams, only=KINEMATIC_ROBOT)), FormationMPCBlock,
          lambda p: FormationMPCBlock(p["mpc"], p["robot"]), step_size=MPCParams().Ts,
          variable_step=False,  # the step of the first call is kept (Sampler: a later one is refused)
          connect="Inputs x_l, y_l, theta_l, vx_l, vy_l, omega_l from the MecanumLeader and x_f, y_f, theta_f from "
                  "this follower's MecanumPlant; the formation offset is the parameter offset_1..3. Its desired wheel "
                  "speeds w_d1..4 and accelerations w_d_dot1..4 feed the WheelController."),
    Model("WheelController",
          "Wheel dynamics controller of Wang et al. 2021: parameter controller = eso-asmc | smc | ratsmc; nominal "
          "robot parameters; outputs the commanded torque (unsaturated), f_hat, s, e1, e2. Any communication step: "
          "the command holds over it and the observer and integrals advance in forward-Euler sub-steps of at most "
          "max_substep (default 0.1 s; the ESO is unstable above 0.134 s)",
          (Group("controller", ControllerParams), Group("eso", ESOParams, "eso_"), Group("asmc", ESOASMCParams, "asmc_"),
           Group("smc", SMCParams, "smc_"), Group("ratsmc", RATSMCParams, "ratsmc_"), Group("robot", RobotParams)),
          WheelControllerBlock, _controller, input_start=_controller_input_start,
          connect="Inputs w_d1..4 and w_d_dot1..4 from the FormationMPC, w1..w4 from the MecanumPlant; its commanded "
                  "torques tau1..tau4 feed the plant. Step it at the plant's step (0.01 s in the paper scenario)."),
)}
if tuple(MODELS) != FMU_NAMES:  # pragma: no cover - a model added in one place only
    raise RuntimeError(f"fmus.models.MODELS {tuple(MODELS)} and fmus.FMU_NAMES {FMU_NAMES} differ")


def model(name: str) -> Model:
    """The model table's entry of FMU ``name`` (KeyError naming the four models for another name)."""
    if name not in MODELS:
        raise KeyError(f"FMU model {name!r} is unknown: must be one of {', '.join(MODELS)}")
    return MODELS[name]


@functools.cache
def interface(name: str) -> dict[str, Variable]:
    """Every variable of model ``name`` by name, in registration order: parameters, inputs, outputs."""
    m = model(name)
    out = {p.name: Variable(p.name, "parameter", p.kind, p.unit, p.description, p) for p in parameter_vars(m.groups)}
    for n in m.block.inputs:
        out[n] = Variable(n, "input", "real", SIGNALS[n][0], SIGNALS[n][1])
    for n in m.block.outputs:
        out[n] = Variable(n, "output", "integer" if n in INTEGER_SIGNALS else "real", SIGNALS[n][0], SIGNALS[n][1])
    return out
