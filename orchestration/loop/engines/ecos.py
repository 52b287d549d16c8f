"""The ``ecos`` engine: the system exported as SSP, loaded by ecos (ecospy) with the base step, the inline
parameter sets (:data:`orchestration.systems.ssp.PARAMETER_SET`) applied, every output read after every base step.
ecos couples Jacobi-style and makes a decimated component's outputs visible after the next base step, so the
run's system records ``jacobi-early``, the coupling of our own loop that equals it."""

from __future__ import annotations

import numpy as np

from orchestration.loop.engines.external import ExternalEngine


class EcosEngine(ExternalEngine):
    name = "ecos"
    coupling = "jacobi-early"

    def __init__(self, system, fmu_dir=None, archives=None, zero_initial_inputs: bool = False, workdir=None):
        try:
            from ecospy import EcosSimulation
        except (ImportError, OSError) as exc:  # ecospy missing, or its native library's libtbb12
            raise ValueError(f"--engine ecos needs ecospy and Debian's libtbb12 (pip install ecospy; apt-get "
                             f"install libtbb12): {exc}") from None
        self._cls = EcosSimulation
        super().__init__(system, fmu_dir, workdir)
        self.sim = None
        self.reads = [(f"{c.name}::{o}", self.kinds[c.name][o]["kind"] == "integer")
                      for c in self.order for o in self.outputs[c.name]]

    def _read(self) -> np.ndarray:
        sim = self.sim
        return np.array([sim.get_integer(i) if integer else sim.get_real(i) for i, integer in self.reads],
                        dtype=float)

    def start(self) -> np.ndarray:
        from orchestration.systems.ssp import PARAMETER_SET

        self.sim = self._cls(step_size=self.system.step, ssp_path=str(self.ssp))
        self.sim.init(start_time=self.system.start_time, parameter_set=PARAMETER_SET)
        return self._read()

    def advance(self, k: int) -> np.ndarray:
        self.sim.step(1)
        return self._read()

    def close(self) -> None:
        try:
            if self.sim is not None:
                self.sim.terminate()
                self.sim.free()
                self.sim = None
        finally:
            super().close()


engine = EcosEngine
