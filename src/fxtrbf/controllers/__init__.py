"""Controllers sharing one interface: ``tau = controller(t, q, v, q_d, qd_d, qdd_d)``."""

from .base import Controller, TorqueSaturationWarning, gain_scale, unit_direction
from .ctc import ComputedTorque, CTCGains
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .fxtsmc_rbf import FixedTimeSMCRBF
from .smc import SlidingModeControl, SMCGains

__all__ = [
    "Controller",
    "TorqueSaturationWarning",
    "FixedTimeGains",
    "FixedTimeSMC",
    "FixedTimeSMCRBF",
    "SMCGains",
    "SlidingModeControl",
    "CTCGains",
    "ComputedTorque",
    "gain_scale",
    "unit_direction",
]
