"""How a run ends: the failures that stop it and the typed status that says so.

:class:`StepFailure` (a component failed: which, in which call, when, why), :class:`Diverged` (a signal passed a
bound of :mod:`orchestration.loop.divergence`), :class:`Interrupted` (SIGINT/SIGTERM), and :class:`RunStatus`, which the
master's loop makes of whichever stopped the run (or ``ok``), read by attribute, converted to and from the
mapping ``run.json`` stores (:meth:`RunStatus.as_dict`, :meth:`RunStatus.from_dict`) and formatting itself.  Nothing here imports the rest of the package.
"""

from __future__ import annotations

import signal
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

#: The kinds of run status: ``ok`` (ran to the stop time), ``failed`` (a component failed), ``diverged`` (a
#: signal became non-finite or passed a divergence bound), ``interrupted`` (SIGINT/SIGTERM).
STATUSES = ("ok", "failed", "diverged", "interrupted")


#: The exceptions of a computation whose numbers grew past what a float holds: a blow-up, not a broken component.
NUMERICAL_ERRORS = (OverflowError, FloatingPointError)


class StepFailure(RuntimeError):
    """A component failed: which one, in which call, at what time, and why; ``numerical``: it failed because its
    numbers overflowed (:data:`NUMERICAL_ERRORS`, in the block's own code or in an FMU's), which the loop reports
    as a divergence of the signal that grew."""

    def __init__(self, component: str, call: str, time: float | None, message: str, numerical: bool = False):
        self.component, self.call, self.time, self.message = component, call, time, message
        self.numerical = numerical
        where = "" if time is None else f" at t = {time:.6g} s"
        super().__init__(f"{component}: {call}{where}: {message}")


class Interrupted(RuntimeError):
    def __init__(self, signum: int, time: float):
        self.signum, self.time = signum, time
        super().__init__(f"interrupted by {signal.Signals(signum).name} at t = {time:.6g} s")


@dataclass(frozen=True)
class RunStatus:
    """How a run ended (``status``, one of :data:`STATUSES`), where and why, and how far it got, read by attribute.

    ``run.json`` stores it as the mapping :meth:`as_dict` makes (``ok``, ``status``, ``steps_done``,
    ``steps_planned``; after a stop also ``component``, ``call``, ``time``, ``message``, and ``quantity``/``value``
    of a divergence or ``signal`` of an interruption; :meth:`from_dict` reads it back); it formats itself (``str``)."""

    status: str = "ok"
    message: str | None = None
    component: str | None = None
    call: str | None = None
    time: float | None = None
    quantity: str | None = None
    value: float | None = None
    signal: str | None = None
    steps_done: int = 0
    steps_planned: int = 0

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status = {self.status!r} is invalid: must be one of {', '.join(STATUSES)}")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @classmethod
    def from_exception(cls, exc: BaseException, **counts) -> "RunStatus":
        """The status of a run that ``exc`` stopped (a :class:`StepFailure`, a divergence, an interruption or
        any other exception, which is a failure named by its type)."""
        if isinstance(exc, StepFailure):
            return cls("failed", exc.message, exc.component, exc.call, exc.time, **counts)
        if isinstance(exc, Diverged):
            return cls("diverged", f"diverged: {exc}", exc.quantity.split(".")[0], None, exc.time, exc.quantity,
                       exc.value, **counts)
        if isinstance(exc, Interrupted):
            return cls("interrupted", str(exc), None, None, exc.time, signal=signal.Signals(exc.signum).name,
                       **counts)
        return cls("failed", f"{type(exc).__name__}: {exc}", **counts)

    @classmethod
    def from_dict(cls, data: Mapping) -> "RunStatus":
        """The status :meth:`as_dict` wrote (``run.json``); unknown keys are ignored."""
        known = {f.name for f in fields(cls)}
        values = {k: v for k, v in data.items() if k in known}
        values.setdefault("status", "ok" if data.get("ok", False) else "failed")
        return cls(**values)

    def with_counts(self, steps_done: int, steps_planned: int) -> "RunStatus":
        return replace(self, steps_done=steps_done, steps_planned=steps_planned)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"ok": self.ok, "status": self.status}
        if not self.ok:
            out.update(component=self.component, call=self.call, time=self.time, message=self.message)
        if self.status == "diverged":
            out.update(quantity=self.quantity, value=self.value)
        if self.status == "interrupted":
            out["signal"] = self.signal
        out.update(steps_done=self.steps_done, steps_planned=self.steps_planned)
        return out

    def where(self) -> str:
        """``component: call at t = ... s`` (the parts known), or ''."""
        parts = ": ".join(p for p in (self.component, self.call) if p)
        if self.time is not None:
            parts += f" at t = {self.time:.6g} s"
        return parts.strip()

    def __str__(self) -> str:
        if self.ok:
            return "ok"
        where = self.where() if self.status == "failed" else ""
        return f"{self.status.upper()}: {where + ': ' if where else ''}{self.message}"


class Diverged(RuntimeError):
    def __init__(self, time: float, quantity: str, value: float, bound: str):
        self.time, self.quantity, self.value, self.bound = time, quantity, value, bound
        super().__init__(f"{quantity} = {value:.6g} at t = {time:.6g} s ({bound})")
