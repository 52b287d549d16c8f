"""The engines that run a :class:`~orchestration.systems.system.System`, behind one protocol
(:class:`~orchestration.loop.engines.base.Engine`), each in its own module:

- ``fmpy`` (:mod:`.fmi`): every component an FMU instance through FMPy, in our own loop;
- ``direct`` (:mod:`.direct`): every component its block in-process, in the same loop;
- ``libcosim`` (:mod:`.libcosim`): the SSP export in OSP libcosim (Jacobi);
- ``ecos`` (:mod:`.ecos`): the SSP export in ecos (jacobi-early).

The one loop over an engine, with the record, the divergence monitor, progress, interruption and the run
status, is :func:`orchestration.loop.master.run`.
"""

from __future__ import annotations

import importlib

from orchestration.loop.engines.base import (
    STATUSES,
    Engine,
    Interrupted,
    RunStatus,
    StepFailure,
)

#: engine name -> module (each has ``engine(system, fmu_dir, archives, zero_initial_inputs, workdir)``)
ENGINE_MODULES = {"fmpy": "fmi", "direct": "direct", "libcosim": "libcosim", "ecos": "ecos"}
ENGINES = tuple(ENGINE_MODULES)


def make_engine(name: str, system, fmu_dir=None, archives=None, zero_initial_inputs: bool = False,
                workdir=None) -> Engine:
    """The engine ``name`` (one of :data:`ENGINES`) for ``system``; an unknown name is a ValueError."""
    if name not in ENGINE_MODULES:
        raise ValueError(f"engine = {name!r} is invalid: must be one of {', '.join(ENGINES)}")
    module = importlib.import_module(f".{ENGINE_MODULES[name]}", __name__)
    return module.engine(system, fmu_dir=fmu_dir, archives=archives, zero_initial_inputs=zero_initial_inputs,
                         workdir=workdir)


__all__ = ["ENGINES", "STATUSES", "Engine", "Interrupted", "RunStatus", "StepFailure", "make_engine"]
