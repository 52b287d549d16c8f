"""Drive single FMU instances through FMPy by name (for the FMU tests)."""

from __future__ import annotations

import pytest

from orchestration.loop.fmu import FMUComponent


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
        """Values by name, each read with its variable's FMI type (Real or Integer)."""
        var = self.c.archive.variables
        reals = [n for n in names if var[n].type == "Real"]
        ints = [n for n in names if var[n].type != "Real"]
        out = dict(zip(reals, self.c.get_real(self.c.vrs(reals))))
        out.update(zip(ints, self.c.get_integer(self.c.vrs(ints))))
        return {n: out[n] for n in names}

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
