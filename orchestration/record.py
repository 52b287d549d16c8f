"""The record of a run, in memory independent of the run's length.

The master hands :meth:`Record.append` the values of every communication point.  Rows are gathered in
chunks of :data:`CHUNK` rows at full resolution; each full chunk goes to the metrics accumulator (every row:
the metrics integrate at the communication step), and every ``every``-th row (``--output-interval``) to the
CSV writer, and every ``keep_every``-th row to the in-memory copy.  The CSV writer is a separate process
(``python -m orchestration.csvwriter``) that formats the rows while the simulation goes on, so that writing
costs the simulation little wall time on a machine with a second core; it writes to a temporary name that
:meth:`Record.close` renames into place, complete or, after a failure, with the rows recorded so far.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

#: Rows per chunk handed on at once.
CHUNK = 1024


class WriterError(RuntimeError):
    """The CSV writer process failed (the message says how)."""


class CSVWriter:
    """``results.csv`` written by a child process from raw float64 rows sent through a pipe."""

    def __init__(self, path: Path, header: list[str]):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.width = len(header)
        self.proc = subprocess.Popen([sys.executable, "-m", "orchestration.csvwriter", str(self.tmp),
                                      str(self.width)], stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self.proc.stdin.write((",".join(header) + "\n").encode())

    def write(self, rows: np.ndarray) -> None:
        try:
            self.proc.stdin.write(np.ascontiguousarray(rows, dtype="<f8").tobytes())
        except (BrokenPipeError, OSError) as exc:
            raise WriterError(f"the writer of {self.path} stopped: {self._error() or exc}") from None

    def _error(self) -> str:
        self.proc.wait()
        return self.proc.stderr.read().decode(errors="replace").strip()

    def close(self) -> None:
        """Finish the file and rename it into place (raises WriterError if the writer failed)."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        err = self.proc.stderr.read().decode(errors="replace")
        if self.proc.wait() != 0:
            raise WriterError(f"the writer of {self.path} failed (exit {self.proc.returncode}): {err.strip()}")
        os.replace(self.tmp, self.path)

    def abandon(self) -> None:
        """Stop the writer and remove its temporary file."""
        try:
            self.proc.kill()
            self.proc.wait()
        finally:
            self.tmp.unlink(missing_ok=True)


class Record:
    """Rows ``[t, values...]`` of a run (see the module docstring)."""

    def __init__(self, columns: list[str], every: int = 1, csv_path: Path | None = None, accumulator=None,
                 keep_every: int | None = None):
        self.keep_every = every if keep_every is None else keep_every
        for name, v in (("every", every), ("keep_every", self.keep_every)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} = {v!r} is invalid: must be a positive integer")
        self.columns = columns
        self.every = every
        self.accumulator = accumulator
        self.writer = CSVWriter(csv_path, ["time", *columns]) if csv_path is not None else None
        self._chunk = np.empty((CHUNK, 1 + len(columns)))
        self._n = 0  # rows in the chunk
        self._k = 0  # communication points seen
        self._kept: list[np.ndarray] = []
        self._last: np.ndarray | None = None  # the last row, recorded at close if not on the grid
        #: True once results.csv is complete in place (:meth:`close` renamed it)
        self.committed = False
        self._error: WriterError | None = None  # the writer's failure, raised by close()

    @property
    def rows(self) -> int:
        return self._k

    def append(self, t: float, values: np.ndarray) -> None:
        row = self._chunk[self._n]
        row[0] = t
        row[1:] = values
        self._n += 1
        self._k += 1
        if self._n == CHUNK:
            self._flush()

    def _flush(self) -> None:
        if not self._n:
            return
        chunk = self._chunk[:self._n]
        if self.accumulator is not None:
            self.accumulator.add(chunk)
        first = self._k - self._n  # index of the chunk's first communication point
        if self.writer is not None:
            picked = chunk[(-first) % self.every::self.every]
            if len(picked):
                self._write(picked)
        picked = chunk[(-first) % self.keep_every::self.keep_every]
        if len(picked):
            self._kept.append(picked.copy())
        self._last = chunk[-1].copy()  # recorded at close unless it is on the grids
        self._n = 0

    def close(self) -> None:
        """Hand on what is left (the last row is recorded even off the output grids) and rename the CSV into
        place, the partial result of a failed run included.  If the writer failed (now or during the run), its
        temporary file is removed and its WriterError raised: the rows kept in memory are all there is."""
        self._flush()
        if self._last is not None:
            last_k = self._k - 1
            if self.writer is not None and last_k % self.every:
                self._write(self._last[None, :])
            if last_k % self.keep_every:
                self._kept.append(self._last[None, :])
            self._last = None
        if self.writer is not None:
            writer, self.writer = self.writer, None
            try:
                writer.close()
            except WriterError as exc:
                writer.abandon()
                self._error = exc
            else:
                self.committed = True
        if self._error is not None:
            raise self._error

    def _write(self, rows: np.ndarray) -> None:
        """Rows to the CSV writer; if it failed, drop it (the run goes on in memory) and keep its error."""
        try:
            self.writer.write(rows)
        except WriterError as exc:
            self.writer.abandon()
            self.writer, self._error = None, exc

    @property
    def data(self) -> np.ndarray:
        if not self._kept:
            return np.empty((0, 1 + len(self.columns)))
        return np.concatenate(self._kept) if len(self._kept) > 1 else self._kept[0]
