"""``mwmr``: the project's command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _build_fmus(args) -> int:
    from fmus.build import build_all

    problems = 0
    for path in build_all(Path(args.out)):
        print(path)
        if args.validate:
            from fmpy.validation import validate_fmu

            found = validate_fmu(str(path))
            problems += len(found)
            print("  fmpy validation: " + ("no problems found" if not found else "; ".join(map(str, found))))
    return 1 if problems else 0


def _system_from_args(args):
    from .scenarios import resolve

    system = resolve(args.scenario)
    overrides: dict = {}
    if getattr(args, "controller", None):
        overrides.setdefault("WheelController", {})["controller"] = args.controller
    if getattr(args, "qp", None):
        overrides.setdefault("FormationMPC", {})["qp"] = args.qp
    return system.with_overrides(stop_time=args.stop_time, coupling=args.coupling, parameters_by_fmu=overrides)


def _run(args) -> int:
    from .master import run
    from .results import summary_lines, write_run

    try:
        system = _system_from_args(args)
    except ValueError as exc:
        print(f"mwmr run: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or Path("out") / system.name)
    result = run(system, engine=args.engine, fmu_dir=args.fmu_dir)
    metrics = write_run(result, out)
    print(f"{system.name}: engine {args.engine}, coupling {result.system.coupling}, "
          f"{result.status['steps_done']}/{result.status['steps_planned']} steps in {result.wall_time:.2f} s -> {out}")
    for line in summary_lines(metrics):
        print(line)
    if not result.ok:
        s = result.status
        print(f"mwmr run: FAILED: {s.get('component')}: {s.get('call')} at t = {s.get('time')}: {s.get('message')}"
              f" (partial results in {out})", file=sys.stderr)
        return 1
    return 0


def _compare(args) -> int:
    from .compare import compare

    out = Path(args.out or Path("out") / f"compare-{args.scenario.replace('/', '_')}")
    try:
        summary = compare(args.scenario, out, engine=args.engine, fmu_dir=args.fmu_dir, stop_time=args.stop_time,
                          qp=args.qp, coupling=args.coupling, figures=not args.no_figures,
                          variant=not args.no_variant)
    except ValueError as exc:
        print(f"mwmr compare: {exc}", file=sys.stderr)
        return 2
    for line in summary["summary"]:
        print(line)
    if not summary["ok"]:
        print(f"mwmr compare: a run failed (see {out}/report.md)", file=sys.stderr)
        return 1
    return 0


def _export_ssp(args) -> int:
    from .scenarios import resolve
    from .ssp import export_ssp

    try:
        system = resolve(args.scenario)
    except ValueError as exc:
        print(f"mwmr export-ssp: {exc}", file=sys.stderr)
        return 2
    print(export_ssp(system, args.out, args.fmu_dir))
    return 0


def _sweep(args) -> int:
    from .sweep import SpecError, load_spec, sweep

    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        print(f"mwmr sweep: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or Path("out") / f"sweep-{spec.name}")
    res = sweep(spec, out, scheduler=args.scheduler, workers=args.workers, limit=args.limit, stop_time=args.stop_time,
                fmu_dir=args.fmu_dir)
    print(f"{spec.name}: {res['cases']} cases, {res['ran']} run now, {res['skipped']} already done, "
          f"{res['failed_total']} failed in all; {res['wall_time_s']:.1f} s -> {res['summary']}")
    return 0


def _bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args.quick, args.json, args.fmu_dir)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mwmr", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("build-fmus", help="build MecanumLeader, MecanumPlant, FormationMPC and WheelController FMUs")
    p.add_argument("--out", default="build/fmus", help="output folder (default: build/fmus)")
    p.add_argument("--validate", action="store_true", help="validate each FMU with fmpy (exit 1 on a problem)")
    p.set_defaults(func=_build_fmus)

    p = sub.add_parser("run", help="run a scenario (paper, paper-euler, formation) or a system file (TOML)")
    p.add_argument("scenario", metavar="SCENARIO_OR_FILE")
    p.add_argument("--controller", choices=("eso-asmc", "smc", "ratsmc"), help="wheel controller of every follower")
    p.add_argument("--engine", choices=("fmpy", "direct", "libcosim"), default="fmpy",
                   help="fmpy (FMUs through FMPy, default), direct (blocks in-process) or libcosim (OSP libcosim via SSP)")
    p.add_argument("--coupling", choices=("gauss-seidel", "jacobi"), default=None,
                   help="coupling scheme (default: the scenario's, gauss-seidel for the built-ins)")
    p.add_argument("--qp", choices=("osqp", "dnn", "cvxpy", "daqp"), help="QP back end of every MPC")
    p.add_argument("--stop-time", type=float, default=None, help="stop time, s (default: the scenario's, 80 s)")
    p.add_argument("--out", default=None, help="output folder (default: out/<scenario>)")
    p.add_argument("--fmu-dir", default="build/fmus", help="where the FMUs are (built when missing or stale)")
    p.set_defaults(func=_run)

    p = sub.add_parser("compare", help="run ESO-ASMC, RATSMC and SMC; write table3.csv, table2.csv, report.md, figures")
    p.add_argument("scenario", metavar="SCENARIO")
    p.add_argument("--out", default=None, help="output folder (default: out/compare-<scenario>)")
    p.add_argument("--engine", choices=("fmpy", "direct"), default="fmpy")
    p.add_argument("--coupling", choices=("gauss-seidel", "jacobi"), default=None)
    p.add_argument("--qp", choices=("osqp", "dnn", "cvxpy", "daqp"))
    p.add_argument("--stop-time", type=float, default=None)
    p.add_argument("--fmu-dir", default="build/fmus")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--no-variant", action="store_true",
                   help="skip the three runs with wd_dot_first = zero shown beside the adopted rule")
    p.set_defaults(func=_compare)

    p = sub.add_parser("export-ssp", help="export a scenario or system file as an SSP 1.0 archive with its FMUs")
    p.add_argument("scenario", metavar="SCENARIO_OR_FILE")
    p.add_argument("--out", required=True, help="the .ssp file to write")
    p.add_argument("--fmu-dir", default="build/fmus")
    p.set_defaults(func=_export_ssp)

    p = sub.add_parser("sweep", help="Monte Carlo / parameter sweep of co-simulations on dask.distributed")
    p.add_argument("spec", metavar="SPEC.toml")
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="workers of the LocalCluster (default: one per core)")
    p.add_argument("--out", default=None, help="output folder (default: out/sweep-<name>); rerun into it to resume")
    p.add_argument("--limit", type=int, default=None, help="run only the first N cases")
    p.add_argument("--stop-time", type=float, default=None, help="stop time of every case, s")
    p.add_argument("--fmu-dir", default="build/fmus")
    p.set_defaults(func=_sweep)

    p = sub.add_parser("bench", help="benchmarks: MPC step per QP back end, co-simulation overhead, scaling")
    p.add_argument("--quick", action="store_true", help="a short run (smoke test; figures not representative)")
    p.add_argument("--json", default=None, help="write the results as JSON to this file")
    p.add_argument("--fmu-dir", default="build/fmus")
    p.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
