"""The FMI glue shared by every FMU: a pythonfmu slave that wraps one :mod:`mwmr_blocks` block.

A concrete FMU names its model in the model table (``MODEL = MODELS[...]``, :mod:`fmus.models`: the parameter groups,
the block and how it is made from them); everything else is here, once:

- variables: parameters generated from the dataclass fields (unit, description and range from the field
  metadata; vectors as ``name_1..name_n``; choices as String, integers as Integer), inputs and outputs
  from the block's names with the units and descriptions of :data:`fmus.variables.SIGNALS`;
- lifecycle: parameters are validated when initialisation ends (``fmi2ExitInitializationMode``), inputs
  before every step; the call sequence, value references, types and causalities are checked by the native
  FMI layer (``fmus/csrc``) before a call reaches this object;
- errors: the native layer turns a Python exception into ``fmi2Error`` with its message.  An invalid
  parameter raises :class:`InitialisationError` from ``exit_initialization_mode`` (the message names the FMU
  variable, the value and the allowed range); ``do_step`` reports a step it refuses (an input or step size the
  block does not accept: a ValueError) by returning False (``fmi2Discard``) with an ``fmi2Error`` log message,
  and lets any other exception through (``fmi2Error``, the traceback logged); an
  undecodable or foreign state raises from ``_fmu_state_from_bytes``/``_set_fmu_state``, the instance unchanged;
- state: ``_get_fmu_state``/``_set_fmu_state`` save the block's full state (ESO estimates, adaptive gains,
  integrals, u(k-1), the QP warm start), the parameters, inputs, outputs and lifecycle flags, JSON-safe.
"""

from __future__ import annotations

import json
import traceback
from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from mwmr_blocks.block import Block, state_from_json, state_to_json

from .models import Model, interface
from .variables import INTEGER_SIGNALS, check_name, check_unit

#: Version of the saved FMU state layout (2: the leader's, plant's and wheel controller's block state is a flat list of
#: floats, see mwmr_blocks.block; version 1 held a dict of arrays).
STATE_VERSION = 2


class InitialisationError(ValueError):
    """Initialisation failed (an invalid parameter): ``fmi2ExitInitializationMode`` returns fmi2Error with this
    message."""


