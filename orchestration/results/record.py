"""The record of a run, in memory independent of the run's length.

The master hands :meth:`Record.append` the values of every communication point.  Rows are gathered in
chunks of :data:`CHUNK` rows at full resolution; each full chunk goes to the metrics accumulator (every row:
the metrics integrate at the communication step), and every ``every``-th row (``--output-interval``) to the
CSV writer, and every ``keep_every``-th row to the in-memory copy.  The CSV writer is a separate process
(``python -m orchestration.results.csvwriter``) that formats the rows while the simulation goes on, so that writing
costs the simulation little wall time on a machine with a second core; it writes to a temporary name that
:meth:`Record.close` renames into place, complete or, after a failure, with the rows recorded so far.

If the writer process fails during the run (killed, out of memory), the run loses no row: the record keeps the
last :data:`RESEND_ROWS` rows it sent, cuts the writer's file after its last complete line, writes the rows the
writer had not written itself, and from then on writes every row in-process (:attr:`Record.notes` says so, and
``run.json`` with it).  Only a failure of the file itself (a full disk) ends the run ``failed``.
"""

from __future__ import annotations

import collections
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from orchestration.atomic import commit, temporary_name
from orchestration.results.csvwriter import format_rows

#: Rows per chunk handed on at once.
CHUNK = 1024
#: Rows sent to the writer that the record keeps, to write them itself if the writer fails: more than the writer
#: can hold unwritten (its batch, the pipe and its file buffer are each below a chunk).
RESEND_ROWS = 4 * CHUNK
#: Seconds the writer may go without reading (a full pipe) before it counts as stalled and the run takes over.
WRITER_STALL_S = 30.0
#: Seconds between two looks at a full pipe (and at a pending SIGINT/SIGTERM).
WRITER_POLL_S = 0.05


