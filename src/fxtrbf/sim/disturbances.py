"""Torque disturbances on the plant: callables ``d(t)`` [N m] added to the control torque."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: A disturbance: time [s] to torque [N m], one entry per joint.
Disturbance = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """An additive torque ``amplitude * sin(2 pi frequency t)`` per joint [N m]."""

    amplitude: Sequence[float] | float
    frequency: float = 1.0

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.amplitude, dtype=float) * math.sin(2 * math.pi * self.frequency * t)


@dataclass(frozen=True)
class StepDisturbance:
    """An additive torque [N m] that switches on at ``t0`` [s]."""

    torque: Sequence[float] | float
    t0: float = 0.0

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.torque, dtype=float) * (1.0 if t >= self.t0 else 0.0)
