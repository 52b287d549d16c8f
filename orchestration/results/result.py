"""A run's result in memory: its recorded rows, its status and what it reported (:class:`RunResult`), read by column,
as numpy, as an FMPy-style structured array or as a pandas DataFrame."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestration.results.status import RunStatus
from orchestration.systems.system import System


class MissingColumn(KeyError):
    """A column the reader asked for that the run did not record (``column``: its name)."""

    def __init__(self, column: str):
        super().__init__(f"no recorded column {column!r}")
        self.column = column

    def __str__(self) -> str:  # (KeyError's own quotes the message again)
        return str(self.args[0])


@dataclass
class RunResult:
    """Recorded outputs (``data[:, 0]`` is time) with the run's status."""

    system: System
    engine: str
    columns: list[str]
    data: np.ndarray
    status: RunStatus
    wall_time: float
    parameters: dict[str, dict] = field(default_factory=dict)
    #: the metrics accumulated at every communication point while the run went on (None: from ``data``)
    metrics: dict | None = None
    #: the results.csv the run streamed (None: not streamed)
    csv_path: Path | None = None
    #: wall time of the stepping loop alone, s (``wall_time`` less loading, initialisation and closing)
    loop_time: float = float("nan")
    #: what the run had to say about its files beside its status (run.json ``notes``), e.g. a writer take-over
    notes: list = field(default_factory=list)
    #: what the components reported while stepping (a failed QP's reason, an FMU's warnings): ``count`` and the
    #: ``first`` ones with ``time``, ``component``, ``message`` (run.json and metrics.json ``warnings``)
    warnings: dict = field(default_factory=lambda: {"count": 0, "first": []})

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.data[:, 1 + self.columns.index(column)]
        except ValueError:
            raise MissingColumn(column) from None

    def to_numpy(self) -> np.ndarray:
        """The recorded rows as one float array (a copy): column 0 is time, then :attr:`columns` in order."""
        return np.array(self.data, dtype=float)

    def to_pandas(self):
        """The recorded rows as a pandas DataFrame indexed by ``time``, one column per ``instance.variable``.
        pandas is optional: without it, ImportError says what to install."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("RunResult.to_pandas needs pandas: pip install pandas (or pip install "
                              "\"mwmr-fmi[pandas]\"); to_numpy() and to_structured() need nothing more") from None
        frame = pd.DataFrame(self.data[:, 1:], columns=list(self.columns), index=pd.Index(self.data[:, 0], name="time"))
        return frame

    def to_structured(self) -> np.ndarray:
        """FMPy-style structured array: ``time`` first, then one field per ``instance.variable``."""
        dtype = [("time", float)] + [(c, float) for c in self.columns]
        out = np.empty(len(self.data), dtype=dtype)
        for i, name in enumerate(["time", *self.columns]):
            out[name] = self.data[:, i]
        return out