def cut_to_complete_rows(path: Path) -> int:
    """Cut the CSV file ``path`` after its last complete line; the number of complete rows after its header (0
    for an empty file or a header alone)."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    with open(path, "rb+") as cut:
        cut.truncate(end)
    return max(data[:end].count(b"\n") - 1, 0)


class WriterError(RuntimeError):
    """The CSV writer process failed (the message says how)."""


class CSVWriter:
    """``results.csv`` written by a child process from raw float64 rows sent through a pipe."""

    def __init__(self, path: Path, header: list[str]):
        self.path = Path(path)
        self.tmp = temporary_name(self.path)
        self.width = len(header)
        # in a session of its own: a Ctrl-C or SIGTERM to the terminal's process group reaches the run, which
        # decides when the writer stops (closing its stdin), never the writer while its Python starts (two
        # SIGINTs in a row once ended it before it could ignore them: "the writer failed")
        self.proc = subprocess.Popen([sys.executable, "-m", "orchestration.results.csvwriter", str(self.tmp),
                                      str(self.width)], stdin=subprocess.PIPE, stderr=subprocess.PIPE,
                                     start_new_session=True)
        # written without blocking: a writer that stops reading (stalled) must not hold the run, nor a Ctrl-C
        self.fd = self.proc.stdin.fileno()
        os.set_blocking(self.fd, False)
        self.header_line = ",".join(header) + "\n"
        self._send(memoryview(self.header_line.encode()))

    def _send(self, data: memoryview) -> None:
        from orchestration import interrupt

        deadline = time.monotonic() + WRITER_STALL_S
        while len(data):
            try:
                data = data[os.write(self.fd, data):]
                deadline = time.monotonic() + WRITER_STALL_S
            except BlockingIOError:  # the pipe is full: the writer is behind, or stalled
                if interrupt.pending() is not None:
                    raise WriterError(f"the writer of {self.path} was still behind when the run was interrupted")
                if time.monotonic() > deadline:
                    raise WriterError(f"the writer of {self.path} read nothing for {WRITER_STALL_S:g} s (stalled)")
                select.select([], [self.fd], [], WRITER_POLL_S)

    def write(self, rows: np.ndarray) -> None:
        try:
            self._send(memoryview(np.ascontiguousarray(rows, dtype="<f8").tobytes()))
        except OSError as exc:  # BrokenPipeError: the writer is gone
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
        try:  # the writer formats what is left in the pipe, then exits; one that stalls is given up
            self.proc.wait(timeout=WRITER_STALL_S + self.width * 1e-3)
        except subprocess.TimeoutExpired:
            raise WriterError(f"the writer of {self.path} did not finish within {WRITER_STALL_S:g} s (stalled)") \
                from None
        err = self.proc.stderr.read().decode(errors="replace")
        if self.proc.wait() != 0:
            raise WriterError(f"the writer of {self.path} failed (exit {self.proc.returncode}): {err.strip()}")
        os.replace(self.tmp, self.path)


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
        self._sent: collections.deque = collections.deque()  # the last rows sent to the writer (chunks)
        self._sent_rows = 0  # rows sent to the writer in all
        self._sent_kept = 0  # rows of them still kept in _sent
        self._inproc = None  # the file the record writes itself after the writer failed
        #: what happened to results.csv on the way (for run.json), e.g. the writer's failure and the take-over
        self.notes: list[str] = []

    @property
    def _writing(self) -> bool:
        """Rows still go to results.csv (the writer process, or the record itself after taking over)."""
        return self.writer is not None or self._inproc is not None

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
        if self._writing:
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
            if self._writing and last_k % self.every:
                self._write(self._last[None, :])
            if last_k % self.keep_every:
                self._kept.append(self._last[None, :])
            self._last = None
        if self.writer is not None:
            writer, self.writer = self.writer, None
            try:
                writer.close()
            except WriterError as exc:
                self._take_over(writer, exc)
            else:
                self.committed = True
        if self._inproc is not None:
            fh, path, tmp = self._inproc
            self._inproc = None
            try:
                commit(fh, tmp, path)
                self.committed = True
            except OSError as exc:
                self._salvage(path, tmp, exc.strerror or str(exc))
        if self._error is not None:
            raise self._error

    def _salvage(self, path: Path, tmp: Path, why: str) -> None:
        """A write failed (a full disk): keep the complete rows written so far as ``path`` (a rename needs no
        space), so that the partial result stays readable, and keep the error for :meth:`close`."""
        rows = 0
        try:
            rows = cut_to_complete_rows(tmp)
            os.replace(tmp, path)
        except OSError:
            tmp.unlink(missing_ok=True)
        self._error = WriterError(f"{path} could not be written after {rows} rows: {why}")

    def _write(self, rows: np.ndarray) -> None:
        """Rows to the CSV writer, or to the file the record writes itself after the writer failed."""
        if self._inproc is not None:
            try:
                self._inproc[0].write(format_rows(rows))
            except OSError as exc:
                fh, path, tmp = self._inproc
                self._inproc = None
                try:
                    fh.close()
                except OSError:
                    pass
                self._salvage(path, tmp, exc.strerror or str(exc))
            return
        if self.writer is None:
            return
        try:
            self.writer.write(rows)
        except WriterError as exc:
            writer, self.writer = self.writer, None
            self._take_over(writer, exc, rows)
            return
        self._sent.append(rows.copy())
        self._sent_rows += len(rows)
        self._sent_kept += len(rows)
        while len(self._sent) > 1 and self._sent_kept - len(self._sent[0]) >= RESEND_ROWS:
            self._sent_kept -= len(self._sent.popleft())

    def _take_over(self, writer: CSVWriter, exc: WriterError, pending: np.ndarray | None = None) -> None:
        """The writer failed: keep the complete lines it wrote, write the rows it had not (kept since they were
        sent) and ``pending``, then write every later row in-process; if the rows it lost are no longer kept,
        drop the file and keep the error (the run goes on in memory and ends ``failed``)."""
        try:
            writer.proc.kill()
        except OSError:
            pass
        writer.proc.wait()
        first_kept = self._sent_rows - self._sent_kept  # index of the first row still kept
        try:
            if not writer.tmp.exists() or b"\n" not in writer.tmp.read_bytes():  # not even the header: start again
                writer.tmp.write_text(writer.header_line, newline="")
            done = cut_to_complete_rows(writer.tmp)
            if done < first_kept:
                raise WriterError(f"{exc}; {self._sent_rows - done} rows it had not written are no longer kept")
            fh = open(writer.tmp, "a", newline="")
            rows = np.concatenate(list(self._sent)) if self._sent else np.empty((0, 1 + len(self.columns)))
            fh.write(format_rows(rows[done - first_kept:]))
            if pending is not None:
                fh.write(format_rows(pending))
        except WriterError as err:  # rows lost: the file would have a gap
            writer.tmp.unlink(missing_ok=True)
            self._error = err
            return
        except OSError as err:  # the file itself cannot be written (a full disk): keep what it holds
            self._salvage(writer.path, writer.tmp, f"{exc}; {err.strerror or err}")
            return
        self._sent.clear()
        self._sent_kept = 0
        self._inproc = (fh, writer.path, writer.tmp)
        self.notes.append(f"the results.csv writer process failed after writing {done} rows ({exc}); the run wrote "
                          f"the other rows itself: results.csv holds every recorded row")

    @property
    def data(self) -> np.ndarray:
        if not self._kept:
            return np.empty((0, 1 + len(self.columns)))
        return np.concatenate(self._kept) if len(self._kept) > 1 else self._kept[0]
