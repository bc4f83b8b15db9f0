"""What the controller measures: the plant's state through a sensor model (seeded).

A :class:`SensorModel` is a frozen description; :meth:`SensorModel.sensor` makes the stateful
:class:`Sensor` of one run, whose ``measure(t, q, v)`` turns the true state into what the
controller sees, in this order:

1. position noise (Gaussian, ``position_noise`` [rad]) and encoder quantisation
   (``counts_per_revolution``: q rounded to multiples of ``2 pi / counts``);
2. velocity: the drive's (true v plus ``velocity_noise`` [rad/s]), or estimated from the
   measured positions (:mod:`fxtrbf.sim.velocity`: ``"difference"``, ``"low_pass"``, ``"levant"``);
3. a measurement delay of ``delay`` ticks (the controller sees what was measured ``delay``
   ticks before; until then, the first measurement).

``jitter`` [s] moves each control tick time (after the first) by a uniform random amount in
``[-jitter, jitter]`` around ``k dt``: the simulator holds each torque until the next (jittered)
tick, and the controller integrates its adaptation over the real intervals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..validation import check_choice, finite_real
from .velocity import (
    LEVANT,
    MEASURED,
    FiniteDifference,
    LevantDifferentiator,
    LowPassDifference,
    VelocityEstimator,
    estimator_advance,
    estimator_start,
)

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
        check_choice("sensing velocity", self.velocity, VELOCITY_SOURCES)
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


class SensorState(NamedTuple):
    """The arrays of a :class:`Sensor`, as :func:`sense` reads and changes them.

    Attributes:
        settings: ``position_noise, velocity_noise, quantum, estimator code, cutoff, delay``.
        lipschitz: Levant's ``L`` per joint [rad/s^2].
        previous: The estimator's previous sample (Levant's ``z_0``).
        estimate: The estimator's velocity [rad/s].
        history: The last ``delay + 1`` measurements, ``(delay + 1, 2, n)`` (q, v rows).
        clock: ``[measurements so far, time of the last]``.
    """

    settings: np.ndarray
    lipschitz: np.ndarray
    previous: np.ndarray
    estimate: np.ndarray
    history: np.ndarray
    clock: np.ndarray


#: Entries of :attr:`SensorState.settings`.
POSITION_NOISE, VELOCITY_NOISE, QUANTUM, ESTIMATOR, CUTOFF, DELAY = range(6)


@jit(inline=True)
def sense(t, q, v, z_position, z_velocity, state, q_out, v_out):  # pragma: no cover - compiled
    """One measurement at time ``t`` [s] of the true ``q`` [rad], ``v`` [rad/s].

    Writes ``q_out``, ``v_out``: what the controller sees, ``delay`` measurements late.
    ``z_position`` and ``z_velocity`` are standard normal draws (one per joint; unused where
    the noise is zero): ``q + sigma_q z``, rounded to the encoder's quantum; the drive's
    ``v + sigma_v z`` or the estimator's update from the measured positions.
    """
    settings = state.settings
    delay = int(settings[DELAY])
    seen = int(state.clock[0])
    slot = seen % (delay + 1)
    q_meas, v_meas = state.history[slot, 0], state.history[slot, 1]
    sigma_q, sigma_v, quantum = settings[POSITION_NOISE], settings[VELOCITY_NOISE], settings[QUANTUM]
    for i in range(q.shape[0]):
        x = q[i] + sigma_q * z_position[i] if sigma_q > 0 else q[i]
        q_meas[i] = np.rint(x / quantum) * quantum if quantum > 0 else x
    code = int(settings[ESTIMATOR])
    if code == MEASURED:
        for i in range(q.shape[0]):
            v_meas[i] = v[i] + sigma_v * z_velocity[i] if sigma_v > 0 else v[i]
    else:
        if seen == 0:
            estimator_start(state.previous, q_meas)
        else:
            dt = t - state.clock[1]
            if dt > 0:
                estimator_advance(code, state.previous, state.estimate, q_meas, dt,
                                  settings[CUTOFF], state.lipschitz)
        for i in range(q.shape[0]):
            v_meas[i] = state.estimate[i]
    state.clock[0] = seen + 1
    state.clock[1] = t
    oldest = max(0, seen - delay) % (delay + 1)
    for i in range(q.shape[0]):
        q_out[i] = state.history[oldest, 0, i]
        v_out[i] = state.history[oldest, 1, i]


def warm_up() -> None:
    """Compile (or load from the cache) :func:`sense`."""
    x = np.zeros(1)
    for code in (MEASURED, LEVANT):
        state = SensorModel(position_noise=0.1, counts_per_revolution=100,
                            velocity="measured" if code == MEASURED else "levant").sensor(1).state
        sense(0.0, x, x, x, x, state, np.zeros(1), np.zeros(1))


class Sensor:
    """The stateful sensor of one run (made by :meth:`SensorModel.sensor`).

    Attributes:
        state: Its :class:`SensorState` (what :func:`sense` reads and changes).
        draws: Standard normal draws per measurement (position, then the drive's velocity).
    """

    def __init__(self, model: SensorModel, n: int) -> None:
        self.model = model
        self.n = n
        self._rng = np.random.default_rng([model.seed, 0])
        code, cutoff, lipschitz = MEASURED, model.cutoff, np.full(n, float(model.lipschitz))
        estimator = model.estimator(n)
        if estimator is not None:
            code = estimator.code
        quantum = 2.0 * math.pi / model.counts_per_revolution if model.counts_per_revolution else 0.0
        settings = np.array([model.position_noise, model.velocity_noise, quantum, code, cutoff,
                             model.delay], dtype=float)
        self.state = SensorState(settings, lipschitz, np.zeros(n), np.zeros(n),
                                 np.zeros((model.delay + 1, 2, n)), np.zeros(2))
        self._position_draws = n if model.position_noise else 0
        self._velocity_draws = n if model.velocity_noise and code == MEASURED else 0
        self.draws = self._position_draws + self._velocity_draws

    def normals(self, count: int) -> np.ndarray:
        """The next ``count`` measurements' standard normal draws, ``(count, draws)``.

        In the order :meth:`measure` takes them.
        """
        return self._rng.standard_normal((count, self.draws))

    def split(self, draws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(position, velocity)`` draws of one or more rows of :meth:`normals`.

        Where that noise is off, a single row of zeros (:func:`sense` then reads nothing of it).
        """
        zeros = np.zeros((1,) * (draws.ndim - 1) + (self.n,))  # one row: never read
        position = draws[..., :self._position_draws] if self._position_draws else zeros
        velocity = draws[..., self._position_draws:] if self._velocity_draws else zeros
        return position, velocity

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the controller sees at time ``t`` [s] of the true ``q`` [rad], ``v`` [rad/s]."""
        z_position, z_velocity = self.split(self.normals(1)[0])
        q_out, v_out = np.empty(self.n), np.empty(self.n)
        sense(t, q, v, z_position, z_velocity, self.state, q_out, v_out)
        return q_out, v_out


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
