"""Interop: the exported SSP runs in ecos with the results of our Jacobi loop with early publication
(``jacobi-early``), parameters of every component included; libcosim keeps matching ``jacobi``."""

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.systems.scenarios import formation, paper

from ..helpers import comparable

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_ecos")

try:
    import ecospy  # noqa: F401 - its native library needs Debian's libtbb12
except (ImportError, OSError) as exc:
    pytest.skip(f"ecospy cannot be loaded ({exc}): pip install ecospy; apt-get install libtbb12",
                allow_module_level=True)


@pytest.fixture(scope="module")
def fmu_dir(fmu_paths):
    return next(iter(fmu_paths.values())).parent


@pytest.mark.parametrize("system", [paper().with_overrides(stop_time=20.0),
                                    formation(4).with_overrides(stop_time=5.0)], ids=["paper", "formation"])
def test_ecos_equals_jacobi_early(system, fmu_dir, archives):
    ref = run(system.with_overrides(coupling="jacobi-early"), engine="fmpy", archives=archives, progress=False)
    got = run(system, engine="ecos", fmu_dir=fmu_dir, progress=False)
    assert ref.ok and got.ok, (ref.status, got.status)
    assert got.system.coupling == "jacobi-early" and got.columns == ref.columns
    diff = np.abs(comparable(got) - comparable(ref))
    assert diff.max() <= 1e-9, got.columns[int(np.argmax(diff.max(axis=0))) - 1]
    # the early rule is not libcosim's: the two Jacobi variants differ (by the MPC's decimation)
    late = run(system.with_overrides(coupling="jacobi"), engine="fmpy", archives=archives, progress=False)
    assert np.abs(comparable(late) - comparable(ref)).max() > 1e-6


def test_every_follower_gets_its_parameters_in_ecos(fmu_dir, archives):
    """One parameter set name for all components: followers 2-4 keep their own offsets and starts."""
    system = formation(4).with_overrides(stop_time=1.0)
    got = run(system, engine="ecos", fmu_dir=fmu_dir, progress=False)
    assert got.ok, got.status
    for i, c in enumerate(c for c in system.components if c.fmu == "MecanumPlant"):
        start = c.params()["plant"]  # the follower's own initial position (the model table's dataclass)
        assert got[f"{c.name}.x"][0] == start.x0 and got[f"{c.name}.y"][0] == start.y0, i
