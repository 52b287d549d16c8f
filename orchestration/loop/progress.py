"""Progress of a long loop on every output: a tqdm bar on a terminal, otherwise a plain line to stderr every
:data:`LINE_INTERVAL` seconds (so that a piped or logged run is not silent), nothing when quiet."""

from __future__ import annotations

import sys
import time

#: Seconds between two progress lines when stderr is not a terminal.
LINE_INTERVAL = 5.0
#: Seconds between two redraws of the bar on a terminal.
BAR_INTERVAL = 0.5


class Progress:
    """``update(n)`` after each unit of work, ``close()`` at the end.  ``enabled``: True (bar or lines),
    False (quiet), None (the default: bar or lines as well; ``--quiet`` passes False)."""

    def __init__(self, total: int, label: str, unit: str = "step", enabled: bool | None = None,
                 stream=None):
        self.total, self.label, self.unit = total, label, unit
        self.stream = stream or sys.stderr
        self.done = 0
        self._bar = None
        self._active = enabled is not False
        self._start = self._last = time.monotonic()
        if self._active and self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit=unit, mininterval=BAR_INTERVAL, file=self.stream)

    def update(self, n: int = 1) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
        elif self._active:
            now = time.monotonic()
            if now - self._last >= LINE_INTERVAL:
                self._last = now
                self._line(now)

    def _line(self, now: float) -> None:
        pct = 100.0 * self.done / self.total if self.total else 100.0
        print(f"{self.label}: {self.done}/{self.total} {self.unit}s ({pct:.0f} %), {now - self._start:.0f} s",
              file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self._active and time.monotonic() - self._start >= LINE_INTERVAL:
            self._line(time.monotonic())  # a last line for a run that printed any
        self._active = False
