"""Measuring this tree against another, alternated: a benchmark script run in fresh interpreters.

A script that compares trees (``dynamics_kernels.py``, ``section51_ticks.py``) prints its
measurement as JSON when given ``--json``; :func:`alternate` runs it on this tree's ``src``
folder and, with a baseline, on the other tree's, one after the other three times, so that a
machine whose speed changes over the minutes weighs on both alike.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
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
