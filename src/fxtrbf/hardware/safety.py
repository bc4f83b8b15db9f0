"""The safety layer between a controller and a robot: limits, guards, a watchdog, a controlled stop.

Every torque the drive loop sends passes :meth:`SafetyLayer.command`:

1. **Clipping** at the effort limits (:attr:`RobotLimits.effort`).
2. **Torque-rate limiting**: the command changes by at most ``torque_rate * dt`` per tick and
   joint (a Franka refuses steps above 1000 N m/s; fxtrbf never sends one).

and every tick passes the **guards** before the controller runs:

* **position**: a joint that would come within ``position_margin`` of a limit before the
  controlled stop halts it (its position plus ``v / stop_gain``, the stop's braking distance);
* **velocity**: a joint faster than ``velocity_fraction`` of its speed limit;
* **watchdog**: a gap in the robot's clock longer than ``watchdog_ticks`` periods (missed
  ticks), or a tick whose own computation took longer than ``late_tick`` (late ticks; stop
  after ``max_late_ticks`` in a row);
* **faults**: a non-finite state or torque, an exception anywhere in the tick, a stop asked
  from outside (Ctrl-C).

A guard that trips starts the **controlled stop** (:meth:`SafetyLayer.stop_torque`): from the
state at the trip, a braking path that decays the velocity at the rate ``stop_gain``, followed
with a PD law through the nominal model; then hold the path's end for ``hold_time``; then finish
(the robot takes over with its own brakes or hold). The stop's torques are clipped and
rate-limited like any other. Each trip is a :class:`SafetyEvent`
(tick, time, kind, reason, joint) in the result's metadata.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel
from ..validation import finite_real
from .interface import RobotLimits

#: :func:`state_guard`'s verdicts.
OK, NOT_FINITE, LOWER, UPPER, VELOCITY = range(5)
#: :func:`limit_command`'s flags.
CLIPPED, RATE_LIMITED = 1, 2


@jit
def state_guard(q, v, low, high, fast, horizon):  # pragma: no cover - compiled
    """``(verdict, joint)``: the first guard ``(q, v)`` trips, or ``(OK, -1)``.

    ``NOT_FINITE`` for a NaN or inf entry; ``LOWER`` / ``UPPER`` for a joint that would pass
    ``low`` / ``high`` before it stops (``q + v * horizon``: the controlled stop's
    deceleration ``dv/dt = -v / horizon`` covers ``v * horizon``) while moving out;
    ``VELOCITY`` for a speed above ``fast``.
    """
    for j in range(q.shape[0]):
        if not (math.isfinite(q[j]) and math.isfinite(v[j])):
            return NOT_FINITE, j
    for j in range(q.shape[0]):
        stop_at = q[j] + v[j] * horizon
        if stop_at <= low[j] and v[j] < 0.0:
            return LOWER, j
        if stop_at >= high[j] and v[j] > 0.0:
            return UPPER, j
    for j in range(q.shape[0]):
        if abs(v[j]) > fast[j]:
            return VELOCITY, j
    return OK, -1


@jit
def limit_command(torque, last, effort, max_step, out):  # pragma: no cover - compiled
    """``out`` = ``torque`` clipped to ``+-effort``, moved at most ``max_step`` from ``last``.

    A non-finite entry keeps ``last``. ``last`` becomes ``out``. Returns the flags
    ``CLIPPED | RATE_LIMITED`` of what changed the torque.
    """
    flags = 0
    for j in range(torque.shape[0]):
        x = torque[j]
        if not math.isfinite(x):
            x = last[j]
        if x > effort[j]:
            x, flags = effort[j], flags | CLIPPED
        elif x < -effort[j]:
            x, flags = -effort[j], flags | CLIPPED
        step = x - last[j]
        if step > max_step[j]:
            x, flags = last[j] + max_step[j], flags | RATE_LIMITED
        elif step < -max_step[j]:
            x, flags = last[j] - max_step[j], flags | RATE_LIMITED
        out[j] = x
        last[j] = x
    return flags


#: The kinds of :class:`SafetyEvent`.
EVENT_KINDS = ("position_limit", "velocity_limit", "missed_ticks", "late_ticks", "non_finite",
               "exception", "stop_requested", "connection_lost", "finished")


@dataclass(frozen=True)
class SafetySettings:
    """How the safety layer guards a robot. The defaults are on; every distance is SI.

    Attributes:
        position_margin: Stop when a joint would come this close to a position limit before the
            controlled stop halts it [rad].
        velocity_fraction: Stop when a joint exceeds this fraction of its speed limit, in (0, 1].
        watchdog_ticks: Stop when the robot's clock jumps by more than this many periods
            between two ticks (missed ticks), >= 1.5.
        late_tick: A tick whose computation takes longer than this is late [s] (default: the
            period, set by the drive loop when None).
        max_late_ticks: Stop after this many late ticks in a row, >= 1.
        stop_gain: Rate ``k`` at which the stop's braking path decays the velocity [1/s], > 0.
        stop_speed: The stop holds once the braking path is slower than this [rad/s], > 0.
        hold_gain: Stiffness of the PD law that follows the path and holds [1/s^2], > 0
            (damping ``2 sqrt(hold_gain)``).
        hold_time: How long the stop holds before it hands back [s], >= 0.
        max_stop_time: The deceleration phase ends after this long even if a joint still moves
            [s] (the hold then starts where the arm is), > 0.
    """

    position_margin: float = 0.05
    velocity_fraction: float = 0.95
    watchdog_ticks: float = 10.0
    late_tick: float | None = None
    max_late_ticks: int = 50
    stop_gain: float = 20.0
    stop_speed: float = 0.02
    hold_gain: float = 400.0
    hold_time: float = 0.2
    max_stop_time: float = 1.0

    def __post_init__(self) -> None:
        def check(name: str, ok: bool, rule: str) -> None:
            value = getattr(self, name)
            if not ok:
                raise InvalidParameter(f"safety {name} must be {rule}, got {value!r}")

        for name in ("position_margin", "hold_time"):
            check(name, finite_real(getattr(self, name)) and getattr(self, name) >= 0,
                  "a finite number >= 0")
        for name in ("stop_gain", "stop_speed", "hold_gain", "max_stop_time"):
            check(name, finite_real(getattr(self, name)) and getattr(self, name) > 0,
                  "a finite number > 0")
        check("velocity_fraction", finite_real(self.velocity_fraction)
              and 0 < self.velocity_fraction <= 1, "in (0, 1]")
        check("watchdog_ticks", finite_real(self.watchdog_ticks) and self.watchdog_ticks >= 1.5,
              "a finite number >= 1.5 (periods)")
        check("late_tick", self.late_tick is None or (finite_real(self.late_tick)
                                                       and self.late_tick > 0),
              "None or a finite number of seconds > 0")
        check("max_late_ticks", isinstance(self.max_late_ticks, int)
              and not isinstance(self.max_late_ticks, bool) and self.max_late_ticks >= 1,
              "an integer >= 1")


@dataclass(frozen=True)
class SafetyEvent:
    """One trip of the safety layer.

    Attributes:
        tick: The tick index at which it tripped (0 = the first tick).
        time: The drive loop's time at that tick [s].
        kind: One of :data:`EVENT_KINDS`.
        reason: What happened, in words (the exception's message for ``exception``).
        joint: The joint concerned, if one is.
    """

    tick: int
    time: float
    kind: str
    reason: str
    joint: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        return asdict(self)


class SafetyLayer:
    """The guards, the limits and the controlled stop of one motion (one per :func:`drive`).

    Args:
        model: The nominal model (for the stop law and gravity).
        limits: The robot's limits.
        settings: The guard settings.
        period: The control period [s].
    """

    #: Phases of the controlled stop.
    RUNNING, DECELERATING, HOLDING, DONE = range(4)

    def __init__(self, model: RobotModel, limits: RobotLimits, settings: SafetySettings,
                 period: float) -> None:
        self.model, self.limits, self.settings, self.period = model, limits, settings, period
        self.late_tick = settings.late_tick if settings.late_tick is not None else period
        self.events: list[SafetyEvent] = []
        self.phase = self.RUNNING
        self.stop_tick: int | None = None
        self.hold_tick: int | None = None
        self.done_tick: int | None = None
        self.rate_limited_ticks = 0
        self.clipped_ticks = 0
        self.late_in_a_row = 0
        self.late_ticks = 0
        self.missed_ticks = 0
        self._phase_started = 0.0
        self._brake_from: tuple[float, np.ndarray, np.ndarray] | None = None
        self._last_command = np.zeros(model.n)
        self._started = False
        self._max_step = np.array(limits.torque_rate * period)
        self._names = tuple(model.joint_names)
        self._low = np.array(limits.lower + settings.position_margin)
        self._high = np.array(limits.upper - settings.position_margin)
        self._fast = np.array(settings.velocity_fraction * limits.velocity)
        self._horizon = 1.0 / settings.stop_gain

    # ------------------------------------------------------------------ guards
    def trip(self, tick: int, time: float, kind: str, reason: str, joint: str | None = None) -> None:
        """Record an event and start the controlled stop (if it is not running yet)."""
        self.events.append(SafetyEvent(tick, float(time), kind, reason, joint))
        if self.phase == self.RUNNING:
            self.phase = self.DECELERATING
            self.stop_tick = tick
            self._phase_started = time

    @property
    def stopping(self) -> bool:
        """Whether the controlled stop has started."""
        return self.phase != self.RUNNING

    def check_state(self, tick: int, time: float, q: np.ndarray, v: np.ndarray) -> bool:
        """The position and velocity guards; whether the state is finite (a fault if not)."""
        code, j = state_guard(q, v, self._low, self._high, self._fast, self._horizon)
        if code == OK or (self.stopping and code != NOT_FINITE):
            return True
        if code == NOT_FINITE:
            self.trip(tick, time, "non_finite", f"the measured state is not finite: q={q}, v={v}")
            return False
        name, limits = self._names[j], self.limits
        if code == VELOCITY:
            self.trip(tick, time, "velocity_limit",
                      f"{name} at {v[j]:.3f} rad/s passes {self.settings.velocity_fraction:g} of "
                      f"its speed limit {limits.velocity[j]:.3f} rad/s", name)
            return True
        side = "lower" if code == LOWER else "upper"
        bound = limits.lower[j] if code == LOWER else limits.upper[j]
        self.trip(tick, time, "position_limit",
                  f"{name} at {q[j]:.4f} rad moves towards its {side} limit {bound:.4f} rad "
                  f"(margin {self.settings.position_margin} rad)", name)
        return True

    def check_clock(self, tick: int, time: float, gap: float) -> None:
        """The watchdog on the robot's clock: ``gap`` [s] since the previous tick."""
        if gap > 1.5 * self.period:
            self.missed_ticks += int(round(gap / self.period)) - 1
        if gap > self.settings.watchdog_ticks * self.period and not self.stopping:
            self.trip(tick, time, "missed_ticks",
                      f"the robot's clock jumped {gap * 1e3:.2f} ms between two ticks (more than "
                      f"{self.settings.watchdog_ticks:g} periods of {self.period * 1e3:g} ms)")

    def check_compute_time(self, tick: int, time: float, seconds: float) -> None:
        """The watchdog on our own tick: ``seconds`` of computation for the previous tick."""
        if seconds > self.late_tick:
            self.late_ticks += 1
            self.late_in_a_row += 1
            if self.late_in_a_row >= self.settings.max_late_ticks and not self.stopping:
                self.trip(tick, time, "late_ticks",
                          f"{self.late_in_a_row} ticks in a row took longer than "
                          f"{self.late_tick * 1e6:.0f} us to compute (the last {seconds * 1e6:.0f} us)")
        else:
            self.late_in_a_row = 0

    # ------------------------------------------------------------------ the stop
    def stop_torque(self, tick: int, time: float, q: np.ndarray,
                    v: np.ndarray) -> tuple[np.ndarray, bool]:
        """The controlled stop's torque at this tick and whether the stop is done.

        At the trip the arm is at ``(q_0, v_0)``. It follows the braking path
        ``q_b(t) = q_0 + v_0 (1 - e^(-k t)) / k`` (``k = stop_gain``; it comes to rest at
        ``q_0 + v_0 / k``, the guard's braking distance) with a PD law through the nominal model,
        ``tau = ID(q, v, a_b + k_p (q_b - q) + k_d (v_b - v))`` (``k_p = hold_gain``,
        ``k_d = 2 sqrt(k_p)``): decelerating until the path is slower than ``stop_speed`` (or
        after ``max_stop_time``), then holding its end for ``hold_time``, then done. The PD term
        keeps the arm on the path where the nominal model is wrong (an unknown payload).
        """
        s, dyn = self.settings, self.model.unchecked
        if self._brake_from is None:  # the caller gives a finite state (drive checks it)
            self._brake_from = (time, q.copy(), v.copy())
        start, q0, v0 = self._brake_from
        k = s.stop_gain
        elapsed = time - start
        decay = math.exp(-k * elapsed)
        q_b, v_b, a_b = q0 + v0 * (1.0 - decay) / k, v0 * decay, -k * v0 * decay
        if self.phase == self.DECELERATING and (
                float(np.max(np.abs(v_b), initial=0.0)) < s.stop_speed
                or elapsed >= s.max_stop_time):
            self.phase, self._phase_started, self.hold_tick = self.HOLDING, time, tick
        if self.phase != self.DECELERATING:
            q_b, v_b, a_b = q0 + v0 / k, 0.0 * v0, 0.0 * v0
            if time - self._phase_started >= s.hold_time:
                self.phase, self.done_tick = self.DONE, tick
        gain = s.hold_gain
        acceleration = a_b + gain * (q_b - q) + 2.0 * math.sqrt(gain) * (v_b - v)
        return dyn.rigid_inverse_dynamics(q, v, acceleration), self.phase == self.DONE

    # ------------------------------------------------------------------ the command
    def command(self, torque: np.ndarray) -> tuple[np.ndarray, bool]:
        """``torque`` clipped at the effort limits and rate-limited; whether either changed it.

        The first command of a motion is limited against :meth:`begin`'s holding torque. A
        non-finite entry becomes the previous command (the caller records the
        fault before).
        """
        sent = np.empty_like(self._last_command)
        flags = limit_command(torque, self._last_command, self.limits.effort, self._max_step, sent)
        self.clipped_ticks += flags & CLIPPED != 0
        self.rate_limited_ticks += flags & RATE_LIMITED != 0
        return sent, flags != 0

    def begin(self, holding: np.ndarray) -> None:
        """Start a motion from ``holding``, the torque the robot applies before it [N m].

        The first command is rate-limited against it: zero for a robot that adds gravity
        itself (it holds its own weight), the nominal gravity at the start for one that does not.
        """
        self._last_command = np.array(holding, dtype=float)

    @property
    def last_command(self) -> np.ndarray:
        """The last torque sent [N m] (zeros before the first)."""
        return self._last_command.copy()

    def summary(self) -> dict[str, Any]:
        """What the result's metadata keeps of this layer."""
        return {
            "events": [event.to_dict() for event in self.events],
            "stop_tick": self.stop_tick,
            "hold_tick": self.hold_tick,
            "done_tick": self.done_tick,
            "stopped": self.stopping,
            "rate_limited_ticks": self.rate_limited_ticks,
            "clipped_ticks": self.clipped_ticks,
            "late_ticks": self.late_ticks,
            "missed_ticks": self.missed_ticks,
            "settings": asdict(self.settings),
        }


__all__ = ["EVENT_KINDS", "SafetyEvent", "SafetyLayer", "SafetySettings"]
