"""A co-simulation system as data: components, parameters, connections, steps, coupling.

Loadable from a TOML file (``connections`` is a top-level key, so it comes before the first table)::

    connections = [
        "leader.x -> mpc1.x_l",   # output -> input, units must agree
        "plant1.x -> mpc1.x_f",
        # ...
    ]

    [system]
    name = "my-formation"
    start_time = 0.0
    stop_time = 80.0
    step = 0.01                 # base communication step h (every component step is a multiple of it)
    coupling = "gauss-seidel"   # or "jacobi", "jacobi-early"
    # order = ["mpc1", "ctrl1", "plant1", "leader"]   # optional Gauss-Seidel order

    [[components]]
    name = "leader"
    fmu = "MecanumLeader"       # one of the four FMUs
    step = 0.01                 # optional, default: the base step
    parameters = { kind = "paper" }

    [[components]]
    name = "mpc1"
    fmu = "FormationMPC"
    step = 0.1
    parameters = { offset_2 = 0.2 }

Every error in a file names the file, the entry and what is wrong (:class:`SystemError_`).

Coupling: ``gauss-seidel`` (the default) steps the components in ``order`` (default: MPCs, wheel
controllers, plants, leaders; the samplers first, so that every component reads the values of the same
instant and the loop equals a monolithic forward simulation); ``jacobi`` steps every component on the
outputs of the previous communication point, and a component stepping from t to t + r h publishes its
outputs at t + r h (what OSP libcosim does; for r = 1 the two schemes differ by one step of delay).
"""

from __future__ import annotations

import collections

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestration.systems.bounds import Bounds

COUPLINGS = ("gauss-seidel", "jacobi", "jacobi-early")
#: Default Gauss-Seidel order by FMU: samplers first, then the continuous parts.
DEFAULT_ORDER = ("FormationMPC", "WheelController", "MecanumPlant", "MecanumLeader")
#: Tolerance of "a component step is a whole multiple of the base step".
STEP_RTOL = 1e-9
#: The most base steps a run may have (about 300 years of simulated time at h = 0.01 s).
MAX_STEPS = 10**12


def base_steps(duration: float, h: float) -> int | None:
    """``duration`` as a whole number (>= 1) of base steps ``h``, or None when it is not one (to
    :data:`STEP_RTOL`)."""
    ratio = duration / h
    if not (math.isfinite(ratio) and ratio > 0 and abs(ratio - round(ratio)) <= STEP_RTOL * ratio
            and round(ratio) >= 1):
        return None
    return int(round(ratio))


def record_width(system: "System") -> int:
    """The columns of a run's record: time and every output of every component."""
    return 1 + sum(sum(v["causality"] == "output" for v in interface(c.fmu).values()) for c in system.components)


class SystemError_(ValueError):
    """An invalid system description; the message names the source, the entry and the problem."""


@dataclass
class Component:
    name: str
    fmu: str
    parameters: dict[str, Any] = field(default_factory=dict)
    step: float | None = None
    #: constant values of inputs that no connection feeds (every other input must be connected)
    inputs: dict[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, name: str, fmu: str, step: float | None = None, inputs: dict[str, float] | None = None,
           **groups: Any) -> "Component":
        """A component from the model table's dataclasses, by group key (``Component.of("plant1", "MecanumPlant",
        robot=replace(RobotParams(), m=330.0))``): its parameters are the FMU values that differ from the defaults
        (:meth:`fmus.models.Model.values`)."""
        from fmus.models import model

        return cls(name, fmu, model(fmu).values(groups), step, dict(inputs or {}))

    def params(self) -> dict[str, Any]:
        """The component's parameters as the model table's validated dataclasses, by group key (``"robot"``,
        ``"mpc"``, ...; :meth:`fmus.models.Model.params`)."""
        from fmus.models import model

        return model(self.fmu).params(self.parameters)

    def with_params(self, group: str, **changes: Any) -> "Component":
        """A copy with fields of one parameter group replaced through its dataclass (``c.with_params("robot",
        m=c.params()["robot"].m * 1.1)``); the values given before stay given."""
        from fmus.models import model

        return dataclasses.replace(self, parameters=model(self.fmu).replace(self.parameters, group, **changes))


