"""Build the four FMUs once per test session and give tests a way to drive them through FMPy."""

from __future__ import annotations

import pytest

from fmus import FMU_NAMES
from fmus.build import build_all
from orchestration.fmu import FMUArchive, FMUComponent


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


class Driven:
    """An initialised FMU instance with name-based set/step/get (for the tests)."""

    def __init__(self, archive, name, params=None, t0=0.0):
        self.c = FMUComponent(archive, name)
        self.c.instantiate()
        self.params = params or {}
        self.t0 = t0
        self.init()

    def init(self):
        self.c.setup(self.t0)
        self.c.enter_initialization()
        self.c.set_parameters(self.params)
        self.c.exit_initialization()

    def step(self, t, h, inputs):
        names = list(inputs)
        self.c.set_real(self.c.vrs(names), [inputs[n] for n in names])
        self.c.do_step(t, h)

    def get(self, names):
        return dict(zip(names, self.c.get_real(self.c.vrs(names))))

    def close(self):
        try:
            self.c.terminate()
        finally:
            self.c.free()


@pytest.fixture
def drive(archives):
    made = []

    def _make(fmu, instance="inst", params=None, t0=0.0):
        d = Driven(archives[fmu], instance, params, t0)
        made.append(d)
        return d

    yield _make
    for d in made:
        d.c.free()
