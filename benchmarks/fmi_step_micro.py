"""Per-step cost of one FMU through the project's FMPy wrapper, two builds side by side in one process
(BENCHMARKS.md run 8):

    python benchmarks/fmi_step_micro.py OLD/MecanumPlant.fmu NEW/MecanumPlant.fmu

Both are instantiated and initialised, then stepped in 8 blocks of 5,000 steps (old and new alternating, the order
swapped every block) with zero inputs; the median microseconds per step of each is printed, with every block's.
A development tool, not part of the package.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from orchestration.loop.fmu import FMUArchive, FMUComponent

#: Steps per block, blocks, and the communication step (s).
STEPS, BLOCKS, H = 5000, 8, 0.01


def ready(path: str, name: str) -> tuple[FMUComponent, int]:
    """An initialised instance of the FMU at ``path`` bound for stepping, and its number of inputs."""
    archive = FMUArchive(path)
    c = FMUComponent(archive, name)
    c.instantiate(logging_on=False)
    variables = archive.md.modelVariables
    inputs = [v.valueReference for v in variables if v.causality == "input"]
    outputs = [v.valueReference for v in variables if v.causality == "output" and v.type == "Real"]
    c.setup(0.0)
    c.enter_initialization()
    c.exit_initialization()
    c.bind_step(inputs, outputs)
    return c, len(inputs)


def main(old: str, new: str) -> None:
    comps = {"old": ready(old, "old"), "new": ready(new, "new")}
    times = {"old": [], "new": []}
    clock = {"old": 0.0, "new": 0.0}
    for block in range(BLOCKS):
        for key in ("old", "new") if block % 2 == 0 else ("new", "old"):
            c, n = comps[key]
            u = np.zeros(n)
            start = time.perf_counter()
            for _ in range(STEPS):
                c.step(clock[key], H, u)
                clock[key] += H
            times[key].append((time.perf_counter() - start) / STEPS * 1e6)
    for key, values in times.items():
        print(f"{key}: {statistics.median(values):.2f} us per step (blocks: {', '.join(f'{v:.2f}' for v in values)})")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
