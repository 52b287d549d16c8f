"""Per-step cost of one FMU through the project's FMPy wrapper, two builds side by side in one process (BENCHMARKS.md run 8):

    python benchmarks/fmi_step_micro.py OLD/MecanumPlant.fmu NEW/MecanumPlant.fmu

8 blocks of 5,000 steps, old and new alternating; the median us per step of each."""
import sys, time, statistics as st
import numpy as np
from orchestration.loop.fmu import FMUArchive, FMUComponent
def setup(path, name):
    a = FMUArchive(path); c = FMUComponent(a, name); c.instantiate(logging_on=False)
    md = a.md
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    c.setup(0.0); c.enter_initialization(); c.exit_initialization()
    c.bind_step(ins, outs)
    return c, len(ins)
comps = {k: setup(p, k) for k, p in (("old", sys.argv[1]), ("new", sys.argv[2]))}
N = 5000
res = {"old": [], "new": []}
t = {"old": 0.0, "new": 0.0}
for rep in range(8):
    for k in ("old", "new") if rep % 2 == 0 else ("new", "old"):
        c, n = comps[k]; u = np.zeros(n); h = 0.01
        t0 = time.perf_counter()
        for i in range(N):
            c.step(t[k], h, u); t[k] += h
        res[k].append((time.perf_counter() - t0) / N * 1e6)
for k in res: print(k, "us per step median", round(st.median(res[k]), 2), [round(x, 2) for x in res[k]])