@dataclass(frozen=True)
class Connection:
    src: str
    src_var: str
    dst: str
    dst_var: str

    def __str__(self) -> str:
        return f"{self.src}.{self.src_var} -> {self.dst}.{self.dst_var}"

    @classmethod
    def parse(cls, text: str) -> "Connection":
        try:
            left, right = (s.strip() for s in text.split("->"))
            src, src_var = left.split(".")
            dst, dst_var = right.split(".")
        except ValueError:
            raise ValueError(f"connection {text!r} is not of the form 'a.out -> b.in'") from None
        return cls(src, src_var, dst, dst_var)


@dataclass
class System:
    name: str
    components: list[Component]
    connections: list[Connection]
    start_time: float = 0.0
    stop_time: float = 80.0
    step: float = 0.01
    coupling: str = "gauss-seidel"
    order: list[str] | None = None
    source: str = "<built-in>"
    #: what counts as divergence while the system runs (TOML: the ``[divergence]`` table)
    divergence: Bounds = field(default_factory=Bounds)

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    def component_step(self, c: Component) -> float:
        return self.step if c.step is None else c.step

    def ratio(self, c: Component) -> int:
        """Base steps per communication step of component ``c`` (a whole number: :func:`validate`)."""
        return int(round(self.component_step(c) / self.step))

    @property
    def n_steps(self) -> int:
        """Base steps of a run: from the start to the stop time, rounded to a whole number of steps ``h``."""
        return int(round((self.stop_time - self.start_time) / self.step))

    def step_order(self) -> list[Component]:
        """Components in Gauss-Seidel order (explicit ``order``, else by :data:`DEFAULT_ORDER`)."""
        if self.order:
            return [self.component(n) for n in self.order]
        rank = {f: i for i, f in enumerate(DEFAULT_ORDER)}
        return sorted(self.components, key=lambda c: rank.get(c.fmu, len(rank)))

    def single_rate(self) -> "System":
        """The system with every component at the base step (for hosts with one step size): the MPC then samples
        every Ts inside and holds its outputs in between, which FormationMPC accepts for h = Ts / r."""
        return dataclasses.replace(self, components=[dataclasses.replace(c, step=None) for c in self.components])

    def with_params(self, fmu: str, group: str, **changes: Any) -> "System":
        """A copy in which every component of model ``fmu`` has fields of its parameter group ``group`` replaced
        (:meth:`Component.with_params`; ``system.with_params("WheelController", "controller", controller="smc")``)."""
        comps = [c.with_params(group, **changes) if c.fmu == fmu else c for c in self.components]
        sys_ = dataclasses.replace(self, components=comps)
        validate(sys_)
        return sys_

    def with_component(self, component: Component) -> "System":
        """A copy in which ``component`` replaces the component of its name (``system.with_component(
        plant.with_params("robot", m=330.0))``)."""
        self.component(component.name)  # KeyError: no component of that name
        comps = [component if c.name == component.name else c for c in self.components]
        sys_ = dataclasses.replace(self, components=comps)
        validate(sys_)
        return sys_

    def with_controller(self, controller: str) -> "System":
        """A copy in which every wheel controller runs the law ``controller`` (eso-asmc, smc or ratsmc)."""
        return self.with_params("WheelController", "controller", controller=controller)

    def with_qp(self, qp: str) -> "System":
        """A copy in which every MPC solves its QP with back end ``qp`` (:data:`mwmr_blocks.qp.BACKENDS`)."""
        return self.with_params("FormationMPC", "mpc", qp=qp)

    def with_overrides(self, *, stop_time=None, coupling=None, parameters_by_fmu: dict | None = None) -> "System":
        """A copy with the stop time, coupling or parameters of every component of an FMU replaced."""
        comps = []
        for c in self.components:
            params = dict(c.parameters)
            params.update((parameters_by_fmu or {}).get(c.fmu, {}))
            comps.append(dataclasses.replace(c, parameters=params))
        sys_ = dataclasses.replace(self, components=comps)
        if stop_time is not None:
            sys_.stop_time = float(stop_time)
        if coupling is not None:
            sys_.coupling = coupling
        validate(sys_)
        return sys_

    def to_dict(self) -> dict:
        return {
            "name": self.name, "source": self.source, "start_time": self.start_time, "stop_time": self.stop_time,
            "step": self.step, "coupling": self.coupling, "order": [c.name for c in self.step_order()],
            "components": [dataclasses.asdict(c) for c in self.components],
            "connections": [str(c) for c in self.connections],
            "divergence": dataclasses.asdict(self.divergence),
        }


