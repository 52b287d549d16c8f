"""Session fixtures shared by every layer: the four FMUs, built once, and their extracted archives."""

from __future__ import annotations

import pytest

from fmus import FMU_NAMES
from fmus.build import build_all
from orchestration.loop.fmu import FMUArchive


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    paths = build_all(out)
    return {p.stem: p for p in paths}


@pytest.fixture(scope="session")
def archives(fmu_paths, tmp_path_factory):
    work = tmp_path_factory.mktemp("unzip")
    arch = {name: FMUArchive(fmu_paths[name], work) for name in FMU_NAMES}
    yield arch
    for a in arch.values():
        a.cleanup()


