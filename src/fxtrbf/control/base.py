"""The interface every controller shares: one call per control tick.

A controller is the object that would run on the robot. It is built from the *nominal*
:class:`~fxtrbf.robot.model.RobotModel` and its nominal control period. At each tick, in the style of
ros2_control's ``update(time, period)``::

    out = controller.update(t, q, v, q_d, qd_d, qdd_d)   # a ControlOutput
    send(out.torque)

or, for the torque alone, ``tau = controller(t, q, v, q_d, qd_d, qdd_d)``. The controller owns its
adaptive state (RBF weights) and integrates it over the **real elapsed time** since its previous
tick (so a late or missed tick integrates the time that really passed). The rules for time:

* the first tick after construction or :meth:`~Controller.reset` advances nothing;
* a repeated ``t`` advances nothing: calling twice with the same inputs and ``t`` gives the
  same output (the later call's inputs are what the next tick's update uses);
* a ``t`` earlier than the previous tick raises :class:`~fxtrbf.errors.InvalidState` (call
  ``reset()`` to restart a clock);
* :meth:`~Controller.preview` computes the output at ``t`` without changing any state.

Every law here has the form ``tau = ID_nom(q, v, a_r) - S r(s)``: a model term (the nominal
inverse dynamics at a reference acceleration ``a_r``, i.e. ``-eta`` of eq. (26)) and a robust
term ``r(s)`` of the sliding variable, scaled by ``S``:

* ``scaling="none"``: ``S = I``, gains are torques [N m], the paper's form;
* ``scaling="inertia"``: ``S = D``, the constant apparent inertias ``D_i = 1/(M(q_0)^-1)_ii``
  of :func:`gain_scale`, gains are accelerations;
* ``scaling="mass_matrix"`` (default): ``S = M(q)``, gains are accelerations and the nominal
  closed loop is ``s_dot = -r(s)`` for any arm. It costs nothing: ``ID(q, v, a_r) - M r =
  ID(q, v, a_r - r)``, one RNEA call.

Raw torque gains do not transfer between robots (a wrist has ~1/1000 of the inertia of the
paper's links); scaled gains do.
"""

from __future__ import annotations

import json
import math
import warnings
import zipfile
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidParameter, InvalidState
from ..robot.model import RobotModel
from ..validation import check_matrix, check_physical, check_time, check_vector
from .saturation import clip_in_place

#: Reference samples ``(q_d, qd_d, qdd_d)``, each ``(N, n)``, along which the period is checked.
OperatingPoints = tuple[np.ndarray, np.ndarray, np.ndarray]


#: Shortest and longest control period a controller accepts [s].
MIN_PERIOD, MAX_PERIOD = 1e-6, 1.0
#: The inputs of a tick and their units (:func:`~fxtrbf.validation.check_physical` bounds them:
#: a value beyond would saturate the torque without a word).
_TICK_INPUTS = (("q", "rad"), ("v", "rad/s"), ("q_d", "rad"), ("qd_d", "rad/s"),
                ("qdd_d", "rad/s^2"))


class TorqueSaturationWarning(UserWarning):
    """A controller asked for more torque than a joint's effort limit (warned once per reset)."""


class ControlOutput(NamedTuple):
    """What one control tick gives back. Immutable; its arrays belong to the caller.

    Attributes:
        torque: Torque to apply until the next tick, after saturation [N m].
        commanded: Torque the law asked for, before saturation [N m].
        sliding_variable: ``s`` at this tick [rad/s].
        saturated: Whether ``torque`` was clipped at an effort limit.
        weight_norm: Frobenius norm of the adaptive weights used at this tick (0 without).
    """

    torque: np.ndarray
    commanded: np.ndarray
    sliding_variable: np.ndarray
    saturated: bool
    weight_norm: float


