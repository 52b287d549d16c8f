"""Golden regression data: the FMU engine reproduces tests/golden/ to 1e-9 on every column."""

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.paper.values import CONTROLLERS
from tests.golden import regenerate as golden

#: Tolerance, relative to max(1, |golden value|).
TOL = 1e-9


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fmu_engine_reproduces_golden_data(controller, archives):
    header, expected = golden.read(controller)
    assert len(expected) == golden.system(controller).n_steps // golden.EVERY + 1 and len(header) > 40
    result = run(golden.system(controller), engine="fmpy", archives=archives, progress=False)
    assert result.ok, result.status
    got_header, got = golden.select(result)
    assert got_header == header
    err = np.abs(got - expected) / np.maximum(1.0, np.abs(expected))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= TOL, (f"{header[worst[1]]} at t = {expected[worst[0], 0]}: {got[worst]!r} "
                              f"against golden {expected[worst]!r}")
