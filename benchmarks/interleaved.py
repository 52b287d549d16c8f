"""The paper scenario's stepping loop of two checkouts, side by side on one machine, interleaved (BENCHMARKS.md run 6).

    git worktree add /tmp/old f1b924c
    python -c "import sys; sys.path.insert(0, '/tmp/old'); import fmus.build as b; b.build_all('/tmp/old/build-fmus')"
    python benchmarks/interleaved.py --old /tmp/old --old-fmus /tmp/old/build-fmus --new . --pairs 5 --json out.json

Each pair runs one process per checkout, old first, then new; each process imports its checkout's code only (checked),
warms both engines up and times the paper scenario (80 s) three times per engine with that checkout's own
``bench_paper`` (the median of the three is its figure).  The medians over the pairs and their ratio are printed,
with the machine.  A development tool, not part of the package (the checkout of 2026-12-14 has another module
layout: ``orchestration.bench``, which this finds too).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = """
import json, sys
tree, fmu_dir = sys.argv[1], sys.argv[2] or None
sys.path.insert(0, tree)
try:
    from orchestration.campaigns.bench import bench_paper
except ImportError:
    from orchestration.bench import bench_paper
import orchestration
assert orchestration.__file__.startswith(tree), orchestration.__file__
r = bench_paper(None, fmu_dir, repeats=3)
print(json.dumps({k: r[k] for k in ("fmpy_loop_s", "direct_loop_s", "fmpy_wall_s", "direct_wall_s")}))
"""


def one(tree: Path, fmu_dir: str | None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tree), fmu_dir or ""], capture_output=True, text=True,
                          env=env, timeout=1800)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: the benchmark failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--old", required=True, type=Path, help="the older checkout (a git worktree)")
    p.add_argument("--old-fmus", default=None, help="its FMUs (default: its own default folder)")
    p.add_argument("--new", required=True, type=Path, help="the newer checkout")
    p.add_argument("--new-fmus", default=None, help="its FMUs (default: its own default folder)")
    p.add_argument("--pairs", type=int, default=5)
    p.add_argument("--json", default=None, help="write the figures there")
    args = p.parse_args(argv)
    sys.path.insert(0, str(args.new.resolve()))
    from orchestration.campaigns.bench import machine

    host = machine()
    runs = {"old": [], "new": []}
    for i in range(args.pairs):
        for key, tree, fmus in (("old", args.old, args.old_fmus), ("new", args.new, args.new_fmus)):
            runs[key].append(one(tree.resolve(), fmus))
            print(f"pair {i + 1} {key}: fmpy loop {runs[key][-1]['fmpy_loop_s']:.3f} s, direct loop "
                  f"{runs[key][-1]['direct_loop_s']:.3f} s", flush=True)
    med = {k: {f: statistics.median(r[f] for r in v) for f in v[0]} for k, v in runs.items()}
    ratio = med["old"]["fmpy_loop_s"] / med["new"]["fmpy_loop_s"]
    ratio_direct = med["old"]["direct_loop_s"] / med["new"]["direct_loop_s"]
    print(f"medians over {args.pairs} pairs: fmpy loop {med['old']['fmpy_loop_s']:.3f} s -> {med['new']['fmpy_loop_s']:.3f} "
          f"s ({ratio:.2f} x), direct loop {med['old']['direct_loop_s']:.3f} s -> {med['new']['direct_loop_s']:.3f} s "
          f"({ratio_direct:.2f} x); machine {host['cpu']}, {host['cores']} cores, calibration {host['calibration_s']:.3f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": host, "runs": runs, "medians": med, "fmpy_loop_speedup": ratio,
                                               "direct_loop_speedup": ratio_direct}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
