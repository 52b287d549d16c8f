"""``mwmr``: the project's command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _build_fmus(args) -> int:
    from fmus.build import build_all

    for path in build_all(Path(args.out)):
        print(path)
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mwmr", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("build-fmus", help="build MecanumLeader, MecanumPlant, FormationMPC and WheelController FMUs")
    p.add_argument("--out", default="build/fmus", help="output folder (default: build/fmus)")
    p.set_defaults(func=_build_fmus)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
