"""The ``libcosim`` engine: the system exported as SSP and run by OSP libcosim (libcosimpy), stepped one base
step at a time, every output read after every step through a last-value observer.  libcosim couples
Jacobi-style whatever ``system.coupling`` says (the run's system records ``jacobi``)."""

from __future__ import annotations

import numpy as np

from orchestration.loop.engines.base import StepFailure
from orchestration.loop.engines.external import ExternalEngine

#: libcosim counts time in integer nanoseconds.
NS = 1_000_000_000
#: Samples requested from libcosim's time-series observer when reading the initial outputs.
LIBCOSIM_SAMPLE_WINDOW = 10_000


def _libcosim_error() -> str:
    from libcosimpy._internal import get_last_error_message

    msg = get_last_error_message()
    return msg.decode() if isinstance(msg, bytes) else str(msg)


class LibcosimEngine(ExternalEngine):
    name = "libcosim"
    coupling = "jacobi"

    def __init__(self, system, fmu_dir=None, archives=None, zero_initial_inputs: bool = False, workdir=None):
        super().__init__(system, fmu_dir, workdir)
        self.execution = self.observer = self.initial = None

    def start(self) -> None:
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver

        self._REAL = CosimVariableType.REAL
        log_output_level(CosimLogLevel.WARNING)
        h = self.system.step
        self.execution = CosimExecution.from_ssp_file(ssp_path=str(self.ssp), step_size=int(round(h * NS)))
        self.observer = CosimObserver.create_last_value()
        self.initial = CosimObserver.create_time_series()
        self.execution.add_observer(self.observer)
        self.execution.add_observer(self.initial)
        # per component and FMI type: (slave index, type, value references, their positions)
        self.reads = []
        self.pending = []
        col = 0
        for c in self.order:
            index = self.execution.slave_index_from_instance_name(c.name)
            refs = {v.name.decode(): v.reference for v in self.execution.slave_variables(index)}
            outputs, kinds = self.outputs[c.name], self.kinds[c.name]
            for kind in ("real", "integer"):
                names = [o for o in outputs if kinds[o]["kind"] == kind]
                cols = [col + outputs.index(o) for o in names]
                vtype = CosimVariableType.REAL if kind == "real" else CosimVariableType.INTEGER
                if names:
                    self.reads.append((index, kind, [refs[o] for o in names], np.array(cols, dtype=int)))
                for o, cc in zip(names, cols):
                    self.initial.start_time_series(index, refs[o], vtype)
                    self.pending.append((index, refs[o], cc, vtype))
            col += len(outputs)
        self.values = np.full(len(self.columns), np.nan)
        self.first = np.full(len(self.columns), np.nan)
        return None  # libcosim initialises the FMUs in its first step

    def advance(self, k: int) -> np.ndarray:
        if not self.execution.step(1):
            raise StepFailure("libcosim", "step", self.system.start_time + k * self.system.step, _libcosim_error())
        if self.pending:
            # the time-series observer holds each initial output (sample 0) once its slave has completed a
            # step: copy it, stop its series (libcosimpy returns nothing when asked for fewer samples than the
            # slave's decimation spans, so ask for a generous count)
            for item in list(self.pending):
                index, ref, col, vtype = item
                series = (self.initial.time_series_real_samples if vtype == self._REAL
                          else self.initial.time_series_integer_samples)
                samples = series(index, ref, from_step=0, sample_count=LIBCOSIM_SAMPLE_WINDOW)
                if samples[1] and samples[1][0] == 0:
                    self.first[col] = samples[2][0]
                    self.initial.stop_time_series(index, ref, vtype)
                    self.pending.remove(item)
        for index, kind, refs, cols in self.reads:
            last = self.observer.last_real_values if kind == "real" else self.observer.last_integer_values
            self.values[cols] = last(index, refs)
        return self.values

    def initial_values(self, final: bool = False) -> np.ndarray | None:
        """Complete once every slave has completed its first step (a decimated one after several base steps)."""
        return None if self.pending and not final else self.first

    def close(self) -> None:
        self.execution = self.observer = self.initial = None  # free libcosim's FMU instances now
        super().close()


engine = LibcosimEngine
