"""One FMU instance driven through FMPy's low-level ``FMU2Slave``.

Two call paths, one rule: a status worse than ``fmi2Warning``, or an error the FMU logged during the call, raises
:class:`ComponentError` naming the instance, the call, the simulation time and the status, with the log messages
the FMU sent.

- :meth:`FMUComponent._call` takes every call but the communication step's: instantiation, parameters,
  initialisation, state, termination, each through FMPy's ``FMU2Slave`` wrapper (argument conversion, its
  exception on a bad status).
- :meth:`FMUComponent.step` takes the communication step's ``fmi2SetReal`` + ``fmi2DoStep`` + ``fmi2GetReal``
  (+ ``fmi2GetInteger``), on buffers bound once by :meth:`FMUComponent.bind_step`, calling the FMU's C functions
  directly.  It is the loop's hot path, thousands of calls per simulated second: FMPy's wrapper costs about
  twice the call itself there (1.6 against 0.7 us per call, measured), so it is bypassed, and the statuses are
  checked as :meth:`FMUComponent._call` checks them.

``FMU2Slave.dll`` and ``FMU2Slave.component``, ``fmpy.fmi1.calloc``/``free``/``FMICallException`` and
``fmpy.logging.addLoggerProxy`` are FMPy internals: pyproject.toml bounds FMPy's version.
"""

from __future__ import annotations

import shutil
import signal
import tempfile
import weakref
import zipfile
import zlib
from ctypes import byref
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

#: Live instances by instance name, to route log messages (see _route_log).  Instance names
#: should be unique within a process; the most recent instance of a name receives its messages.
_INSTANCES: "weakref.WeakValueDictionary[str, FMUComponent]" = weakref.WeakValueDictionary()

STATUS_NAMES = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")
#: Log messages kept per instance (the most recent ones).
MAX_MESSAGES = 200


