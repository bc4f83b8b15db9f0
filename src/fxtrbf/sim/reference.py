"""Reference trajectories ``(q_d, qd_d, qdd_d)`` that are consistent (qd_d = d/dt q_d, ...).

Every reference answers :meth:`Reference.sample` for one time and :meth:`Reference.tabulate` for
many; the simulator tabulates once at the control ticks, and checks the result against the joint
position and speed limits of the controller's model (:meth:`Reference.check_limits`).
"""

from __future__ import annotations

import hashlib
import math
import pickle
import threading
import warnings
from abc import ABC, abstractmethod
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameter, InvalidState
from ..robot.model import RobotModel
from ..validation import check_matrix, check_vector

#: Share of each effort limit a reference may not use: left for what the model does not know.
TORQUE_HEADROOM = 0.1
#: Shortest move or revolution a reference takes [s] (its accelerations scale as 1/duration^2).
MIN_DURATION = 1e-6
#: Most grid points an inverse-kinematics reference (:class:`CartesianCircle`) solves for.
MAX_IK_POINTS = 1_000_000

_REAL = (int, float, np.integer, np.floating)


def real_number(name: str, value, *, low: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float, ``>= low`` (``> low`` with ``strict``).

    Raises:
        InvalidParameter: A bool, string, complex number, None, NaN, inf or out of range.
    """
    if isinstance(value, bool) or not isinstance(value, _REAL):
        raise InvalidParameter(f"{name} must be a finite number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise InvalidParameter(f"{name} must be a finite number, got {value!r}")
    if low is not None and (number <= low if strict else number < low):
        raise InvalidParameter(f"{name} must be {'>' if strict else '>='} {low:g}, got {value!r}")
    return number


def real_vector(name: str, value, n: int | None = None) -> np.ndarray:
    """``value`` as a new 1-D float array of finite real numbers.

    With ``n``: of length ``n``; a single number (or a list of one) stands for all ``n``.

    Raises:
        InvalidParameter: Anything else (strings, booleans, complex, None, NaN, a matrix).
    """
    if n is not None and isinstance(value, _REAL) and not isinstance(value, bool):
        return np.full(n, real_number(name, value))
    if isinstance(value, np.ndarray) and value.ndim == 0 and n is not None:
        return real_vector(name, value.item(), n)
    if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1):
        size = len(value)
    else:
        size = -1
    if n is not None and size == 1:
        return np.full(n, real_vector(name, value, None)[0])
    if size <= 0 or (n is not None and size != n):
        count = f"one number or {n} numbers (one per joint)" if n is not None else \
            "a non-empty list of numbers (one per joint)"
        raise InvalidParameter(f"{name} must be {count}, got {value!r}")
    try:
        return check_vector(name, value, size, owner="the reference").copy()
    except InvalidState as error:
        raise InvalidParameter(str(error)) from None


class Reference(ABC):
    """A joint-space reference for ``n`` joints."""

    n: int

    @abstractmethod
    def tabulate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions [rad], velocities [rad/s], accelerations [rad/s^2], each ``(len(times), n)``."""

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at one time ``t`` [s] (a finite number)."""
        q, qd, qdd = self.tabulate(np.array([real_number("t", t)]))
        return q[0], qd[0], qdd[0]

    def check_limits(
        self, robot: RobotModel, times: np.ndarray, *, margin: float = 0.0, table=None,
        torque_headroom: float | None = TORQUE_HEADROOM,
    ) -> None:
        """Raise :class:`InvalidParameter` if the reference is not finite or leaves a limit.

        The limits are the joint positions, speeds and torques of ``robot``. The torque is the
        inverse dynamics of the nominal model along the reference (about 200 samples), against
        ``(1 - torque_headroom)`` of each effort limit: the headroom is what is left for the
        unknown (payload, friction, the robust term). ``None`` skips it.
        ``table`` is ``tabulate(times)`` when the caller has it already.
        """
        if not isinstance(robot, RobotModel):
            raise InvalidParameter(f"robot must be a RobotModel, got {type(robot).__name__}")
        if robot.n != self.n:
            raise InvalidParameter(f"the reference has {self.n} joints, {robot.name} has {robot.n}")
        times = real_vector("times", times)
        margin = real_number("margin", margin, low=0.0)
        if torque_headroom is not None:
            check_headroom(torque_headroom)
        q, qd, qdd = table if table is not None else self.tabulate(times)
        for name, values in (("position", q), ("velocity", qd), ("acceleration", qdd)):
            if not np.all(np.isfinite(values)):
                k, j = np.argwhere(~np.isfinite(values))[0]
                raise InvalidParameter(f"the reference's {name} of {robot.joint_names[j]} is "
                                       f"{values[k, j]} at t={times[k]:.3f} s: it must be finite")
        low, high = robot.lower_position_limit + margin, robot.upper_position_limit - margin
        # each joint's samples as one contiguous row: numpy compares and reduces a (samples,
        # joints) table a short row at a time, ~20x slower (0.8 ms of a 25 s run at 1 kHz)
        rows, speeds = np.ascontiguousarray(q.T), np.ascontiguousarray(qd.T)
        for name, extreme, limit, outside in (
                ("below the lower", rows.min(axis=1), low, np.less),
                ("above the upper", rows.max(axis=1), high, np.greater)):
            if np.any(outside(extreme, limit)):
                k, j = np.argwhere(outside(q, limit))[0]
                raise InvalidParameter(
                    f"the reference goes {name} position limit of {robot.joint_names[j]} at "
                    f"t={times[k]:.3f} s (q_d={q[k, j]:.4f} rad, limits "
                    f"[{robot.lower_position_limit[j]:.4f}, {robot.upper_position_limit[j]:.4f}]);"
                    " reduce its amplitude or move its centre"
                )
        if np.any(np.maximum(speeds.max(axis=1), -speeds.min(axis=1)) > robot.velocity_limit):
            k, j = np.argwhere(np.abs(qd) > robot.velocity_limit)[0]
            raise InvalidParameter(
                f"the reference exceeds the speed limit of {robot.joint_names[j]} at "
                f"t={times[k]:.3f} s (|qd_d|={abs(qd[k, j]):.3f} > {robot.velocity_limit[j]:.3f} "
                "rad/s); slow it down"
            )
        if torque_headroom is not None:
            check_torque(robot, times, (q, qd, qdd), torque_headroom)


def check_torque(robot: RobotModel, times: np.ndarray, table, headroom: float = TORQUE_HEADROOM,
                 samples: int = 200) -> None:
    """Raise :class:`InvalidParameter` where the reference needs more than the allowed torque.

    The torque is the nominal inverse dynamics along the reference; allowed is
    ``(1 - headroom)`` of each effort limit (beyond it no controller could track).
    """
    check_headroom(headroom)
    limit = (1.0 - headroom) * robot.effort_limit
    if not np.any(np.isfinite(limit)):
        return
    q, qd, qdd = table
    every = max(1, len(q) // samples)
    rows = range(0, len(q), every)
    inverse_dynamics = robot.unchecked.inverse_dynamics
    torques = np.abs([inverse_dynamics(q[k], qd[k], qdd[k]) for k in rows])
    over = np.any(torques > limit, axis=1)
    if np.any(over):
        first = int(np.argmax(over))
        k, tau = rows[first], torques[first]
        j = int(np.argmax(tau / limit))
        raise InvalidParameter(
            f"the reference needs {abs(tau[j]):.4g} N m on {robot.joint_names[j]} at "
            f"t={times[k]:.3f} s, beyond {100 * (1 - headroom):.0f} % of its effort limit "
            f"({robot.effort_limit[j]:.4g} N m; the rest is headroom for what the model does "
            "not know): no controller can track it. Move it where gravity is lower, slow it "
            "down, or pass torque_headroom=None to check_limits to run anyway"
        )


def check_headroom(headroom: float) -> None:
    """Raise unless ``headroom`` is a number in [0, 1)."""
    value = real_number("torque_headroom", headroom, low=0.0)
    if not value < 1.0:
        raise InvalidParameter(f"torque_headroom must lie in [0, 1), got {headroom!r}")


def quintic_blend(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``sigma(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` on [0, 1] and its first two derivatives.

    Zero velocity and acceleration at both ends; held at 0 before and 1 after.
    """
    x = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    sigma = x * x * x * (10 - 15 * x + 6 * x * x)  # products: numpy's x**3 calls pow
    dsigma = np.where(inside, 30 * x**2 * (1 - x) ** 2, 0.0)
    ddsigma = np.where(inside, 60 * x * (1 - x) * (1 - 2 * x), 0.0)
    return sigma, dsigma, ddsigma


#: Samples a closed-form reference tabulates at a time (:func:`in_blocks`).
BLOCK = 4096
#: Largest table :func:`in_blocks` keeps for the next run [bytes].
KEPT_TABLE_BYTES = 16_000_000
#: How many tables :func:`in_blocks` keeps (the last ones used).
KEPT_TABLES = 4
# the last tables of :func:`in_blocks` by (class, block function, digest of the attributes and
# times); read-only, callers get copies. The key holds the class and the function themselves,
# so that another class or a replaced method never meets a table of the old one. The lock lets
# threads of one process (a Dask worker's, say) share them.
_TableKey = tuple[type, object, bytes]
_kept: OrderedDict[_TableKey, tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()
_kept_lock = threading.Lock()


def in_blocks(tabulate, times, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``tabulate(times)`` of a closed-form reference, :data:`BLOCK` samples at a time.

    The numpy temporaries of a block stay in the cache and in the heap; a 25 s table at 1 kHz
    in one piece allocates dozens of arrays of 200 kB or more, each mapped afresh by the
    allocator and faulted in page by page (about twice the time here).

    A table of more than one block is kept for the next call with an equal reference (same
    class, same attributes) and the same times, and handed out as new arrays each time: the
    runs of a campaign, a study or ``fxtrbf reproduce`` share one reference, and copying its
    table costs a tenth of computing it (0.3 ms against 5.6 ms for the 25 s circle of Section
    5.1). A closed-form reference's table is a function of its class, its block function and
    its attributes alone (keep it so in a reference of your own that calls this), so an equal
    one has the same table.
    """
    times = np.asarray(times, dtype=float)
    if len(times) <= BLOCK:
        return tabulate(times)
    key = _table_key(tabulate, times)
    kept = None
    if key is not None:
        with _kept_lock:
            kept = _kept.get(key)
            if kept is not None:
                _kept.move_to_end(key)
    if kept is not None:
        return tuple(column.copy() for column in kept)  # type: ignore[return-value]
    table = tuple(np.empty((len(times), n)) for _ in range(3))
    for start in range(0, len(times), BLOCK):
        for whole, part in zip(table, tabulate(times[start:start + BLOCK])):
            whole[start:start + BLOCK] = part
    if key is not None and 3 * table[0].nbytes <= KEPT_TABLE_BYTES:
        frozen = tuple(column.copy() for column in table)
        for column in frozen:
            column.flags.writeable = False
        with _kept_lock:
            _kept[key] = frozen  # type: ignore[assignment]
            while len(_kept) > KEPT_TABLES:
                _kept.popitem(last=False)
    return table  # type: ignore[return-value]


def _table_key(tabulate, times: np.ndarray) -> _TableKey | None:
    """The key of the table of ``tabulate`` (a reference's bound method) at ``times``.

    The reference's class, the function, and a digest of the reference's attributes and of
    ``times``; None when ``tabulate`` is not a bound method or an attribute does not pickle.
    """
    reference, function = getattr(tabulate, "__self__", None), getattr(tabulate, "__func__", None)
    if reference is None or function is None:
        return None
    try:
        state = pickle.dumps(vars(reference), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - an attribute that does not pickle: tabulate every time
        return None
    digest = hashlib.blake2b(state, digest_size=20)
    digest.update(np.ascontiguousarray(times).tobytes())
    return type(reference), function, digest.digest()


class QuinticMove(Reference):
    """A point-to-point move from ``start`` to ``goal`` with a quintic profile.

    Args:
        start: Initial joint positions [rad].
        goal: Final joint positions [rad].
        t0: Start time of the move [s] (held at ``start`` before).
        duration: Duration of the move [s], > 0 (held at ``goal`` after).
    """

    def __init__(self, start: Sequence[float], goal: Sequence[float], t0: float, duration: float):
        self.start = real_vector("start", start)
        self.goal = real_vector("goal", goal)
        if self.start.shape != self.goal.shape:
            raise InvalidParameter(
                f"start and goal must be vectors of one length, got {self.start.shape} and "
                f"{self.goal.shape}"
            )
        self.n = len(self.start)
        self.t0 = real_number("t0", t0)
        self.duration = real_number("duration [s]", duration, low=MIN_DURATION)

    def tabulate(self, times):
        """Positions, velocities, accelerations at ``times``."""
        tau = (np.asarray(times, dtype=float) - self.t0) / self.duration
        sigma, dsigma, ddsigma = quintic_blend(tau)
        delta = self.goal - self.start
        return (
            self.start + sigma[:, None] * delta,
            dsigma[:, None] * delta / self.duration,
            ddsigma[:, None] * delta / self.duration**2,
        )


class JointSinusoid(Reference):
    """``q_d = centre + amplitude * sin(2 pi f t + phase) * ramp(t)``, per joint.

    The amplitude fades in over ``fade_in`` seconds with a quintic blend, so the reference
    starts at rest at ``centre + 0``; with ``fade_in = 0`` it is a plain sinusoid.

    Args:
        centre: Mean position per joint [rad].
        amplitude: Amplitude per joint [rad] (scalar or vector).
        frequency: Frequency per joint [Hz] (scalar or vector).
        phase: Phase per joint [rad].
        fade_in: Duration of the amplitude fade-in [s], >= 0.
    """

    def __init__(self, centre, amplitude, frequency, phase=0.0, fade_in: float = 1.0):
        self.centre = real_vector("centre", centre)
        self.n = len(self.centre)
        self.amplitude = real_vector("amplitude", amplitude, self.n)
        self.frequency = real_vector("frequency", frequency, self.n)
        self.phase = real_vector("phase", phase, self.n)
        if np.any(self.frequency < 0):
            raise InvalidParameter(f"frequency must be >= 0 Hz, got {self.frequency}")
        self.fade_in = real_number("fade_in [s]", fade_in, low=0.0)

    def tabulate(self, times):
        """Positions, velocities, accelerations at ``times``."""
        return in_blocks(self._tabulate_block, times, self.n)

    def _tabulate_block(self, times: np.ndarray):
        t = times[:, None]
        w = 2 * math.pi * self.frequency
        angle = w * t + self.phase
        wave = self.amplitude * np.sin(angle)
        dwave = (self.amplitude * w) * np.cos(angle)
        ddwave = -(w * w) * wave  # one pass of sines, not two
        if self.fade_in > 0:
            r, dr, ddr = quintic_blend(t[:, 0] / self.fade_in)
            r, dr, ddr = r[:, None], dr[:, None] / self.fade_in, ddr[:, None] / self.fade_in**2
        else:
            r, dr, ddr = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        q = self.centre + r * wave
        qd = dr * wave + r * dwave
        qdd = ddr * wave + 2 * dr * dwave + r * ddwave
        return q, qd, qdd


class TwoLinkCircle(Reference):
    """The paper's end-effector circle (Fig. 5) for a planar 2-link arm, by analytic IK.

    The tool point stays at the circle's start point for ``hold`` seconds, then goes once
    around the circle in ``duration`` seconds with a quintic time law (smooth start and stop).

    Args:
        l1: Length of link 1 [m] (the nominal model's).
        l2: Length of link 2 [m].
        centre: Circle centre (x, y) in the base frame [m].
        radius: Circle radius [m].
        hold: Time held at the start point [s].
        duration: Time for one revolution [s].
        start_angle: Angle of the start point on the circle [rad], counter-clockwise from +x.
        elbow: ``+1`` for ``q2 > 0``, ``-1`` for ``q2 < 0``.
    """

    n = 2

    def __init__(
        self,
        l1: float = 0.5,
        l2: float = 0.5,
        centre: Sequence[float] = (0.5, 0.5),
        radius: float = 0.2,
        hold: float = 5.0,
        duration: float = 20.0,
        start_angle: float = 0.0,
        elbow: int = 1,
    ) -> None:
        self.l1 = real_number("l1 [m]", l1, low=0.0, strict=True)
        self.l2 = real_number("l2 [m]", l2, low=0.0, strict=True)
        self.centre = real_vector("centre", centre, 2)
        self.radius = real_number("radius [m]", radius, low=0.0, strict=True)
        self.hold = real_number("hold [s]", hold, low=0.0)
        self.duration = real_number("duration [s]", duration, low=MIN_DURATION)
        self.start_angle = real_number("start_angle [rad]", start_angle)
        if isinstance(elbow, bool) or elbow not in (1, -1):
            raise InvalidParameter(f"elbow must be +1 or -1, got {elbow!r}")
        self.elbow = int(elbow)
        distance = np.linalg.norm(self.centre)
        inner, outer = abs(self.l1 - self.l2), self.l1 + self.l2
        if not (inner < distance - self.radius and distance + self.radius < outer):
            raise InvalidParameter(
                f"the circle (centre {tuple(self.centre)}, radius {self.radius}) leaves the "
                f"workspace of the arm (reach {abs(self.l1 - self.l2)}..{self.l1 + self.l2} m)"
            )

    def end_effector(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tool point position, velocity and acceleration in the plane, each ``(N, 2)``."""
        sigma, dsigma, ddsigma = quintic_blend((np.asarray(times, float) - self.hold) / self.duration)
        theta = self.start_angle + 2 * math.pi * sigma
        dtheta = 2 * math.pi * dsigma / self.duration
        ddtheta = 2 * math.pi * ddsigma / self.duration**2
        c, s = np.cos(theta), np.sin(theta)
        r = self.radius
        p = self.centre + r * np.stack([c, s], axis=1)
        dp = r * np.stack([-s, c], axis=1) * dtheta[:, None]
        ddp = r * (np.stack([-s, c], axis=1) * ddtheta[:, None]
                   - np.stack([c, s], axis=1) * (dtheta**2)[:, None])
        return p, dp, ddp

    def tabulate(self, times):
        """Positions, velocities, accelerations at ``times`` (exact, through the Jacobian)."""
        return in_blocks(self._tabulate_block, times, 2)

    def _tabulate_block(self, times: np.ndarray):
        p, dp, ddp = self.end_effector(times)
        l1, l2 = self.l1, self.l2
        x, y = p[:, 0], p[:, 1]
        squared = x * x + y * y
        c2 = np.clip((squared - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
        q2 = self.elbow * np.arccos(c2)
        s2 = self.elbow * np.sqrt(1.0 - c2 * c2)  # sin q2, without another pass of sines
        # polar angle of the tool point, measured from the direction of the centre: the circle
        # leaves out the origin, so this stays within +-pi/2 of it and q1 never jumps by 2 pi
        # (np.arctan2(y, x) alone does where the circle crosses the negative x axis)
        phi = math.atan2(self.centre[1], self.centre[0])
        polar = phi + np.arctan2(math.cos(phi) * y - math.sin(phi) * x,
                                 math.cos(phi) * x + math.sin(phi) * y)
        reach_x, reach_y = l1 + l2 * c2, l2 * s2  # the tool point in link 1's frame
        q1 = polar - np.arctan2(reach_y, reach_x)
        q = np.stack([q1, q2], axis=1)
        # q1 = polar - beta: its cosine and sine from the two directions, |p|^2 = |reach|^2
        c1 = (x * reach_x + y * reach_y) / squared
        s1 = (y * reach_x - x * reach_y) / squared
        c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
        # the Jacobian J = [[a, b], [c, d]], solved in closed form (det = l1 l2 sin q2, nonzero:
        # the circle stays off the workspace's boundaries); 10x numpy's batched solve here
        a, b = -l1 * s1 - l2 * s12, -l2 * s12
        c, d = l1 * c1 + l2 * c12, l2 * c12
        inverse_det = 1.0 / (a * d - b * c)

        def solve(rhs: np.ndarray) -> np.ndarray:
            """``J^-1 rhs`` for every sample, ``rhs`` of shape ``(N, 2)``."""
            return np.stack([(d * rhs[:, 0] - b * rhs[:, 1]) * inverse_det,
                             (a * rhs[:, 1] - c * rhs[:, 0]) * inverse_det], axis=1)

        qd = solve(dp)
        w1, w12 = qd[:, 0], qd[:, 0] + qd[:, 1]
        # J_dot qd = -(l1 c1 w1^2 + l2 c12 w12^2, l1 s1 w1^2 + l2 s12 w12^2)
        jdot_qd = -np.stack(
            [l1 * c1 * w1**2 + l2 * c12 * w12**2, l1 * s1 * w1**2 + l2 * s12 * w12**2], axis=1
        )
        qdd = solve(ddp - jdot_qd)
        return q, qd, qdd


class Tabulated(Reference):
    """A reference given by samples on a uniform time grid, linearly interpolated.

    ``qd`` and ``qdd`` are the central finite differences of ``q`` on the grid, so the three
    agree to the grid's second-order accuracy. Outside the grid the end values hold, at rest.

    Args:
        step: Grid step [s], > 0.
        q: Positions at ``t = 0, step, 2 step, ...``, shape ``(N, n)``.
    """

    def __init__(self, step: float, q: np.ndarray) -> None:
        width = np.shape(q)[1] if isinstance(q, np.ndarray) and q.ndim == 2 else (
            len(q[0]) if isinstance(q, (list, tuple)) and q and isinstance(q[0], (list, tuple))
            else 0)
        try:
            q = check_matrix("q", q, width, owner="the tabulated reference")
        except InvalidState as error:
            raise InvalidParameter(f"{error}: a tabulated reference needs at least 3 samples of "
                                   "q, each a row of finite numbers") from None
        if q.ndim != 2 or len(q) < 3 or q.shape[1] == 0:
            raise InvalidParameter("a tabulated reference needs at least 3 samples of q")
        self.step = real_number("step [s]", step, low=0.0, strict=True)
        self.n = q.shape[1]
        self.grid = np.arange(len(q)) * self.step
        self.q = q
        self.qd = np.gradient(q, self.step, axis=0, edge_order=2)
        self.qdd = np.gradient(self.qd, self.step, axis=0, edge_order=2)

    def tabulate(self, times):
        """Positions, velocities, accelerations at ``times`` (linear interpolation)."""
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.grid[-1])
        columns = [np.stack([np.interp(t, self.grid, x[:, j]) for j in range(self.n)], axis=1)
                   for x in (self.q, self.qd, self.qdd)]
        raw = np.asarray(times, dtype=float)
        outside = (raw < 0.0) | (raw > self.grid[-1])
        columns[1][outside] = 0.0
        columns[2][outside] = 0.0
        return columns[0], columns[1], columns[2]


class CartesianCircle(Tabulated):
    """An end-effector circle for any arm, by closed-loop inverse kinematics on the nominal model.

    The tool point starts where the arm is at ``q_start``; it stays there for ``hold`` seconds,
    then goes once around a circle of ``radius`` in the plane with normal ``normal`` (through
    the start point, centre at ``start + radius * u``) in ``duration`` seconds, with a quintic
    time law. Joint positions come from damped least squares IK at each grid point, warm
    started, with a pull toward ``q_start`` in the null space (redundant arms).

    Args:
        robot: The nominal model (its end-effector frame is used).
        q_start: Start configuration [rad].
        radius: Circle radius [m].
        normal: Normal of the circle's plane in the base frame.
        hold: Time at the start point [s].
        duration: Time for one revolution [s].
        step: IK grid step [s].
    """

    def __init__(
        self,
        robot: RobotModel,
        q_start: ArrayLike,
        radius: float = 0.1,
        normal: Sequence[float] = (1.0, 0.0, 0.0),
        hold: float = 1.0,
        duration: float = 8.0,
        step: float = 2e-3,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise InvalidParameter(f"robot must be a RobotModel, got {type(robot).__name__}")
        q = check_vector("q_start", q_start, robot.n, owner=robot.name).copy()
        radius = real_number("radius [m]", radius, low=0.0, strict=True)
        hold = real_number("hold [s]", hold, low=0.0)
        duration = real_number("duration [s]", duration, low=MIN_DURATION)
        step = real_number("step [s]", step, low=0.0, strict=True)
        if (hold + duration) / step > MAX_IK_POINTS:
            raise InvalidParameter(
                f"the circle asks for {(hold + duration) / step:.3g} IK points ((hold + duration) / "
                f"step); at most {MAX_IK_POINTS:.0e}: shorten it or take a longer step")
        normal_vector = real_vector("normal", normal, 3)
        if not np.linalg.norm(normal_vector) > 1e-12:
            raise InvalidParameter(f"normal must be a non-zero 3-vector, got {normal!r}")
        normal_vector /= np.linalg.norm(normal_vector)
        helper = np.array([0.0, 0.0, 1.0]) if abs(normal_vector[2]) < 0.9 else np.array([1, 0, 0.0])
        u = np.cross(normal_vector, helper)
        u /= np.linalg.norm(u)
        w = np.cross(normal_vector, u)
        start = robot.frame_position(q)
        self.centre = start + radius * u
        total = hold + duration
        times = np.arange(int(np.ceil(total / step)) + 1) * step
        sigma, _, _ = quintic_blend((times - hold) / duration)
        angle = math.pi + 2 * math.pi * sigma  # start at centre - radius * u = start point
        targets = self.centre + radius * (np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * w)
        rows = []
        q_home = q.copy()
        for target in targets:
            # one null-space step per grid point, then Newton on the position alone: a pull
            # inside the loop ran a varying number of times per point, and that jitter of q
            # (~1e-6 rad) came out of the double finite difference as qdd noise of ~1 rad/s^2
            jac = robot.frame_jacobian(q)
            damped = jac.T @ np.linalg.inv(jac @ jac.T + 1e-8 * np.eye(3))
            q = q + 0.05 * (np.eye(robot.n) - damped @ jac) @ (q_home - q)
            for _ in range(20):
                error = target - robot.frame_position(q)
                if np.linalg.norm(error) < 1e-10:
                    break
                jac = robot.frame_jacobian(q)
                damped = jac.T @ np.linalg.inv(jac @ jac.T + 1e-8 * np.eye(3))
                q = q + damped @ error
            if np.linalg.norm(target - robot.frame_position(q)) > 1e-6:
                raise InvalidParameter(
                    f"the circle (radius {radius} m) leaves the reachable workspace of "
                    f"{robot.name} near {np.round(target, 3).tolist()}; use a smaller radius or "
                    "another start configuration"
                )
            rows.append(q.copy())
        super().__init__(step, np.array(rows))
        self.targets = targets


class ReferenceAdjusted(UserWarning):
    """A default reference was made smaller or slower to respect the joint limits."""


def joint_centre(robot: RobotModel) -> np.ndarray:
    """Middle of each joint's range, limited to [-pi, pi] for joints with a wide range [rad]."""
    low = np.maximum(robot.lower_position_limit, -math.pi)
    high = np.minimum(robot.upper_position_limit, math.pi)
    return 0.5 * (low + high)


def default_sinusoid(
    robot: RobotModel,
    *,
    amplitude: float = 0.3,
    frequency: float = 0.2,
    fade_in: float = 1.0,
    speed_fraction: float = 0.5,
) -> JointSinusoid:
    """A joint-space sinusoid about the middle of each joint's range, inside its limits.

    Joint ``i`` moves at ``frequency`` Hz with ``amplitude`` rad, less where its range is narrow
    (at most 40 % of the half-range) or where the speed would exceed ``speed_fraction`` of its
    limit. The amplitude fades in over ``fade_in`` s, so the peak speed is at most
    ``A (2 pi f + 1.875 / fade_in)``. Phases are spread over the joints so that they do not
    move in lockstep.
    """
    if not isinstance(robot, RobotModel):
        raise InvalidParameter(f"robot must be a RobotModel, got {type(robot).__name__}")
    amplitude = real_number("amplitude [rad]", amplitude, low=0.0, strict=True)
    frequency = real_number("frequency [Hz]", frequency, low=0.0, strict=True)
    fade_in = real_number("fade_in [s]", fade_in, low=0.0)
    speed_fraction = real_number("speed_fraction", speed_fraction, low=0.0, strict=True)
    low = np.maximum(robot.lower_position_limit, -math.pi)
    high = np.minimum(robot.upper_position_limit, math.pi)
    omega = 2 * math.pi * frequency
    fade_rate = 1.875 / fade_in if fade_in > 0 else 0.0  # max of the quintic blend's slope
    amplitudes = np.minimum(amplitude, 0.4 * 0.5 * (high - low))
    amplitudes = np.minimum(amplitudes, speed_fraction * robot.velocity_limit / (omega + fade_rate))
    frequencies = np.full(robot.n, float(frequency))
    changed = [name for name, a, f in zip(robot.joint_names, amplitudes, frequencies)
               if a < amplitude or f < frequency]
    if changed:
        warnings.warn(
            f"reference reduced to stay inside the limits of {', '.join(changed)}: amplitudes "
            f"{np.round(amplitudes, 3).tolist()} rad, frequencies "
            f"{np.round(frequencies, 3).tolist()} Hz",
            ReferenceAdjusted,
            stacklevel=2,
        )
    phases = np.linspace(0.0, math.pi, robot.n, endpoint=False)
    centre = _feasible_centre(robot, amplitudes)
    return JointSinusoid(centre, amplitudes, frequencies, phases, fade_in=fade_in)


def _feasible_centre(robot: RobotModel, amplitudes: np.ndarray) -> np.ndarray:
    """The middle of the joint ranges, or a pose where gravity needs less torque.

    Where gravity at the middle needs more than 90 % of an effort limit: the pose that needs the
    least among the neutral pose, the zero pose and 1000 seeded samples of the box that keeps
    the sinusoid inside the limits (with a warning).
    """
    limit = (1.0 - TORQUE_HEADROOM) * robot.effort_limit
    low = np.maximum(robot.lower_position_limit, -math.pi) + amplitudes
    high = np.minimum(robot.upper_position_limit, math.pi) - amplitudes
    centre = joint_centre(robot)

    def need(q: np.ndarray) -> float:
        return float(np.max(np.abs(robot.gravity(q)) / limit))

    if need(centre) <= 1.0:
        return centre
    samples = np.random.default_rng(0).uniform(low, high, (1000, robot.n))
    candidates = [np.clip(robot.neutral(), low, high), np.clip(np.zeros(robot.n), low, high),
                  *samples]
    best = min(candidates, key=need)
    warnings.warn(
        f"gravity at the middle of the joint ranges of {robot.name} needs {need(centre):.2f} x "
        f"90 % of an effort limit; the sinusoid is centred where it needs {need(best):.2f} x: "
        f"{np.round(best, 3).tolist()} rad",
        ReferenceAdjusted, stacklevel=3)
    return best
