"""The Python slave shared by every FMU: a pythonfmu ``Fmi2Slave`` that wraps one :mod:`mwmr_blocks` block and
satisfies the slave interface (:class:`fmus.slave.Slave`, ``mwmr_slave_ops`` in ``fmus/csrc/mwmr_slave.h``).

A concrete FMU names its model in the model table (``MODEL = MODELS[...]``, :mod:`fmus.models`: the parameter groups,
the block and how it is made from them); everything else is here, once:

- variables: parameters generated from the dataclass fields (unit, description and range from the field
  metadata; vectors as ``name_1..name_n``; choices as String, integers as Integer), inputs and outputs
  from the block's names with the units and descriptions of :data:`fmus.variables.SIGNALS`;
- lifecycle: the native FMI layer owns it (state machine, value references, types, causalities, finite values are
  checked before a call reaches this object) and says the phase of each call; this object keeps no lifecycle flag.
  Parameters are validated at :meth:`BlockSlave.initialise` (``fmi2ExitInitializationMode``), inputs by the block
  at every step;
- errors: an exception fails the operation (``fmi2Error`` with its message).  An invalid parameter raises
  :class:`InitialisationError` from ``initialise`` (the message names the FMU variable, the value and the allowed
  range); ``step`` reports a step it refuses (an input or step size the block does not accept: a ValueError) by
  returning False (``fmi2Discard``) with an ``fmi2Error`` log message, and lets any other exception through; an
  undecodable, foreign or invalid state raises from ``deserialize_state``/``set_state``, the slave unchanged;
- state: ``get_state``/``set_state`` save the parameters and the block's full state (ESO estimates, adaptive gains,
  integrals, u(k-1), the QP warm start), JSON-safe; the layer saves its caches of inputs and outputs beside it.
"""

from __future__ import annotations

import json
import traceback
from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from mwmr_blocks.block import Block, state_from_json, state_to_json

from .models import Model, interface
from .slave import Phase, ValueType
from .variables import check_name, check_unit

#: Version of the saved FMU state layout (3: parameters, start time and block state; the native layer keeps the
#: inputs and outputs; 2 held them here too; the block state is a flat list of floats, see mwmr_blocks.block).
STATE_VERSION = 3


class InitialisationError(ValueError):
    """Initialisation failed (an invalid parameter): ``fmi2ExitInitializationMode`` returns fmi2Error with this
    message."""


