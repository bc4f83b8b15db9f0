"""fxtrbf: fixed-time sliding mode control with an adaptive RBF network, for any serial arm.

The data flow: a :class:`RobotModel` (Pinocchio) is the nominal model; a perturbed copy is the
plant (:mod:`fxtrbf.perturb`); a :class:`Reference` gives ``(q_d, qd_d, qdd_d)``; a controller
(:mod:`fxtrbf.controllers`) turns state and reference into torque; :func:`simulate` closes the
loop and returns a :class:`Result`, which :mod:`fxtrbf.metrics`, :mod:`fxtrbf.plots` and
:mod:`fxtrbf.playback` read. meshcat and matplotlib are imported only where they are used.
"""

from .controllers import (
    ComputedTorque,
    Controller,
    CTCGains,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    SMCGains,
    TorqueSaturationWarning,
)
from .errors import (
    FxtrbfError,
    InvalidParameter,
    InvalidScenario,
    InvalidState,
    LinkNotFound,
    ModelError,
    OutputExists,
    ResultFileError,
    RobotNotFound,
    SimulationDiverged,
)
from .model import RobotModel
from .perturb import LinearRamp, TimeVaryingMass, add_payload, scale_link_length, scale_link_mass
from .rbf import RBFParameters
from .reference import JointSinusoid, QuinticMove, Reference, TwoLinkCircle
from .result import Result
from .scenario import load_scenario
from .simulate import MeasurementNoise, SinusoidalDisturbance, StepDisturbance, simulate

__version__ = "0.1.0"

__all__ = [
    "RobotModel",
    "Controller",
    "FixedTimeSMC",
    "FixedTimeSMCRBF",
    "SlidingModeControl",
    "ComputedTorque",
    "FixedTimeGains",
    "SMCGains",
    "CTCGains",
    "RBFParameters",
    "TorqueSaturationWarning",
    "Reference",
    "JointSinusoid",
    "QuinticMove",
    "TwoLinkCircle",
    "simulate",
    "MeasurementNoise",
    "SinusoidalDisturbance",
    "StepDisturbance",
    "Result",
    "load_scenario",
    "scale_link_mass",
    "scale_link_length",
    "add_payload",
    "LinearRamp",
    "TimeVaryingMass",
    "FxtrbfError",
    "ModelError",
    "RobotNotFound",
    "LinkNotFound",
    "InvalidState",
    "InvalidParameter",
    "InvalidScenario",
    "ResultFileError",
    "OutputExists",
    "SimulationDiverged",
    "__version__",
]
