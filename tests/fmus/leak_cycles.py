"""Run in a subprocess by test_native.py: instantiate/initialise/step/terminate/free cycles of one FMU.

    python -m tests.fmus.leak_cycles FMU_PATH CYCLES STEPS

Prints one JSON line: the resident set size (VmRSS, bytes) after each of the sample points in ``rss`` (every
:data:`EVERY` cycles, after a garbage collection), and whether ``sys.path`` was the same after the cycles.
"""

from __future__ import annotations

import gc
import json
import sys

from orchestration.loop.fmu import FMUArchive, FMUComponent

#: Cycles between two RSS samples.
EVERY = 10


def rss() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def main(path: str, cycles: int, steps: int) -> None:
    archive = FMUArchive(path)
    h = float(archive.md.defaultExperiment.stepSize)
    before = list(sys.path)
    samples = []
    try:
        for k in range(cycles):
            c = FMUComponent(archive, f"leak{k}")
            c.instantiate()
            c.setup(0.0)
            c.enter_initialization()
            c.exit_initialization()
            for i in range(steps):
                c.do_step(i * h, h)
            c.terminate()
            c.free()
            if (k + 1) % EVERY == 0:
                gc.collect()
                samples.append((k + 1, rss()))
        same = sys.path == before
    finally:
        archive.cleanup()
    print(json.dumps({"samples": samples, "sys_path_unchanged": same,
                      "added": [p for p in sys.path if p not in before]}))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
