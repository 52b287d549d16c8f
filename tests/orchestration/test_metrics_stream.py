"""The streaming metrics accumulator equals the whole-array computation (tests/orchestration/metrics_oracle.py,
mwmr_blocks.metrics on the complete record), whatever the chunking, and the record's decimation leaves the
metrics alone."""

import numpy as np
import pytest

from orchestration.loop.master import run
from orchestration.results.metrics import MetricsAccumulator, compute_metrics
from orchestration.systems.chains import followers
from orchestration.systems.scenarios import formation, paper
from tests.golden.regenerate import WALL_CLOCK

from .metrics_oracle import follower_metrics

#: this module's tests share its module-scoped fixture on one pytest-xdist worker
pytestmark = pytest.mark.xdist_group("test_metrics_stream")


def _close(a, b, path=""):
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert (np.isnan(a) and np.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=1e-15), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.fixture(scope="module")
def runs(archives):
    out = {}
    for name, system in (("paper", paper().with_overrides(stop_time=25.0)), ("formation", formation(2))):
        r = run(system.with_overrides(stop_time=25.0), engine="fmpy", archives=archives, progress=False)
        assert r.ok
        out[name] = r
    return out


@pytest.mark.parametrize("name", ["paper", "formation"])
@pytest.mark.parametrize("chunk", [1, 7, 1024, 100000])
def test_accumulator_equals_the_whole_array_oracle(runs, name, chunk):
    r = runs[name]
    oracle = [follower_metrics(r, f) for f in followers(r.system)]
    acc = MetricsAccumulator(r.system, r.columns, r.parameters)
    for i in range(0, len(r.data), chunk):
        acc.add(r.data[i:i + chunk])
    _close(acc.result(True)["followers"], oracle)


def test_master_metrics_are_those_of_every_step_whatever_is_kept(archives, tmp_path):
    system = paper().with_overrides(stop_time=5.0)
    full = run(system, engine="fmpy", archives=archives, progress=False)
    thin = run(system, engine="fmpy", archives=archives, progress=False, csv_path=tmp_path / "results.csv",
               output_every=10, keep_every=50)
    assert len(full.data) == 501 and len(thin.data) == 11
    _close(compute_metrics(thin)["followers"], compute_metrics(full)["followers"])
    rows = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)
    model = [0] + [1 + i for i, c in enumerate(full.columns) if c.split(".")[1] not in WALL_CLOCK]
    np.testing.assert_array_equal(rows[:, model], full.data[::10][:, model])  # exactly: repr round-trips
