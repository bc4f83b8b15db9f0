"""What the controller measures: the plant's state through a sensor model (seeded).

A :class:`SensorModel` is a frozen description; :meth:`SensorModel.sensor` makes the stateful
:class:`Sensor` of one run, whose ``measure(t, q, v)`` turns the true state into what the
controller sees, in this order:

1. position noise (Gaussian, ``position_noise`` [rad]) and encoder quantisation
   (``counts_per_revolution``: q rounded to multiples of ``2 pi / counts``);
2. velocity: the drive's (true v plus ``velocity_noise`` [rad/s]), or estimated from the
   measured positions (:mod:`fxtrbf.velocity`: ``"difference"``, ``"low_pass"``, ``"levant"``);
3. a measurement delay of ``delay`` ticks (the controller sees what was measured ``delay``
   ticks before; until then, the first measurement).

``jitter`` [s] moves each control tick time (after the first) by a uniform random amount in
``[-jitter, jitter]`` around ``k dt``: the simulator holds each torque until the next (jittered)
tick, and the controller integrates its adaptation over the real intervals.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import InvalidParameter
from .validation import finite_real
from .velocity import FiniteDifference, LevantDifferentiator, LowPassDifference, VelocityEstimator

VelocitySource = Literal["measured", "difference", "low_pass", "levant"]
VELOCITY_SOURCES = ("measured", "difference", "low_pass", "levant")


@dataclass(frozen=True)
class SensorModel:
    """How the controller measures the state.

    Attributes:
        position_noise: Standard deviation of the noise on q [rad], >= 0.
        velocity_noise: Standard deviation of the noise on the drive's v [rad/s], >= 0 (with
            ``velocity="measured"`` only).
        counts_per_revolution: Encoder resolution; 0 for none. Quantises q to ``2 pi / counts``.
        velocity: ``"measured"`` (the drive reports v), ``"difference"``, ``"low_pass"``
            (difference + first-order filter) or ``"levant"`` (robust exact differentiator).
        cutoff: Cutoff of ``"low_pass"`` [Hz], > 0.
        lipschitz: ``L`` of ``"levant"``, a bound on ``|q_ddot|`` [rad/s^2], > 0.
        delay: Measurement delay [control ticks], >= 0.
        jitter: Largest deviation of a tick time from ``k dt`` [s], >= 0, below ``dt / 2``.
        seed: Seed of the noise and jitter generators.
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    counts_per_revolution: int = 0
    velocity: VelocitySource = "measured"
    cutoff: float = 100.0
    lipschitz: float = 50.0
    delay: int = 0
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name, unit in (("position_noise", "rad"), ("velocity_noise", "rad/s"),
                           ("jitter", "s")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and finite_real(value) and value >= 0):
                raise InvalidParameter(f"sensing {name} must be a finite number >= 0 [{unit}], "
                                       f"got {value!r}")
        for name, unit in (("cutoff", "Hz"), ("lipschitz", "rad/s^2")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and finite_real(value) and value > 0):
                raise InvalidParameter(f"sensing {name} must be a finite number > 0 [{unit}], "
                                       f"got {value!r}")
        for name, high in (("counts_per_revolution", 2**40), ("delay", 10_000), ("seed", 2**63)):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, int) and 0 <= value <= high):
                raise InvalidParameter(f"sensing {name} must be an integer in [0, {high}], "
                                       f"got {value!r}")
        if self.velocity not in VELOCITY_SOURCES:
            raise InvalidParameter(f"sensing velocity must be one of {', '.join(VELOCITY_SOURCES)},"
                                   f" got {self.velocity!r}")
        if self.velocity_noise > 0 and self.velocity != "measured":
            raise InvalidParameter(
                f"velocity_noise applies to a measured velocity; with velocity={self.velocity!r} "
                "the velocity comes from the (noisy) positions: set position_noise instead")

    @property
    def is_exact(self) -> bool:
        """Whether the controller sees the true state at the nominal tick times."""
        return self == SensorModel(seed=self.seed)

    def check_period(self, dt: float) -> None:
        """Raise unless the jitter is below half the control period ``dt`` [s]."""
        if self.jitter >= 0.5 * dt:
            raise InvalidParameter(
                f"sensing jitter {self.jitter:g} s must be below half the control period "
                f"({0.5 * dt:g} s), or ticks could come out of order")

    def estimator(self, n: int) -> VelocityEstimator | None:
        """The velocity estimator of ``velocity`` for ``n`` joints (None for ``"measured"``)."""
        if self.velocity == "difference":
            return FiniteDifference(n)
        if self.velocity == "low_pass":
            return LowPassDifference(n, self.cutoff)
        if self.velocity == "levant":
            return LevantDifferentiator(n, self.lipschitz)
        return None

    def sensor(self, n: int) -> Sensor:
        """A fresh, seeded :class:`Sensor` for a run on ``n`` joints."""
        return Sensor(self, n)

    def tick_times(self, ticks: int, dt: float) -> np.ndarray:
        """The control tick times [s]: ``k dt`` moved by the seeded jitter (none at k = 0)."""
        self.check_period(dt)
        times = np.arange(ticks) * dt
        if self.jitter > 0 and ticks > 1:
            rng = np.random.default_rng([self.seed, 1])
            times[1:] += rng.uniform(-self.jitter, self.jitter, ticks - 1)
        return times


class Sensor:
    """The stateful sensor of one run (made by :meth:`SensorModel.sensor`)."""

    def __init__(self, model: SensorModel, n: int) -> None:
        self.model = model
        self.n = n
        self._rng = np.random.default_rng([model.seed, 0])
        self._estimator = model.estimator(n)
        self._step = 2.0 * math.pi / model.counts_per_revolution if model.counts_per_revolution else 0.0
        self._history: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=model.delay + 1)

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller sees at time ``t`` [s] of the true ``q`` [rad], ``v`` [rad/s]."""
        m = self.model
        q_meas = q + self._rng.normal(0.0, m.position_noise, self.n) if m.position_noise else q.copy()
        if self._step:
            q_meas = np.round(q_meas / self._step) * self._step
        if self._estimator is None:
            v_meas = v + self._rng.normal(0.0, m.velocity_noise, self.n) if m.velocity_noise else v.copy()
        else:
            v_meas = self._estimator.update(t, q_meas)
        self._history.append((q_meas, v_meas))
        return self._history[0]


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured state (seeded): the simplest :class:`SensorModel`.

    Attributes:
        position_std: Standard deviation on q [rad], >= 0.
        velocity_std: Standard deviation on v [rad/s], >= 0.
        seed: Seed of the generator.
    """

    position_std: float = 0.0
    velocity_std: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        self.sensor_model()  # checks the values

    def sensor_model(self) -> SensorModel:
        """The same noise as a :class:`SensorModel`."""
        return SensorModel(position_noise=self.position_std, velocity_noise=self.velocity_std,
                           seed=self.seed)
