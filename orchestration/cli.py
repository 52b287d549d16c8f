"""The ``mwmr`` command line (see ``mwmr --help``)."""

from __future__ import annotations

import argparse
import contextlib
import errno
import math
import os
import signal
import sys
from pathlib import Path


def _build_fmus(args) -> int:
    from fmus.build import build_all

    problems = 0
    try:
        paths = build_all(args.out)
    except (ValueError, OSError) as exc:
        print(f"mwmr build-fmus: {_os_error(exc) if isinstance(exc, OSError) else exc}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
        if args.validate:
            from fmpy.validation import validate_fmu

            found = validate_fmu(str(path))
            problems += len(found)
            print("  fmpy validation: " + ("no problems found" if not found else "; ".join(map(str, found))))
    if args.cross_check:
        from fmpy.cross_check.validate_vendor_repo import validate_repo

        from orchestration.campaigns.crosscheck import write_tree

        for folder in write_tree(args.cross_check, args.out):
            print(folder)
        _, _, found = validate_repo(args.cross_check)  # (test FMUs, results, problems)
        problems += len(found)
        print("  fmpy.cross_check validation: " + ("no problems found" if not found else "; ".join(map(str, found))))
    return 1 if problems else 0


def _system_from_args(args):
    from orchestration.systems.scenarios import resolve

    if getattr(args, "case", None):
        from orchestration.campaigns.sweep import SpecError, load_case

        if args.scenario:
            raise ValueError(f"give a scenario or --case, not both ({args.scenario!r} and --case {args.case})")
        try:
            spec, args.case_row, system = load_case(args.case)
        except SpecError as exc:
            raise ValueError(str(exc)) from None
        args.engine = args.engine or spec.engine  # the sweep's engine: the same numbers
    elif not args.scenario:
        raise ValueError("a scenario (a built-in name or a system file) or --case FILE is needed")
    else:
        system = resolve(args.scenario)
    args.engine = args.engine or "fmpy"
    if getattr(args, "controller", None):
        system = system.with_params("WheelController", "controller", controller=args.controller)
    if getattr(args, "qp", None):
        system = system.with_params("FormationMPC", "mpc", qp=args.qp)
    return system.with_overrides(stop_time=args.stop_time, coupling=args.coupling)


def _positive_int(text: str) -> int:
    """An argument that is a whole number, at least 1 (argparse names the option and the value otherwise)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is invalid: must be at least 1")
    return value


def _progress(args) -> bool | None:
    return False if getattr(args, "quiet", False) else None


def _run(args) -> int:
    from orchestration import interrupt
    from orchestration.loop.master import run
    from orchestration.results import outdir
    from orchestration.results.files import write_run
    from orchestration.results.summary import summary_lines

    try:
        system = _system_from_args(args)
        default = f"case-{args.case_row['id']}" if getattr(args, "case", None) else system.name
        out = Path(args.out or Path("out") / default)
        every = _output_every(system, args.output_interval)
        _check_disk(system, every, out)
        with outdir.claim(out), interrupt.stop_on_signals():
            result = run(system, engine=args.engine, fmu_dir=args.fmu_dir, progress=_progress(args),
                         csv_path=out / "results.csv", output_every=every, keep_every=_keep_every(system, every),
                         processes=args.processes)
            late = None
            try:
                metrics = write_run(result, out, extra={"output_interval_s": every * system.step,
                                                        "processes": args.processes},
                                    figures=not args.no_figures)
                late = interrupt.pending() if result.status.status != "interrupted" else None
            except OSError as exc:  # a full disk, say: what could be written stays
                print(f"mwmr run: failed: the run's files in {out} could not all be written: "
                      f"{exc.strerror or exc}{f' ({exc.filename})' if exc.filename else ''}; status of the run: "
                      f"{result.status.status}", file=sys.stderr)
                return 1
    except ValueError as exc:  # input errors: system, parameters, output folder (in use too), FMU archives, size
        print(f"mwmr run: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path that cannot be used (too long, below a file, the FMU folder a file, ...)
        print(f"mwmr run: {_os_error(exc)}", file=sys.stderr)
        return 2
    s = result.status
    print(f"{system.name}: engine {args.engine}, coupling {result.system.coupling}, "
          f"{s.steps_done}/{s.steps_planned} steps in {result.wall_time:.2f} s, status {s.status}")
    for line in summary_lines(metrics):
        print(line)
    print(f"wrote {out} ({', '.join(_written(out))})")
    for note in result.notes:  # what happened to the files on the way (also in run.json "notes")
        print(f"mwmr run: note: {note}", file=sys.stderr)
    if s.status == "interrupted":
        print(f"mwmr run: {s.message} (partial results in {out})", file=sys.stderr)
        return interrupt.exit_code(signal.Signals[s.signal])
    if late is not None:  # a signal while the files were written: they are complete, but say it and exit so
        print(f"mwmr run: {signal.Signals(late).name} received while the run's files were written (they are "
              f"complete in {out})", file=sys.stderr)
        return interrupt.exit_code(late)
    if getattr(args, "case", None):  # a replay: the case's own numbers again (a diverged case too), or where not
        from orchestration.campaigns.sweep import REPLAY_TOLERANCE, replay_difference, row_metrics

        again = row_metrics(result, metrics) if metrics["followers"] else {}
        diff, key = replay_difference(args.case_row, again)
        if not again and "formation_error_final_m" in args.case_row:
            diff, key = math.inf, "the metrics (the replay has none)"
        if diff > REPLAY_TOLERANCE or result.status.status != args.case_row.get("status"):
            what = (f"{key} by {diff:.3g} (relative; more than {REPLAY_TOLERANCE:g})" if diff > REPLAY_TOLERANCE else
                    f"status {result.status.status}, the row's {args.case_row.get('status')}")
            print(f"mwmr run: the replay differs from the case's row: {what}: {_replay_cause(args)}",
                  file=sys.stderr)
            return 1
        print(f"replay of case {args.case_row['id']}: its metrics equal the case's row (largest relative difference "
              f"{diff:.3g}), status {result.status.status} as recorded")
    if not result.ok:
        print(f"mwmr run: {s} (partial results in {out})", file=sys.stderr)
        return 1
    return 0


def _written(out: Path) -> list[str]:
    """What the run wrote into ``out``, in :data:`~orchestration.results.files.RUN_FILES` order, as its run.json
    lists it (run.json itself, and figures/ only when a figure was drawn: not with --no-figures, nor for a run
    that stopped before its first step)."""
    from orchestration.results.files import RUN_FILES, recorded_files

    names = set(recorded_files(out / "run.json") or []) | {"run.json"}
    drawn = any(n.startswith("figures/") for n in names)
    return [n + "/" if n == "figures" else n for n in RUN_FILES if n in names or (n == "figures" and drawn)]


def _replay_cause(args) -> str:
    """Why a replay of a case may differ from its row, as far as can be told: its sweep ran another engine, or
    under other sources or settings (the context its folder's spec.json records), or neither."""
    from orchestration.campaigns.sweep import folder_context, folder_spec

    folder = Path(args.case).parent.parent
    spec = folder_spec(folder)
    _, same = folder_context(folder, spec)
    if args.engine != spec.engine:
        return f"the sweep ran engine {spec.engine}, this replay {args.engine}"
    if not same:
        return ("the sweep's cases were made under other sources or another base system (the context its "
                "spec.json records is not these sources' one)")
    return ("same engine, sources and base system as the sweep: the run is not reproducible here (another "
            "machine's floating point, or a bug: please report it)")


def _os_error(exc: OSError) -> str:
    """An OSError as one line naming the path and the reason (of a rename, its target: a temporary name is
    nothing the user gave)."""
    path = exc.filename2 or exc.filename
    where = f"{path}: " if path else ""
    return f"{where}{exc.strerror or exc}"


def _output_every(system, interval: float | None) -> int:
    """``--output-interval`` as a whole number of base steps (an error unless it is a multiple of h)."""
    from orchestration.systems.system import base_steps

    if interval is None:
        return 1
    every = base_steps(interval, system.step)
    if every is None:
        raise ValueError(f"--output-interval {interval!r} is invalid: must be a positive multiple of the base step "
                         f"h = {system.step!r} s")
    return every


def _keep_every(system, every: int) -> int:
    """Rows kept in memory for the figures: every ``every``-th, thinned to about FIGURE_ROWS."""
    from orchestration.loop.master import FIGURE_ROWS

    return max(every, -(-system.n_steps // FIGURE_ROWS))


#: Bytes of one value in results.csv (about 20 characters and a comma), for the disk-space check.
CSV_BYTES_PER_VALUE = 21


def _check_disk(system, every: int, out: Path) -> None:
    """Refuse a run whose results.csv would not fit on the output folder's disk."""
    import shutil

    from orchestration.systems.system import record_width

    n_rows = system.n_steps // every + 2
    width = record_width(system)
    need = n_rows * width * CSV_BYTES_PER_VALUE
    probe = next((p for p in [out, *out.resolve().parents] if p.exists()), Path("/"))
    free = shutil.disk_usage(probe).free
    if need > free:
        raise ValueError(f"results.csv would need about {need / 2**30:.3g} GiB ({n_rows:.3g} rows x {width} columns), "
                         f"{probe} has {free / 2**30:.1f} GiB free; use --output-interval to record fewer rows")


def _compare(args) -> int:
    from orchestration import interrupt
    from orchestration.paper.compare import COMPARE_FILES, COMPARE_MANIFEST, compare
    from orchestration.results import outdir

    out = Path(args.out or Path("out") / f"compare-{Path(args.scenario).stem}")
    try:
        with outdir.claim(out, COMPARE_FILES, COMPARE_MANIFEST), interrupt.stop_on_signals():
            summary = compare(args.scenario, out, engine=args.engine or "fmpy", fmu_dir=args.fmu_dir,
                              stop_time=args.stop_time, qp=args.qp, coupling=args.coupling,
                              figures=not args.no_figures, variant=not args.no_variant, progress=_progress(args))
    except ValueError as exc:
        print(f"mwmr compare: {exc}", file=sys.stderr)
        return 2
    for line in summary["summary"]:
        print(line)
    stopped = [st for st in summary["statuses"].values() if st.status == "interrupted"]
    if stopped:
        print(f"mwmr compare: {stopped[0].message} (partial results in {out})", file=sys.stderr)
        return interrupt.exit_code(signal.Signals[stopped[0].signal])
    if not summary["ok"]:
        print(f"mwmr compare: a run failed (see {out}/report.md)", file=sys.stderr)
        return 1
    return 0


def _plot(args) -> int:
    from orchestration.results import outdir
    from orchestration.results.figures import write_run_figures
    from orchestration.results.files import RunFilesError, load_run, record_files
    from orchestration.results.result import MissingColumn

    out = Path(args.out) if args.out else Path(args.run_dir) / "figures"
    try:
        result = load_run(args.run_dir, max_values=PLOT_MAX_VALUES)
        for note in result.notes:  # (a long run: the figures draw every k-th row)
            print(f"mwmr plot: note: {note}")
        outdir.check(out, "--out" if args.out else "the figures folder")
        paths = write_run_figures(result, out)
        if args.animate:
            from orchestration.results.animation import GIF_NAME, animate

            paths.append(animate(result, out / GIF_NAME))
    except MissingColumn as exc:
        print(f"mwmr plot: {Path(args.run_dir) / 'results.csv'}: no column {exc.column!r}, which the figures of "
              f"its run.json's system need: the two files are not of one run", file=sys.stderr)
        return 2
    except (RunFilesError, ValueError) as exc:
        print(f"mwmr plot: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the figures could not be written there (what was written before stays whole)
        print(f"mwmr plot: {_os_error(exc)}", file=sys.stderr)
        return 1 if exc.errno in DISK_ERRNOS else 2
    if not args.out:  # the run folder's own figures: its run.json lists them (a later run replaces them)
        record_files(Path(args.run_dir), [f"figures/{p.name}" for p in paths])
    print(f"wrote {out} ({', '.join(p.name for p in paths)})")
    return 0


#: The most values (rows x columns) ``mwmr plot`` reads of a run: 32 MB of floats, whatever its length; a longer
#: run's figures draw every k-th row (a figure shows no more points than its pixels; every row is still in the file).
PLOT_MAX_VALUES = 4_000_000


#: The errors of a full disk or a failing device: the command's failure (exit 1), not the user's input (2).
DISK_ERRNOS = (errno.ENOSPC, errno.EIO, errno.EDQUOT)


def _export_ssp(args) -> int:
    from orchestration.systems.scenarios import resolve
    from orchestration.systems.ssp import export_ssp

    try:
        system = resolve(args.scenario)
        print(export_ssp(system.single_rate() if args.single_rate else system, args.out, args.fmu_dir))
    except ValueError as exc:
        print(f"mwmr export-ssp: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the archive could not be written: the old one, if any, is intact
        print(f"mwmr export-ssp: {args.out} not written: {exc.strerror or exc}", file=sys.stderr)
        # a full disk or an I/O error is the run's failure (1); a path that cannot be one is the user's (2)
        return 1 if exc.errno in DISK_ERRNOS else 2
    return 0


def _sweep_folder_lock(folder: Path):
    """The sweep folder's lock (a running sweep's folder is not rewritten under it)."""
    from orchestration.campaigns.sweep import SWEEP_LOCK
    from orchestration.results.outdir import locked

    if not (folder / "spec.json").is_file():
        raise ValueError(f"{folder}: not a sweep folder (no spec.json)")
    return locked(folder, SWEEP_LOCK)


def _sweep(args) -> int:
    from orchestration.campaigns.sweep import SpecError, load_spec, report, sweep

    if args.report:  # the report again, from the case files: nothing runs
        if args.spec:
            print(f"mwmr sweep: give a spec or --report DIR, not both ({args.spec!r} and --report {args.report})",
                  file=sys.stderr)
            return 2
        try:
            with _sweep_folder_lock(Path(args.report)):
                res = report(args.report)
        except (SpecError, ValueError) as exc:
            print(f"mwmr sweep: {exc}", file=sys.stderr)
            return 2
        print(f"{args.report}: {res['cases']} cases, {res['successes']} meet every requirement -> {res['report']}, "
              f"report.html, {res['summary']}")
        return 0
    if not args.spec:
        print("mwmr sweep: a spec (SPEC.toml) or --report DIR is needed", file=sys.stderr)
        return 2
    try:
        spec = load_spec(args.spec)
        if args.stop_time is not None and not args.stop_time > 0:
            raise SpecError(f"--stop-time {args.stop_time!r} is invalid: must be positive")
        if args.limit is not None and args.limit < 1:
            raise SpecError(f"--limit {args.limit!r} is invalid: must be a positive integer")
        if args.workers is not None and args.workers < 1:
            raise SpecError(f"--workers {args.workers!r} is invalid: must be a positive integer")
    except SpecError as exc:
        print(f"mwmr sweep: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or Path("out") / f"sweep-{spec.name}")
    try:
        res = sweep(spec, out, scheduler=args.scheduler, workers=args.workers, limit=args.limit,
                    stop_time=args.stop_time, fmu_dir=args.fmu_dir, progress=_progress(args),
                    keep_failed=args.keep_failed)
    except SpecError as exc:  # dask.distributed missing
        print(f"mwmr sweep: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError, TimeoutError) as exc:  # a scheduler address that is none, refuses or is silent
        what = f"--scheduler {args.scheduler}: " if args.scheduler else ""
        print(f"mwmr sweep: {what}{_os_error(exc) if isinstance(exc, OSError) else exc}", file=sys.stderr)
        return 2
    print(f"{spec.name}: {res['cases']} cases, {res['ran']} run now, {res['skipped']} already done, "
          f"{res['failed_total']} failed in all; {res['wall_time_s']:.1f} s -> {res['summary']}")
    if res["cases"] and not res["ok_total"]:
        print(f"mwmr sweep: every case failed (see {res['summary']})", file=sys.stderr)
        return 1
    return 0


def _bench(args) -> int:
    from orchestration.campaigns.bench import main as bench_main

    return bench_main(args.quick, args.json, args.fmu_dir, long=args.long, sweep=args.sweep)


EXAMPLES = """examples:
  mwmr compare paper                          the paper's scenario with ESO-ASMC, RATSMC and SMC
  mwmr run paper --controller smc             one run; prints a summary, writes out/paper/
  mwmr run formation --stop-time 30           one leader, four followers
  mwmr run my-system.toml --engine direct     a system file, blocks in-process (no FMU)
  mwmr plot out/paper                         redraw the figures of a results folder
  mwmr build-fmus --out fmus/ --validate      the four FMUs, for another tool
  mwmr export-ssp formation --out formation.ssp
  mwmr sweep examples/robustness.toml --workers 2

FMUs are built on first use into $MWMR_FMU_DIR or the per-user cache (~/.cache/mwmr-fmi/fmus/<source hash>),
whatever the current folder; --fmu-dir names another folder."""


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mwmr-fmi")
    except PackageNotFoundError:  # pragma: no cover - run from a source tree without installing
        return "unknown (not installed)"


def _scenario_help(what: str) -> str:
    from orchestration.systems.scenarios import BUILT_IN, describe

    return f"{what}: " + "; ".join(f"{name} ({describe(name)})" for name in BUILT_IN)


def _fmu_dir_option(p) -> None:
    p.add_argument("--fmu-dir", default=None, metavar="DIR",
                   help="folder of the FMUs, built there when missing or built from other sources "
                        "(default: $MWMR_FMU_DIR, else ~/.cache/mwmr-fmi/fmus/<source hash>)")


def _run_options(p, engines) -> None:
    from mwmr_blocks.qp import BACKENDS
    from orchestration.systems.system import COUPLINGS

    p.add_argument("--engine", choices=engines, default=None,
                   help="fmpy: the FMUs through FMPy (default); direct: the blocks in-process, no FMU"
                        + ("; libcosim: OSP libcosim on the exported SSP (Jacobi); ecos: ecos on the exported SSP "
                           "(Jacobi, early publication)" if "libcosim" in engines else ""))
    p.add_argument("--coupling", choices=COUPLINGS, default=None,
                   help="coupling of the components (default: the scenario's; gauss-seidel for the built-ins); "
                        "jacobi matches OSP libcosim, jacobi-early ecos (see README)")
    p.add_argument("--qp", choices=tuple(BACKENDS), default=None,
                   help="QP back end of every MPC (default: the scenario's; osqp for the built-ins)")
    p.add_argument("--stop-time", type=float, default=None, metavar="T",
                   help="stop time, s (default: the scenario's; 80 s for the built-ins)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress (default: a bar on a terminal, else a line every 5 s on stderr)")
    _fmu_dir_option(p)


def make_parser() -> argparse.ArgumentParser:
    from mwmr_blocks.controllers import LAWS

    parser = argparse.ArgumentParser(
        prog="mwmr", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EXAMPLES,
        description="Formation control of Mecanum-wheeled robots (Wang et al. 2021) as FMI 2.0 co-simulation "
                    "FMUs: run the paper's scenario, compare the controllers, build and export the FMUs.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="one co-simulation: summary table, results.csv, run.json, metrics.json, figures/",
                       description=_scenario_help("one co-simulation of a built-in scenario or a system file (TOML)"))
    p.add_argument("scenario", metavar="SCENARIO_OR_FILE", nargs="?", default=None,
                   help="a built-in scenario name or a system file (TOML)")
    p.add_argument("--case", default=None, metavar="FILE",
                   help="instead of a scenario: replay one case of a sweep exactly, DIR/cases/<id>.json (its engine "
                        "unless --engine is given; out/case-<id> unless --out); exit 1 if its metrics differ from "
                        "the case's row")
    _run_options(p, ("fmpy", "direct", "libcosim", "ecos"))
    p.add_argument("--controller", choices=tuple(LAWS), default=None,
                   help="wheel controller of every follower (default: the scenario's; eso-asmc for the built-ins)")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: out/<scenario name>)")
    p.add_argument("--output-interval", type=float, default=None, metavar="T",
                   help="record results.csv every T s, a multiple of the base step h (default: every step; the "
                        "metrics always use every step)")
    p.add_argument("--no-figures", action="store_true", help="do not draw DIR/figures/ (default: draw them)")
    p.add_argument("--processes", type=_positive_int, default=1, metavar="N",
                   help="split the followers over N worker processes, each with its own leader (the same results, "
                        "bit for bit; engines fmpy and direct; default: 1, this process)")
    p.set_defaults(func=_run)

    p = sub.add_parser("compare", help="ESO-ASMC, RATSMC and SMC on one scenario: Tables 2-3 beside the paper's, "
                                       "Figs. 3-32",
                       description=_scenario_help("run the three controllers on one scenario, write table3.csv, "
                                                  "table2.csv, report.md and Figs. 3-32; scenarios"))
    p.add_argument("scenario", metavar="SCENARIO", help="a built-in scenario (see above) or a system file (TOML)")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: out/compare-<scenario>)")
    _run_options(p, ("fmpy", "direct"))
    p.add_argument("--no-figures", action="store_true", help="skip Figs. 3-32 and the per-run figures")
    p.add_argument("--no-variant", action="store_true",
                   help="skip the three runs with wd_dot_first = zero shown beside the adopted rule")
    p.set_defaults(func=_compare)

    p = sub.add_parser("plot", help="redraw the figures of a results folder (also one written by an older run)",
                       description="redraw trajectories, formation error, torques and QP figures from DIR's "
                                   "results.csv and run.json")
    p.add_argument("run_dir", metavar="DIR", help="a folder written by mwmr run (results.csv, run.json)")
    p.add_argument("--out", default=None, metavar="DIR2", help="where to write the figures (default: DIR/figures)")
    p.add_argument("--animate", action="store_true",
                   help="also write formation.gif there: the robots moving (footprint, wheels, heading), the leader's "
                        "path and each follower's desired place, at most about 20 s of frames")
    p.set_defaults(func=_plot)

    p = sub.add_parser("build-fmus", help="build MecanumLeader, MecanumPlant, FormationMPC and WheelController FMUs")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: $MWMR_FMU_DIR, else ~/.cache/mwmr-fmi/fmus/<source hash>)")
    p.add_argument("--validate", action="store_true", help="validate each FMU with FMPy (exit 1 on a problem)")
    p.add_argument("--cross-check", default=None, metavar="DIR",
                   help="also write the fmi-cross-check tree DIR/fmus/2.0/cs/linux64/mwmr-fmi/<version>/<Model>/ "
                        "(the FMU, _in.csv, _ref.csv, _ref.opt, ReadMe.md from the paper scenario's first 10 s) and "
                        "validate it with fmpy.cross_check")
    p.set_defaults(func=_build_fmus)

    p = sub.add_parser("export-ssp", help="a scenario or system file as an SSP 1.0 archive with its FMUs",
                       description=_scenario_help("write an SSP 1.0 archive (SystemStructure.ssd, FMUs under "
                                                  "resources/, OSP step annotations); scenarios"))
    p.add_argument("scenario", metavar="SCENARIO_OR_FILE", help="a built-in scenario name or a system file (TOML)")
    p.add_argument("--out", required=True, metavar="FILE.ssp", help="the .ssp file to write")
    p.add_argument("--single-rate", action="store_true",
                   help="every component at the base step (for hosts with one step size: the MPC samples every Ts "
                        "inside and holds its outputs in between)")
    _fmu_dir_option(p)
    p.set_defaults(func=_export_ssp)

    p = sub.add_parser("sweep", help="Monte Carlo / grid campaign of co-simulations on dask.distributed")
    p.add_argument("spec", metavar="SPEC.toml", nargs="?", default=None,
                   help="the campaign (see README, 'Robustness campaigns')")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="instead of running: rewrite DIR's report.md, report.html, summary.csv and figures from its "
                        "case files (requirements from DIR/spec.json)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of an existing dask scheduler (default: a LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: one per core)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: out/sweep-<name>); rerun into it to resume")
    p.add_argument("--limit", type=int, default=None, metavar="N", help="run only the first N cases (default: all)")
    p.add_argument("--stop-time", type=float, default=None, metavar="T",
                   help="stop time of every case, s (default: the base scenario's)")
    p.add_argument("--keep-failed", action="store_true",
                   help="on resume, do not run the failed cases again (default: they are retried)")
    p.add_argument("--quiet", action="store_true", help="no progress (default: a bar, or a line every 5 s)")
    _fmu_dir_option(p)
    p.set_defaults(func=_sweep)

    p = sub.add_parser("bench", help="benchmarks: MPC step per QP back end, co-simulation overhead, scaling")
    p.add_argument("--quick", action="store_true", help="a short run (smoke test; figures not representative)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the results as JSON to FILE")
    p.add_argument("--long", action="store_true",
                   help="only the long-run benchmark: the paper scenario for 80 s, 1 h and 10 h of simulated time "
                        "(wall time, peak RSS, what writing results.csv costs; about 15 minutes)")
    p.add_argument("--sweep", action="store_true",
                   help="only the sweep throughput: the same cases in one process and through dask with 1 and 2 "
                        "workers (cases per second per worker, the scheduler's overhead; about 3 minutes)")
    _fmu_dir_option(p)
    p.set_defaults(func=_bench)
    return parser


#: The exit status when the reader of standard output went away (``mwmr run ... | head -1``): 128 + SIGPIPE, as
#: for a program that SIGPIPE ended; what the command wrote to files is complete.
EXIT_BROKEN_PIPE = 141


class _Terminated(BaseException):
    """SIGTERM outside a run's own handling (imports, FMU extraction, figures, the final writes): unwinds like
    Ctrl-C, so that the cleanup of every ``finally`` runs (extracted FMUs removed, temporary files gone)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise _Terminated(signum)


def main(argv: list[str] | None = None) -> int:
    from orchestration.interrupt import exit_code, held_while_starting, in_main_thread

    with held_while_starting() as early:  # a Ctrl-C during the start-up: honoured, once nothing is half done
        args = make_parser().parse_args(argv)
        # the command line draws into files only: the Agg backend, unless the user chose one with MPLBACKEND (the
        # library modules leave the backend alone, so that a notebook keeps its inline figures; the environment is
        # left alone too, so that what this process starts, a notebook kernel say, chooses its own); not imported
        # at all for a command that draws nothing (--no-figures; --help has exited above): matplotlib is a quarter
        # of a short run's start-up
        if "MPLBACKEND" not in os.environ and not getattr(args, "no_figures", False):
            import matplotlib

            matplotlib.use("Agg")
    if early:
        print(f"mwmr: interrupted by {signal.Signals(early[0]).name} while starting; nothing was run", file=sys.stderr)
        return exit_code(early[0])

    previous = signal.getsignal(signal.SIGTERM)
    if in_main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return args.func(args)
    except KeyboardInterrupt:  # SIGINT outside a run: what was being done is cleaned up; nothing half-written
        print("mwmr: interrupted by SIGINT", file=sys.stderr)
        return exit_code(signal.SIGINT)
    except _Terminated as exc:
        print(f"mwmr: interrupted by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return exit_code(exc.signum)
    except BrokenPipeError:
        # the reader of stdout is gone: no traceback, and none at exit when Python flushes stdout again
        with contextlib.suppress(OSError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # a path a command was given or writes to that cannot be used, named in one line
        print(f"mwmr {args.command}: {_os_error(exc)}", file=sys.stderr)
        return 1 if exc.errno in DISK_ERRNOS else 2
    finally:
        if in_main_thread():
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
