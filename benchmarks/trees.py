"""Measuring this tree against another, alternated: a benchmark script run in fresh interpreters.

A script that compares trees (``dynamics_kernels.py``, ``section51_ticks.py``) prints its
measurement as JSON when given ``--json``; :func:`alternate` runs it on this tree's ``src``
folder and, with a baseline, on the other tree's, one after the other three times, so that a
machine whose speed changes over the minutes weighs on both alike.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from collections.abc import Callable
from typing import Any

#: This tree's ``src`` folder.
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")


def in_tree(script: str, src: str) -> Any:
    """``python script --json`` in a fresh interpreter on the fxtrbf of ``src``, its JSON read."""
    env = {**os.environ, "PYTHONPATH": os.path.abspath(src)}
    done = subprocess.run([sys.executable, script, "--json"], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout)


def alternate(script: str, baseline: str | None) -> tuple[list[Any], list[Any]]:
    """``(this tree's measurements, the baseline's)``: three of each, alternated, with a
    baseline ``src`` folder; one of this tree's (and none) without."""
    ours, theirs = [], []
    for _ in range(3 if baseline else 1):
        if baseline:
            theirs.append(in_tree(script, baseline))
        ours.append(in_tree(script, HERE))
    return ours, theirs


def command_line(script: str, description: str, measure: Callable[[], Any],
                 argv: list[str] | None) -> tuple[list[Any], list[Any]] | None:
    """The command line of a script that compares trees: ``[--baseline SRC]``.

    With the hidden ``--json`` (how :func:`in_tree` runs it) it prints ``measure()`` as JSON
    and returns None; otherwise it returns :func:`alternate`'s measurements to tabulate.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--baseline", help="the src folder of another fxtrbf tree")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.json:
        print(json.dumps(measure()))
        return None
    return alternate(script, args.baseline)


def median_of(runs: list[Any], *keys: str) -> float:
    """The median over ``runs`` of ``run[key][key]...``."""
    values = []
    for run in runs:
        for key in keys:
            run = run[key]
        values.append(run)
    return statistics.median(values)
