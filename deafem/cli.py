"""Command line: ``deafem run | sweep | bench | calibrate | validate | explain | new | show``.

Every command is a thin wrapper over a plain Python function so scripts can do
the same without the CLI. Exit status (each command's ``--help`` lists its own):
0 success, 1 a run or sweep failed (or a run computed nothing), 2 invalid input (a study, a key, a folder;
nothing was run), 130 interrupted by Ctrl-C."""

from __future__ import annotations

import argparse
import logging
import sys
import textwrap

from .errors import DeafemError, NothingComputed


def _cmd_run(args) -> int:
    from .study.runner import run_study

    try:
        path = run_study(args.study, args.out, overwrite=args.overwrite, progress=not args.quiet)
    except KeyboardInterrupt:
        print(
            "deafem: run interrupted; what was written is kept in the partial run folder (*.partial, with error.txt)",
            file=sys.stderr,
        )
        return 130
    except NothingComputed as exc:
        print(f"deafem: error: {exc}", file=sys.stderr)
        return 1
    print(f"run complete: {path}")
    return 0


def _cmd_validate(args) -> int:
    from .study.inspect import format_validation, validate_study
    from .sweep import plan_sweep

    report = validate_study(args.study, planner=plan_sweep)
    print(format_validation(report), end="")
    if report.missing_inputs and args.strict:
        print("deafem: error: --strict: run folders named in the study do not exist", file=sys.stderr)
        return 2
    return 0


def _cmd_explain(args) -> int:
    from .study.reference import format_text

    print(format_text(args.kind, args.key), end="")
    return 0


def _cmd_new(args) -> int:
    from pathlib import Path

    from .errors import ConfigError
    from .study.template import template

    text = template(args.kind, args.variant)
    if args.out is None:
        print(text, end="")
        return 0
    out = Path(args.out)
    if out.exists() and not args.overwrite:
        raise ConfigError(f"{out} exists; choose another --out or pass --overwrite (nothing was written)")
    out.write_text(text)
    print(f"template written: {out} (check it with: deafem validate {out})")
    return 0


def _cmd_show(args) -> int:
    from .results.show import show_folder

    print(show_folder(args.folder), end="")
    return 0


def _cmd_bench(args) -> int:
    if args.suite:
        from .bench_suite import main as suite_main

        return suite_main(args)
    from .bench import main as bench_main

    return bench_main(args)


def _cmd_calibrate(args) -> int:
    from pathlib import Path

    from .study.runner import run_study

    stem = Path(args.data).stem
    study = {
        "kind": "calibration",
        "name": f"calibrate-{stem}",
        "data": args.data,
        "models": args.model,
        "confidence": args.confidence,
        "output": {"plots": not args.no_plots},
    }
    path = run_study(study, args.out, overwrite=args.overwrite, progress=False)
    import json

    summary = json.loads((path / "summary.json").read_text())
    for model, fit in summary["fits"].items():
        best = "  <- best (AIC)" if model == summary["best_model_by_aic"] else ""
        rms = [f"{fit[k]:.4g}{u}" for k, u in (("rms_residual_Pa", " Pa"), ("rms_residual_stretch", "")) if fit.get(k)]
        print(f"{model}: rms residual {', '.join(rms)}, AIC {fit['aic']:.2f}{best}")
        for name, p in fit["parameters"].items():
            flag = "" if p["identified"] else "  (not identified by the data)"
            print(
                f"  {name} = {p['value']:.6g} {p['unit']}  [{p['ci'][0]:.6g}, {p['ci'][1]:.6g}] "
                f"({fit['confidence']:.0%}){flag}"
            )
        for msg in fit["messages"]:
            print(f"  note: {msg}")
    print(f"calibration complete: {path}")
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import run_sweep
    from .sweep.values import parse_grid_option

    grid: dict = {}
    for option in args.grid or []:
        key, values = parse_grid_option(option)
        grid[key] = values
    try:
        res = run_sweep(
            args.study,
            grid,
            zipped=True if args.zip else None,
            out=args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
            plots=not args.no_plots,
        )
    except KeyboardInterrupt:
        print(
            "deafem: sweep interrupted; finished points are kept, run the same command again to resume", file=sys.stderr
        )
        return 130
    c = res.counts
    print(
        f"sweep complete: {res.out} ({sum(c.values())} points: "
        f"{c['ok']} ok, {c['incomplete']} incomplete, {c['failed']} failed; {res.computed} computed, "
        f"{res.reused} reused; {res.wall_time_s:.1f} s)"
    )
    if c["failed"]:
        print(f"failed points are listed in {res.out / 'failed'}; rerun them with --retry-failed", file=sys.stderr)
    return 1 if c["failed"] else 0


