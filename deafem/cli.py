"""Command line: ``deafem run | bench``.

Every command is a thin wrapper over a plain Python function so scripts can do
the same without the CLI."""

from __future__ import annotations

import argparse
import logging
import sys

from .errors import DeafemError


def _cmd_run(args) -> int:
    from .study.runner import run_study

    path = run_study(args.study, args.out, overwrite=args.overwrite, progress=not args.quiet)
    print(f"run complete: {path}")
    return 0


def _cmd_bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``deafem`` command."""
    p = argparse.ArgumentParser(prog="deafem", description="Finite elements for dielectric elastomer actuators")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a study TOML into a run folder")
    r.add_argument("study", help="path of the study TOML")
    r.add_argument("--out", help="run folder to create (default: runs/<study name>)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    b = sub.add_parser("bench", help="benchmark the FE core on the reference stiffened plate")
    b.add_argument("--vs", choices=["felupe"], help="also run the identical problem in FElupe")
    b.add_argument("--element", choices=["hex20", "hex27", "hex8"], default="hex20",
                   help="quadratic serendipity (hex20, default), Lagrange (hex27) or trilinear (hex8)")
    b.add_argument("--solver", choices=["auto", "pardiso", "scipy"], default="auto")
    b.add_argument("--formulation", choices=["hybrid", "displacement"], default="displacement",
                   help="displacement (default) is the problem the reference codes solved")
    b.add_argument("--predictor", choices=["tangent", "secant", "none"], default="tangent",
                   help="load-step predictor ('none' starts each step from the previous solution)")
    b.add_argument("--json", help="also write the results to this JSON file")
    b.set_defaults(func=_cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``deafem`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except DeafemError as exc:
        print(f"deafem: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
