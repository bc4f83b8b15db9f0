"""``fxtrbf campaign``: the command line of :func:`~fxtrbf.app.campaign.run.run_campaign`."""

from __future__ import annotations

import argparse
import sys

from .load import packaged_campaigns


def add_parser(commands) -> None:
    """Add the ``campaign`` subcommand to the ``fxtrbf`` parser's ``commands``."""
    camp = commands.add_parser(
        "campaign", help="Monte-Carlo robustness campaign: controllers on sampled plants",
        description="Run a campaign file's controllers on sampled plants (paired), store the "
                    "runs in DIR/campaign.sqlite as they finish, and write DIR/report.md. "
                    f"Packaged campaigns: {', '.join(packaged_campaigns())}.")
    camp.add_argument("campaign", nargs="?", help="campaign name or .toml file (omit to list)")
    camp.add_argument("--samples", type=int, help="override the file's number of samples")
    add_run_options(camp, "campaign")
    camp.set_defaults(func=run)


def add_run_options(parser: argparse.ArgumentParser, what: str) -> None:
    """The options ``campaign`` and ``tune`` share: output, overrides, where to run, resume."""
    parser.add_argument("--out", help="output folder (required to run)")
    parser.add_argument("--duration", type=float, help="override the scenario's run duration [s]")
    parser.add_argument("--dt", type=float, help="override the control period [s]")
    parser.add_argument("--workers", type=int, default=1,
                        help="local worker processes (default 1: this process)")
    parser.add_argument("--scheduler", help="Dask scheduler address tcp://HOST:PORT (needs the "
                                            "cluster extra: pip install 'fxtrbf[cluster]')")
    parser.add_argument("--resume", action="store_true", help=f"go on with the {what} in --out")
    parser.add_argument("--force", action="store_true", help="replace an earlier output in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--print", dest="print_file", action="store_true",
                        help=f"print the {what} file (to copy and edit) and exit")


def run(args: argparse.Namespace) -> int:
    """Run (or list, or print) a campaign; returns the exit status."""
    from .load import campaign_path
    from .run import run_campaign

    if args.campaign is None:
        for name in packaged_campaigns():
            print(name)
        print("\nprint one with `fxtrbf campaign NAME --print > my.toml`, edit it, run "
              "`fxtrbf campaign my.toml --out DIR`")
        return 0
    if args.print_file:
        sys.stdout.write(campaign_path(args.campaign).read_text())
        return 0
    if not args.out:
        print("fxtrbf campaign: error: --out DIR is required (the folder for the database and "
              "the report)", file=sys.stderr)
        return 2
    from .load import load_campaign

    spec = load_campaign(args.campaign, samples=args.samples, duration=args.duration, dt=args.dt)
    results = run_campaign(spec, args.out,
                           workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                           force=args.force, progress=not args.quiet)
    print(f"{len(results.samples)} samples x {len(results.controllers)} controllers; "
          f"report: {args.out}/report.md")
    for controller in results.controllers:
        rate, low, high = results.success_rate(controller)
        print(f"  {results.label(controller):28s} tracked {100 * rate:5.1f} % "
              f"(95 % CI {100 * low:.0f}-{100 * high:.0f} %)")
    return 0
