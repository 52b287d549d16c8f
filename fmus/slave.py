"""The slave interface on the Python side: what the native layer's Python binding (``fmus/csrc/mwmr_pyslave.c``) calls.

The C declaration is ``mwmr_slave_ops`` in ``fmus/csrc/mwmr_slave.h``; :class:`Slave` names the same operations
(``tests/fmus/test_native.py`` checks that the two agree), and :class:`fmus.adapter.BlockSlave` satisfies it.  The
FMI glue owns the lifecycle and checks every call before it reaches the slave: the slave is told the
:class:`Phase` of each call and keeps no state machine of its own.

One error convention: an operation that fails raises (the binding turns the exception into ``fmi2Error`` with its
text); ``step`` returns False for a step it refuses before integrating anything (``fmi2Discard``, the reason
logged); messages go through pythonfmu's ``Fmi2Slave.log``, forwarded after every operation.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Literal, Protocol, runtime_checkable


class Phase(IntEnum):
    """The phase of the instance at a call (``mwmr_phase`` in mwmr_slave.h)."""

    INSTANTIATED = 0
    #: initialisation mode: outputs are previewed from the parameters set so far
    INIT = 1
    #: initialised: the slave has its computation state
    STEPPING = 2
    TERMINATED = 3


class ValueType(IntEnum):
    """The FMI type of the values of a set or get (``enum mwmr_type`` in mwmr_model.h)."""

    REAL = 0
    INTEGER = 1
    BOOLEAN = 2
    STRING = 3


@runtime_checkable
class Slave(Protocol):
    """The operations of ``mwmr_slave_ops``, by the same names.  Outputs travel as one list: the Real outputs, then
    the Integer outputs, each in modelDescription order; inputs as one list in modelDescription order."""

    @classmethod
    def create(cls, instance_name: str, resources: str, visible: bool) -> "Slave":
        """A new slave, parameters at their start values."""

    def set_values(self, phase: int, type: int, vrs: list[int], values: list) -> None:
        """Set parameters (inputs come with :meth:`step`)."""

    def get_values(self, phase: int, type: int, vrs: list[int]) -> list:
        """Parameters, or in :attr:`Phase.INIT` outputs previewed from the parameters set so far."""

    def initialise(self, start_time: float) -> list:
        """Validate the parameters, make the computation state at ``start_time``; the initial outputs."""

    def step(self, t: float, h: float, inputs: list[float] | None) -> list | Literal[False]:
        """One communication step (``inputs`` None: as in the previous step); the outputs, or False: refused."""

    def get_state(self, phase: int) -> object:
        """A copy of the whole state (parameters and computation state)."""

    def set_state(self, phase: int, state: object) -> None:
        """Restore a state into a slave whose phase becomes ``phase``; a refused state leaves the slave unchanged."""

    def serialize_state(self, state: object) -> bytes:
        """A state as bytes."""

    def deserialize_state(self, data: bytes) -> object:
        """Bytes of :meth:`serialize_state` as a state; raises for anything else."""

    def free_state(self, state: object) -> None:
        """The binding no longer holds ``state``."""

    def reset(self) -> None:
        """Back to the state :meth:`create` made."""

    def free(self) -> None:
        """The instance is freed."""
