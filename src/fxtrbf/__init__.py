"""fxtrbf: fixed-time sliding mode control with an adaptive RBF network, for any serial arm.

The data flow: a :class:`RobotModel` (Pinocchio) is the nominal model; a perturbed copy is the
plant (:mod:`fxtrbf.perturb`); a :class:`Reference` gives ``(q_d, qd_d, qdd_d)``; a controller
(:mod:`fxtrbf.controllers`) turns state and reference into torque, one tick at a time;
:func:`simulate` closes the loop and returns a :class:`Result`, which :mod:`fxtrbf.metrics`,
:mod:`fxtrbf.plots` and :mod:`fxtrbf.playback` read. The application layer (scenario files,
``reproduce``, ``track``, the command line) is :mod:`fxtrbf.app`. See docs/architecture.md.

The names below are imported on first use, so ``import fxtrbf`` is instant and numba,
Pinocchio, meshcat and matplotlib load only when something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "RobotModel": "model",
    "Controller": "controllers",
    "ControlOutput": "controllers",
    "FixedTimeSMC": "controllers",
    "FixedTimeSMCRBF": "controllers",
    "SlidingModeControl": "controllers",
    "ComputedTorque": "controllers",
    "SlidingMode": "controllers",
    "Composition": "sliding",
    "FixedTimeGains": "controllers",
    "SMCGains": "controllers",
    "CTCGains": "controllers",
    "CONTROLLERS": "controllers",
    "build_controller": "controllers",
    "TorqueSaturationWarning": "controllers",
    "RBFParameters": "rbf",
    "Reference": "reference",
    "JointSinusoid": "reference",
    "QuinticMove": "reference",
    "TwoLinkCircle": "reference",
    "CartesianCircle": "reference",
    "Tabulated": "reference",
    "default_sinusoid": "reference",
    "simulate": "simulator",
    "MeasurementNoise": "sensing",
    "SinusoidalDisturbance": "disturbances",
    "StepDisturbance": "disturbances",
    "Result": "result",
    "load_scenario": "app.scenario",
    "scale_link_mass": "perturb",
    "scale_link_length": "perturb",
    "add_payload": "perturb",
    "payload_plant": "perturb",
    "LinearRamp": "perturb",
    "TimeVaryingMass": "perturb",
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
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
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
    from .controllers import (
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
    from .disturbances import SinusoidalDisturbance, StepDisturbance
    from .errors import (
        CampaignDatabaseError,
        FxtrbfError,
        IncompleteOutput,
        InvalidParameter,
        InvalidScenario,
        InvalidState,
        LinkNotFound,
        ModelError,
        OutputExists,
        OutputNotWritable,
        ResultFileError,
        RobotNotFound,
        SimulationDiverged,
        ViewerError,
    )
    from .model import RobotModel
    from .perturb import (
        LinearRamp,
        TimeVaryingMass,
        add_payload,
        payload_plant,
        scale_link_length,
        scale_link_mass,
    )
    from .rbf import RBFParameters
    from .reference import (
        CartesianCircle,
        JointSinusoid,
        QuinticMove,
        Reference,
        Tabulated,
        TwoLinkCircle,
        default_sinusoid,
    )
    from .result import Result
    from .sensing import MeasurementNoise
    from .simulator import simulate
    from .sliding import Composition
