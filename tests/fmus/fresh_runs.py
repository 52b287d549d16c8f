"""Run in a subprocess by test_native.py: many runs in one process, each with a fresh extraction of the FMUs (as the
API, a script's loop of runs or a sweep worker does), the folder removed after each.

    python -m tests.fmus.fresh_runs RUNS STEPS FMU_PATH...

Prints one JSON line: after each of the sample points (every :data:`EVERY` runs, after a garbage collection) the
resident set size (VmRSS, bytes) and how many copies of each FMU's binary the process has mapped; and whether, in the
last run (the first run's folder long gone), the modules of each FMU's private package that no run had imported
yet import from that run's folder.
"""

from __future__ import annotations

import gc
import json
import sys
from pathlib import Path

from orchestration.loop.fmu import FMUArchive, FMUComponent

from .leak_cycles import rss

#: Runs between two samples.
EVERY = 10


def mapped_copies(names) -> dict[str, int]:
    """How many distinct files named <Model>.so the process has mapped (each extraction is another file)."""
    files = {n: set() for n in names}
    with open("/proc/self/maps") as fh:
        for line in fh:
            parts = line.split(maxsplit=5)
            if len(parts) == 6:
                for n in names:
                    if parts[5].rstrip().replace(" (deleted)", "").endswith(f"/{n}.so"):
                        files[n].add(parts[5].strip())
    return {n: len(f) for n, f in files.items()}


def main(runs: int, steps: int, paths: list[str]) -> None:
    names = [Path(p).stem for p in paths]
    samples, late = [], {}
    for k in range(runs + 1):  # (the last one, after the samples: the late imports)
        archives = [FMUArchive(p) for p in paths]
        try:
            for a in archives:
                c = FMUComponent(a, f"run{k}")
                c.instantiate()
                c.setup(0.0)
                c.enter_initialization()
                c.exit_initialization()
                h = float(a.md.defaultExperiment.stepSize)
                for i in range(steps):
                    c.do_step(i * h, h)
                c.terminate()
                if k == runs:
                    late.update(late_imports(a))
                c.free()
        finally:
            for a in archives:
                a.cleanup()
        if (k + 1) % EVERY == 0 and k < runs:
            gc.collect()
            samples.append((k + 1, rss(), mapped_copies(names)))
    print(json.dumps({"samples": samples, "late_imports": late}))


def late_imports(archive) -> dict[str, list[str]]:
    """Import the modules of the FMU's private package that are not imported yet; the names, per FMU."""
    import importlib

    info = json.loads((Path(archive.unzip_dir) / "resources" / "mwmr_build.json").read_text())
    package = info["package"]
    blocks = Path(archive.unzip_dir) / "resources" / package / "mwmr_blocks"
    todo = [f"{package}.mwmr_blocks.{p.stem}" for p in blocks.glob("*.py") if p.stem != "__init__"]
    todo = [m for m in todo if m not in sys.modules]
    for m in todo:
        importlib.import_module(m)
    return {info["model"]: todo}


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:])
