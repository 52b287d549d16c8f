"""SIGINT and SIGTERM as a request to stop at the next communication point (not an exception raised in the
middle of an FMU call, which pythonfmu would turn into fmi2Fatal).

``with stop_on_signals():`` installs the handlers (main thread only) and restores the previous ones;
:func:`pending` returns the number of the signal received, or None.  The master checks it at every
communication point and ends the run with status ``interrupted``; the command line then exits 128 + signal
(130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_received: list[int] = []


def pending() -> int | None:
    """The first signal received since the handlers were installed, or None."""
    return _received[0] if _received else None


def in_main_thread() -> bool:
    """Whether signal handlers can be installed here (Python allows it in the main thread only)."""
    return threading.current_thread() is threading.main_thread()


#: The shell reports a process ended by signal N with exit status SIGNAL_EXIT_BASE + N (POSIX shells).
SIGNAL_EXIT_BASE = 128


def exit_code(signum: int) -> int:
    """The shell's exit status of a process ended by ``signum``: 128 + its number."""
    return SIGNAL_EXIT_BASE + int(signum)


def _handler(signum, frame) -> None:
    if not _received:
        _received.append(signum)


@contextlib.contextmanager
def held_while_starting():
    """Flag-only handlers for SIGINT and SIGTERM while a command starts (its imports, some of them compiled modules
    whose initialisation a KeyboardInterrupt would break or that would swallow it, and its argument parsing); yields
    a list that holds the signal received meanwhile, if any, when the block ends.  The previous handlers are back
    after the block, so the command itself sees a Ctrl-C as usual (main thread only; elsewhere a no-op)."""
    got: list[int] = []
    if not in_main_thread():
        yield got
        return
    previous = {s: signal.signal(s, lambda signum, frame: got or got.append(signum)) for s in SIGNALS}
    try:
        yield got
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextlib.contextmanager
def stop_on_signals():
    """Turn SIGINT and SIGTERM into a stop request for the duration of the block (a no-op outside the main
    thread, where Python cannot install signal handlers)."""
    if not in_main_thread():
        yield
        return
    _received.clear()
    previous = {s: signal.signal(s, _handler) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _received.clear()
