"""``fxtrbf drive``: one controller on a robot, the record saved like a simulation's.

Two robots: ``franka HOST`` (a Franka FR3 through libfranka's protocol, or franky-sim) and
``sim ROBOT`` (a :class:`~fxtrbf.hardware.simulated.SimulatedRobot`: fxtrbf's own plant, or MuJoCo
with ``--plant mujoco[:FILE.xml]``, optionally adding gravity itself like a Franka). The output
folder is owned as ``run`` owns it (checked before connecting, atomic files, ``manifest.json``
last): the record (``.npz`` + ``.json``), the metric suite (``metrics.csv``, ``metrics.json``)
and the safety layer's events (``safety.json``). Ctrl-C is a controlled stop; the record up to
the arm's rest is saved.
"""

from __future__ import annotations

import json
import signal
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import build_controller
from ..control.base import Controller
from ..errors import InvalidParameter
from ..hardware.drive import drive
from ..hardware.interface import RobotInterface
from ..hardware.safety import SafetySettings
from ..sim.reference import QuinticMove, Reference, default_sinusoid
from ..sim.result import Result
from .output import OutputFolder
from .scenario import load_controllers
from .track import metrics_files, metrics_table

#: References ``fxtrbf drive`` builds.
REFERENCES = ("sinusoid", "quintic")


@dataclass(frozen=True)
class DriveRun:
    """What one ``fxtrbf drive`` did.

    Attributes:
        result: The record.
        table: The metrics as the Markdown table ``run`` prints.
        stopped: Why the motion stopped early (None when it finished its reference).
        window: The metric window [s].
    """

    result: Result
    table: str
    stopped: str | None
    window: tuple[float, float]


def make_reference(kind: str, model, *, amplitude: float, frequency: float,
                   duration: float, start: np.ndarray) -> Reference:
    """The reference of a drive: a joint sinusoid, or a quintic move out from ``start`` and back."""
    if kind == "sinusoid":
        return default_sinusoid(model, amplitude=amplitude, frequency=frequency)
    if kind == "quintic":
        return QuinticMove(list(start), list(np.clip(start + amplitude, model.lower_position_limit,
                                                     model.upper_position_limit)),
                           0.5, max(duration - 1.0, 0.5))
    raise InvalidParameter(f"reference must be one of {', '.join(REFERENCES)}, got {kind!r}")


def make_controller(model, period: float, *, kind: str, gains: str | None,
                    operating_points) -> Controller:
    """``kind`` with default gains, or the table named ``kind`` of a gains file."""
    if gains is None:
        return build_controller(kind, model, period=period, operating_points=operating_points)
    specs = {spec.name: spec for spec in load_controllers(gains)}
    if kind not in specs:
        raise InvalidParameter(f"{gains} has no [controllers.{kind}] table; it has "
                               f"{', '.join(sorted(specs))}: pass --controller NAME")
    return specs[kind].build(model, period, operating_points=operating_points)


def run_drive(robot: RobotInterface, folder: OutputFolder, *, kind: str, gains: str | None,
              reference: str, duration: float, amplitude: float, frequency: float,
              safety: SafetySettings | None = None, metadata: dict[str, Any] | None = None
              ) -> DriveRun:
    """Drive ``robot`` with one controller and save everything into ``folder``."""
    model = robot.model
    start = robot.current_state()
    tracked = make_reference(reference, model, amplitude=amplitude, frequency=frequency,
                             duration=duration, start=np.asarray(start.q, dtype=float))
    samples = tracked.tabulate(np.linspace(0.0, duration, 101))
    controller = make_controller(model, robot.period, kind=kind, gains=gains,
                                 operating_points=samples)
    # Ctrl-C must reach the loop as KeyboardInterrupt (a controlled stop), even when this
    # process inherited SIGINT ignored
    signal.signal(signal.SIGINT, signal.default_int_handler)
    metadata = dict(metadata or {})
    urdf = getattr(robot, "urdf", None)
    if isinstance(urdf, str) and model.source.kind == "urdf_string":
        # a robot that sent its URDF: kept beside the record, which names it, so that
        # `fxtrbf play` and `fxtrbf plot` rebuild the robot from the folder
        path = folder.write_text("robot.urdf", urdf)
        metadata["robot"] = {**model.source.to_dict(), "kind": "urdf",
                             "reference": str(path.resolve())}
    result = drive(robot, controller, tracked, duration=duration, safety=safety,
                   metadata=metadata)
    stopped = result.metadata.get("stopped")
    stem = f"{model.name}_{kind}"
    folder.save_result(result, stem)
    window = (min(1.0, duration / 2), duration)
    table_text, summaries = metrics_files({kind: result}, window)
    folder.write_text("metrics.csv", table_text)
    folder.write_text("metrics.json", summaries)
    safety_summary = {"robot": robot.name, "stopped": stopped, **result.metadata["safety"],
                      "timing": result.metadata["timing"]}
    folder.write_text("safety.json", json.dumps(safety_summary, indent=2) + "\n")
    folder.finish(stopped=[stem] if stopped else [])
    return DriveRun(result, metrics_table({kind: result}, window), stopped, window)


__all__ = ["REFERENCES", "DriveRun", "make_controller", "make_reference", "run_drive"]
