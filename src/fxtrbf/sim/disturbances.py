"""Torque disturbances on the plant: callables ``d(t)`` [N m] added to the control torque."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..validation import finite_real

#: A disturbance: time [s] to torque [N m], one entry per joint.
Disturbance = Callable[[float], np.ndarray]

#: Largest disturbance torque accepted [N m]: beyond it a value is a unit error, not a push.
MAX_TORQUE = 1e6


def _torques(owner: str, name: str, value) -> float | tuple[float, ...]:
    """``value`` as a finite torque or a tuple of them [N m], or :class:`InvalidParameter`."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    items = value if isinstance(value, (list, tuple)) else [value]
    if not items or not all(finite_real(x) and abs(float(x)) <= MAX_TORQUE for x in items):
        raise InvalidParameter(f"{owner} {name} must be a finite number of N m (|x| <= "
                               f"{MAX_TORQUE:g}) or a list of them, one per joint; got {value!r}")
    floats = tuple(float(x) for x in items)
    return floats if isinstance(value, (list, tuple)) else floats[0]


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """An additive torque ``amplitude * sin(2 pi frequency t)`` per joint [N m]."""

    amplitude: Sequence[float] | float
    frequency: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude",
                           _torques("SinusoidalDisturbance", "amplitude", self.amplitude))
        if not (finite_real(self.frequency) and self.frequency >= 0):
            raise InvalidParameter(f"SinusoidalDisturbance frequency must be a finite number of Hz "
                                   f">= 0, got {self.frequency!r}")

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.amplitude, dtype=float) * math.sin(2 * math.pi * self.frequency * t)


@dataclass(frozen=True)
class StepDisturbance:
    """An additive torque [N m] that switches on at ``t0`` [s]."""

    torque: Sequence[float] | float
    t0: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "torque", _torques("StepDisturbance", "torque", self.torque))
        if not finite_real(self.t0):
            raise InvalidParameter(f"StepDisturbance t0 must be a finite time [s], got {self.t0!r}")

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.torque, dtype=float) * (1.0 if t >= self.t0 else 0.0)
