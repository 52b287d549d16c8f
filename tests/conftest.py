"""Session fixtures shared by every layer: the four FMUs, built once for the whole run (every pytest-xdist worker
reads the same ones), and their extracted archives (one copy per worker)."""

from __future__ import annotations

import fcntl
import os

import pytest

from fmus import FMU_NAMES
from fmus.build import build_all
from orchestration.loop.fmu import FMUArchive


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory):
    # the base temporary folder's parent is common to the workers of one run: the first worker builds the FMUs
    # there under an exclusive lock, the others wait for it and find them built (a fresh folder per pytest run)
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base  # (without xdist: this run's own)
    out = shared / "fmus"
    with open(shared / "fmus.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "built").exists():
            out.mkdir(exist_ok=True)
            build_all(out)
            (out / "built").touch()
    return {name: out / f"{name}.fmu" for name in FMU_NAMES}


@pytest.fixture(scope="session")
def archives(fmu_paths, tmp_path_factory):
    work = tmp_path_factory.mktemp("unzip")
    arch = {name: FMUArchive(fmu_paths[name], work) for name in FMU_NAMES}
    yield arch
    for a in arch.values():
        a.cleanup()


