"""The CSV writer process of :mod:`orchestration.results.record`: ``python -m orchestration.results.csvwriter FILE WIDTH``.

Reads from stdin a header line, then float64 rows of WIDTH values (little-endian, as :class:`CSVWriter` sends them),
and writes FILE:
the header, then one line per row with every value as ``repr`` (shortest exact round trip).  Exits 0 when
stdin closes after whole rows, 1 (with a message on stderr) otherwise.
"""

from __future__ import annotations

import signal
import sys

import numpy as np

#: Rows formatted per read.
BATCH = 1024


def format_rows(rows: np.ndarray) -> str:
    """CSV lines of float rows, every value as ``repr`` (the shortest text that reads back to the same float)."""
    return "".join(",".join(map(repr, r)) + "\n" for r in rows.tolist())


def main(path: str, width: int) -> int:
    # the run decides when to stop (it handles SIGINT/SIGTERM and then closes our stdin): a Ctrl-C sent to the
    # terminal's whole process group must not cut the file short
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    src = sys.stdin.buffer
    row_bytes = 8 * width
    try:
        out = open(path, "w", newline="")
    except OSError as exc:  # one line: the run names the file it was to become
        print(f"it cannot be created there: {exc.strerror or exc}", file=sys.stderr)
        return 1
    with out:
        out.write(src.readline().decode())
        while True:
            data = src.read(row_bytes * BATCH)
            if not data:
                return 0
            if len(data) % row_bytes:
                print(f"csvwriter: {len(data)} bytes is not a whole number of rows of {width}", file=sys.stderr)
                return 1
            out.write(format_rows(np.frombuffer(data, dtype="<f8").reshape(-1, width)))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2])))
