"""What the controller measures: the plant's state through a sensor model (seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InvalidParameter


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured state (seeded).

    Attributes:
        position_std: Standard deviation on q [rad], >= 0.
        velocity_std: Standard deviation on v [rad/s], >= 0.
        seed: Seed of the generator.
    """

    position_std: float = 0.0
    velocity_std: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_std", "velocity_std"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value) and value >= 0):
                raise InvalidParameter(f"measurement noise {name} must be a finite number >= 0, "
                                       f"got {value!r}")
