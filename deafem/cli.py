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


def _cmd_sweep(args) -> int:
    from .sweep import run_sweep
    from .sweep.values import parse_grid_option

    grid: dict = {}
    for option in args.grid or []:
        key, values = parse_grid_option(option)
        grid[key] = values
    try:
        res = run_sweep(args.study, grid, zipped=True if args.zip else None, out=args.out, workers=args.workers,
                        scheduler=args.scheduler, retry_failed=args.retry_failed, progress=not args.quiet,
                        plots=not args.no_plots)
    except KeyboardInterrupt:
        print("deafem: sweep interrupted; finished points are kept, run the same command again to resume",
              file=sys.stderr)
        return 130
    c = res.counts
    print(f"sweep complete: {res.out} ({sum(c.values())} points: "
          f"{c['ok']} ok, {c['incomplete']} incomplete, {c['failed']} failed; {res.computed} computed, "
          f"{res.reused} reused; {res.wall_time_s:.1f} s)")
    if c["failed"]:
        print(f"failed points are listed in {res.out / 'failed'}; rerun them with --retry-failed", file=sys.stderr)
    return 1 if c["failed"] else 0


def _add_sweep_parser(sub) -> None:
    s = sub.add_parser("sweep", help="run a study over a grid of parameters (resumable, parallel)",
                       description="Run STUDY at every point of a parameter grid. KEY is a dotted key of the study "
                                   "(loading.field.to, params.p); VALUES a comma list (1,2,3), an integer range "
                                   "(1..5) or numbers with one trailing unit (18,20,22.4 kV/mm). A [sweep] table "
                                   "in the TOML gives the same (grid = {...}, zip = false). Exit status: 0 all "
                                   "points ok or incomplete, 1 some failed, 2 invalid sweep (nothing run), "
                                   "130 interrupted (rerun to resume).")
    s.add_argument("study", help="path of the study TOML (may hold a [sweep] table)")
    s.add_argument("--grid", action="append", metavar="KEY=VALUES", help="a swept key and its values (repeatable)")
    s.add_argument("--zip", action="store_true", help="pair the value lists instead of taking all combinations")
    s.add_argument("--out", help="sweep folder (default: runs/<study name>-sweep); an existing one is resumed")
    s.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: CPU count)")
    s.add_argument("--scheduler", metavar="ADDRESS", help="use this Dask scheduler (tcp://host:8786) instead of "
                                                           "a local cluster; its workers must see --out")
    s.add_argument("--retry-failed", action="store_true", help="recompute the points recorded as failed")
    s.add_argument("--no-plots", action="store_true", help="do not write plots/summary.png")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_sweep)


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
    _add_sweep_parser(sub)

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
