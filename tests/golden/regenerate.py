"""Regenerate the golden regression data of the paper scenario (one CSV per controller).

    python -m tests.golden.regenerate

Runs the built-in ``paper`` scenario for :data:`STOP_TIME` s with each controller through the FMU engine
and keeps every :data:`EVERY`-th communication point (every 0.1 s) of every recorded column except the
wall-clock ones (:data:`WALL_CLOCK`).  A deliberate change of numbers regenerates these files, and the
commit that does so says why the numbers moved; speed or structure changes must leave them untouched.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from orchestration.loop.master import run
from orchestration.paper.values import CONTROLLERS
from orchestration.systems.scenarios import resolve
from tests.helpers import EXCLUDED

HERE = Path(__file__).resolve().parent
#: Simulated time of each golden run, s.
STOP_TIME = 10.0
#: Keep every EVERY-th communication point (h = 0.01 s: every 0.1 s).
EVERY = 10
#: Columns that are wall-clock measurements, not functions of the model (the tests' one list of them).
WALL_CLOCK = EXCLUDED


def path(controller: str) -> Path:
    return HERE / f"paper-{controller}.csv"


def system(controller: str):
    return resolve("paper").with_overrides(stop_time=STOP_TIME,
                                           parameters_by_fmu={"WheelController": {"controller": controller}})


def select(result) -> tuple[list[str], np.ndarray]:
    """The golden columns (time first) and rows of a run."""
    keep = [i for i, c in enumerate(result.columns) if c.split(".", 1)[1] not in WALL_CLOCK]
    return ["time"] + [result.columns[i] for i in keep], result.data[::EVERY][:, [0] + [1 + i for i in keep]]


def read(controller: str) -> tuple[list[str], np.ndarray]:
    with open(path(controller), newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def main(fmu_dir: str | None = None) -> int:
    for c in CONTROLLERS:
        result = run(system(c), engine="fmpy", **({"fmu_dir": fmu_dir} if fmu_dir else {}), progress=False)
        if not result.ok:
            print(f"{c}: run failed: {result.status}", file=sys.stderr)
            return 1
        header, data = select(result)
        tmp = path(c).with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows([repr(float(x)) for x in row] for row in data)
        tmp.replace(path(c))
        print(f"wrote {path(c)} ({len(data)} rows x {len(header)} columns)")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