#: exit statuses of every command, shown by its --help
EXIT_CODES: dict[str, list[tuple[int, str]]] = {
    "run": [
        (0, "the run is complete (its folder holds summary.json)"),
        (
            1,
            "the run failed with an unexpected error (traceback printed), or it ran but computed nothing "
            "(no converged state past the start, no evaluated layout: reason on stderr); the partial "
            "folder <out>.partial keeps what was written and error.txt",
        ),
        (
            2,
            "invalid study or output folder (nothing was written), or deafem stopped the run on an "
            "input problem (message on stderr)",
        ),
        (130, "interrupted (the partial folder keeps what was written)"),
    ],
    "sweep": [
        (0, "all points ok or incomplete"),
        (1, "some points failed (listed in <out>/failed)"),
        (2, "invalid sweep (nothing was run)"),
        (130, "interrupted (run the same command again to resume)"),
    ],
    "bench": [
        (0, "benchmark done"),
        (1, "a solve failed (traceback printed)"),
        (2, "--vs felupe without FElupe installed"),
        (130, "interrupted"),
    ],
    "calibrate": [
        (0, "fitted (parameters printed, run folder written)"),
        (2, "unreadable data file or bad option (nothing was written)"),
        (130, "interrupted"),
    ],
    "validate": [
        (0, "the study is valid (with --strict: and every run folder it names exists)"),
        (
            2,
            "invalid study: one line per problem naming the file and key (with --strict: or a run "
            "folder it names does not exist)",
        ),
        (130, "interrupted"),
    ],
    "explain": [(0, "reference printed"), (2, "unknown kind or key (close keys are suggested)")],
    "new": [(0, "template printed or written"), (2, "unknown kind or variant, or --out exists")],
    "show": [(0, "summary printed"), (2, "not a run folder or sweep folder")],
}


def _epilog(command: str) -> str:
    return "exit status:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES[command])


def _parser(sub, name: str, **kw):
    """A sub-command parser whose --help ends with the command's exit statuses."""
    if "description" in kw:
        kw["description"] = textwrap.fill(kw["description"], 88)
    return sub.add_parser(name, epilog=_epilog(name), formatter_class=argparse.RawDescriptionHelpFormatter, **kw)


