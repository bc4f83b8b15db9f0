"""fxtrbf: fixed-time sliding mode control with an adaptive RBF network, for any serial arm.

The data flow: a :class:`RobotModel` (Pinocchio) is the nominal model; a perturbed copy is the
plant (:mod:`fxtrbf.robot.perturb`); a :class:`Reference` gives ``(q_d, qd_d, qdd_d)``; a controller
(:mod:`fxtrbf.control`) turns state and reference into torque, one tick at a time;
:func:`simulate` closes the loop and returns a :class:`Result`, which :mod:`fxtrbf.analysis.metrics`,
:mod:`fxtrbf.analysis.plots` and :mod:`fxtrbf.analysis.playback` read. The application layer (scenario files,
``reproduce``, ``track``, the command line) is :mod:`fxtrbf.app`. See docs/architecture.md.

The names below are imported on first use, so ``import fxtrbf`` is instant and numba,
Pinocchio, meshcat and matplotlib load only when something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .version import __version__

#: Public name -> the module that defines it.
_EXPORTS = {
    "RobotModel": "robot.model",
    "Controller": "control",
    "ControlOutput": "control",
    "FixedTimeSMC": "control",
    "FixedTimeSMCRBF": "control",
    "SlidingModeControl": "control",
    "ComputedTorque": "control",
    "SlidingMode": "control",
    "Composition": "control.sliding",
    "FixedTimeGains": "control",
    "SMCGains": "control",
    "CTCGains": "control",
    "CONTROLLERS": "control",
    "build_controller": "control",
    "TorqueSaturationWarning": "control",
    "RBFParameters": "control.sliding.rbf",
    "Reference": "sim.reference",
    "JointSinusoid": "sim.reference",
    "QuinticMove": "sim.reference",
    "TwoLinkCircle": "sim.reference",
    "CartesianCircle": "sim.reference",
    "Tabulated": "sim.reference",
    "default_sinusoid": "sim.reference",
    "simulate": "sim.simulator",
    "MeasurementNoise": "sim.sensing",
    "SinusoidalDisturbance": "sim.disturbances",
    "StepDisturbance": "sim.disturbances",
    "Result": "sim.result",
    "load_scenario": "app.scenario",
    "scale_link_mass": "robot.perturb",
    "scale_link_length": "robot.perturb",
    "add_payload": "robot.perturb",
    "payload_plant": "robot.perturb",
    "LinearRamp": "robot.perturb",
    "TimeVaryingMass": "robot.perturb",
    "FxtrbfError": "errors",
    "ModelError": "errors",
    "RobotNotFound": "errors",
    "LinkNotFound": "errors",
    "InvalidState": "errors",
    "InvalidParameter": "errors",
    "InvalidScenario": "errors",
    "ResultFileError": "errors",
    "OutputExists": "errors",
    "CampaignDatabaseError": "errors",
    "OutputNotWritable": "errors",
    "IncompleteOutput": "errors",
    "SimulationDiverged": "errors",
    "ViewerError": "errors",
    "RobotUnreachable": "errors",
    "RobotConnectionLost": "errors",
    "MissingExtra": "errors",
    "drive": "hardware.drive",
    "SafetySettings": "hardware.safety",
    "RobotLimits": "hardware.interface",
    "MujocoPlant": "sim.mujoco_plant",
}

__all__ = sorted(_EXPORTS) + ["__version__", "metrics", "plots"]


#: Modules of the analysis layer that the public API names as modules (``from fxtrbf import metrics``).
_MODULES = {"metrics": "analysis.metrics", "plots": "analysis.plots"}


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        value = importlib.import_module(f".{_MODULES[name]}", __name__)
        globals()[name] = value
        return value
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'fxtrbf' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from .app.scenario import load_scenario
    from .control import (
        CONTROLLERS,
        ComputedTorque,
        Controller,
        ControlOutput,
        CTCGains,
        FixedTimeGains,
        FixedTimeSMC,
        FixedTimeSMCRBF,
        SlidingMode,
        SlidingModeControl,
        SMCGains,
        TorqueSaturationWarning,
        build_controller,
    )
    from .control.sliding import Composition
    from .control.sliding.rbf import RBFParameters
    from .errors import (
        CampaignDatabaseError,
        FxtrbfError,
        IncompleteOutput,
        InvalidParameter,
        InvalidScenario,
        InvalidState,
        LinkNotFound,
        MissingExtra,
        ModelError,
        OutputExists,
        OutputNotWritable,
        ResultFileError,
        RobotConnectionLost,
        RobotNotFound,
        RobotUnreachable,
        SimulationDiverged,
        ViewerError,
    )
    from .hardware.drive import drive
    from .hardware.interface import RobotLimits
    from .hardware.safety import SafetySettings
    from .robot.model import RobotModel
    from .robot.perturb import (
        LinearRamp,
        TimeVaryingMass,
        add_payload,
        payload_plant,
        scale_link_length,
        scale_link_mass,
    )
    from .sim.disturbances import SinusoidalDisturbance, StepDisturbance
    from .sim.mujoco_plant import MujocoPlant
    from .sim.reference import (
        CartesianCircle,
        JointSinusoid,
        QuinticMove,
        Reference,
        Tabulated,
        TwoLinkCircle,
        default_sinusoid,
    )
    from .sim.result import Result
    from .sim.sensing import MeasurementNoise
    from .sim.simulator import simulate
