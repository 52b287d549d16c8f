"""The FMI glue shared by every FMU: a pythonfmu slave that wraps one :mod:`mwmr_blocks` block.

A concrete FMU names its parameter groups (dataclasses of :mod:`mwmr_blocks.params`) and how to build its
block from them; everything else is here, once:

- variables: parameters generated from the dataclass fields (unit, description and range from the field
  metadata; vectors as ``name_1..name_n``; choices as String, integers as Integer), inputs and outputs
  from the block's names with the units and descriptions of :data:`fmus.variables.SIGNALS`;
- lifecycle: parameters are validated when initialisation ends (``fmi2ExitInitializationMode``), inputs
  before every step, and the call sequence is checked (pythonfmu's C++ wrapper checks none of it);
- errors: pythonfmu turns every Python exception into ``fmi2Fatal`` *and frees the Python object*, after
  which any further call on the instance touches freed memory.  So no method here ever raises.  ``do_step``
  reports a failure as ``fmi2Discard`` (returning False) with an ``fmi2Error`` log message.  pythonfmu
  ignores the result of ``exit_initialization_mode``: an invalid parameter is logged there with status
  error (the message names the FMU variable, the value and the allowed range) and every later
  ``fmi2DoStep`` is refused with ``fmi2Discard``.  Wrongly typed get/set calls and undecodable states are
  logged with status error and change nothing;
- state: ``_get_fmu_state``/``_set_fmu_state`` save the block's full state (ESO estimates, adaptive gains,
  integrals, u(k-1), the QP warm start), the parameters, inputs, outputs and lifecycle flags, JSON-safe.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import os
import traceback
from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from mwmr_blocks.block import Block, state_from_json, state_to_json
from mwmr_blocks.params import ParameterError, Params

from .variables import INTEGER_SIGNALS, SIGNALS, check_name, check_unit, element_units

#: Version of the saved FMU state layout.
STATE_VERSION = 1
#: pythonfmu 0.7.0 hands every slave the address of its C++ logger (``PyLogger``: a vtable pointer, then
#: ``bool debugLogging_`` at this offset), which drops every message while the host's ``loggingOn`` is false.
LOGGER_FLAG_OFFSET = 8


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


def parameter_vars(groups: tuple[Group, ...]) -> list[ParamVar]:
    """The FMU parameters of ``groups``, in a stable order."""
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
                                        units[i], f"{doc}, component {i + 1}"))
            else:
                unit = "" if kind == "string" else (meta["unit"] or "1")
                out.append(ParamVar(f"{g.prefix}{f.name}", g.key, f.name, None, kind, default, unit, doc))
    return out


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
            out[g.key] = g.cls(**kwargs[g.key])
        except ParameterError as exc:
            names = [p.name for p in pvars if p.group == g.key and p.field == exc.field
                     and (exc.index is None or p.index == exc.index)]
            raise ParameterError(f"parameter {', '.join(names)}: {exc}", exc.field, exc.value, exc.index) from None
    return out


class BlockSlave(Fmi2Slave):
    """Base of the four FMUs.  Subclasses set ``GROUPS``, ``BLOCK`` (the block class, for the variable
    names), ``DESCRIPTION``, ``STEP_SIZE`` (the default communication step) and implement the
    classmethod :meth:`make_block`."""

    GROUPS: tuple[Group, ...] = ()
    BLOCK: type[Block] = Block
    DESCRIPTION = ""
    STEP_SIZE = 0.01
    #: modelDescription's canHandleVariableCommunicationStepSize
    VARIABLE_STEP = True
    STOP_TIME = 80.0

    author = "mwmr-fmi developers"
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._logger_flag = self._find_logger_flag(kwargs.get("logger"))
        self.description = self.DESCRIPTION
        self._params = {p.name: p for p in parameter_vars(self.GROUPS)}
        self._values: dict[str, Any] = {name: p.default for name, p in self._params.items()}
        self._in: dict[str, float] = {name: 0.0 for name in self.BLOCK.inputs}
        self._out: dict[str, float] = {name: 0.0 for name in self.BLOCK.outputs}
        self._block: Block | None = None
        self._state = None
        self._built_from: dict | None = None
        self._initialized = False
        self._failed = False
        self._start_time = 0.0
        self._in_init = False
        self._register()
        # value reference -> (which dict, key) of every Real, for the fast paths of get_real/set_real
        sources = {"parameter": 0, "input": 1, "output": 2}
        self._real_src = {vr: (sources[v.causality.name], v.name) for vr, v in self.vars.items() if isinstance(v, Real)}
        self._real_dst = {vr: src for vr, src in self._real_src.items() if src[0] < 2}
        # the value references of all inputs and of all Real outputs, in order: the master's batched calls
        self._input_vrs = [vr for vr, v in self.vars.items() if v.causality == Fmi2Causality.input]
        self._output_vrs = [vr for vr, v in self.vars.items()
                            if v.causality == Fmi2Causality.output and isinstance(v, Real)]
        self._real_outputs = [n for n in self.BLOCK.outputs if n not in INTEGER_SIGNALS]

    # -- errors reach the host ----------------------------------------------------------------------
    def _find_logger_flag(self, address):
        """The ``debugLogging_`` flag of pythonfmu's C++ logger of this instance, when the FMU ships the native
        library this project built and checked (``resources/mwmr_build.json`` names its patch), else None:
        the object's layout is known only for that library."""
        if not isinstance(address, int) or not address or not self.resources:
            return None
        try:
            with open(os.path.join(self.resources, "mwmr_build.json")) as fh:
                if not json.load(fh).get("native_patch"):
                    return None
        except (OSError, ValueError):
            return None
        return ctypes.c_bool.from_address(address + LOGGER_FLAG_OFFSET)

    def log(self, msg: str, status: Fmi2Status = Fmi2Status.ok, category=None, debug=None):
        """pythonfmu's ``log``; a warning or an error also switches the instance's logger on, so that the host
        receives it even when it instantiated with ``loggingOn = false`` (FMI: errors must reach the host).
        What it costs: it writes one byte of pythonfmu's C++ logger (its layout is that of the one native
        library the build accepts), and from then on the instance reports every message, as if the host had
        called ``fmi2SetDebugLogging(true)``; these adapters log nothing below a warning."""
        if status.value >= Fmi2Status.warning.value and self._logger_flag is not None:
            self._logger_flag.value = True
        super().log(msg, status, category)

    # -- variables ---------------------------------------------------------------------------------
    def _register(self) -> None:
        all_names = [*self._params, *self.BLOCK.inputs, *self.BLOCK.outputs]
        clash = sorted({n for n in all_names if all_names.count(n) > 1})
        if clash:
            raise ValueError(f"{type(self).__name__}: variable names used twice: {', '.join(clash)}")
        for p in self._params.values():
            check_name(p.name)
            getter = (lambda n=p.name: self._values[n])
            setter = (lambda v, n=p.name: self._set_param(n, v))
            common = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                          description=p.description, getter=getter, setter=setter)
            if p.kind == "string":
                self.register_variable(String(p.name, **common))
            elif p.kind == "integer":
                self.register_variable(Integer(p.name, **common))
            else:
                check_unit(p.unit)
                self.register_variable(Real(p.name, **common))
        for name in self.BLOCK.inputs:
            check_name(name)
            check_unit(SIGNALS[name][0])
            self.register_variable(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                                        description=SIGNALS[name][1], getter=(lambda n=name: self._in[n]),
                                        setter=(lambda v, n=name: self._set_input(n, v))))
        for name in self.BLOCK.outputs:
            check_name(name)
            check_unit(SIGNALS[name][0])
            if name in INTEGER_SIGNALS:
                self.register_variable(Integer(name, causality=Fmi2Causality.output,
                                               variability=Fmi2Variability.discrete, initial=Fmi2Initial.calculated,
                                               description=SIGNALS[name][1], getter=(lambda n=name: int(self._out[n]))))
                continue
            self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                        initial=Fmi2Initial.calculated, description=SIGNALS[name][1],
                                        getter=(lambda n=name: self._out[n])))

    def units(self) -> dict[str, str]:
        """Unit of every Real variable (used by the build to complete modelDescription.xml)."""
        out = {p.name: p.unit for p in self._params.values() if p.kind == "real"}
        out.update({n: SIGNALS[n][0] for n in (*self.BLOCK.inputs, *self.BLOCK.outputs) if n not in INTEGER_SIGNALS})
        return out

    def _set_param(self, name: str, value: Any) -> None:
        # stored as given; validated (with its range) when initialisation ends
        self._values[name] = value

    def _set_input(self, name: str, value: float) -> None:
        self._in[name] = value

    # -- parameters -> block -----------------------------------------------------------------------
    @classmethod
    def block_from_values(cls, values: dict[str, Any]) -> Block:
        """The block of this FMU for the FMU parameter ``values`` (defaults for the others); used by the
        adapter itself and by the in-process ``direct`` engine, so both build the same block."""
        return cls.make_block(group_params(cls.GROUPS, values))

    @classmethod
    def make_block(cls, params: dict[str, Params]) -> Block:  # pragma: no cover - interface
        raise NotImplementedError

    def _ensure_block(self) -> None:
        if self._block is None or self._built_from != self._values:
            self._block = self.block_from_values(self._values)
            self._built_from = dict(self._values)

    # -- lifecycle ---------------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self._start_time = float(start_time)

    def enter_initialization_mode(self) -> None:
        self._in_init = True

    def _preview_initial_outputs(self) -> None:
        """In initialisation mode the outputs (initial="calculated") follow from the parameters set so far:
        hosts such as libcosim read them there to initialise the connected inputs.  A parameter that is
        not (yet) valid leaves them as they are; it is reported when initialisation ends."""
        try:
            self._ensure_block()
            self._out.update(self._block.initial_outputs(self._block.initial_state(), self._start_time))
        except Exception:
            pass

    def exit_initialization_mode(self) -> None:
        self._in_init = False
        try:
            self._ensure_block()
            self._state = self._block.initial_state()
            self._out = dict(self._block.initial_outputs(self._state, self._start_time))
        except Exception as exc:  # an invalid parameter: initialisation fails (see the module docstring)
            self._failed = True
            self._initialized = False
            self.log(f"{self.instance_name}: initialisation failed: {exc}", Fmi2Status.error)
            return
        self._initialized = True
        self._failed = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self._initialized:
            reason = "initialisation failed" if self._failed else "the FMU is not initialised"
            self.log(f"{self.instance_name}: fmi2DoStep at t = {current_time!r} refused: {reason} "
                     f"(call fmi2ExitInitializationMode first)", Fmi2Status.error)
            return False
        try:  # the block checks its inputs: a NaN or infinite one is a ValueError that names it
            state, out = self._block.step(current_time, self._state, self._in, step_size)
        except ValueError as exc:
            self.log(f"{self.instance_name}: fmi2DoStep at t = {current_time!r}, h = {step_size!r} refused: {exc}",
                     Fmi2Status.error)
            return False
        except Exception as exc:
            self.log(f"{self.instance_name}: fmi2DoStep at t = {current_time!r}, h = {step_size!r} failed: {exc}",
                     Fmi2Status.error)
            self.log(traceback.format_exc(), Fmi2Status.error, category="logAll")
            return False
        self._state, self._out = state, out
        self._after_step(current_time, out)
        return True

    def _after_step(self, current_time: float, out: dict) -> None:
        """Hook for warnings after a successful step (the MPC logs a failed QP)."""

    def terminate(self) -> None:
        self._initialized = False

    # -- state ---------------------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict:
        return {
            "version": STATE_VERSION,
            "values": dict(self._values),
            "inputs": dict(self._in),
            "outputs": dict(self._out),
            "initialized": self._initialized,
            "failed": self._failed,
            "start_time": self._start_time,
            "block": None if self._state is None else state_to_json(self._state),
        }

    def _restore(self, backup: dict) -> None:
        (self._values, self._in, self._out, self._initialized, self._failed, self._start_time, self._state,
         self._block, self._built_from) = backup

    def _set_fmu_state(self, state: dict) -> None:
        backup = (self._values, self._in, self._out, self._initialized, self._failed, self._start_time, self._state,
                  self._block, self._built_from)
        try:
            if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
                raise ValueError(f"state version {state.get('version')!r}, expected {STATE_VERSION}")
            self._values = dict(state["values"])
            self._in = dict(state["inputs"])
            self._out = dict(state["outputs"])
            self._initialized = bool(state["initialized"])
            self._failed = bool(state["failed"])
            self._start_time = float(state["start_time"])
            self._state = None if state["block"] is None else state_from_json(state["block"])
            if self._initialized:
                self._ensure_block()
        except Exception as exc:
            self.log(f"{self.instance_name}: fmi2SetFMUstate refused, the instance is unchanged: {exc}",
                     Fmi2Status.error)
            self._restore(backup)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        """Decode a serialized state; never raises (an undecodable one is refused by ``_set_fmu_state``)."""
        try:
            return json.loads(state.decode("utf-8"))
        except Exception as exc:
            return {"invalid": f"undecodable serialized state: {exc}"}

    # -- typed access that never raises (pythonfmu raises TypeError on a wrongly typed call) -------------
    def _guard(self, call: str, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:
            self.log(f"{self.instance_name}: {call} refused: {exc}", Fmi2Status.error)
            return None

    def get_real(self, vrs):
        if self._in_init:
            self._preview_initial_outputs()
        if vrs == self._output_vrs:  # all Real outputs, in the block's order
            out = self._out
            return [out[n] for n in self._real_outputs]
        try:
            dicts = (self._values, self._in, self._out)
            return [float(dicts[k][n]) for k, n in map(self._real_src.__getitem__, vrs)]
        except Exception:  # not a Real, or unknown: the checked path logs why
            out = self._guard("fmi2GetReal", super().get_real, vrs)
            return out if out is not None else [math.nan] * len(vrs)

    def get_integer(self, vrs):
        out = self._guard("fmi2GetInteger", super().get_integer, vrs)
        return out if out is not None else [0] * len(vrs)

    def get_boolean(self, vrs):
        out = self._guard("fmi2GetBoolean", super().get_boolean, vrs)
        return out if out is not None else [False] * len(vrs)

    def get_string(self, vrs):
        out = self._guard("fmi2GetString", super().get_string, vrs)
        return out if out is not None else [""] * len(vrs)

    def set_real(self, vrs, values):
        if vrs == self._input_vrs:  # all inputs at once
            self._in.update(zip(self.BLOCK.inputs, values))
            return
        try:
            targets = [self._real_dst[vr] for vr in vrs]
        except (KeyError, TypeError):  # an output, not a Real, or unknown: the checked path logs why
            self._guard("fmi2SetReal", super().set_real, vrs, values)
            return
        dicts = (self._values, self._in)
        for (k, n), v in zip(targets, values):
            if k == 0 and self._initialized:  # variability "fixed": no change after initialisation
                self.log(f"{self.instance_name}: fmi2SetReal refused: parameter {n} is fixed after initialisation",
                         Fmi2Status.error)
                continue
            dicts[k][n] = v

    def set_integer(self, vrs, values):
        self._guard("fmi2SetInteger", super().set_integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._guard("fmi2SetBoolean", super().set_boolean, vrs, values)

    def set_string(self, vrs, values):
        self._guard("fmi2SetString", super().set_string, vrs, values)
