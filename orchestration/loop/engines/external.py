"""What the engines of outside masters share: the system exported as SSP into a temporary folder, each
component's outputs from the model table, and the coupling the outside master has."""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

from orchestration.loop.engines.base import Engine
from orchestration.systems.system import interface


class ExternalEngine(Engine):
    """An outside master running the SSP export of ``system``; ``coupling`` is the one it has."""

    coupling = "jacobi"

    def __init__(self, system, fmu_dir=None, workdir=None):
        self.fmu_dir, self.workdir = fmu_dir, workdir
        self.tmp = None
        self.system = dataclasses.replace(system, coupling=self.coupling)
        self.order = self.system.step_order()
        self.outputs = {c.name: [n for n, m in interface(c.fmu).items() if m["causality"] == "output"]
                        for c in self.order}
        self.kinds = {c.name: interface(c.fmu) for c in self.order}
        self.columns = [f"{c.name}.{o}" for c in self.order for o in self.outputs[c.name]]

    def open(self) -> None:
        """Export the system as SSP (building missing FMUs) into a temporary folder that ``close`` removes."""
        from orchestration.systems.ssp import export_ssp

        self.tmp = Path(tempfile.mkdtemp(prefix=f"mwmr_{self.name}_", dir=self.workdir))
        self.ssp = export_ssp(self.system, self.tmp / f"{self.system.name}.ssp", self.fmu_dir)

    def _remove(self) -> None:
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)

    def close(self) -> None:
        self._remove()