class Controller(ABC):
    """Base class of the controllers.

    Args:
        model: The nominal model the controller believes in.
        period: Nominal control period [s] (1 ms for a 1 kHz loop), > 0; the stability checks
            use it, the adaptation integrates the real elapsed time.
        saturate: Clip the torque at the model's effort limits (default on).

    Attributes:
        model: The nominal model.
        period: Nominal control period [s].
        last_output: The :class:`ControlOutput` of the last tick (None before the first).
        saturated_ticks: Number of clipped ticks since :meth:`reset`.
        fastest_rate: Fastest linear mode of the sampled loop near s = 0 [1/s], or None.
    """

    #: Short name of the law, used in reports and scenario files.
    kind: str = "controller"

    def __init__(self, model: RobotModel, period: float = 1e-3, *, saturate: bool = True) -> None:
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"model must be a RobotModel, got {type(model).__name__}")
        if isinstance(period, bool) or not (isinstance(period, (int, float, np.floating))
                                            and math.isfinite(period) and period > 0):
            raise InvalidParameter(f"period must be a positive number of seconds, got {period!r}")
        if not MIN_PERIOD <= period <= MAX_PERIOD:
            raise InvalidParameter(
                f"period must be between {MIN_PERIOD:g} s (a 1 MHz loop: no drive or encoder "
                f"answers faster) and {MAX_PERIOD:g} s, got {period!r} s: give it in seconds "
                "(1 ms is 0.001)")
        if not isinstance(saturate, bool):
            raise InvalidParameter(f"saturate must be True or False, got {saturate!r}")
        self.model = model
        self.period = float(period)
        self.saturate = saturate
        # torque limits (inf everywhere when saturation is off: the clip then only checks)
        self._limit = model.effort_limit if saturate else np.full(model.n, np.inf)
        self.fastest_rate: float | None = None
        # the inputs of the last period check passed, and the fastest rate it found
        self._passed_check: tuple[tuple, float | None] = ((), None)
        self.last_output: ControlOutput | None = None
        self.saturated_ticks = 0
        self._last_time: float | None = None
        self._warned = False

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.n

    @property
    def label(self) -> str:
        """A name for reports that says which variant runs (e.g. ``fxtsmc_rbf (residual)``)."""
        return self.kind

    def reset(self) -> None:
        """Forget the past: adaptive state to its initial value, clock and counters cleared."""
        self.last_output = None
        self.saturated_ticks = 0
        self._last_time = None
        self._warned = False

    # ------------------------------------------------------------------ the tick
    def update(self, t: float, q: Any, v: Any, q_d: Any, qd_d: Any, qdd_d: Any) -> ControlOutput:
        """One control tick at time ``t``: check the inputs, compute, advance the state.

        Args:
            t: Time of this tick [s] (any clock that only moves forward).
            q: Measured joint positions [rad].
            v: Measured (or estimated) joint velocities [rad/s].
            q_d: Reference position [rad].
            qd_d: Reference velocity [rad/s].
            qdd_d: Reference acceleration [rad/s^2].

        Raises:
            InvalidState: A vector of the wrong length or with NaN/inf entries, a non-finite
                time or one earlier than the previous tick, or a non-finite torque.
        """
        return self.step(self._check_time(t), *self._check_vectors(q, v, q_d, qd_d, qdd_d))

    def __call__(self, t: float, q: Any, v: Any, q_d: Any, qd_d: Any, qdd_d: Any) -> np.ndarray:
        """:meth:`update`, returning only the torque to apply [N m]."""
        return self.update(t, q, v, q_d, qd_d, qdd_d).torque

    def preview(self, t: float, q: Any, v: Any, q_d: Any, qd_d: Any, qdd_d: Any) -> ControlOutput:
        """The output :meth:`update` would give at ``t``, without changing any state."""
        t = self._check_time(t)
        vectors = self._check_vectors(q, v, q_d, qd_d, qdd_d)
        saved = [array.copy() for array in self._state_arrays()]
        try:
            q, v, q_d, qd_d, qdd_d = vectors
            tau, s, weight_norm = self._law(q, v, q_d, qd_d, qdd_d, self._elapsed(t))
            applied, saturated = self._saturate(t, tau, count=False)
        finally:
            for array, copy in zip(self._state_arrays(), saved):
                array[...] = copy
        return ControlOutput(applied, tau, s.copy(), saturated, weight_norm)

    def step(self, t: float, q, v, q_d, qd_d, qdd_d) -> ControlOutput:
        """:meth:`update` for inputs already known to be finite float arrays of length n.

        The unchecked fast path: the simulator uses it on its own, already checked, arrays.
        """
        elapsed = self._elapsed(t)
        tau, s, weight_norm = self._law(q, v, q_d, qd_d, qdd_d, elapsed)
        applied, saturated = self._saturate(t, tau, count=True)
        self._last_time = t
        out = ControlOutput(applied, tau, s.copy(), saturated, weight_norm)
        self.last_output = out
        return out

    def _elapsed(self, t: float) -> float:
        last = self._last_time
        if last is None:
            return 0.0
        if t < last:
            raise InvalidState(
                f"{type(self).__name__}: time went backward (t={t!r} s after a tick at {last!r} s); "
                "ticks need a clock that only moves forward: call reset() to restart"
            )
        return t - last

    def _saturate(self, t: float, tau: np.ndarray, *, count: bool) -> tuple[np.ndarray, bool]:
        applied = tau.copy()
        code = clip_in_place(applied, self._limit)
        if code < 0:
            raise InvalidState(self._non_finite_message(t, tau))
        saturated = code == 1
        if saturated and count:
            self.saturated_ticks += 1
            self._warn_saturation(t, tau, applied, stacklevel=5)
        return applied, saturated

    def _non_finite_message(self, t: float, tau: np.ndarray) -> str:
        return (f"{type(self).__name__} produced a non-finite torque {tau} at t={t}: the state or "
                "the adaptive weights blew up (check the gains, the period and the inputs)")

    def _warn_saturation(self, t: float, tau: np.ndarray, applied: np.ndarray, *,
                         stacklevel: int) -> None:
        """Warn once per reset that the torque ``tau`` [N m] was clipped to ``applied``."""
        if self._warned:
            return
        self._warned = True
        joints = [self.model.joint_names[i] for i in np.flatnonzero(applied != tau)]
        warnings.warn(
            f"{type(self).__name__}: torque clipped at the effort limit on "
            f"{', '.join(joints)} at t={t:.3f} s (commanded {tau}); counted in saturated_ticks",
            TorqueSaturationWarning,
            stacklevel=stacklevel,
        )

    def compiled_law(self) -> Any:
        """The law as one compiled kernel, for :mod:`fxtrbf.sim.closed_loop` (None: none).

        A :class:`~fxtrbf.control.compiled.CompiledLaw`; with None the simulator calls
        :meth:`step` in its Python loop.
        """
        return None

    def _after_compiled_run(self, t: float, out: ControlOutput, saturated_ticks: int,
                            first_saturated: tuple[float, np.ndarray, np.ndarray] | None) -> None:
        """Leave the clock, counters and warning as the ticks of a compiled run would have.

        Args:
            t: Time of the last tick [s].
            out: The last tick's output.
            saturated_ticks: Clipped ticks in the run.
            first_saturated: ``(t, commanded, applied)`` of the first clipped tick, or None.
        """
        self._last_time = t
        self.last_output = out
        self.saturated_ticks += saturated_ticks
        if first_saturated is not None:
            self._warn_saturation(*first_saturated, stacklevel=4)

    def _check_time(self, t: Any) -> float:
        return check_time(t)

    def _check_vectors(self, *vectors: Any) -> list[np.ndarray]:
        n, owner = self.model.n, self.model.name
        return [check_physical(name, check_vector(name, x, n, owner=owner), unit, owner=owner)
                for (name, unit), x in zip(_TICK_INPUTS, vectors)]

    @abstractmethod
    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The control law before saturation: ``(tau, s, weight_norm)``.

        ``elapsed`` [s] is the time since the previous tick (0 at the first): the adaptive
        state advances over it before the output is computed. ``tau`` must be a new array;
        ``s`` may be a buffer (the caller copies it).
        """

    def _state_arrays(self) -> list[np.ndarray]:
        """The arrays :meth:`_law` changes in place (restored by :meth:`preview`)."""
        return []

    def check_period(self, operating_points: OperatingPoints | None = None) -> None:
        """Refuse a control period too long for the arm: an unstable sampled loop.

        Near s = 0 (inside the boundary layer) the loop is ``s_dot = -A s`` with
        ``A = M(q)^-1 diag(g)`` (torque gains) or ``A = diag(g)`` (``mass_matrix``), ``g`` the
        slope of the robust term at s = 0; sampled with a zero-order hold at period ``dt`` it is
        unstable once ``dt * lambda_max(A) > 2``. Adaptive controllers also check their sampled
        adaptation (:meth:`_check_adaptation`). The constructors call this at the neutral
        configuration, or along ``operating_points`` when given; :func:`fxtrbf.simulate`
        calls it again along the reference it runs.

        The check is made once per set of inputs: called again with the same points, the same
        ``M(q)`` there, period and adaptation gain (a scenario builds its controller on the
        points :func:`fxtrbf.simulate` checks), it returns at once with the same outcome.

        Args:
            operating_points: ``(q_d, qd_d, qdd_d)``, arrays of shape ``(N, n)``: the reference
                samples the loop will visit (default: the neutral configuration at rest).

        Raises:
            InvalidParameter: The period is too long; the message gives the longest that works.
        """
        points = self._operating_points(operating_points)
        slope = self._robust_slope()
        if slope is None:  # no finite slope at s = 0 (no boundary layer): nothing to linearise
            return
        if not np.all(np.isfinite(slope)):  # k / phi overflowed: a boundary layer of 1e-308
            raise InvalidParameter(
                f"the slope of the robust term at s = 0 (gain / boundary_layer) is not finite "
                f"for these gains ({slope}): no control period can sample it; give a "
                "boundary_layer of a physical size (e.g. 0.01 to 1) or smaller gains")
        masses = self.model.masses(points[0])
        inputs = self._check_inputs(points, masses)
        passed, rate = self._passed_check
        if _same_arrays(passed, inputs):
            self.fastest_rate = rate  # as the check found it (a refused one may have come between)
            return
        rates = self._mode_rates(slope, masses)
        rate = float(np.max(rates))
        self.fastest_rate = rate
        if self.period * rate > 2.0:
            raise InvalidParameter(
                f"control period {self.period * 1e3:g} ms is too long for {self.model.name} with "
                f"these gains: the fastest mode of the sliding dynamics is {rate:.3g} 1/s and a "
                f"sampled loop needs period x rate < 2 (here {self.period * rate:.2f}); use a "
                f"period below {2e3 / rate:.3g} ms, smaller gains, or a wider boundary layer"
            )
        self._check_adaptation(points, masses, slope)
        # the inputs again: an automatic adaptation gain is set by the check just made
        self._passed_check = (self._check_inputs(points, masses), rate)

    def _check_inputs(self, points: OperatingPoints, masses: np.ndarray) -> tuple:
        """What the period check reads besides the fixed gains: its outcome is a function of it.

        Copies: a caller may write new numbers into the arrays it passed.
        """
        return (np.float64(self.period), *(np.array(p) for p in points), masses)

    def _operating_points(self, points: OperatingPoints | None) -> OperatingPoints:
        n = self.n
        if points is None:
            q = self.model.neutral()[None, :]
            return q, np.zeros((1, n)), np.zeros((1, n))
        try:
            if not isinstance(points, (tuple, list)) or len(points) != 3:
                raise InvalidState("not three arrays")
            arrays = tuple(check_matrix("operating_points", p, n) for p in points)
        except InvalidState as error:
            raise InvalidParameter(
                f"operating_points must be (q_d, qd_d, qdd_d): three finite arrays of shape "
                f"(N, {n}) of real numbers, e.g. reference.tabulate(times) ({error})") from None
        if any(len(a) == 0 for a in arrays):
            raise InvalidParameter("operating_points must hold at least one sample")
        return arrays  # type: ignore[return-value]

    def _mode_rates(self, slope: np.ndarray, masses: np.ndarray) -> np.ndarray:
        """``|eig(A)|`` of the linearised sliding dynamics at each configuration [1/s].

        ``masses`` is ``M(q)`` at the configurations, ``(N, n, n)``.
        """
        if self._robust_through_mass:
            return slope
        return np.abs(np.linalg.eigvals(np.linalg.solve(masses, np.diag(slope)))).ravel()

    def _robust_slope(self) -> np.ndarray | None:
        """The slope of the robust term at s = 0 per joint (scaled), or None if it has none."""
        return None

    #: Whether the robust term is an acceleration applied through M(q).
    _robust_through_mass = False

    def _check_adaptation(self, points: OperatingPoints, masses: np.ndarray,  # noqa: B027
                          slope: np.ndarray) -> None:
        """Adaptive controllers refuse an adaptation gain too large for the period (none here).

        ``masses`` is ``M(q)`` at the points' configurations.
        """

    # ------------------------------------------------------------------ adaptive state
    def get_state(self) -> dict[str, np.ndarray]:
        """The adaptive state as a dict of arrays (empty for non-adaptive controllers)."""
        return {}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        if state:
            raise InvalidParameter(f"{type(self).__name__} has no adaptive state to restore")

    def save_state(self, path: str | Path) -> Path:
        """Write :meth:`get_state` to a ``.npz`` file."""
        path = Path(path)
        np.savez(path, **self.get_state())  # type: ignore[arg-type]  # numpy stub: allow_pickle
        return path

    def load_state(self, path: str | Path) -> None:
        """Restore the state saved by :meth:`save_state`.

        Raises:
            InvalidParameter: The file is missing, not a ``.npz`` archive of arrays (pickled
                objects are refused), truncated, or holds another controller's state.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as archive:
                state = {key: archive[key] for key in archive.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
            raise InvalidParameter(f"cannot read the adaptive state file {path} ({error}): give a "
                                   ".npz written by save_state") from error
        self.set_state(state)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.model.name!r}, period={self.period:g} s)"


