"""The engineer's path: default controllers, references and uncertain plants for any arm.

These helpers choose sensible defaults from the robot itself (joint ranges, speed limits, link
masses), so that a user can compare controllers on their own arm in a few lines::

    robot = RobotModel.load("ur5")
    reference = default_sinusoid(robot)
    plant = add_payload(robot, "tool0", 2.0)
    results = compare(robot, plant, reference, duration=10.0)
    print(metrics_table(results))
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import metrics
from .controllers import (
    ComputedTorque,
    Controller,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
)
from .errors import InvalidParameter, SimulationDiverged
from .model import RobotModel
from .perturb import add_payload
from .rbf import RBFParameters
from .reference import JointSinusoid, Reference
from .result import Result
from .simulate import simulate

CONTROLLER_KINDS = ("fxtsmc_rbf", "fxtsmc", "smc", "ctc")


class ReferenceAdjusted(UserWarning):
    """A default reference was made smaller or slower to respect the joint limits."""


def make_controller(
    kind: str,
    robot: RobotModel,
    *,
    period: float = 1e-3,
    mode: str = "residual",
    gains: Any = None,
    rbf: RBFParameters | None = None,
) -> Controller:
    """A controller of ``kind`` (``fxtsmc_rbf``, ``fxtsmc``, ``smc``, ``ctc``) with default gains.

    The defaults are inertia-scaled (gains are accelerations times ``M_ii(q_0)``), so they work
    on the paper's arm and on 6/7-DoF arms alike.
    """
    if kind == "fxtsmc_rbf":
        return FixedTimeSMCRBF(robot, gains, rbf, mode, period)  # type: ignore[arg-type]
    if kind == "fxtsmc":
        return FixedTimeSMC(robot, gains, period)
    if kind == "smc":
        return SlidingModeControl(robot, gains, period)
    if kind == "ctc":
        return ComputedTorque(robot, gains, period)
    raise InvalidParameter(f"unknown controller {kind!r}; choose one of {', '.join(CONTROLLER_KINDS)}")


def joint_centre(robot: RobotModel) -> np.ndarray:
    """Middle of each joint's range, limited to [-pi, pi] for joints with a wide range [rad]."""
    low = np.maximum(robot.lower_position_limit, -math.pi)
    high = np.minimum(robot.upper_position_limit, math.pi)
    return 0.5 * (low + high)


def default_sinusoid(
    robot: RobotModel,
    *,
    amplitude: float = 0.3,
    frequency: float = 0.2,
    fade_in: float = 1.0,
    speed_fraction: float = 0.5,
) -> JointSinusoid:
    """A joint-space sinusoid about the middle of each joint's range, inside its limits.

    Joint ``i`` moves at ``frequency`` Hz with ``amplitude`` rad, less where its range is narrow
    (at most 40 % of the half-range) or where the speed would exceed ``speed_fraction`` of its
    limit. The amplitude fades in over ``fade_in`` s, so the peak speed is at most
    ``A (2 pi f + 1.875 / fade_in)``. Phases are spread over the joints so that they do not
    move in lockstep.
    """
    if not (amplitude > 0 and frequency > 0):
        raise InvalidParameter("amplitude and frequency must be > 0")
    low = np.maximum(robot.lower_position_limit, -math.pi)
    high = np.minimum(robot.upper_position_limit, math.pi)
    omega = 2 * math.pi * frequency
    fade_rate = 1.875 / fade_in if fade_in > 0 else 0.0  # max of the quintic blend's slope
    amplitudes = np.minimum(amplitude, 0.4 * 0.5 * (high - low))
    amplitudes = np.minimum(amplitudes, speed_fraction * robot.velocity_limit / (omega + fade_rate))
    frequencies = np.full(robot.n, float(frequency))
    changed = [name for name, a, f in zip(robot.joint_names, amplitudes, frequencies)
               if a < amplitude or f < frequency]
    if changed:
        warnings.warn(
            f"reference reduced to stay inside the limits of {', '.join(changed)}: amplitudes "
            f"{np.round(amplitudes, 3).tolist()} rad, frequencies "
            f"{np.round(frequencies, 3).tolist()} Hz",
            ReferenceAdjusted,
            stacklevel=2,
        )
    phases = np.linspace(0.0, math.pi, robot.n, endpoint=False)
    return JointSinusoid(joint_centre(robot), amplitudes, frequencies, phases, fade_in=fade_in)


def last_links_mass(robot: RobotModel, links: int = 3) -> float:
    """Total mass of the bodies of the last ``links`` joints [kg]."""
    model = robot.pinocchio_model
    return float(sum(model.inertias[j].mass for j in range(max(1, model.njoints - links),
                                                              model.njoints)))


def payload_plant(
    robot: RobotModel,
    *,
    mass: float | None = None,
    fraction: float = 0.25,
    link: str | None = None,
    com: Sequence[float] = (0.0, 0.0, 0.05),
) -> tuple[RobotModel, float]:
    """The robot with an unknown payload on its tool frame; returns ``(plant, payload_mass)``.

    Args:
        robot: The nominal model (not changed).
        mass: Payload mass [kg]; default ``fraction`` of the mass of the last three links.
        fraction: See ``mass``.
        link: Link or frame that carries it; default: the end-effector frame.
        com: Payload centre of mass in that frame [m].
    """
    payload = float(mass) if mass is not None else fraction * last_links_mass(robot)
    plant = add_payload(robot, link or robot.ee_frame, payload, com)
    return plant, payload


def compare(
    robot: RobotModel,
    plant: Any,
    reference: Reference,
    *,
    controllers: Sequence[str] = CONTROLLER_KINDS,
    duration: float = 10.0,
    period: float = 1e-3,
    mode: str = "residual",
    q0: Sequence[float] | None = None,
) -> dict[str, Result]:
    """Run each controller (built on the nominal ``robot``) on ``plant`` and return the results.

    A run that diverges is kept (its partial record, with ``metadata["diverged"]``) rather
    than stopping the comparison.
    """
    results: dict[str, Result] = {}
    for kind in controllers:
        controller = make_controller(kind, robot, period=period, mode=mode)
        label = f"{kind} ({mode})" if kind == "fxtsmc_rbf" else kind
        try:
            results[kind] = simulate(plant, controller, reference, duration=duration, q0=q0,
                                     metadata={"controller_label": label})
        except SimulationDiverged as error:
            results[kind] = error.result
    return results


def metrics_table(results: dict[str, Result], window: tuple[float, float] | None = None) -> str:
    """A Markdown table of RMSE (all joints), max error, RMS torque and chattering per run."""
    lines = [
        "| controller | RMSE [rad] | max abs(e) [rad] | RMS torque [N m] | chattering [N m/tick] | "
        "saturated [s] | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, result in results.items():
        note = "diverged" if "diverged" in result.metadata else ""
        rms = float(np.sqrt(np.mean(metrics.rmse(result, window) ** 2)))
        torque = float(np.sqrt(np.mean(metrics.rms_torque(result, window) ** 2)))
        lines.append(
            f"| {result.metadata.get('controller_label', name)} | {rms:.3g} | "
            f"{metrics.max_error(result, window).max():.3g} | {torque:.3g} | "
            f"{metrics.chattering_index(result, window).mean():.3g} | "
            f"{metrics.time_saturated(result, window):.3g} | {note} |"
        )
    return "\n".join(lines)
