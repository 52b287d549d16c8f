"""``mwmr bench``: MPC solve speed per QP back end, co-simulation overhead, scaling with followers.

Everything is measured side by side in one run on this machine; the figures are medians and 99th
percentiles over repeats.  Nothing here asserts a time: the test suite runs ``--quick`` as a smoke test.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import shutil
import time
from pathlib import Path

import numpy as np

from mwmr_blocks.mpc import FormationMPC, build_problem, constant_data
from mwmr_blocks.params import MPCParams
from mwmr_blocks.qp import bench_variants
from mwmr_blocks.qp import make_backend as mk

#: Back ends measured, from the registry (:func:`mwmr_blocks.qp.bench_variants`): each back end, the cvxpy reference
#: as ``cvxpy-osqp`` and ``cvxpy-clarabel`` (either solver).
BACKENDS = tuple(bench_variants())
SIZES = (1, 4, 16, 64)
QUICK_SIZES = (1, 4)
SCALING = (1, 2, 4, 8, 16, 32)
QUICK_SCALING = (1, 2, 4)
#: Followers of the real-time benchmark (formation scenario, h = 0.01 s, both engines side by side).
FOLLOWERS = (1, 8, 32, 64, 128)
QUICK_FOLLOWERS = (1, 8)
#: Worker processes of the split followers runs (``followers.<n>.rtf.fmpy_2proc``).
SPLIT_PROCESSES = 2
#: Simulated time of each followers run, s.
FOLLOWERS_STOP = 5.0
QUICK_FOLLOWERS_STOP = 0.5
#: Simulated time of each scaling run, s (the full paper scenario is 80 s).
SCALING_STOP = 10.0
QUICK_SCALING_STOP = 1.0
QUICK_PAPER_STOP = 5.0
#: QPs of the paper's sequence each back end solves in ``--quick`` (a smoke test of the bench, not a measurement).
QUICK_QPS = 10
#: Repeats of the paper scenario per engine (medians are reported).
PAPER_REPEATS = 5
#: QPs measured per size (the first ones of the paper sequence): the large stacked problems are slow in
#: the reference back ends, so they are timed on fewer samples (their p99 is then close to their max).
SAMPLES_PER_SIZE = {1: None, 4: None, 16: 200, 64: 50}


def make_backend(name: str):
    """The back end of benchmark row ``name`` (:data:`BACKENDS`)."""
    backend, kwargs = bench_variants()[name]
    return mk(backend, **kwargs)


def paper_qp_sequence(stop_time: float | None = None) -> list[tuple]:
    """(formation state, u(k-1), leader velocity) of every MPC sample of the paper scenario (direct engine)."""
    from orchestration.loop.master import run
    from orchestration.systems.chains import sampled
    from orchestration.systems.scenarios import paper

    system = paper()
    if stop_time is not None:
        system = system.with_overrides(stop_time=stop_time)
    r = run(system, engine="direct", progress=False)
    ratio = system.ratio(system.component("mpc1"))  # base steps per MPC sample (Ts / h)
    rows = range(0, len(r.time) - 1, ratio)
    x = np.column_stack([sampled(r, f"mpc1.{v}") for v in ("lx", "ly", "theta_e")])
    u = np.column_stack([sampled(r, f"mpc1.u{i}") for i in (1, 2, 3)])
    v = np.column_stack([r[f"leader.{c}"] for c in ("vx", "vy", "omega")])
    seq = []
    for k in rows:
        u_prev = u[k - ratio] if k >= ratio else np.zeros(3)
        seq.append((x[k], u_prev, v[k]))
    return seq


def _stats(samples_s: list[float]) -> dict:
    us = np.asarray(samples_s) * 1e6
    return {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "count": int(len(us))}


def bench_mpc(sequence, backends=BACKENDS, sizes=SIZES, seed: int = 0) -> dict:
    """MPC step time (QP build + solve, warm-started along the sequence) per back end and size.

    Size n: the stacked problem (17) of n followers (``stacked``) and n per-follower problems
    (``separate``); follower 1 is the paper's follower, the others it with seeded perturbations of its state
    (before 2026-12-15 follower 1 was perturbed too: OSQP then needs about 50 ADMM iterations per QP instead of
    25, as a state that does not lie on the paper's trajectory makes the warm start worse)."""
    params = MPCParams()
    rng = np.random.default_rng(seed)
    out: dict = {}
    for name in backends:
        out[name] = {}
        for n in sizes:
            pert = rng.normal(scale=0.01, size=(n, 3))
            pert[0] = 0.0  # follower 1 is the paper's follower (so n = 1 times the paper's own QPs)
            stacked_b = make_backend(name)
            single = FormationMPC(params, backend=make_backend(name))  # one follower's QP as the block solves it
            constants = constant_data(params, n)
            t_stacked, t_sep, t_solver = [], [], []
            warm_s = (np.zeros(0), np.zeros(0))
            warm = [(np.zeros(0), np.zeros(0))] * n
            limit = SAMPLES_PER_SIZE.get(n)
            # warm-up, untimed: the first solve sets the solver up (and imports it); the timed sequence then
            # starts cold again, as the paper's first sample does
            x, u_prev, v_l = sequence[0]
            stacked_b.solve(build_problem(params, np.tile(x, n), np.tile(u_prev, n), v_l, n, constants), *warm_s)
            single.solve_qp(x, u_prev, v_l, *warm[0])
            for x, u_prev, v_l in sequence[:limit]:
                xs = (x[None, :] + pert).reshape(-1)
                us = np.tile(u_prev, n)
                t0 = time.perf_counter()
                res = stacked_b.solve(build_problem(params, xs, us, v_l, n, constants), *warm_s)
                t_stacked.append(time.perf_counter() - t0)
                t_solver.append(res.solver_time)
                warm_s = (res.primal, res.dual)
                t0 = time.perf_counter()
                for i in range(n):
                    res = single.solve_qp(xs[3 * i:3 * i + 3], u_prev, v_l, *warm[i])
                    warm[i] = (res.primal, res.dual)
                t_sep.append(time.perf_counter() - t0)
            entry = {**_stats(t_stacked), "separate": _stats(t_sep)}
            if all(np.isfinite(t_solver)):  # the solver's own solve call within the same steps (osqp, daqp)
                entry["solve_only_median"] = float(np.median(t_solver) * 1e6)
                entry["step_over_solve"] = entry["median"] / entry["solve_only_median"]
            out[name][str(n)] = entry
    # ratio to cvxpy (the OSQP-backed cvxpy reference), side by side
    ref = out.get("cvxpy-osqp") or out.get("cvxpy-clarabel")
    if ref:
        for name in out:
            for n in out[name]:
                out[name][n]["speedup_vs_cvxpy"] = ref[n]["median"] / out[name][n]["median"]
    return out


#: Steps each block is replayed in the kernel benchmark (20 s of the paper scenario at h = 0.01 s), and the timed
#: repeats of the replay (medians are reported).
KERNEL_STEPS = 2000
QUICK_KERNEL_STEPS = 200
KERNEL_REPEATS = 7


def kernel_replay(steps: int = KERNEL_STEPS) -> dict:
    """Each flat-state block of the paper scenario (leader, plant, ESO-ASMC controller) with the inputs it saw in a
    direct run (the recorded columns at each step's start), its reference kernel
    (:mod:`orchestration.campaigns.kernels`), and the step size: name -> (block, kernel, inputs, h)."""
    from fmus.models import model
    from orchestration.campaigns.kernels import eso_asmc_kernel, leader_kernel, plant_kernel
    from orchestration.loop.master import run
    from orchestration.systems.scenarios import paper

    system = paper()
    h = system.step
    system = system.with_overrides(stop_time=system.start_time + steps * h)
    r = run(system, engine="direct", progress=False)
    col = lambda name: np.asarray(r[name], dtype=float)[:steps].tolist()  # noqa: E731
    blocks = {c.fmu: model(c.fmu).block_from_values(dict(c.parameters)) for c in system.components}
    tau = list(zip(*(col(f"ctrl1.tau{i}") for i in range(1, 5))))
    ctrl_in = list(zip(*(col(f"mpc1.w_d{i}") for i in range(1, 5)), *(col(f"mpc1.w_d_dot{i}") for i in range(1, 5)),
                       *(col(f"plant1.w{i}") for i in range(1, 5))))
    return {"leader": (blocks["MecanumLeader"], leader_kernel, [()] * steps, h),
            "plant": (blocks["MecanumPlant"], plant_kernel, [list(u) for u in tau], h),
            "controller": (blocks["WheelController"], eso_asmc_kernel, [list(u) for u in ctrl_in], h)}


def bench_kernels(steps: int = KERNEL_STEPS, repeats: int = KERNEL_REPEATS) -> dict:
    """Each block's ``step_values`` against its reference kernel on the same replayed inputs, alternating
    (median microseconds per step over ``repeats`` replays each, after one untimed replay of each), and whether
    the two agree bit for bit on every output of every step."""
    out = {}
    for name, (block, make_kernel, inputs, h) in kernel_replay(steps).items():
        state0, kernel = make_kernel(block)
        times = [t * h for t in range(len(inputs))]

        def replay_block():
            state, outs = block.initial_state(), []
            for t, u in zip(times, inputs):
                state, values, _ = block.step_values(t, state, u, h)
                outs.append(values)
            return outs

        def replay_kernel():
            state, outs = state0, []
            for t, u in zip(times, inputs):
                state, values = kernel(t, state, u, h)
                outs.append(values)
            return outs

        identical = [list(a) for a in replay_block()] == [list(b) for b in replay_kernel()]  # (also the warm-up)
        t_block, t_kernel = [], []
        for _ in range(repeats):
            for f, acc in ((replay_block, t_block), (replay_kernel, t_kernel)):
                t0 = time.perf_counter()
                f()
                acc.append((time.perf_counter() - t0) / len(inputs) * 1e6)
        b, k = float(np.median(t_block)), float(np.median(t_kernel))
        out[name] = {"step_values_us": b, "kernel_us": k, "ratio": b / k, "bit_identical": identical,
                     "steps": len(inputs)}
    return out


#: Simulated seconds of the untimed warm-up run of each engine before the paper scenario is timed (ten MPC samples).
WARMUP_S = 1.0


def bench_paper(stop_time: float | None = None, fmu_dir=None, repeats: int = 1) -> dict:
    """The paper scenario with the FMU and the direct engine, side by side, and where the time goes."""
    from orchestration.loop.master import prepare_archives, run
    from orchestration.systems.scenarios import paper

    system = paper() if stop_time is None else paper().with_overrides(stop_time=stop_time)
    ratio = system.ratio(system.component("mpc1"))  # base steps per MPC sample (Ts / h)
    archives = prepare_archives(system, fmu_dir)
    try:
        # warm-up, untimed: the first run of a process imports scipy.sparse and sets OSQP up at its first MPC
        # sample, inside the stepping loop; whichever engine ran first would be charged with it
        warm = system.with_overrides(stop_time=system.start_time + WARMUP_S)
        for engine in ("fmpy", "direct"):
            run(warm, engine=engine, archives=archives if engine == "fmpy" else None, progress=False)
        walls = {"fmpy": [], "direct": []}
        loops = {"fmpy": [], "direct": []}
        for _ in range(repeats):
            for engine in ("fmpy", "direct"):
                r = run(system, engine=engine, archives=archives if engine == "fmpy" else None, progress=False)
                if not r.ok:
                    raise RuntimeError(f"benchmark run failed: {r.status}")
                walls[engine].append(r.wall_time)
                loops[engine].append(r.loop_time)
                if engine == "fmpy":
                    last_fmpy = r
                if engine == "direct":
                    # the MPC's value of sample k is recorded one MPC step later: rows ratio, 2 ratio, ...
                    qp_time = float(np.sum(r["mpc1.qp_solve_time"][ratio::ratio]))
        bookkeeping = bookkeeping_replay(system, last_fmpy, archives)
    finally:
        for a in archives.values():
            a.cleanup()
    fmpy_wall, direct_wall = float(np.median(walls["fmpy"])), float(np.median(walls["direct"]))
    sim = system.stop_time - system.start_time
    return {
        "bookkeeping_s": bookkeeping,
        "bookkeeping_share": bookkeeping / float(np.median(loops["fmpy"])),
        "component_steps": component_steps(system),
        "fmpy_loop_s": float(np.median(loops["fmpy"])),
        "direct_loop_s": float(np.median(loops["direct"])),
        "repeats": repeats,
        "fmpy_wall_s_all": walls["fmpy"],
        "direct_wall_s_all": walls["direct"],
        "simulated_s": sim,
        "fmpy_wall_s": fmpy_wall,
        "direct_wall_s": direct_wall,
        "ratio": fmpy_wall / direct_wall,
        "rtf": sim / fmpy_wall,
        "rtf_direct": sim / direct_wall,
        "profile_s": {
            "fmi_calls": fmpy_wall - direct_wall,
            "qp_build_and_solve": qp_time,
            "block_math_and_master": direct_wall - qp_time,
        },
    }


def bookkeeping_replay(system, result, archives=None) -> float:
    """Seconds the master loop's bookkeeping takes over a run, measured apart: the calls the loop makes besides
    the engine's step at every communication point (the interruption check, the record with its metrics
    accumulator, the divergence monitor, the progress bar, :func:`orchestration.loop.master.run`) replayed, with
    fresh objects of the same kind, on the run's own rows (kept every row), in the loop's order."""
    from orchestration import interrupt
    from orchestration.loop.divergence import Monitor
    from orchestration.loop.master import PROGRESS_EVERY
    from orchestration.loop.progress import Progress
    from orchestration.results.metrics import MetricsAccumulator
    from orchestration.results.record import Record

    rows = np.asarray(result.data)[:, 1:]
    parameters = {c.name: dict(c.parameters) for c in system.components}
    columns = list(result.columns)
    acc = MetricsAccumulator(result.system, columns, parameters)
    record = Record(columns, accumulator=acc)
    # the monitor as the run's engine sets it up (the columns it checks for finiteness at every point)
    from orchestration.loop.engines import make_engine

    engine = make_engine(result.engine, system, archives=archives if result.engine == "fmpy" else None)
    try:
        engine.open()
        finite_idx, alarm = getattr(engine, "finite_idx", None), getattr(engine, "alarm", None)
    finally:
        engine.close()
    monitor = Monitor(result.system, columns, result.system.divergence, finite_idx, alarm)
    t0, h, n = system.start_time, system.step, len(rows) - 1
    record.append(t0, rows[0].copy())
    monitor.start(t0, rows[0])
    bar = Progress(n, system.name, "step", False)
    append, check, pending = record.append, monitor.check, interrupt.pending
    values = np.empty(rows.shape[1])  # the engine's vector, which the loop hands on (the record copies it)
    start = time.perf_counter()
    for k in range(n):
        if pending() is not None:  # pragma: no cover - no signal in a benchmark
            break
        values[:] = rows[k + 1]
        t_next = t0 + (k + 1) * h
        append(t_next, values)
        check(k + 1, t_next, values)
        if k % PROGRESS_EVERY == 0:
            bar.update(min(PROGRESS_EVERY, n - k))
    elapsed = time.perf_counter() - start
    bar.close()
    record.close()
    acc.result(True)
    copy_cost = _copy_cost(rows)
    return elapsed - copy_cost


def _copy_cost(rows: np.ndarray) -> float:
    """Seconds of the replay's own row copies (which the real loop does not make), measured the same way."""
    values = np.empty(rows.shape[1])
    start = time.perf_counter()
    for k in range(len(rows) - 1):
        values[:] = rows[k + 1]
    return time.perf_counter() - start


def component_steps(system) -> int:
    """Component steps of a run of ``system``: each component steps every ``r``-th base step."""
    return sum(system.n_steps // system.ratio(c) for c in system.components)


def fmi_overhead_us(paper: dict) -> float:
    """What the FMU engine adds per component step over the direct engine, microseconds: the difference of
    the two stepping loops' medians over the component steps (the same blocks compute in both)."""
    return (paper["fmpy_loop_s"] - paper["direct_loop_s"]) / paper["component_steps"] * 1e6


def formation_runs(ns, stop_time: float, engines=("fmpy",), fmu_dir=None, **run_options):
    """Yield ``(n, engine, result)`` of the formation scenario with ``n`` followers for every ``n`` of ``ns`` and
    every engine, one set of extracted FMUs for all; a failed run raises (a benchmark of a failure means
    nothing)."""
    from orchestration.loop.master import prepare_archives, run
    from orchestration.systems.scenarios import formation

    archives = prepare_archives(formation(1), fmu_dir)
    try:
        for engine in engines:  # warm-up, untimed: imports and the first set-up of OSQP, outside the timed runs
            run(formation(1).with_overrides(stop_time=WARMUP_S), engine=engine,
                archives=archives if engine == "fmpy" else None, progress=False)
        for n in ns:
            system = formation(n).with_overrides(stop_time=stop_time)
            for engine in engines:
                r = run(system, engine=engine, archives=archives if engine == "fmpy" else None, progress=False,
                        **run_options)
                if not r.ok:
                    raise RuntimeError(f"formation run n={n} ({engine}) failed: {r.status}")
                yield n, engine, r
    finally:
        for a in archives.values():
            a.cleanup()


def bench_followers(ns=FOLLOWERS, stop_time: float = FOLLOWERS_STOP, fmu_dir=None) -> dict:
    """The formation scenario (h = 0.01 s) with n followers through both engines, side by side: the real-time
    factor of the stepping loop (simulated time / loop wall time; loading and initialising n x 3 + 1
    components is reported apart as ``setup_s``)."""
    from orchestration.loop.master import run
    from orchestration.systems.scenarios import PAPER_STEP, formation

    keep = int(round(stop_time / PAPER_STEP))
    out: dict = {}
    for n, engine, r in formation_runs(ns, stop_time, ("fmpy", "direct"), fmu_dir, keep_every=keep):
        entry = out.setdefault(str(n), {"rtf": {}, "loop_s": {}, "setup_s": {}})
        entry["rtf"][engine] = stop_time / r.loop_time
        entry["loop_s"][engine] = r.loop_time
        entry["setup_s"][engine] = r.wall_time - r.loop_time
    # the followers over two worker processes, each with its own leader (the loop: the slower worker's; one
    # follower makes one worker)
    for n in ns:
        r = run(formation(n).with_overrides(stop_time=stop_time), engine="fmpy", fmu_dir=fmu_dir, progress=False,
                keep_every=keep, processes=SPLIT_PROCESSES)
        if not r.ok:
            raise RuntimeError(f"formation run n={n} (fmpy, {SPLIT_PROCESSES} processes) failed: {r.status}")
        entry = out[str(n)]
        key = f"fmpy_{SPLIT_PROCESSES}proc"
        entry["rtf"][key] = stop_time / r.loop_time
        entry["loop_s"][key] = r.loop_time
        entry["setup_s"][key] = r.wall_time - r.loop_time
    return out


def bench_scaling(ns=SCALING, stop_time: float = SCALING_STOP, fmu_dir=None) -> dict:
    """The formation scenario with n followers (FMU engine): wall time per simulated second."""
    out = {str(n): {"wall_s": r.wall_time, "wall_per_sim_s": r.wall_time / stop_time}
           for n, _, r in formation_runs(ns, stop_time, fmu_dir=fmu_dir)}
    n = np.array([int(k) for k in out])
    w = np.array([v["wall_per_sim_s"] for v in out.values()])
    slope, intercept = np.polyfit(n, w, 1)
    pred = slope * n + intercept
    r2 = 1 - np.sum((w - pred) ** 2) / max(np.sum((w - w.mean()) ** 2), 1e-300)
    fit = {"per_follower_s_per_sim_s": float(slope), "intercept_s_per_sim_s": float(intercept), "r2": float(r2)}
    return out, fit


#: The calibration loop's size and repeats (``machine()["calibration_s"]``, the median of the repeats).
CALIBRATION_N = 1_000_000
CALIBRATION_REPEATS = 5


def calibration_s() -> float:
    """Seconds of a fixed plain-Python loop (a sum of ``CALIBRATION_N`` float products), the median of
    :data:`CALIBRATION_REPEATS`: a figure of this machine's speed for Python code, recorded beside every benchmark
    so that runs on other machines (or the same machine under load) can be compared."""
    times = []
    for _ in range(CALIBRATION_REPEATS):
        t0 = time.perf_counter()
        acc = 0.0
        for i in range(CALIBRATION_N):
            acc += i * 0.5
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def machine() -> dict:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from orchestration.results.files import versions

    from mwmr_blocks import condense

    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
            "calibration_s": calibration_s(), "calibration_loop": f"sum of {CALIBRATION_N} float products in Python",
            "mpc_condensing": "compiled" if condense.library() is not None else f"numpy ({condense.UNAVAILABLE})",
            "versions": versions()}


def bench(quick: bool = False, fmu_dir=None, backends=BACKENDS) -> dict:
    host = machine()  # (its calibration loop first, on the idle machine)
    # the co-simulation figures first, while the machine is fresh (on a shared VM, minutes of solver
    # benchmarks measurably slow what follows), each engine alternating with the other over repeats
    paper = bench_paper(QUICK_PAPER_STOP if quick else None, fmu_dir, repeats=1 if quick else PAPER_REPEATS)
    kernels = bench_kernels(QUICK_KERNEL_STEPS if quick else KERNEL_STEPS, 1 if quick else KERNEL_REPEATS)
    scaling, fit = bench_scaling(QUICK_SCALING if quick else SCALING, QUICK_SCALING_STOP if quick else SCALING_STOP,
                                 fmu_dir)
    followers = bench_followers(QUICK_FOLLOWERS if quick else FOLLOWERS,
                                QUICK_FOLLOWERS_STOP if quick else FOLLOWERS_STOP, fmu_dir)
    seq = paper_qp_sequence(stop_time=QUICK_PAPER_STOP if quick else None)
    mpc = bench_mpc(seq[:QUICK_QPS] if quick else seq, backends, QUICK_SIZES if quick else SIZES)
    return {"machine": host, "quick": quick, "mpc_step_us": mpc, "paper": paper, "kernels": kernels,
            "fmi_overhead_us_per_component_step": fmi_overhead_us(paper), "followers": followers,
            "scaling": scaling, "scaling_fit": fit}


def format_table(res: dict) -> str:
    lines = [machine_line(res["machine"]), "",
             "MPC step (QP build + solve), microseconds; stacked = one QP of n followers, separate = n QPs; solve = the "
             "solver's own call in the same steps",
             f"{'backend':16s} {'n':>3s} {'median':>10s} {'p99':>10s} {'sep. median':>12s} {'x vs cvxpy':>10s} "
             f"{'solve':>8s} {'step/solve':>10s}"]
    for name, by_n in res["mpc_step_us"].items():
        for n, s in by_n.items():
            lines.append(f"{name:16s} {n:>3s} {s['median']:10.1f} {s['p99']:10.1f} {s['separate']['median']:12.1f} "
                         f"{s.get('speedup_vs_cvxpy', float('nan')):10.1f} {s.get('solve_only_median', float('nan')):8.1f}"
                         f" {s.get('step_over_solve', float('nan')):10.2f}")
    lines += ["", "block step_values against its reference kernel (orchestration.campaigns.kernels), us per step"]
    for name, k in res["kernels"].items():
        lines.append(f"  {name:10s} {k['step_values_us']:7.2f} / {k['kernel_us']:7.2f} = {k['ratio']:.2f}"
                     f"{'' if k['bit_identical'] else '  (NOT bit-identical)'}")
    p = res["paper"]
    lines += ["", f"paper scenario ({p['simulated_s']:g} s simulated): fmpy {p['fmpy_wall_s']:.2f} s, direct "
              f"{p['direct_wall_s']:.2f} s, ratio {p['ratio']:.2f}, real-time factor {p['rtf']:.1f} (direct "
              f"{p['rtf_direct']:.1f})",
              "  where the time goes: " + ", ".join(f"{k} {v:.2f} s" for k, v in p["profile_s"].items()),
              f"  FMI overhead: {res['fmi_overhead_us_per_component_step']:.2f} us per component step "
              f"({p['component_steps']} component steps; stepping loops fmpy {p['fmpy_loop_s']:.3f} s, direct "
              f"{p['direct_loop_s']:.3f} s)",
              f"  loop bookkeeping (monitor, record, metrics, progress, interruption): {p['bookkeeping_s']:.3f} s, "
              f"{100 * p['bookkeeping_share']:.1f} % of the fmpy stepping loop", "",
              "followers (formation, h = 0.01 s): n -> real-time factor of the stepping loop, fmpy / direct / fmpy in "
              f"{SPLIT_PROCESSES} processes"]
    for n, s in res["followers"].items():
        split_rtf = s["rtf"].get(f"fmpy_{SPLIT_PROCESSES}proc", float("nan"))
        lines.append(f"  {n:>3s}: {s['rtf']['fmpy']:8.2f} / {s['rtf']['direct']:8.2f} / {split_rtf:8.2f}   (setup "
                     f"{s['setup_s']['fmpy']:.1f} s / {s['setup_s']['direct']:.1f} s)")
    lines += ["", "scaling (formation, FMU engine): n -> wall per simulated second"]
    for n, s in res["scaling"].items():
        lines.append(f"  {n:>3s}: {s['wall_per_sim_s']:.4f} s/s")
    f = res["scaling_fit"]
    lines.append(f"  linear fit: {f['per_follower_s_per_sim_s']:.4f} s/s per follower + {f['intercept_s_per_sim_s']:.4f}"
                 f" s/s, R^2 = {f['r2']:.4f}")
    return "\n".join(lines)


#: Simulated lengths of the long-run benchmark (``mwmr bench --long``), s: the paper's 80 s, 1 h and 10 h.
LONG_RUNS = (80.0, 3600.0, 36000.0)
QUICK_LONG_RUNS = (8.0, 80.0)
#: The cost of writing results.csv is measured (two more runs) up to this simulated length, s.
WRITE_COST_MAX_STOP = 3600.0
_PEAK_RSS_CHILD = ("import json, resource, sys, time; from orchestration.cli import main; t = time.perf_counter(); "
                   "code = main(sys.argv[1:]); print(json.dumps({'exit': code, 'wall_s': time.perf_counter() - t, "
                   "'peak_rss_bytes': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))")
#: The master alone, with or without results.csv streamed (the same rows kept in memory either way).
_RUN_CHILD = ("import json, sys; from pathlib import Path; from orchestration.cli import _keep_every; "
              "from orchestration.loop.master import run; from orchestration.systems.scenarios import paper; "
              "s = paper().with_overrides(stop_time=float(sys.argv[1])); csv = sys.argv[3] or None; "
              "r = run(s, fmu_dir=sys.argv[2], progress=False, csv_path=Path(csv) if csv else None, "
              "keep_every=_keep_every(s, 1)); print(json.dumps({'ok': r.ok, 'wall_s': r.wall_time}))")


def _child(code: str, args: list[str]) -> dict:
    """``code`` in a fresh Python process with ``args``; its last line of output, as JSON."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)
    try:
        return json.loads(proc.stdout.splitlines()[-1])
    except (IndexError, ValueError):
        return {"exit": proc.returncode, "error": proc.stderr[-500:]}


def bench_long_runs(stops=LONG_RUNS, fmu_dir=None, out_dir: Path | str | None = None) -> dict:
    """The paper scenario through the FMUs for each simulated length: wall time and peak RSS of ``mwmr run``
    (results.csv streamed at every step, metrics, figures), and the master alone with and without results.csv
    streamed (the difference is what writing costs in wall time; its writer is a second process)."""
    import tempfile

    from fmus.build import ensure_built, resolve_fmu_dir

    fmu_dir = str(resolve_fmu_dir(fmu_dir))
    ensure_built(fmu_dir)
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="mwmr-long-", dir=out_dir) as tmp:
        for stop in stops:
            cli = _child(_PEAK_RSS_CHILD, ["run", "paper", "--stop-time", repr(stop), "--fmu-dir", fmu_dir, "--quiet",
                                           "--out", f"{tmp}/cli"])
            csv = f"{tmp}/cli/results.csv"
            csv_mb = os.path.getsize(csv) / 2**20 if os.path.exists(csv) else 0.0
            shutil.rmtree(f"{tmp}/cli", ignore_errors=True)
            compare = stop <= WRITE_COST_MAX_STOP
            with_csv = _child(_RUN_CHILD, [repr(stop), fmu_dir, f"{tmp}/results.csv"]) if compare else {}
            without = _child(_RUN_CHILD, [repr(stop), fmu_dir, ""]) if compare else {}
            Path(f"{tmp}/results.csv").unlink(missing_ok=True)
            v = {"wall_s": cli.get("wall_s"), "peak_rss_mb": cli.get("peak_rss_bytes", 0) / 2**20, "csv_mb": csv_mb,
                 "exit": cli.get("exit"), "run_wall_s_with_csv": with_csv.get("wall_s"),
                 "run_wall_s_without_csv": without.get("wall_s")}
            if with_csv.get("wall_s") and without.get("wall_s"):
                v["csv_share_of_wall"] = (with_csv["wall_s"] - without["wall_s"]) / without["wall_s"]
            out[f"{stop:g}"] = v
    first = out[f"{stops[0]:g}"]["peak_rss_mb"]
    for v in out.values():
        v["peak_rss_ratio_to_first"] = v["peak_rss_mb"] / first if first else None
    return out


#: The throughput benchmark: cases (paired draws of the robustness study's quantities) and their stop time, s.
SWEEP_CASES, SWEEP_STOP = 40, 20.0
QUICK_SWEEP_CASES, QUICK_SWEEP_STOP = 4, 1.0


def bench_sweep(n_cases: int, stop_time: float, fmu_dir=None, workers=(1, 2)) -> dict:
    """Sweep throughput: the same ``n_cases`` cases (FMU engine) run one after the other in this process, then
    through a dask scheduler with each number of ``workers`` (a LocalCluster, as ``mwmr sweep`` makes; an external
    scheduler's workers run the same ``run_case``), timed from the first submission to the last row written:
    cases per second, per worker, and the scheduler's overhead ``1 - (rate per worker) / (one-process rate)``
    (with as many workers as cores it includes their sharing of the cores with the scheduler and the client)."""
    import dataclasses
    import tempfile

    from fmus.build import ensure_built, resolve_fmu_dir

    from .sweep import expand, run_case, spec_from_dict, sweep

    spec_data = {"sweep": {"name": "bench", "base": "paper", "samples": n_cases, "seed": 1, "engine": "fmpy",
                           "stop_time": stop_time},
                 "vary": {"mass_scale": {"uniform": [0.8, 1.2]}, "disturbance_scale": {"uniform": [0.5, 2.0]}}}
    spec = spec_from_dict(spec_data, "<bench>")
    folder = str(resolve_fmu_dir(fmu_dir).resolve())
    ensure_built(folder)
    cases = list(expand(spec))
    run_case(dataclasses.asdict(spec), cases[0], folder)  # warm-up: imports, the FMUs' first extraction
    start = time.perf_counter()
    rows = [run_case(dataclasses.asdict(spec), c, folder) for c in cases]
    one = len(rows) / (time.perf_counter() - start)
    out = {"cases": len(cases), "stop_time_s": stop_time, "cases_per_s": {"one_process": one},
           "cases_per_s_per_worker": {}, "scheduler_overhead": {}}
    from dask.distributed import LocalCluster

    for w in workers:
        # a running cluster, given by address as --scheduler gives one; its workers warmed up by a first sweep (a
        # cold worker's first case imports the packages and loads the FMUs: seconds, once per worker); then the
        # cases timed from the first submission to the last row written (no report at the end)
        with tempfile.TemporaryDirectory(prefix="mwmr-bench-sweep-") as tmp, \
                LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0",
                             local_directory=tmp, silence_logs=logging.CRITICAL) as cluster:
            warm = dataclasses.replace(spec, seed=spec.seed + 1, samples=w)  # other cases: nothing to resume
            sweep(warm, Path(tmp) / "warm", scheduler=cluster.scheduler_address, fmu_dir=folder, progress=False,
                  report=False)
            res = sweep(spec, Path(tmp) / "s", scheduler=cluster.scheduler_address, fmu_dir=folder, progress=False,
                        report=False)
            rate = res["cases"] / res["cases_wall_time_s"]
        out["cases_per_s"][f"{w}_workers"] = rate
        out["cases_per_s_per_worker"][str(w)] = rate / w
        out["scheduler_overhead"][str(w)] = 1 - rate / w / one
    return out


def machine_line(m: dict) -> str:
    """The machine of a benchmark, one line (printed above every table)."""
    return (f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}; calibration loop {m['calibration_s']:.3f} s "
            f"({m['calibration_loop']}); MPC condensing {m['mpc_condensing']}")


def main(quick: bool, json_path: str | None, fmu_dir=None, long: bool = False, sweep: bool = False) -> int:
    if sweep:
        res = {"machine": machine(), "sweep": bench_sweep(QUICK_SWEEP_CASES if quick else SWEEP_CASES,
                                                          QUICK_SWEEP_STOP if quick else SWEEP_STOP, fmu_dir)}
        print(machine_line(res["machine"]))
        v = res["sweep"]
        print(f"sweep of {v['cases']} cases of {v['stop_time_s']:g} s: one process {v['cases_per_s']['one_process']:.3f} "
              "cases/s; " + "; ".join(f"{w} worker(s) {v['cases_per_s_per_worker'][w]:.3f} cases/s per worker "
                                      f"(overhead {100 * v['scheduler_overhead'][w]:.1f} %)"
                                      for w in v["cases_per_s_per_worker"]))
        if json_path:
            Path(json_path).write_text(json.dumps(res, indent=2))
        return 0
    if long:
        res = {"machine": machine(), "long_runs": bench_long_runs(QUICK_LONG_RUNS if quick else LONG_RUNS, fmu_dir)}
        print(machine_line(res["machine"]))
        for stop, v in res["long_runs"].items():
            line = (f"paper {stop} s: mwmr run {v['wall_s']:.1f} s, peak RSS {v['peak_rss_mb']:.0f} MB "
                    f"({v['peak_rss_ratio_to_first']:.2f} x the first), results.csv {v['csv_mb']:.0f} MB, exit {v['exit']}")
            if v.get("run_wall_s_with_csv"):
                line += (f"; master {v['run_wall_s_with_csv']:.1f} s with results.csv, "
                         f"{v['run_wall_s_without_csv']:.1f} s without (writing +{100 * v['csv_share_of_wall']:.1f} %)")
            print(line)
        if json_path:
            Path(json_path).write_text(json.dumps(res, indent=2))
        return 0
    res = bench(quick=quick, fmu_dir=fmu_dir)
    print(format_table(res))
    if json_path:
        Path(json_path).write_text(json.dumps(res, indent=2))
    return 0
