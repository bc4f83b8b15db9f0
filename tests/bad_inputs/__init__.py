"""fxtrbf's own bad-input corpus: one module per entry point, each a list of :class:`Case`.

Every case is an input and what it must do: raise fxtrbf's own exception of a stated class
(with a message naming the key or value), or, for a valid input, be accepted. The corpus runs
in CI (``tests/test_bad_inputs.py``) and, outside pytest, with a per-case time limit and a
count per entry point (``benchmarks/bad_inputs.py``, reported in ``docs/reliability.md``).
"""

from __future__ import annotations

import importlib

from .case import OUTCOMES, Case, Outcome, outcome

#: The entry points, in report order: (module of this package, what it covers).
ENTRY_POINTS = (
    ("urdf", "URDF loading: from_urdf, from_urdf_string, RobotModel.load"),
    ("model", "model queries: mass, bias, gravity, forward/inverse dynamics, frames"),
    ("controllers", "controller constructors, gains, update / preview / step, saved state"),
    ("compositions", "SlidingMode, Composition, the parts of fxtrbf.control.sliding, sliding_mode tables"),
    ("references", "JointSinusoid, QuinticMove, TwoLinkCircle, Tabulated, sample, check_limits"),
    ("simulate", "simulate and every keyword"),
    ("sensing", "SensorModel, MeasurementNoise, velocity estimators"),
    ("perturb", "fxtrbf.robot.perturb: scaled links, payloads, friction, time-varying mass"),
    ("scenario", "scenario files: load_scenario, every table and key"),
    ("campaign", "campaign files: load_campaign, run_campaign"),
    ("tune", "tuning files: load_study"),
    ("tune_compositions", "tuning files of a sliding_mode composition: its parts' [space] names"),
    ("result_files", "result files: Result.load, Result.save"),
    ("metrics", "fxtrbf.analysis.metrics on a run: windows, tolerances, bands, cutoffs"),
    ("hardware", "drive, SafetySettings, RobotLimits, SimulatedRobot, MujocoPlant, FrankaRobot, "
                 "with_drive_train, fxtrbf drive"),
    ("cli", "the command line: fxtrbf.app.cli.main for every subcommand"),
    ("fuzz_found", "cases hypothesis found: tests/test_fuzz.py's failures, minimised"),
)


def cases(entry: str) -> list[Case]:
    """The cases of one entry point."""
    return list(importlib.import_module(f".{entry}", __name__).CASES)


def all_cases() -> list[Case]:
    """Every case of the corpus, entry point by entry point."""
    found = [case for entry, _ in ENTRY_POINTS for case in cases(entry)]
    ids = [case.id for case in found]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise AssertionError(f"corpus bug: case ids used twice: {duplicates}")
    return found


__all__ = ["ENTRY_POINTS", "OUTCOMES", "Case", "Outcome", "all_cases", "cases", "outcome"]