def status_name(status: int) -> str:
    """``OK``, ``WARNING``, ``DISCARD``, ``ERROR``, ``FATAL``, ``PENDING`` (or the number)."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)


def _route_log(component, instance_name, status, category, message) -> None:
    """The one FMI logger of the process: every instance is given this callback, which lives as long as the
    process (an FMU that logs after its instance is freed, or a host that frees the callbacks' owner first, finds
    no dangling pointer) and delivers each message to the instance it names."""
    text = f"[{status_name(status)}] " \
           f"{message.decode('utf-8', 'replace') if isinstance(message, bytes) else message}"
    name = instance_name.decode("utf-8", "replace") if isinstance(instance_name, bytes) else str(instance_name)
    target = _INSTANCES.get(name)
    if target is not None:  # (a message for an instance already freed has no reader: it is dropped)
        target._receive(text)


_CALLBACKS: list = []


def _shared_callbacks():
    if not _CALLBACKS:
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_route_log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(cb))
        except Exception:  # pragma: no cover - the formatting proxy is optional
            pass
        _CALLBACKS.append(cb)
    return _CALLBACKS[0]


class ComponentError(RuntimeError):
    """A failed FMI call: which instance, which call, at what time, with which status and messages."""

    def __init__(self, instance: str, call: str, time: float | None, status: str, messages: Sequence[str]):
        self.instance, self.call, self.time, self.status = instance, call, time, status
        self.messages = list(messages)
        where = "" if time is None else f" at t = {time:.6g} s"
        detail = f": {self.messages[-1]}" if self.messages else ""
        super().__init__(f"{instance}: {call}{where} returned {status}{detail}")


class FMUArchiveError(ValueError):
    """An .fmu file that cannot be read or extracted (the message names the file)."""


class FMUArchive:
    """An extracted .fmu: its model description and unzip folder (shared by all its instances)."""

    def __init__(self, path: Path | str, workdir: Path | None = None):
        self.path = Path(path)
        self.unzip_dir = None
        try:
            self.md = read_model_description(str(self.path))
            self.unzip_dir = tempfile.mkdtemp(prefix=f"{self.path.stem}_", dir=workdir)
            extract(str(self.path), unzipdir=self.unzip_dir)
        except (zipfile.BadZipFile, zlib.error, KeyError, OSError, ValueError, SyntaxError) as exc:
            self.cleanup()
            raise FMUArchiveError(f"{self.path}: not a usable FMU ({type(exc).__name__}: {exc}); delete it to have "
                                  f"it rebuilt, or rebuild with 'mwmr build-fmus --out {self.path.parent}'") from None
        self.variables = {v.name: v for v in self.md.modelVariables}
        self._check_binary()
        self.checks_outputs = self._native_layer()

    def _native_layer(self) -> bool:
        """Whether the FMU runs this project's native FMI layer (its build record says so): that layer refuses a
        step whose Real outputs are not all finite (fmi2Error), so that every value it hands on after an accepted
        step is finite (the master's per-step finiteness check can leave its columns out)."""
        import json

        from fmus.build import BUILD_INFO

        try:
            info = json.loads((Path(self.unzip_dir) / BUILD_INFO).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        return isinstance(info, dict) and bool(info.get("native_layer"))

    #: What a shared library for this platform starts with (ELF).
    _BINARY_MAGIC = b"\x7fELF"

    def _check_binary(self) -> None:
        """The FMU's binary for this platform is there and is a shared library (before anything runs: a missing
        or garbage binary is the archive's fault, named, not a run that fails inside FMPy)."""
        from fmus.native import LINUX_BINARY

        ident = self.md.coSimulation.modelIdentifier if self.md.coSimulation else None
        relative = LINUX_BINARY.format(model=ident)
        try:
            with open(Path(self.unzip_dir) / relative, "rb") as fh:
                ok = fh.read(4) == self._BINARY_MAGIC
        except OSError:
            ok = False
        if not ok:
            self.cleanup()
            raise FMUArchiveError(f"{self.path}: {relative} is missing or not a shared library; delete the FMU to "
                                  f"have it rebuilt, or rebuild with 'mwmr build-fmus --out {self.path.parent}'")

    def cleanup(self) -> None:
        if self.unzip_dir is not None:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)


class FMUComponent:
    """One instance of an :class:`FMUArchive`."""

    def __init__(self, archive: FMUArchive, instance_name: str):
        self.archive = archive
        self.name = instance_name
        self.messages: list[str] = []
        self._n_logged = 0
        md = archive.md
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=archive.unzip_dir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.instantiated = False
        self.time: float | None = None
        _INSTANCES[instance_name] = self

    # -- logging and calls --------------------------------------------------------------------------
    def _receive(self, text: str) -> None:
        self.messages.append(text)
        self._n_logged += 1
        del self.messages[:-MAX_MESSAGES]

    def _call(self, call: str, fn, *args):
        """Run one FMI call; a status worse than fmi2Warning, or an error the FMU logged during the call while
        returning OK (not ours: the native layer returns fmi2Error with every error it logs, but an outside FMU
        may), raises ComponentError."""
        from fmpy.fmi1 import FMICallException

        seen = self._n_logged
        try:
            result = fn(*args)
        except FMICallException as exc:
            raise self._failure(call, status_name(exc.status), seen) from None
        except Exception as exc:
            raise ComponentError(self.name, call, self.time, type(exc).__name__ + f" ({exc})", self.messages) from None
        self._raise_if_logged_error(call, seen)
        return result

    def _raise_if_logged_error(self, call: str, seen: int) -> None:
        """Raise ComponentError if the FMU logged an error or fatal message since message count ``seen``."""
        n_new = min(self._n_logged - seen, len(self.messages))
        if n_new and any(m.startswith(("[ERROR]", "[FATAL]")) for m in self.messages[len(self.messages) - n_new:]):
            raise ComponentError(self.name, call, self.time, "OK with a logged error", self.messages)

    def vr(self, name: str) -> int:
        try:
            return self.archive.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{self.name}: no variable {name!r} in {self.archive.path.name}") from None

    def vrs(self, names: Iterable[str]) -> list[int]:
        return [self.vr(n) for n in names]

    # -- lifecycle ----------------------------------------------------------------------------------
    def instantiate(self, logging_on: bool = True) -> None:
        self._call("fmi2Instantiate",
                   lambda: self.slave.instantiate(callbacks=_shared_callbacks(), loggingOn=logging_on))
        self.instantiated = True

    def set_parameters(self, values: dict[str, Any]) -> None:
        """Set parameters by name, each with the FMI type its variable declares."""
        for name, value in values.items():
            var = self.archive.variables.get(name)
            if var is None:
                raise KeyError(f"{self.name}: no parameter {name!r} in {self.archive.path.name}")
            if var.type == "Real":
                self._call(f"fmi2SetReal({name})", self.slave.setReal, [var.valueReference], [float(value)])
            elif var.type == "Integer":
                self._call(f"fmi2SetInteger({name})", self.slave.setInteger, [var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self._call(f"fmi2SetBoolean({name})", self.slave.setBoolean, [var.valueReference], [bool(value)])
            else:
                self._call(f"fmi2SetString({name})", self.slave.setString, [var.valueReference], [str(value)])

    def setup(self, start_time: float, stop_time: float | None = None) -> None:
        self.time = start_time
        self._call("fmi2SetupExperiment", lambda: self.slave.setupExperiment(startTime=start_time, stopTime=stop_time))

    def enter_initialization(self) -> None:
        self._call("fmi2EnterInitializationMode", self.slave.enterInitializationMode)

    def exit_initialization(self) -> None:
        self._call("fmi2ExitInitializationMode", self.slave.exitInitializationMode)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        if vrs:
            self._call("fmi2SetReal", self.slave.setReal, vrs, values)

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._call("fmi2GetReal", self.slave.getReal, vrs) if vrs else []

    def do_step(self, t: float, h: float) -> None:
        self.time = t
        self._call("fmi2DoStep", self.slave.doStep, t, h)

    def terminate(self) -> None:
        self._call("fmi2Terminate", self.slave.terminate)

    def free(self) -> None:
        """Free the instance; never raises (used on every exit path)."""
        if self.instantiated:
            self.instantiated = False
            try:
                self.slave.freeInstance()
            except Exception:  # pragma: no cover - best effort on the way out
                pass

    # -- the hot path -------------------------------------------------------------------------------
    def get_integer(self, vrs: Sequence[int]) -> list[int]:
        return self._call("fmi2GetInteger", self.slave.getInteger, vrs) if vrs else []

    def bind_step(self, in_vrs: Sequence[int], out_vrs: Sequence[int], int_vrs: Sequence[int] = ()) -> None:
        """Prepare :meth:`step`: fixed value-reference and value buffers, and FMPy's ctypes functions of
        this FMU (the ones ``FMU2Slave`` calls, with their argument types) called without FMPy's
        per-call wrapper.  Statuses are checked exactly as in :meth:`_call`.  ``int_vrs``: Integer outputs,
        read after the Real ones."""
        from ctypes import CFUNCTYPE, c_double, c_int, c_size_t, c_void_p

        from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference

        dll = self.slave.dll
        # the four functions without argtypes, called with arguments that are ctypes objects already (made here
        # once; t and h are written into two c_double objects): ctypes then converts nothing, which halves the
        # cost of a call (1.6 -> 0.7 us measured); every argument has exactly the C type of fmi2Functions.h
        raw = lambda name: CFUNCTYPE(c_int)((name, dll))  # noqa: E731
        self._c = c_void_p(self.slave.component)
        self._f_set, self._f_get, self._f_step = raw("fmi2SetReal"), raw("fmi2GetReal"), raw("fmi2DoStep")
        self._f_get_int = raw("fmi2GetInteger")
        self._t, self._h, self._no_prior = c_double(), c_double(), c_int(1)
        self._n_int = len(int_vrs)
        self._int_vr = (fmi2ValueReference * max(self._n_int, 1))(*int_vrs)
        self._int_val = (fmi2Integer * max(self._n_int, 1))()
        self._int_np = np.ctypeslib.as_array(self._int_val)[: self._n_int]
        self._n_in, self._n_out = len(in_vrs), len(out_vrs)
        self._n_int_c, self._n_in_c, self._n_out_c = c_size_t(self._n_int), c_size_t(self._n_in), c_size_t(self._n_out)
        self._in_vr = (fmi2ValueReference * self._n_in)(*in_vrs)
        self._in_val = (fmi2Real * max(self._n_in, 1))()
        self._in_np = np.ctypeslib.as_array(self._in_val)[: self._n_in]
        self._out_vr = (fmi2ValueReference * self._n_out)(*out_vrs)
        self._out_val = (fmi2Real * max(self._n_out, 1))()
        self._out_np = np.ctypeslib.as_array(self._out_val)[: self._n_out]

    def input_buffer(self) -> np.ndarray | None:
        """The bound input buffer (:meth:`bind_step`) that :meth:`step` hands to fmi2SetReal; an engine may write
        the inputs into it and pass it as ``inputs``; None before binding or without inputs."""
        return self._in_np if getattr(self, "_n_in", 0) else None

    def _status(self, call: str, status: int, seen: int) -> None:
        if status > 1:  # worse than fmi2Warning
            raise self._failure(call, status_name(status), seen)
        self._raise_if_logged_error(call, seen)

    def _failure(self, call: str, status: str, seen: int) -> Exception:
        """The exception of a failed call: :class:`ComponentError`, or :class:`Interrupted` when the FMU says a
        KeyboardInterrupt in its code failed the call (a Ctrl-C: the run is interrupted, not failed)."""
        from fmus.native import INTERRUPTED_TEXT
        from orchestration.results.status import Interrupted

        new = self.messages[len(self.messages) - min(self._n_logged - seen, len(self.messages)):]
        if any(INTERRUPTED_TEXT in m for m in new):
            return Interrupted(signal.SIGINT, self.time if self.time is not None else 0.0)
        return ComponentError(self.name, call, self.time, status, self.messages)

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        """fmi2SetReal(inputs) + fmi2DoStep(t, h) + fmi2GetReal(outputs) through the bound buffers; the array
        returned is valid until the next call (copy it to keep it).  Every
        status is checked; a message the FMU logged during the three calls is read once, after them (an error
        logged with an OK status fails the step, naming fmi2DoStep)."""
        c = self._c
        self.time = t
        seen = self._n_logged
        if self._n_in:
            if inputs is not self._in_np:  # (the engine may have gathered them into the buffer itself)
                self._in_np[:] = inputs
            status = self._f_set(c, self._in_vr, self._n_in_c, self._in_val)
            if status > 1:
                self._status("fmi2SetReal", status, seen)
        self._t.value, self._h.value = t, h
        status = self._f_step(c, self._t, self._h, self._no_prior)
        if status > 1:
            self._status("fmi2DoStep", status, seen)
        status = self._f_get(c, self._out_vr, self._n_out_c, self._out_val)
        if status > 1:
            self._status("fmi2GetReal", status, seen)
        if self._n_int:
            status = self._f_get_int(c, self._int_vr, self._n_int_c, self._int_val)
            if status > 1:
                self._status("fmi2GetInteger", status, seen)
            out = np.concatenate((self._out_np, self._int_np))
        else:
            out = self._out_np  # the bound buffer: valid until the next step (the master copies it at once)
        if self._n_logged != seen:
            self._raise_if_logged_error("fmi2DoStep", seen)
        return out

    def diagnostic_outputs(self) -> np.ndarray | None:
        """The outputs as the FMU holds them after a failed step (FMI 2.0.4, 4.2.4: readable in the error state, for
        diagnostics), or None when they cannot be read.  The native layer refuses a step whose outputs are not
        finite with fmi2Error; these are those outputs, so that the run can say which signal diverged."""
        c = self._c
        if self._f_get(c, self._out_vr, self._n_out_c, self._out_val) > 1:
            return None
        if self._n_int:
            if self._f_get_int(c, self._int_vr, self._n_int_c, self._int_val) > 1:
                return None
            return np.concatenate((self._out_np, self._int_np))
        return self._out_np.copy()

    # -- state ----------------------------------------------------------------------------------------
    def get_state(self):
        return self._call("fmi2GetFMUstate", self.slave.getFMUstate)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self.slave.setFMUstate, state)

    def free_state(self, state) -> None:
        self._call("fmi2FreeFMUstate", self.slave.freeFMUstate, state)

    def serialize_state(self, state) -> bytes:
        return self._call("fmi2SerializeFMUstate", self.slave.serializeFMUstate, state)

    def deserialize_state(self, data: bytes):
        return self._call("fmi2DeSerializeFMUstate", self.slave.deSerializeFMUstate, data)

    def reset(self) -> None:
        self._call("fmi2Reset", self.slave.reset)
