"""A run owns its output folder: checked before anything runs, locked for the run's duration.

:func:`claim` checks that the folder is (or can be made) a writable folder, takes its lock
(``.mwmr-run.lock``, created exclusively, holding the pid), and removes the previous run's files, so that a
folder never mixes two runs' files.  A second run into a folder in use fails at once with
:class:`FolderInUse`, which names the other run's pid; a lock left by a process that no longer exists is taken
over.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path

LOCK_NAME = ".mwmr-run.lock"


class OutputFolderError(ValueError):
    """The output folder cannot be used (a file, not writable, or in use); the message says which and why."""


class FolderInUse(OutputFolderError):
    def __init__(self, folder: Path, pid: int):
        self.pid = pid
        super().__init__(f"{folder} is in use by another mwmr run (pid {pid}); wait for it or choose another --out")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary name in the same folder, flushed to disk and renamed into
    place: the file is the whole new text or the old file, also after a crash."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def check(folder: Path) -> Path:
    """``folder``, made if missing; OutputFolderError if it is a file or not writable."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"--out {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFolderError(f"--out {folder} cannot be made: {exc.strerror}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFolderError(f"--out {folder} is not writable")
    return folder


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    return True


@contextlib.contextmanager
def claim(folder: Path | str):
    """Check ``folder``, hold its lock while the block runs (FolderInUse if another live run holds it)."""
    from .results import clear_run

    folder = check(Path(folder))
    lock = folder / LOCK_NAME
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and _alive(pid):
                raise FolderInUse(folder, pid) from None
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()  # stale: its process is gone
        except OSError as exc:
            if exc.errno in (errno.EACCES, errno.EROFS, errno.EPERM):
                raise OutputFolderError(f"--out {folder} is not writable: {exc.strerror}") from None
            raise
    else:  # pragma: no cover - another process took the lock between our two attempts
        raise FolderInUse(folder, int(lock.read_text().strip() or 0))
    try:
        os.write(fd, f"{os.getpid()}\n".encode())
        os.close(fd)
        clear_run(folder)
        yield folder
    finally:
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