class BlockSlave(Fmi2Slave):
    """Base of the four FMUs.  A subclass sets ``MODEL`` (its :class:`fmus.models.Model`); the variables, the
    block and the description come from that table (:func:`fmus.models.interface`)."""

    MODEL: Model

    author = "mwmr-fmi developers"
    license = "MIT"
    version = "0.1.0"

    @classmethod
    def create(cls, instance_name: str, resources: str, visible: bool) -> "BlockSlave":
        return cls(instance_name=instance_name, resources=resources, visible=visible)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = self.MODEL.description
        self._vars = interface(self.MODEL.name)
        self._params = {v.name: v.parameter for v in self._vars.values() if v.parameter is not None}
        # inputs and outputs as lists in the block's order (``step_values`` reads and returns them so)
        self._in_names, self._out_names = self.MODEL.block.inputs, self.MODEL.block.outputs
        self._in_index = {n: i for i, n in enumerate(self._in_names)}
        self._out_index = {n: i for i, n in enumerate(self._out_names)}
        self._register()
        self._clear()
        # value reference -> (0 parameter | 2 output, name or list index) of every Real the layer may ask for
        keys = {"parameter": lambda n: n, "output": self._out_index.__getitem__}
        self._real_src = {vr: (0 if v.causality.name == "parameter" else 2, keys[v.causality.name](v.name))
                          for vr, v in self.vars.items() if isinstance(v, Real) and v.causality.name in keys}
        # the slave interface's order of inputs and outputs (modelDescription order: Real outputs, then Integer ones)
        inputs = [v.name for v in self.vars.values() if v.causality == Fmi2Causality.input]
        self._inputs_in_block_order = inputs == list(self._in_names)
        self._in_pos = [self._in_index[n] for n in inputs]
        outputs = [v for v in self.vars.values() if v.causality == Fmi2Causality.output]
        self._real_out_pos = [self._out_index[v.name] for v in outputs if isinstance(v, Real)]
        self._int_out_pos = [self._out_index[v.name] for v in outputs if isinstance(v, Integer)]
        #: the block's output list is already in the interface's order (and every output a Real): handed over as is
        self._out_as_is = self._real_out_pos == list(range(len(self._out_names))) and not self._int_out_pos

    def _clear(self) -> None:
        """Parameters at their start values, no computation state (what :meth:`create` and :meth:`reset` leave)."""
        self._values: dict[str, Any] = {name: p.default for name, p in self._params.items()}
        start = self.MODEL.input_start()
        self._in: list[float] = [start.get(n, 0.0) for n in self._in_names]
        self._out: list[float] = [0.0] * len(self._out_names)
        self._block: Block | None = None
        self._state = None
        self._built_from: dict | None = None
        self._start_time = 0.0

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
                              setter=(lambda x, n=v.name: self._values.__setitem__(n, x)))
                self.register_variable({"string": String, "integer": Integer, "real": Real}[v.kind](v.name, **common))
            elif v.causality == "input":
                self.register_variable(Real(v.name, causality=Fmi2Causality.input,
                                            variability=Fmi2Variability.continuous, description=v.description,
                                            getter=(lambda i=self._in_index[v.name]: self._in[i])))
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

    def _interface_outputs(self, out: list) -> list:
        """The block's outputs in the interface's order (Real outputs, then Integer outputs)."""
        if self._out_as_is:
            return out
        return [out[i] for i in self._real_out_pos] + [int(out[i]) for i in self._int_out_pos]

    # -- the slave interface -----------------------------------------------------------------------
    def set_values(self, phase: int, type: int, vrs: list[int], values: list) -> None:
        # parameters only (the layer keeps the inputs): stored as given, validated by initialise
        for vr, value in zip(vrs, values):
            self.vars[vr].setter(value)

    def get_values(self, phase: int, type: int, vrs: list[int]) -> list:
        if phase == Phase.INIT:
            self._preview_initial_outputs()
        if type == ValueType.REAL:
            dicts = (self._values, None, self._out)
            return [float(dicts[k][n]) for k, n in map(self._real_src.__getitem__, vrs)]
        return [self.vars[vr].getter() for vr in vrs]

    def _preview_initial_outputs(self) -> None:
        """In initialisation mode the outputs (initial="calculated") follow from the parameters set so far:
        hosts such as libcosim read them there to initialise the connected inputs.  A parameter that is
        not (yet) valid leaves them as they are; it is reported when initialisation ends."""
        try:
            self._ensure_block()
            self._out = self._output_list(self._block.initial_outputs(self._block.initial_state(), self._start_time))
        except Exception:
            pass

    def initialise(self, start_time: float) -> list:
        self._start_time = float(start_time)
        try:
            self._ensure_block()
            self._state = self._block.initial_state()
            self._out = self._output_list(self._block.initial_outputs(self._state, self._start_time))
        except Exception as exc:  # an invalid parameter: initialisation fails (see the module docstring)
            raise InitialisationError(f"{self.instance_name}: initialisation failed: {exc}") from None
        return self._interface_outputs(self._out)

    def step(self, t: float, h: float, inputs: list[float] | None):
        if inputs is not None:
            self._in = inputs if self._inputs_in_block_order else self._block_inputs(inputs)
        try:  # the block checks its inputs: a NaN or infinite one is a ValueError that names it
            state, out, note = self._block.step_values(t, self._state, self._in, h)
        except ValueError as exc:
            self.log(f"{self.instance_name}: fmi2DoStep at t = {t!r}, h = {h!r} refused: {exc}", Fmi2Status.error)
            return False
        except Exception:  # not a refusal but a failure of the computation: fmi2Error (the layer adds the message)
            self.log(traceback.format_exc(), Fmi2Status.error, category="logAll")
            raise
        self._state, self._out = state, out if type(out) is list else list(out)
        if note is not None:  # the block's diagnostic (a failed QP and its fallback, say)
            self.log(f"{self.instance_name}: {note}", Fmi2Status.warning)
        return self._out if self._out_as_is else self._interface_outputs(self._out)

    def do_step(self, current_time: float, step_size: float) -> bool:
        """pythonfmu's step (its ``Fmi2Slave`` API; the native layer calls :meth:`step`)."""
        return self.step(current_time, step_size, None) is not False

    def _block_inputs(self, inputs: list[float]) -> list[float]:
        out = list(self._in)
        for pos, value in zip(self._in_pos, inputs):
            out[pos] = value
        return out

    def _output_list(self, outputs: dict) -> list[float]:
        return [outputs[n] for n in self._out_names]

    def get_state(self, phase: int) -> dict:
        return {
            "version": STATE_VERSION,
            "values": dict(self._values),
            "start_time": self._start_time,
            "block": None if self._state is None else state_to_json(self._state),
        }

    def set_state(self, phase: int, state: dict) -> None:
        backup = (self._values, self._start_time, self._state, self._block, self._built_from)
        try:
            if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
                raise ValueError(f"state version {state.get('version') if isinstance(state, dict) else None!r}, "
                                 f"expected {STATE_VERSION}")
            self._values = {name: state["values"][name] for name in self._params}
            self._start_time = float(state["start_time"])
            self._state = None if state["block"] is None else state_from_json(state["block"])
            if phase >= Phase.STEPPING:  # a computation state: its block, from its parameters (validated)
                if self._state is None:
                    raise ValueError("it has no computation state, though it was saved after initialisation")
                self._ensure_block()
        except Exception as exc:
            self._values, self._start_time, self._state, self._block, self._built_from = backup
            raise ValueError(f"{self.instance_name}: the state is refused, the instance is unchanged: {exc}") from None

    def serialize_state(self, state: dict) -> bytes:
        return json.dumps(state).encode("utf-8")

    def deserialize_state(self, data: bytes) -> dict:
        """Decode a serialized state; an undecodable one raises ValueError."""
        try:
            decoded = json.loads(data.decode("utf-8"))
        except Exception as exc:
            raise ValueError(f"undecodable serialized state: {exc}") from None
        if not isinstance(decoded, dict) or decoded.get("version") != STATE_VERSION:
            raise ValueError(f"not a serialized state of layout version {STATE_VERSION}")
        return decoded

    def free_state(self, state: dict) -> None:
        pass  # a state is plain data

    def reset(self) -> None:
        self._clear()

    def free(self) -> None:
        self._block = self._state = None
