"""``fxtrbf tune``: the command line of :func:`~fxtrbf.app.tune.run.run_tuning`."""

from __future__ import annotations

import argparse
import sys

from ..campaign.command import add_run_options
from .spec import packaged_studies


def add_parser(commands) -> None:
    """Add the ``tune`` subcommand to the ``fxtrbf`` parser's ``commands``."""
    tune = commands.add_parser(
        "tune", help="tune a controller's gains with optuna on sampled plants",
        description="Tune one controller of a campaign's scenario on training plants (robust "
                    "statistic of a cost), store the study in DIR/study.sqlite, write the best "
                    "gains as TOML and validate them on held-out plants. Needs the tune extra "
                    "(pip install 'fxtrbf[tune]'). Packaged studies: "
                    f"{', '.join(packaged_studies())}.")
    tune.add_argument("study", nargs="?", help="study name or .toml file (omit to list)")
    tune.add_argument("--trials", type=int, help="override the file's number of trials "
                                                 "(with --resume: go on up to N)")
    add_run_options(tune, "study")
    tune.add_argument("--no-validation", action="store_true", help="skip the held-out campaign")
    tune.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run (or list, or print) a study; returns the exit status."""
    from .spec import load_study, study_path

    if args.study is None:
        for name in packaged_studies():
            print(name)
        print("\nprint one with `fxtrbf tune NAME --print > my.toml`, edit it, run "
              "`fxtrbf tune my.toml --out DIR`")
        return 0
    if args.print_file:
        sys.stdout.write(study_path(args.study).read_text())
        return 0
    if not args.out:
        print("fxtrbf tune: error: --out DIR is required", file=sys.stderr)
        return 2
    try:
        import optuna  # noqa: F401
    except ImportError:
        print("fxtrbf tune: error: tuning needs optuna: pip install 'fxtrbf[tune]'", file=sys.stderr)
        return 2
    from .run import run_tuning

    spec = load_study(args.study, trials=args.trials, duration=args.duration, dt=args.dt)
    study, tuned, validation = run_tuning(
        spec, args.out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
        force=args.force, progress=not args.quiet, validate=not args.no_validation)
    print(f"{len(study.trials)} trials; best gains: {args.out}/best_gains.toml; report: "
          f"{args.out}/report.md")
    if validation is not None:
        for controller in validation.controllers:
            rate, _, _ = validation.success_rate(controller)
            print(f"  {validation.label(controller):34s} tracked {100 * rate:5.1f} % of "
                  f"{len(validation.samples)} held-out plants")
    return 0