def _same_arrays(first: tuple, second: tuple) -> bool:
    """Whether two tuples of arrays hold the same shapes and numbers (NaN equal to NaN), entry by entry."""
    return len(first) == len(second) and all(
        a.shape == b.shape and np.array_equal(a, b, equal_nan=True) for a, b in zip(first, second))


def check_fingerprint(state: dict, ours: dict, fix: str) -> None:
    """Refuse a saved state whose ``fingerprint`` differs from ``ours`` (the robot's name aside).

    Args:
        state: What :meth:`Controller.get_state` returned, perhaps for another controller.
        ours: This controller's fingerprint.
        fix: The end of the message: what to load it into instead.

    Raises:
        InvalidParameter: The fingerprint is not one fxtrbf writes, or differs (named).
    """
    if "fingerprint" not in state:
        return
    try:
        theirs = json.loads(str(np.asarray(state["fingerprint"])))
        if not isinstance(theirs, dict):
            raise ValueError("not a JSON object")
    except ValueError as error:
        raise InvalidParameter(f"the state's fingerprint is not what get_state() writes "
                               f"({error}): is the state from fxtrbf?") from error
    differ = [f"{key}: saved {theirs.get(key)!r}, here {ours[key]!r}" for key in ours
              if key != "robot" and theirs.get(key) != ours[key]]
    if differ:
        raise InvalidParameter(f"this state belongs to another controller ({'; '.join(differ)}): "
                               f"{fix}")


