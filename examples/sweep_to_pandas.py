"""A small Monte Carlo sweep from Python, read back into pandas.

Two controllers x 4 seeded samples of the follower's true mass (0.7-1.3 x nominal), each a short run of the
paper's scenario, on a local dask cluster; then the summary as a DataFrame, grouped by controller.

    python examples/sweep_to_pandas.py [--out DIR] [--samples N] [--stop-time S] [--workers N]

Writes DIR/summary.csv (and one DIR/cases/<id>.json per case) and prints the success rate and the mean IAVE of
wheel 1 per controller.
"""

import argparse

from orchestration import api as mwmr


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/example-sweep", help="the sweep's folder")
    parser.add_argument("--samples", type=int, default=4, help="draws of the mass per controller")
    parser.add_argument("--stop-time", type=float, default=10.0, help="simulated seconds per case")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the local dask cluster")
    args = parser.parse_args()

    spec = {  # the same tables as a spec file's [sweep] and [vary]
        "sweep": {"name": "mass", "base": "paper", "samples": args.samples, "seed": 7, "engine": "direct",
                  "stop_time": args.stop_time},
        "vary": {"controller": ["eso-asmc", "smc"], "mass_scale": {"uniform": [0.7, 1.3]}},
    }
    res = mwmr.sweep(spec, args.out, workers=args.workers)
    print(f"{res['cases']} cases, {res['ran']} run now, {res['failed_total']} failed -> {res['summary']}")
    frame = mwmr.read_summary(args.out, pandas=True)
    table = frame.groupby("controller").agg(cases=("id", "count"), success=("success", "mean"),
                                            IAVE_w1=("IAVE_w1", "mean"), mass_scale=("mass_scale", "mean"))
    print(table.to_string())
    return 0 if res["failed_total"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
