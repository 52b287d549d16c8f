"""A run owns its output folder: checked before anything runs, locked for the run's duration.

:func:`claim` checks that the folder is (or can be made) a writable folder, takes its lock
(``.mwmr-run.lock``: an exclusive ``flock`` on that file, which the kernel releases when the process ends, so a
lock is never stale and two claims can never both hold it; the file holds the holder's pid), and removes the
previous run's files, so that a folder never mixes two runs' files.  A second run into a folder in use fails at
once with :class:`FolderInUse`, which names the other run's pid; the lock file of a run that was killed is taken
over, and the claim says so on stderr.
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
from pathlib import Path

LOCK_NAME = ".mwmr-run.lock"
#: The folders whose lock this process holds, and the thread that holds each (:func:`held`).
_HELD: dict[Path, int] = {}
_HELD_GUARD = threading.Lock()


class OutputFolderError(ValueError):
    """The output folder cannot be used (a file, not writable, or in use); the message says which and why."""


class FolderInUse(OutputFolderError):
    def __init__(self, folder: Path, pid: int):
        self.pid = pid
        who = f"pid {pid}" if pid else "a process that has not yet written its pid"
        super().__init__(f"{folder} is in use by another mwmr run ({who}, which holds its lock); wait for it to end "
                         f"or choose another --out")


def check(folder: Path, what: str = "--out") -> Path:
    """``folder``, made if missing; OutputFolderError if it is a file or not writable (``what`` names it in the
    message: the option it came from, or what it is)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"{what} {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFolderError(f"{what} {folder} cannot be made: {exc.strerror}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFolderError(f"{what} {folder} is not writable")
    return folder


def _take_lock(folder: Path, lock: Path) -> int:
    """An fd holding an exclusive flock on ``lock`` (the file at that path now, not one unlinked meanwhile), with
    this process's pid written in it; FolderInUse naming the holder's pid, or OutputFolderError."""
    import fcntl
    import stat
    import sys

    for _ in range(8):  # retried only when the file was replaced between open and flock
        try:
            st = os.lstat(lock)
            if not stat.S_ISREG(st.st_mode):
                raise OutputFolderError(f"--out {folder}: its lock {lock} exists and is not a file; remove it")
        except FileNotFoundError:
            pass
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644)
        except OSError as exc:
            if exc.errno in (errno.EACCES, errno.EROFS, errno.EPERM):
                raise OutputFolderError(f"--out {folder} is not writable: {exc.strerror}") from None
            raise OutputFolderError(f"--out {folder}: its lock {lock} cannot be opened: {exc.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            text = os.read(fd, 64).decode("ascii", "replace").strip()
            os.close(fd)
            pid = int(text) if text.isdigit() else 0
            raise FolderInUse(folder, pid) from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # the holder removed it between our open and our flock: try the new one
            os.close(fd)
            continue
        old = os.read(fd, 64).decode("ascii", "replace").strip()
        if old.isdigit() and int(old) != os.getpid():
            print(f"mwmr: {folder}: took over the lock file of run {old}, {_why_free(int(old))}", file=sys.stderr)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        os.fsync(fd)
        return fd
    raise FolderInUse(folder, 0)  # pragma: no cover - the lock file kept being replaced


def _why_free(pid: int) -> str:
    """Why the lock file naming ``pid`` was free to take (its holder's flock is gone): what can be told of it."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return "which no longer runs (it ended without removing its lock file: killed, or its machine stopped)"
    except PermissionError:
        pass  # (a process of another user has that number)
    except OverflowError:
        return "a number that is no process"
    return (f"which held no lock on it: pid {pid} is a process that runs, but not that run (the number was taken "
            f"again, or the folder was copied from another machine)")


class ForeignFiles(OutputFolderError):
    """The folder holds files under the names a run writes that no earlier mwmr run recorded as its own."""

    def __init__(self, folder: Path, names: list[str], manifest: str):
        self.names = names
        shown = ", ".join(names[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")
        super().__init__(f"--out {folder} holds {shown}, which no earlier mwmr run wrote (its {manifest} does not list "
                         f"them): a run would replace them; move them away or choose another --out")


@contextlib.contextmanager
def locked(folder: Path, name: str = LOCK_NAME):
    """Hold the lock ``folder/name`` while the block runs (FolderInUse if another live process holds it); the
    lock file is removed at the end."""
    lock = folder / name
    fd = _take_lock(folder, lock)  # (another thread of this process holding it is refused too: flock is per open)
    key = folder.resolve()
    with _HELD_GUARD:
        _HELD[key] = threading.get_ident()
    try:
        yield folder
    finally:
        with _HELD_GUARD:
            _HELD.pop(key, None)
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()  # (while still locked: a claim that opened it meanwhile sees another inode and retries)
        os.close(fd)


@contextlib.contextmanager
def held(folder: Path | str):
    """The folder's lock for the block: already held by this thread (a writer inside :func:`claim`), or taken now
    (FolderInUse if another process or another thread of this one holds it).  Every writer of a run folder writes
    under it."""
    folder = check(Path(folder))
    with _HELD_GUARD:
        mine = _HELD.get(folder.resolve()) == threading.get_ident()
    if mine:
        yield folder
    else:
        with locked(folder):
            yield folder


@contextlib.contextmanager
def claim(folder: Path | str, owned=None, manifest: str = "run.json"):
    """Check ``folder``, hold its lock while the block runs (FolderInUse if another live run holds it), and
    remove what the previous run there recorded as its own (``manifest``'s ``files``); ForeignFiles if entries
    under the names it writes (``owned``, default a run's) are not recorded so."""
    from orchestration.results.files import RUN_FILES, clear_run, foreign_files

    owned = RUN_FILES if owned is None else tuple(owned)
    folder = check(Path(folder))
    with locked(folder):
        foreign = foreign_files(folder, owned, manifest)
        if foreign:
            raise ForeignFiles(folder, foreign, manifest)
        clear_run(folder, (manifest, *owned))
        yield folder