class BlockSlave(Fmi2Slave):
    """Base of the four FMUs.  A subclass sets ``MODEL`` (its :class:`fmus.models.Model`); the variables, the
    block and the description come from that table (:func:`fmus.models.interface`)."""

    MODEL: Model

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        m = cls.MODEL
        cls.GROUPS, cls.BLOCK, cls.DESCRIPTION = m.groups, m.block, m.description
        cls.STEP_SIZE, cls.VARIABLE_STEP, cls.STOP_TIME = m.step_size, m.variable_step, m.stop_time

    author = "mwmr-fmi developers"
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = self.DESCRIPTION
        self._vars = interface(self.MODEL.name)
        self._params = {v.name: v.parameter for v in self._vars.values() if v.parameter is not None}
        self._values: dict[str, Any] = {name: p.default for name, p in self._params.items()}
        # inputs and outputs as lists in the block's order (``step_values`` reads and returns them so)
        self._in_names, self._out_names = self.BLOCK.inputs, self.BLOCK.outputs
        start = self.MODEL.input_start()
        self._in: list[float] = [start.get(n, 0.0) for n in self._in_names]
        self._out: list[float] = [0.0] * len(self._out_names)
        self._in_index = {n: i for i, n in enumerate(self._in_names)}
        self._out_index = {n: i for i, n in enumerate(self._out_names)}
        self._block: Block | None = None
        self._state = None
        self._built_from: dict | None = None
        self._initialized = False
        self._failed = False
        self._start_time = 0.0
        self._in_init = False
        self._register()
        # value reference -> (0 parameter | 1 input | 2 output, name or list index) of every Real, for the fast
        # paths of get_real/set_real
        keys = {"parameter": lambda n: n, "input": self._in_index.__getitem__, "output": self._out_index.__getitem__}
        sources = {"parameter": 0, "input": 1, "output": 2}
        self._real_src = {vr: (sources[v.causality.name], keys[v.causality.name](v.name))
                          for vr, v in self.vars.items() if isinstance(v, Real)}
        self._real_dst = {vr: src for vr, src in self._real_src.items() if src[0] < 2}
        # the value references of all inputs and of all Real outputs, in order: the master's batched calls
        self._input_vrs = [vr for vr, v in self.vars.items() if v.causality == Fmi2Causality.input]
        self._output_vrs = [vr for vr, v in self.vars.items()
                            if v.causality == Fmi2Causality.output and isinstance(v, Real)]
        self._real_outputs = [i for i, n in enumerate(self._out_names) if n not in INTEGER_SIGNALS]
        self._int_outputs = [i for i, n in enumerate(self._out_names) if n in INTEGER_SIGNALS]
        self._int_output_vrs = [vr for vr, v in self.vars.items()
                                if v.causality == Fmi2Causality.output and isinstance(v, Integer)]
        #: every output is a Real: the batched read hands over the output list itself (the wrapper only reads it)
        self._all_real = len(self._real_outputs) == len(self._out_names)

    # -- variables ---------------------------------------------------------------------------------
    def _register(self) -> None:
        """Register the variables of the model's interface table, in its order."""
        for v in self._vars.values():
            check_name(v.name)
            if v.kind == "real":
                check_unit(v.unit)
            if v.causality == "parameter":
                common = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                              description=v.description, getter=(lambda n=v.name: self._values[n]),
                              setter=(lambda x, n=v.name: self._set_param(n, x)))
                self.register_variable({"string": String, "integer": Integer, "real": Real}[v.kind](v.name, **common))
            elif v.causality == "input":
                self.register_variable(Real(v.name, causality=Fmi2Causality.input,
                                            variability=Fmi2Variability.continuous, description=v.description,
                                            getter=(lambda i=self._in_index[v.name]: self._in[i]),
                                            setter=(lambda x, i=self._in_index[v.name]: self._set_input(i, x))))
            elif v.kind == "integer":
                self.register_variable(Integer(v.name, causality=Fmi2Causality.output,
                                               variability=Fmi2Variability.discrete, initial=Fmi2Initial.calculated,
                                               description=v.description,
                                               getter=(lambda i=self._out_index[v.name]: int(self._out[i]))))
            else:
                self.register_variable(Real(v.name, causality=Fmi2Causality.output,
                                            variability=Fmi2Variability.continuous, initial=Fmi2Initial.calculated,
                                            description=v.description,
                                            getter=(lambda i=self._out_index[v.name]: self._out[i])))

    def _set_param(self, name: str, value: Any) -> None:
        # stored as given; validated (with its range) when initialisation ends
        self._values[name] = value

    def _set_input(self, index: int, value: float) -> None:
        self._in[index] = value

    # -- parameters -> block -----------------------------------------------------------------------
    @classmethod
    def block_from_values(cls, values: dict[str, Any]) -> Block:
        """The block of this FMU for the FMU parameter ``values`` (:meth:`fmus.models.Model.block_from_values`,
        which the ``direct`` engine calls too)."""
        return cls.MODEL.block_from_values(values)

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
            self._out = self._output_list(self._block.initial_outputs(self._block.initial_state(), self._start_time))
        except Exception:
            pass

    def exit_initialization_mode(self) -> None:
        self._in_init = False
        try:
            self._ensure_block()
            self._state = self._block.initial_state()
            self._out = self._output_list(self._block.initial_outputs(self._state, self._start_time))
        except Exception as exc:  # an invalid parameter: initialisation fails (see the module docstring)
            self._failed = True
            self._initialized = False
            raise InitialisationError(f"{self.instance_name}: initialisation failed: {exc}") from None
        self._initialized = True
        self._failed = False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self._initialized:
            reason = "initialisation failed" if self._failed else "the FMU is not initialised"
            self.log(f"{self.instance_name}: fmi2DoStep at t = {current_time!r} refused: {reason} "
                     f"(call fmi2ExitInitializationMode first)", Fmi2Status.error)
            return False
        try:  # the block checks its inputs: a NaN or infinite one is a ValueError that names it
            state, out, note = self._block.step_values(current_time, self._state, self._in, step_size)
        except ValueError as exc:
            self.log(f"{self.instance_name}: fmi2DoStep at t = {current_time!r}, h = {step_size!r} refused: {exc}",
                     Fmi2Status.error)
            return False
        except Exception:  # not a refusal but a failure of the computation: fmi2Error (the layer adds the message)
            self.log(traceback.format_exc(), Fmi2Status.error, category="logAll")
            raise
        self._state, self._out = state, out if type(out) is list else list(out)  # (get_real hands it over)
        if note is not None:  # the block's diagnostic (a failed QP and its fallback, say)
            self.log(f"{self.instance_name}: {note}", Fmi2Status.warning)
        return True

    def _fmi_step(self, current_time: float, step_size: float, inputs):
        """The native layer's one call per communication step: the inputs (every input in value-reference order,
        or None when unchanged), ``do_step``, and the Real outputs in value-reference order, or False when the
        step is refused (logged, as ``do_step`` does)."""
        if inputs is not None:
            self._in = inputs
        if not self.do_step(current_time, step_size):
            return False
        out = self._out
        return out if self._all_real else [out[i] for i in self._real_outputs]

    def _output_list(self, outputs: dict) -> list[float]:
        return [outputs[n] for n in self._out_names]

    def terminate(self) -> None:
        self._initialized = False

    # -- state ---------------------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict:
        return {
            "version": STATE_VERSION,
            "values": dict(self._values),
            "inputs": dict(zip(self._in_names, self._in)),
            "outputs": dict(zip(self._out_names, self._out)),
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
            self._in = [float(state["inputs"][n]) for n in self._in_names]
            self._out = [float(state["outputs"][n]) for n in self._out_names]
            self._initialized = bool(state["initialized"])
            self._failed = bool(state["failed"])
            self._start_time = float(state["start_time"])
            self._state = None if state["block"] is None else state_from_json(state["block"])
            if self._initialized:
                self._ensure_block()
        except Exception as exc:
            self._restore(backup)
            raise ValueError(f"{self.instance_name}: the state is refused, the instance is unchanged: {exc}") from None

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        """Decode a serialized state; an undecodable one raises ValueError."""
        try:
            decoded = json.loads(state.decode("utf-8"))
        except Exception as exc:
            raise ValueError(f"undecodable serialized state: {exc}") from None
        if not isinstance(decoded, dict) or decoded.get("version") != STATE_VERSION:
            raise ValueError(f"not a serialized state of layout version {STATE_VERSION}")
        return decoded

    # -- typed access (the native layer has checked every value reference, its type and causality) -----------
    def get_real(self, vrs):
        if self._in_init:
            self._preview_initial_outputs()
        if vrs == self._output_vrs:  # all Real outputs, in the block's order
            out = self._out
            return out if self._all_real else [out[i] for i in self._real_outputs]
        dicts = (self._values, self._in, self._out)
        return [float(dicts[k][n]) for k, n in map(self._real_src.__getitem__, vrs)]

    def get_integer(self, vrs):
        if vrs == self._int_output_vrs and not self._in_init:  # all Integer outputs, in the block's order
            out = self._out
            return [int(out[i]) for i in self._int_outputs]
        if self._in_init:
            self._preview_initial_outputs()
        return super().get_integer(vrs)

    def set_real(self, vrs, values):
        if vrs == self._input_vrs:  # all inputs at once (a list the layer made for this call)
            self._in = values
            return
        dicts = (self._values, self._in)
        for vr, v in zip(vrs, values):
            k, n = self._real_dst[vr]
            dicts[k][n] = v
