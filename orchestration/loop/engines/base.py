"""The engine protocol: an :class:`Engine` runs one :class:`~orchestration.systems.system.System` from ``t0`` in base
steps ``h`` and hands the master's one loop (:func:`orchestration.loop.master.run`) the value of every recorded column
at every communication point; the loop records, monitors, reports progress and turns whatever stops it into a
:class:`~orchestration.results.status.RunStatus`.
"""

from __future__ import annotations

import numpy as np

from orchestration.results.status import NUMERICAL_ERRORS, STATUSES, Interrupted, RunStatus, StepFailure

__all__ = ["Engine", "NUMERICAL_ERRORS", "STATUSES", "Interrupted", "RunStatus", "StepFailure"]


class Engine:
    """One run of a system.  ``system`` is the system as the engine runs it (its coupling), ``columns`` the
    recorded ``instance.variable`` names, in order (known after ``open``).

    Making an engine checks what is the user's to fix (a corrupt FMU archive, a missing package: ValueError,
    before anything runs); ``open()`` loads it (FMU instances, an SSP export: a failure there is the run's).

    ``start()`` returns the values at ``t0``, or None when the engine knows them only after its first step
    (libcosim initialises in it); the loop then calls ``advance`` until ``initial_values()`` has them.
    ``advance(k)`` steps from ``t_k`` to ``t_{k+1}`` and returns the values there (the loop copies them);
    ``close()`` frees everything, on every exit path, and never raises."""

    name = ""
    system = None
    columns: list[str] = []

    def open(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def start(self) -> np.ndarray | None:  # pragma: no cover - interface
        raise NotImplementedError

    def initial_values(self, final: bool = False) -> np.ndarray | None:  # pragma: no cover - interface
        """The values at ``t0`` once known, else None (with ``final``: as far as known, NaN elsewhere)."""
        raise NotImplementedError

    def advance(self, k: int) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:
        pass