# ------------------------------------------------------------------------------------------------
def interface(fmu: str) -> dict[str, dict]:
    """Variables of an FMU model (:func:`fmus.models.interface`, no pythonfmu and no build needed): name ->
    causality, kind, unit."""
    from fmus.models import MODELS
    from fmus.models import interface as model_interface

    if fmu not in MODELS:
        raise KeyError(fmu)
    return {n: {"causality": v.causality, "kind": v.kind, "unit": v.unit} for n, v in model_interface(fmu).items()}


def block_parameters(fmu: str, values: dict) -> dict:
    """The validated parameter dataclasses of a component of ``fmu`` (ParameterError naming the FMU variable,
    the value and its range)."""
    from fmus.models import group_params, model

    return group_params(model(fmu).groups, values)


def _fail(system: System, entry: str, what: str) -> None:
    raise SystemError_(f"{system.source}: {entry}: {what}")


#: A system's name: it names the run's folder (out/<name>), so a plain file name, never a path.
SYSTEM_NAME = re.compile(r"[^/\\\x00-\x1f.][^/\\\x00-\x1f]{0,199}")


def validate(system: System) -> None:
    """Check names, parameters (name and type), steps, connections (existence, direction, units, no component fed
    by itself)."""
    from fmus import FMU_NAMES

    if not (isinstance(system.name, str) and SYSTEM_NAME.fullmatch(system.name)):
        _fail(system, "system.name", f"{system.name!r} must be a plain name (no '/' or '\\', no control "
                                     "character, not starting with '.', at most 200 characters): it names the run's "
                                     "folder out/<name>, and a path there would write elsewhere")
    if system.coupling not in COUPLINGS:
        _fail(system, "system.coupling", f"{system.coupling!r} is not one of {', '.join(COUPLINGS)}")
    for key in ("start_time", "stop_time", "step"):
        v = getattr(system, key)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            _fail(system, f"system.{key}", f"{v!r} is not a finite number")
    if not system.step > 0:
        _fail(system, "system.step", f"{system.step!r} must be positive")
    if not system.stop_time > system.start_time:
        _fail(system, "system.stop_time", f"{system.stop_time!r} must be after start_time {system.start_time!r}")
    n_steps = base_steps(system.stop_time - system.start_time, system.step)
    if n_steps is not None and n_steps > MAX_STEPS:
        _fail(system, "system.stop_time", f"{system.stop_time!r} is {n_steps:.3g} base steps of h = {system.step!r}: "
                                          f"more than {MAX_STEPS:.0e}, a run no machine finishes")
    if n_steps is None:
        _fail(system, "system.stop_time", f"{system.stop_time!r} is not a whole number of base steps h = "
                                          f"{system.step!r} after start_time {system.start_time!r} "
                                          f"({(system.stop_time - system.start_time) / system.step:.6g} steps)")
    names = [c.name for c in system.components]
    if not names:
        _fail(system, "components", "no component")
    # linear in the number of components and connections: each component found by name in one index, each model's
    # interface made once, each distinct (model, parameters, step) checked once (a formation repeats them)
    counts = collections.Counter(names)
    by_name = {c.name: c for c in system.components}
    interfaces: dict[str, dict] = {}

    def iface(fmu: str) -> dict:
        if fmu not in interfaces:
            interfaces[fmu] = interface(fmu)
        return interfaces[fmu]

    checked: dict[tuple, str | None] = {}
    for c in system.components:
        entry = f"component {c.name!r}"
        if counts[c.name] > 1:
            _fail(system, entry, "the name is used twice")
        if not c.name.isidentifier():
            _fail(system, entry, "the name must be an identifier")
        if c.fmu not in FMU_NAMES:
            _fail(system, f"{entry}.fmu", f"{c.fmu!r} is not one of {', '.join(FMU_NAMES)}")
        vars_ = iface(c.fmu)
        for p, value in c.parameters.items():
            if p not in vars_ or vars_[p]["causality"] != "parameter":
                _fail(system, f"{entry}.parameters.{p}", f"{c.fmu} has no parameter {p!r}")
            kind = vars_[p]["kind"]
            if kind == "string" and not isinstance(value, str):
                _fail(system, f"{entry}.parameters.{p}", f"{value!r} must be a string")
            if kind in ("real", "integer") and (isinstance(value, bool) or not isinstance(value, (int, float))):
                _fail(system, f"{entry}.parameters.{p}", f"{value!r} must be a number")
            if kind == "integer" and float(value) != int(value):
                _fail(system, f"{entry}.parameters.{p}", f"{value!r} must be an integer")
        for name, value in c.inputs.items():
            if name not in vars_ or vars_[name]["causality"] != "input":
                _fail(system, f"{entry}.inputs.{name}", f"{c.fmu} has no input {name!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                _fail(system, f"{entry}.inputs.{name}", f"{value!r} must be a finite number")
        step = system.component_step(c)
        if not (isinstance(step, (int, float)) and step > 0):
            _fail(system, f"{entry}.step", f"{step!r} must be a positive number")
        if base_steps(step, system.step) is None:
            _fail(system, f"{entry}.step", f"{step!r} is not a whole multiple of the base step {system.step!r}")
        key = (c.fmu, step, tuple(sorted((k, type(v).__name__, v) for k, v in c.parameters.items())))
        if key not in checked:
            checked[key] = _check_parameters_and_step(c.fmu, c.parameters, step)
        if checked[key] is not None:
            where, why = checked[key]
            _fail(system, f"{entry}.{where}", why)
    if system.order is not None:
        if sorted(system.order) != sorted(names):
            _fail(system, "system.order", f"{system.order!r} must list every component once")
    seen_inputs: dict[tuple[str, str], Connection] = {}
    for conn in system.connections:
        entry = f"connection '{conn}'"
        for comp, var, role in ((conn.src, conn.src_var, "output"), (conn.dst, conn.dst_var, "input")):
            if comp not in by_name:
                _fail(system, entry, f"unknown component {comp!r}")
            vars_ = iface(by_name[comp].fmu)
            if var not in vars_:
                _fail(system, entry, f"{comp} ({by_name[comp].fmu}) has no variable {var!r}")
            if vars_[var]["causality"] != role:
                _fail(system, entry, f"{comp}.{var} is a {vars_[var]['causality']}, not an {role}")
        if conn.src == conn.dst:
            _fail(system, entry, f"{conn.dst}'s input {conn.dst_var} is fed by its own output {conn.src_var}: a "
                                 "component's inputs come from other components (or a constant in its 'inputs')")
        u_src = iface(by_name[conn.src].fmu)[conn.src_var]["unit"]
        u_dst = iface(by_name[conn.dst].fmu)[conn.dst_var]["unit"]
        if u_src != u_dst:
            _fail(system, entry, f"incompatible units: {conn.src}.{conn.src_var} is in {u_src}, "
                                 f"{conn.dst}.{conn.dst_var} in {u_dst}")
        key = (conn.dst, conn.dst_var)
        if key in seen_inputs:
            _fail(system, entry, f"input {conn.dst}.{conn.dst_var} is already fed by '{seen_inputs[key]}'")
        if conn.dst_var in by_name[conn.dst].inputs:
            _fail(system, entry, f"input {conn.dst}.{conn.dst_var} is fed and also given a constant value")
        seen_inputs[key] = conn
    inputs_of = {fmu: [n for n, v in vars_.items() if v["causality"] == "input"] for fmu, vars_ in interfaces.items()}
    for c in system.components:
        loose = [n for n in inputs_of[c.fmu] if (c.name, n) not in seen_inputs and n not in c.inputs]
        if loose:
            _fail(system, f"component {c.name!r}", f"input(s) {', '.join(loose)} are not connected (connect them, or "
                                                   f"give them a value in the component's 'inputs' table)")


def _check_parameters_and_step(fmu: str, parameters: dict, step: float) -> tuple[str, str] | None:
    """None, or (where, why) when the parameters are out of their ranges or the model refuses the step."""
    from fmus.models import StepError
    from fmus.models import model as fmu_model

    try:  # the ranges of the parameter dataclasses, before any FMU is instantiated
        block_parameters(fmu, parameters)
    except ValueError as exc:
        return "parameters", str(exc)
    try:  # the model's own rules on its step (the MPC's sampling period, stability, bounded sub-steps)
        fmu_model(fmu).check(parameters, step)
    except StepError as exc:
        return "step", f"{step!r} s: {exc}"
    except ValueError as exc:  # the block cannot be made (a QP back end whose package is missing, say)
        return "parameters", str(exc)
    return None


_SYSTEM_KEYS = {"name", "start_time", "stop_time", "step", "coupling", "order"}
_COMPONENT_KEYS = {"name", "fmu", "parameters", "step", "inputs"}


def from_dict(data: dict, source: str) -> System:
    """A System from parsed TOML data; unknown keys and wrong types are errors naming the entry."""
    stub = System(name="", components=[], connections=[], source=source)
    unknown = set(data) - {"system", "components", "connections", "divergence"}
    if unknown:
        _fail(stub, "top level", f"unknown key(s) {', '.join(sorted(unknown))}")
    head = data.get("system", {})
    if not isinstance(head, dict):
        _fail(stub, "system", "must be a table")
    unknown = set(head) - _SYSTEM_KEYS
    if unknown:
        _fail(stub, "system", f"unknown key(s) {', '.join(sorted(unknown))}")
    comps = []
    raw_comps = data.get("components", [])
    if not isinstance(raw_comps, list):
        _fail(stub, "components", "must be an array of tables ([[components]])")
    for i, rc in enumerate(raw_comps):
        entry = f"components[{i}]" + (f" ({rc.get('name')!r})" if isinstance(rc, dict) and "name" in rc else "")
        if not isinstance(rc, dict):
            _fail(stub, entry, "must be a table")
        unknown = set(rc) - _COMPONENT_KEYS
        if unknown:
            _fail(stub, entry, f"unknown key(s) {', '.join(sorted(unknown))}")
        for key in ("name", "fmu"):
            if not isinstance(rc.get(key), str):
                _fail(stub, f"{entry}.{key}", f"{rc.get(key)!r} must be a string")
        params = rc.get("parameters", {})
        if not isinstance(params, dict):
            _fail(stub, f"{entry}.parameters", "must be a table")
        step = rc.get("step")
        if step is not None and (isinstance(step, bool) or not isinstance(step, (int, float))):
            _fail(stub, f"{entry}.step", f"{step!r} must be a number")
        inputs = rc.get("inputs", {})
        if not isinstance(inputs, dict):
            _fail(stub, f"{entry}.inputs", "must be a table of input name = value")
        comps.append(Component(rc["name"], rc["fmu"], dict(params), None if step is None else float(step),
                               dict(inputs)))
    conns = []
    raw_conns = data.get("connections", [])
    if not isinstance(raw_conns, list):
        _fail(stub, "connections", "must be an array of strings 'a.out -> b.in'")
    for i, text in enumerate(raw_conns):
        if not isinstance(text, str):
            _fail(stub, f"connections[{i}]", f"{text!r} must be a string 'a.out -> b.in'")
        try:
            conns.append(Connection.parse(text))
        except ValueError as exc:
            _fail(stub, f"connections[{i}]", str(exc))
    kwargs = {}
    for key in ("start_time", "stop_time", "step"):
        if key in head:
            v = head[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                _fail(stub, f"system.{key}", f"{v!r} must be a number")
            kwargs[key] = float(v)
    if "coupling" in head:
        kwargs["coupling"] = head["coupling"]
    if "order" in head:
        if not isinstance(head["order"], list) or not all(isinstance(n, str) for n in head["order"]):
            _fail(stub, "system.order", "must be an array of component names")
        kwargs["order"] = list(head["order"])
    div = data.get("divergence", {})
    if not isinstance(div, dict):
        _fail(stub, "divergence", "must be a table")
    unknown = set(div) - {f.name for f in dataclasses.fields(Bounds)}
    if unknown:
        _fail(stub, "divergence", f"unknown key(s) {', '.join(sorted(unknown))}")
    try:
        kwargs["divergence"] = Bounds(**div)
    except ValueError as exc:
        _fail(stub, "divergence", str(exc))
    system = System(name=str(head.get("name", Path(source).stem)), components=comps, connections=conns,
                    source=source, **kwargs)
    validate(system)
    return system


def load(path: Path | str) -> System:
    from orchestration.inputs import InputFileError, read_toml

    path = Path(path)
    try:
        data = read_toml(path, "system file")
    except InputFileError as exc:
        raise SystemError_(str(exc)) from None
    return from_dict(data, str(path))
