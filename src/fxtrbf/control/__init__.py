"""Controllers sharing one per-tick interface: ``out = controller.update(t, q, v, q_d, qd_d, qdd_d)``."""

from .base import Controller, ControlOutput, TorqueSaturationWarning
from .ctc import ComputedTorque, CTCGains
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .fxtsmc_rbf import FixedTimeSMCRBF
from .gains import gain_scale
from .registry import CONTROLLERS, PRESETS, ControllerKind, build_controller, controller_kind
from .sliding_mode import SlidingMode
from .smc import SlidingModeControl, SMCGains

__all__ = [
    "Controller",
    "ControlOutput",
    "TorqueSaturationWarning",
    "FixedTimeGains",
    "FixedTimeSMC",
    "FixedTimeSMCRBF",
    "SMCGains",
    "SlidingModeControl",
    "CTCGains",
    "ComputedTorque",
    "SlidingMode",
    "CONTROLLERS",
    "PRESETS",
    "ControllerKind",
    "build_controller",
    "controller_kind",
    "gain_scale",
]