def _add_sweep_parser(sub) -> None:
    s = _parser(
        sub,
        "sweep",
        help="run a study over a grid of parameters (resumable, parallel)",
        description="Run STUDY at every point of a parameter grid. KEY is a dotted key of the study "
        "(loading.field.to, params.p); VALUES a comma list (1,2,3), an integer range "
        "(1..5) or numbers with one trailing unit (18,20,22.4 kV/mm). A [sweep] table "
        "in the TOML gives the same (grid = {...}, zip = false).",
    )
    s.add_argument("study", help="path of the study TOML (may hold a [sweep] table)")
    s.add_argument("--grid", action="append", metavar="KEY=VALUES", help="a swept key and its values (repeatable)")
    s.add_argument("--zip", action="store_true", help="pair the value lists instead of taking all combinations")
    s.add_argument("--out", help="sweep folder (default: runs/<study name>-sweep); an existing one is resumed")
    s.add_argument("--workers", type=int, help="worker processes of the local Dask cluster (default: CPU count)")
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="use this Dask scheduler (tcp://host:8786) instead of a local cluster; its workers must see --out",
    )
    s.add_argument("--retry-failed", action="store_true", help="recompute the points recorded as failed")
    s.add_argument("--no-plots", action="store_true", help="do not write plots/summary.png")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_sweep)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``deafem`` command."""
    p = argparse.ArgumentParser(prog="deafem", description="Finite elements for dielectric elastomer actuators")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    r = _parser(
        sub,
        "run",
        help="run a study TOML into a run folder",
        description="Validate STUDY, then run it into a new run folder (written as <out>.partial and "
        "renamed when complete).",
    )
    r.add_argument("study", help="path of the study TOML")
    r.add_argument("--out", help="run folder to create (default: runs/<study name>)")
    r.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)
    _add_sweep_parser(sub)

    b = _parser(sub, "bench", help="benchmark the FE core on the reference stiffened plate")
    b.add_argument("--vs", choices=["felupe"], help="also run the identical problem in FElupe")
    b.add_argument(
        "--element",
        choices=["hex20", "hex27", "hex8"],
        default="hex20",
        help="quadratic serendipity (hex20, default), Lagrange (hex27) or trilinear (hex8)",
    )
    b.add_argument("--solver", choices=["auto", "pardiso", "scipy"], default="auto")
    b.add_argument(
        "--formulation",
        choices=["hybrid", "displacement"],
        default="displacement",
        help="displacement (default) is the problem the reference codes solved",
    )
    b.add_argument(
        "--predictor",
        choices=["tangent", "secant", "none"],
        default="tangent",
        help="load-step predictor ('none' starts each step from the previous solution)",
    )
    b.add_argument(
        "--kernel",
        choices=["numba", "numpy"],
        default=None,
        help="element kernel (default: numba, the compiled fused neo-Hookean loop, when it imports)",
    )
    b.add_argument("--json", help="also write the results to this JSON file")
    b.add_argument(
        "--suite",
        action="store_true",
        help="run the performance targets (curvature run, force-stroke field, reference plate vs "
        "FElupe, optional ladder) each in its own process and print one table",
    )
    b.add_argument("--full", action="store_true", help="suite: also the whole Fig. 9 force-stroke study (3 fields)")
    b.add_argument(
        "--ladder",
        metavar="N,N,...",
        help="suite: the curvature study at about these DOF counts (e.g. 20e3,80e3,300e3)",
    )
    b.add_argument("--against", metavar="GIT_REV", help="suite: also run the study targets with this revision")
    b.add_argument("--workdir", help="suite: folder for the run folders (default: a temporary folder)")
    b.set_defaults(func=_cmd_bench)
    c = _parser(
        sub,
        "calibrate",
        help="fit hyperelastic models to test curves, or Maxwell branches to relaxation / creep tests",
        description="Fit neo-Hookean, Gent and Mooney-Rivlin models (or those named with --model) to "
        "DATA, a CSV with columns mode (uniaxial, equibiaxial, pure_shear), stretch and "
        "nominal_stress_Pa (or _kPa, _MPa). Prints each model's parameters with confidence "
        "intervals, says which the data do not identify, and writes a run folder with the "
        "fit plot (study kind 'calibration'). With relaxation / creep tests (columns test, mode, "
        "time_s, stretch, nominal_stress_Pa) it fits Maxwell-branch models (maxwell_1..3): the "
        "equilibrium and branch moduli and the time constants.",
    )
    c.add_argument("data", help="CSV of test points")
    c.add_argument(
        "--model",
        action="append",
        choices=["neo_hookean", "gent", "mooney_rivlin", "maxwell_1", "maxwell_2", "maxwell_3"],
        help="model to fit (repeatable; default: the three hyperelastic models, or maxwell_1 and maxwell_2 "
        "for relaxation / creep data)",
    )
    c.add_argument("--confidence", type=float, default=0.95, help="level of the intervals (default 0.95)")
    c.add_argument("--out", help="run folder (default: runs/calibrate-<data file stem>)")
    c.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    c.add_argument("--no-plots", action="store_true", help="do not write plots/fit.png")
    c.set_defaults(func=_cmd_calibrate)
    _add_inspect_parsers(sub)
    return p


def _add_inspect_parsers(sub) -> None:
    v = _parser(
        sub,
        "validate",
        help="check a study TOML without running it",
        description="Validate STUDY as 'deafem run' would (a file with a [sweep] table: every grid point, "
        "as 'deafem sweep' would), print the resolved configuration in SI units and the size "
        "of its FE model (elements, nodes, DOFs), estimated without building the mesh. "
        "Nothing is written. Coupled studies whose FE run folders do not exist yet are "
        "checked with coarse FE runs in their place and the missing folders are listed.",
    )
    v.add_argument("study", help="path of the study TOML")
    v.add_argument("--strict", action="store_true", help="also fail when a run folder named in the study is missing")
    v.set_defaults(func=_cmd_validate)

    e = _parser(
        sub,
        "explain",
        help="the keys of a study kind: type, unit, default, allowed values",
        description="Print every key of a study KIND, or the details of one KEY (a dotted key such as "
        "field.to; a table such as plate.geometry lists its keys). The reference is read "
        "from the configuration models, so it matches what validation accepts.",
    )
    e.add_argument("kind", help="study kind (homogeneous, curvature_vs_field, ...)")
    e.add_argument("key", nargs="?", help="dotted key or table")
    e.set_defaults(func=_cmd_explain)

    n = _parser(
        sub,
        "new",
        help="write a commented TOML template of a study kind",
        description="Write a template of a KIND study: required keys hold example values, optional keys "
        "are commented out at their default with unit and allowed values. The template "
        "validates as written. Kinds with variants (control: the scenario; coupled: the "
        "study type) take --variant.",
    )
    n.add_argument("kind", help="study kind")
    n.add_argument("--variant", help="scenario (control) or study type (coupled); default: the first")
    n.add_argument("--out", help="file to write (default: print to the terminal)")
    n.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    n.set_defaults(func=_cmd_new)

    w = _parser(
        sub,
        "show",
        help="the summary of a run folder or sweep folder as a table",
        description="Print a run folder's summary.json (study, kind, stop reason, wall time, results with "
        "the units their names state, files present) or a sweep folder's sweep.json and "
        "sweep.csv (grid, status counts, one row per point).",
    )
    w.add_argument("folder", help="run folder (with summary.json) or sweep folder (with sweep.json)")
    w.set_defaults(func=_cmd_show)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``deafem`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    try:
        return args.func(args)
    except DeafemError as exc:
        print(f"deafem: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("deafem: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
