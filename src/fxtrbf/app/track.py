"""The engineer's path: compare controllers on any arm under an uncertain plant.

The defaults come from the robot itself (joint ranges, speed limits, link masses:
:func:`fxtrbf.sim.reference.default_sinusoid`, :func:`fxtrbf.robot.perturb.payload_plant`), so that a
user can compare controllers on their own arm in a few lines::

    robot = RobotModel.load("ur5")
    reference = default_sinusoid(robot)
    plant, _ = payload_plant(robot, mass=2.0)
    results = compare(robot, plant, reference, duration=10.0)
    print(metrics_table(results))
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..analysis import metrics
from ..control import CONTROLLERS, build_controller
from ..errors import InvalidParameter, SimulationDiverged
from ..robot.model import RobotModel
from ..sim.reference import Reference
from ..sim.result import Result
from ..sim.sensing import SensorModel
from ..sim.simulator import simulate
from .scenario import ControllerSpec


def compare(
    robot: RobotModel,
    plant: Any,
    reference: Reference,
    *,
    controllers: Sequence[str] = tuple(CONTROLLERS),
    duration: float = 10.0,
    period: float = 1e-3,
    mode: str = "residual",
    q0: Sequence[float] | None = None,
    sensing: SensorModel | None = None,
    substeps: int | None = None,
    tuned: Sequence[ControllerSpec] = (),
) -> dict[str, Result]:
    """Run each controller (built on the nominal ``robot``) on ``plant`` and return the results.

    ``tuned`` adds controllers with gains of their own (a tuning study's ``best_gains.toml``,
    read by :func:`fxtrbf.app.scenario.load_controllers`), run under their names. A run that
    diverges is kept (its partial record, with ``metadata["diverged"]``) rather than stopping
    the comparison.
    """
    samples = reference.tabulate(np.linspace(0.0, duration, 101))
    built = [build_controller(kind, robot, period=period, mode=mode, operating_points=samples)
             for kind in controllers]
    built += [spec.build(robot, period, operating_points=samples) for spec in tuned]
    names = [*controllers, *(spec.name for spec in tuned)]
    labels = {spec.name: {"controller_name": spec.name, "controller_label": spec.label}
              for spec in tuned}
    results: dict[str, Result] = {}
    for kind, controller in zip(names, built):
        try:
            results[kind] = simulate(plant, controller, reference, duration=duration, q0=q0,
                                     sensing=sensing, substeps=substeps,
                                     metadata=labels.get(kind))
        except SimulationDiverged as error:
            results[kind] = error.result
    return results


#: What ``--plant`` accepts: fxtrbf's own plant, or MuJoCo's (of the URDF, or of an MJCF file).
PLANTS = "model | mujoco | mujoco:FILE.xml"


def mujoco_plant(option: str, robot: RobotModel, *, nominal_drive_train: bool = True):
    """``--plant mujoco[:FILE.xml]``: the plant, and the nominal model that goes with it.

    ``mujoco`` compiles the robot's URDF file with MuJoCo; ``mujoco:FILE.xml`` loads an MJCF
    file whose joints are the robot's (by name, or its arm joints in order; gripper joints are
    welded). With ``nominal_drive_train`` the nominal model takes the file's armature and
    damping (what a user who has the file knows; docs/hardware.md measures both choices).
    """
    from ..sim.mujoco_plant import MujocoPlant

    kind, _, path = option.partition(":")
    if kind != "mujoco" or (not path and _):
        raise InvalidParameter(f"--plant must be one of {PLANTS}, got {option!r}")
    plant = MujocoPlant.from_mjcf(path, robot) if path else MujocoPlant.from_urdf(robot)
    if nominal_drive_train:
        train = plant.drive_train()
        robot = robot.with_drive_train(armature=train["armature"], friction=train["damping"])
    return plant, robot


def metrics_files(results: dict[str, Result],
                  window: tuple[float, float] | None = None) -> tuple[str, str]:
    """The metric suite of ``results`` as ``(metrics.csv, metrics.json)`` texts.

    The CSV is :func:`fxtrbf.analysis.metrics.table` (one row per run, every metric reduced over the
    joints; ``inf`` where a joint never settles or reaches); the JSON holds
    :func:`fxtrbf.analysis.metrics.summary` per run (every metric per joint, null for ``inf``) with the
    units, and the window each run was taken over: ``window`` [s], or the whole record for a run
    that stopped before it.
    """
    rows, summaries = [], {}
    for name, result in results.items():
        try:
            row, = metrics.table({name: result}, window)
            used = window
        except InvalidParameter:  # a run that stopped before the window: the whole record
            row, = metrics.table({name: result})
            used = None
        row["window"] = "whole run" if used is None else f"{used[0]:g}..{used[1]:g} s"
        rows.append(row)
        summaries[name] = {"window": list(used) if used else None,
                           **metrics.summary(result, used)}
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]) if rows else ["run"])
    writer.writeheader()
    writer.writerows(rows)
    units = {metric: unit for metric, _, unit in metrics.TABLE_COLUMNS}
    text = json.dumps(_finite({"units": units, "runs": summaries}), indent=2, allow_nan=False)
    return buffer.getvalue(), text + "\n"


def _finite(value: Any) -> Any:
    """``value`` with every infinite or NaN number as None (JSON has neither)."""
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(item) for item in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def metrics_table(results: dict[str, Result], window: tuple[float, float] | None = None) -> str:
    """A Markdown table of the metrics of each run, which ``fxtrbf run`` and ``fxtrbf track`` print.

    One row per run: RMSE over all joints and per joint, max error, RMS torque, the chattering
    measures of :mod:`fxtrbf.analysis.metrics` (mean |delta tau| per tick, total variation per second,
    fraction of the torque power above 20 Hz; means over the joints) and saturated time, over
    ``window`` [s] (the whole run if None).
    """
    header = ["controller", "RMSE [rad]", "RMSE per joint [rad]", "max abs(e) [rad]",
              "RMS torque [N m]", "mean abs(dtau) [N m/tick]", "TV [N m/s]", "power > 20 Hz",
              "saturated [s]", "note"]
    rows = []
    for name, result in results.items():
        try:
            per_joint = metrics.rmse(result, window)
            mask_window = window
        except InvalidParameter:  # a run that stopped before the window: the whole record
            per_joint, mask_window = metrics.rmse(result), None
        note = "diverged" if "diverged" in result.metadata else ""
        if mask_window != window:
            note = (note + "; " if note else "") + "whole run (ended before the window)"
        torque = float(np.sqrt(np.mean(metrics.rms_torque(result, mask_window) ** 2)))
        rows.append([
            str(result.metadata.get("controller_label", name)),
            f"{float(np.sqrt(np.mean(per_joint**2))):.3g}",
            " ".join(f"{x:.2g}" for x in per_joint),
            f"{metrics.max_error(result, mask_window).max():.3g}",
            f"{torque:.3g}",
            f"{metrics.torque_change_per_tick(result, mask_window).mean():.3g}",
            f"{metrics.total_variation_rate(result, mask_window).mean():.3g}",
            _power_fraction(result, mask_window),
            f"{metrics.time_saturated(result, mask_window):.3g}",
            note,
        ])
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(header)]
    lines = ["| " + " | ".join(h.ljust(w) for h, w in zip(header, widths)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in rows]
    return "\n".join(lines)


def _power_fraction(result: Result, window) -> str:
    """The high-frequency power fraction as text, or "—" where the run's Nyquist is <= 20 Hz."""
    try:
        return f"{metrics.high_frequency_power_fraction(result, window).mean():.2g}"
    except InvalidParameter:
        return "—"
