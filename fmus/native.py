"""The build-time fix of pythonfmu 0.7.0's native library: no use-after-free at process exit.

pythonfmu's C++ wrapper (``binaries/linux64/<Model>.so`` in every FMU) keeps the interpreter guard in a global
``std::shared_ptr<PyState> pyState`` and also has an ELF destructor ``onLibraryUnload`` that calls
``finalizePythonInterpreter()``, i.e. ``pyState = nullptr``.  The library's STB_GNU_UNIQUE symbols make glibc
mark it NODELETE, so it is torn down only at exit, in this order: ``exit()`` first runs the handlers that
``__cxa_atexit`` registered (the C++ static destructors: ``~shared_ptr`` frees the control block and destroys
the ``PyState``), then ``_dl_fini`` runs ``.fini_array``, where ``onLibraryUnload`` assigns to the destroyed
``shared_ptr`` and decrements the use count *inside the freed chunk*, damaging glibc's free-list links
("corrupted double-linked list", exit 134, about 1 run in 30).  PythonFMU issue 229; the destructor came with
PR 213 and is still on its main branch.

The fix: the entry of ``onLibraryUnload`` becomes ``ret``.  What it did is already done by the static
destructor at exit, and by ``__cxa_finalize`` on ``dlclose`` of a library that is not NODELETE (there the
``.fini_array`` entries run first, so the destructor found a live ``shared_ptr`` and was harmless, and after the
patch the static destructor releases the ``PyState`` instead).  The patch is applied only to a binary whose
SHA-256 is known and only after the exact bytes it replaces are checked; any other binary is refused
(:class:`NativePatchError`), so a new pythonfmu release cannot be patched blindly.  The Windows DLL
(``DllMain``/``DLL_PROCESS_DETACH``) is shipped unchanged: it is not built or tested here.
"""

from __future__ import annotations

import dataclasses
import hashlib

#: Where the native library sits in an FMU.
LINUX_BINARY = "binaries/linux64/{model}.so"


class NativePatchError(RuntimeError):
    """The native library is not one this build knows how to fix."""


@dataclasses.dataclass(frozen=True)
class Patch:
    """Replace ``old`` by ``new`` at file ``offset`` of the binary whose SHA-256 is ``sha256``."""

    sha256: str
    patched_sha256: str
    symbol: str
    offset: int
    old: bytes
    new: bytes
    what: str


#: pythonfmu 0.7.0, ``resources/binaries/linux64/libpythonfmu-export.so`` (x86-64): at 0x16f30
#: ``onLibraryUnload`` is ``endbr64; jmp finalizePythonInterpreter@plt``; the jmp (5 bytes) becomes
#: ``ret`` + 4 ``nop`` (the ``endbr64`` stays, so indirect-branch tracking still accepts the entry).
PATCHES = (
    Patch(sha256="4be156a552c16f30eb4395805c59855d8d4086056d0f165442565f6c5fbac0c9",
          patched_sha256="57fab5e19adfa2c4654715e06ca5fec5aaca338c727a1a164ed693764dbb6b84",
          symbol="_ZN12_GLOBAL__N_115onLibraryUnloadEv", offset=0x16F34,
          old=bytes.fromhex("e937dcffff"), new=bytes.fromhex("c390909090"),
          what="pythonfmu 0.7.0 linux64: onLibraryUnload -> ret (PythonFMU issue 229)"),
)


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _apply(patch: Patch, data: bytes) -> bytes:
    end = patch.offset + len(patch.old)
    if data[patch.offset:end] != patch.old:
        raise NativePatchError(f"{patch.what}: bytes at {patch.offset:#x} are {data[patch.offset:end].hex()}, "
                               f"expected {patch.old.hex()}; not patched")
    return data[:patch.offset] + patch.new + data[end:]


def patched(data: bytes) -> tuple[bytes, Patch]:
    """``data`` (a pythonfmu linux64 library) with the exit-time use-after-free fixed, and the patch used.
    An already patched library is returned unchanged; any unknown library raises :class:`NativePatchError`."""
    digest = _sha(data)
    for patch in PATCHES:
        if digest == patch.sha256:
            out = _apply(patch, data)
            if _sha(out) != patch.patched_sha256:  # pragma: no cover - a wrong entry in PATCHES
                raise NativePatchError(f"{patch.what}: the patched library has an unexpected sha256")
            return out, patch
        if digest == patch.patched_sha256:
            return data, patch
    known = ", ".join(p.what for p in PATCHES)
    raise NativePatchError(f"unknown pythonfmu native library (sha256 {digest}): the fix of the use-after-free "
                           f"at exit is known only for {known}; install pythonfmu==0.7.0 or add a checked patch "
                           f"to fmus/native.py")
