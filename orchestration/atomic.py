"""The one way a file is written: under a temporary name beside it, flushed to disk, renamed into place.

A reader (another process, a crash, a full disk) sees the whole new file or the old one, never part of it, and a
failed write leaves no temporary file behind.  :func:`temporary_name` is the name every writer uses (the run
folder's checks recognise it, :data:`orchestration.results.files.TEMPORARY`); :func:`atomic_file` writes through
it; :func:`atomic_write_text` is the one-call form.  The streamed ``results.csv`` of a run uses the same name but
commits it itself (:mod:`orchestration.results.record`): a failed stream keeps its complete rows instead of
nothing, which a context manager that discards on error cannot do.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import threading
from pathlib import Path
from typing import IO, Iterator

_calls = itertools.count()  # (next() on it is atomic under the GIL)


def temporary_name(path: Path) -> Path:
    """``.<name>.<pid>.<thread>.<call>.tmp`` beside ``path``: the same file system, so the rename into place is
    atomic, and a name of its own for every process, thread and call (two threads writing the same file never
    write into one temporary file)."""
    return path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.{next(_calls)}.tmp")


def temporary_pattern(name: str) -> str:
    """The glob pattern of the temporary names of file ``name`` of any process (a killed writer leaves one)."""
    return f".{name}.*.tmp"


def commit(fh: IO, tmp: Path, path: Path) -> None:
    """Flush ``fh`` (open on ``tmp``) to disk, close it and rename ``tmp`` to ``path``."""
    fh.flush()
    os.fsync(fh.fileno())
    fh.close()
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_file(path: Path | str, mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """A file open for writing (``mode`` "w" or "wb") whose contents replace ``path`` when the block ends without
    an exception; with one (a full disk, an interruption) ``path`` is untouched and the temporary file removed."""
    path = Path(path)
    tmp = temporary_name(path)
    fh = open(tmp, mode, **open_kwargs)
    try:
        yield fh
        commit(fh, tmp, path)
    except BaseException:
        fh.close()
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_text(path: Path | str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_file`)."""
    with atomic_file(path) as fh:
        fh.write(text)
