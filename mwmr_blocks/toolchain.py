"""The project's C toolchain, one for all its native code: the FMUs' FMI layer (``fmus/native.py``) and the MPC's
compiled condensing (:mod:`mwmr_blocks.condense`).

The system C compiler (``$CC``, which may hold arguments, else ``cc``) with :data:`CFLAGS`: C11, optimised,
position-independent shared objects exporting only what their sources mark, every warning an error.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

#: Compiler flags: C11, optimised, position-independent, only the marked symbols exported, every warning an error.
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Wshadow",
          "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wno-missing-field-initializers")


class ToolchainError(RuntimeError):
    """No C compiler, or a compilation that failed (the message says which and how)."""


def compiler() -> list[str]:
    """The C compiler command: ``$CC`` (may hold arguments), else ``cc``."""
    cmd = shlex.split(os.environ.get("CC") or "cc")
    if not cmd or shutil.which(cmd[0]) is None:
        raise ToolchainError(f"no C compiler: {cmd[0] if cmd else 'CC'} is not on PATH (Debian: apt-get install gcc; "
                             f"or set CC)")
    return cmd


def compile_shared(sources: Sequence[Path | str], out: Path, includes: Sequence[Path | str] = (),
                   libs: Sequence[str] = (), what: str = "a shared library") -> Path:
    """Compile ``sources`` into the shared object ``out`` with :data:`CFLAGS`; :class:`ToolchainError` with the
    command and the compiler's message when it fails."""
    cmd = [*compiler(), *CFLAGS, *(f"-I{i}" for i in includes), *map(str, sources), "-o", str(out), *libs]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise ToolchainError(f"compiling {what} failed ({shlex.join(cmd)}):\n"
                             f"{done.stderr.strip() or done.stdout.strip()}")
    return out
