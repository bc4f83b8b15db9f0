"""The interface every controller shares, and what they have in common.

A controller is the object that would run on the robot. It is built from the *nominal*
:class:`~fxtrbf.model.RobotModel` and its control period; one call per control tick,

    tau = controller(t, q, v, q_d, qd_d, qdd_d)

returns the joint torques for the measured state and the reference sample. It owns its adaptive
state (RBF weights), advances it by the control period at each call, and lets a caller read,
save and restore it. It knows nothing about the simulator.

Every law here has the form ``tau = ID_nom(q, v, a_r) - S r(s)``: a model term (the nominal
inverse dynamics at a reference acceleration ``a_r``, i.e. ``-eta`` of eq. (26)) and a robust
term ``r(s)`` of the sliding variable, scaled by ``S`` (:class:`GainScale`):

* ``scaling="none"``: ``S = I``, gains are torques [N m], the paper's form;
* ``scaling="inertia"``: ``S = D``, the constant apparent inertias of :func:`gain_scale`,
  gains are accelerations;
* ``scaling="mass_matrix"`` (default): ``S = M(q)``, gains are accelerations and the nominal
  closed loop is ``s_dot = -r(s)`` for any arm. It costs nothing: ``ID(q, v, a_r) - M r =
  ID(q, v, a_r - r)``, one RNEA call.

Raw torque gains do not transfer between robots (a wrist has ~1/1000 of the inertia of the
paper's links); scaled gains do.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import InvalidParameter, InvalidState
from ..kernels import clip_in_place
from ..model import RobotModel, check_vector

Scaling = Literal["none", "inertia", "mass_matrix"]
SCALINGS = ("none", "inertia", "mass_matrix")
#: A diagonal gain: one number for every joint, or one per joint.
Gain = float | tuple[float, ...]


class TorqueSaturationWarning(UserWarning):
    """A controller asked for more torque than a joint's effort limit (warned once per reset)."""


class Controller(ABC):
    """Base class of the controllers.

    Args:
        model: The nominal model the controller believes in.
        period: Control period [s] (1 ms for a 1 kHz loop), > 0.
        saturate: Clip the torque at the model's effort limits (default on).

    Attributes:
        model: The nominal model.
        period: Control period [s].
        sliding_variable: ``s`` at the last tick [rad/s] (for the logs).
        commanded_torque: Torque before saturation at the last tick [N m].
        saturated: Whether the last tick's torque was clipped.
        saturated_ticks: Number of clipped ticks since :meth:`reset`.
        weight_norm: Frobenius norm of the adaptive weights after the last tick (0 for a
            controller without them).
    """

    #: Short name used in reports and scenario files.
    kind: str = "controller"

    def __init__(self, model: RobotModel, period: float = 1e-3, *, saturate: bool = True) -> None:
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"model must be a RobotModel, got {type(model).__name__}")
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise InvalidParameter(f"period must be a positive number of seconds, got {period!r}")
        self.model = model
        self.period = float(period)
        self.saturate = saturate
        # torque limits (inf everywhere when saturation is off: the clip then only checks)
        self._limit = model.effort_limit if saturate else np.full(model.n, np.inf)
        n = model.n
        self.sliding_variable = np.zeros(n)
        self.commanded_torque = np.zeros(n)
        self.saturated = False
        self.saturated_ticks = 0
        self.weight_norm = 0.0
        self._warned = False
        #: Fastest linear mode near s = 0 [1/s] (set by :meth:`_check_period`).
        self.fastest_rate: float | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.n

    def reset(self) -> None:
        """Forget the past: adaptive state to its initial value, counters to zero."""
        self.sliding_variable[:] = 0.0
        self.commanded_torque[:] = 0.0
        self.saturated = False
        self.saturated_ticks = 0
        self.weight_norm = 0.0
        self._warned = False

    def __call__(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
    ) -> np.ndarray:
        """One control tick: the torque [N m] to apply until the next tick.

        Args:
            t: Time [s].
            q: Measured joint positions [rad].
            v: Measured joint velocities [rad/s].
            q_d: Reference position [rad].
            qd_d: Reference velocity [rad/s].
            qdd_d: Reference acceleration [rad/s^2].
        """
        n = self.model.n
        if not (isinstance(t, (int, float)) and math.isfinite(t)):
            raise InvalidState(f"t must be a finite time in seconds, got {t!r}")
        args = [check_vector(name, x, n, owner=self.model.name)
                for name, x in (("q", q), ("v", v), ("q_d", q_d), ("qd_d", qd_d), ("qdd_d", qdd_d))]
        return self.step(float(t), *args)

    def step(self, t: float, q, v, q_d, qd_d, qdd_d) -> np.ndarray:
        """Like calling the controller, for inputs already known to be float arrays of length n.

        The simulator uses this to skip the checks on its own, already checked, arrays.
        """
        tau = self._torque(t, q, v, q_d, qd_d, qdd_d)
        self.commanded_torque = tau
        applied = tau.copy()
        code = clip_in_place(applied, self._limit)
        if code < 0:
            raise InvalidState(f"{type(self).__name__} produced a non-finite torque {tau} at t={t}")
        self.saturated = code == 1
        if self.saturated:
            self.saturated_ticks += 1
            if not self._warned:
                self._warned = True
                joints = [self.model.joint_names[i] for i in np.flatnonzero(applied != tau)]
                warnings.warn(
                    f"{type(self).__name__}: torque clipped at the effort limit on "
                    f"{', '.join(joints)} at t={t:.3f} s (commanded {tau}); counted in "
                    "saturated_ticks",
                    TorqueSaturationWarning,
                    stacklevel=3,
                )
        return applied

    def _check_period(self, gain: np.ndarray | None, scaling: Scaling) -> None:
        """Refuse a control period too long for the arm: an unstable sampled loop.

        ``gain`` is the slope of the robust term at s = 0 per joint, after scaling (None when
        the law has no finite slope there, i.e. without a boundary layer). Near s = 0 the loop
        is ``s_dot = -A s`` with ``A = M^-1 diag(gain)`` (torque gains) or ``A = diag(gain)``
        (``mass_matrix``); sampled with a zero-order hold at period ``dt`` it is unstable once
        ``dt * lambda_max(A) > 2``. M is taken at the neutral configuration.
        """
        if gain is None:
            return
        if scaling == "mass_matrix":
            rate = float(np.max(gain))
        else:
            m = self.model.mass(self.model.neutral())
            rate = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(m, np.diag(gain))))))
        self.fastest_rate = rate
        if self.period * rate > 2.0:
            raise InvalidParameter(
                f"control period {self.period * 1e3:g} ms is too long for {self.model.name} with "
                f"these gains: the fastest mode of the sliding dynamics is {rate:.3g} 1/s and a "
                f"sampled loop needs period x rate < 2 (here {self.period * rate:.2f}); use a "
                f"period below {2e3 / rate:.3g} ms, smaller gains, or a wider boundary layer"
            )

    @abstractmethod
    def _torque(self, t, q, v, q_d, qd_d, qdd_d) -> np.ndarray:
        """The control law before saturation; sets ``self.sliding_variable``."""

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
        """Restore the state saved by :meth:`save_state`."""
        with np.load(Path(path)) as archive:
            self.set_state({key: archive[key] for key in archive.files})


def per_joint(name: str, value, n: int, *, allow_zero: bool = False) -> np.ndarray:
    """A scalar or a length-n sequence as a positive per-joint array (a diagonal gain)."""
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except ValueError as error:
        raise InvalidParameter(
            f"{name} must be a number or {n} numbers (one per joint), got {value!r}"
        ) from error
    ok = array >= 0 if allow_zero else array > 0
    if not np.all(np.isfinite(array)) or not np.all(ok):
        bound = ">= 0" if allow_zero else "> 0 (positive definite)"
        raise InvalidParameter(f"{name} must be {bound} on every joint, got {array}")
    return array


def check_positive_gain(name: str, value, *, allow_zero: bool = False) -> None:
    """Raise unless ``value`` is a number or a flat list of numbers, all > 0 (or >= 0)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidParameter(f"{name} must be a number or a list of numbers, got {value!r}") from error
    ok = array >= 0 if allow_zero else array > 0
    if array.ndim > 1 or array.size == 0 or not np.all(np.isfinite(array)) or not np.all(ok):
        bound = ">= 0" if allow_zero else "> 0 (a positive definite diagonal gain)"
        raise InvalidParameter(f"{name} must be {bound}, got {value!r}")


def check_scaling(scaling: str) -> None:
    """Raise unless ``scaling`` is one of :data:`SCALINGS`."""
    if scaling not in SCALINGS:
        raise InvalidParameter(f"scaling must be one of {', '.join(SCALINGS)}; got {scaling!r}")


def gain_scale(model: RobotModel, scaling: Scaling, configuration=None) -> np.ndarray:
    """The diagonal scale D of torque-level quantities [kg m^2]: ones, or apparent inertias.

    ``D_i = 1 / (M(q_0)^-1)_ii`` is the inertia joint ``i`` shows when the other joints are
    free. With ``"inertia"`` a gain ``k`` becomes the torque gain ``D_i k``; since
    ``trace(M^-1 D) = n``, the fastest mode of ``M s_dot = -D k s`` stays within a small factor
    of ``k`` on any arm (about 2x on the paper's arm, UR5, Panda, xArm7; with ``D = M_ii`` it
    is up to 27x on xArm7, whose wrist is strongly coupled). With ``"mass_matrix"`` the gains
    go through M(q) instead, and D only scales the RBF adaptation (whose output is a torque).
    ``q_0`` is the neutral configuration unless given.
    """
    check_scaling(scaling)
    if scaling == "none":
        return np.ones(model.n)
    q0 = model.neutral() if configuration is None else configuration
    return 1.0 / np.diag(np.linalg.inv(model.mass(q0)))


def unit_direction(s: np.ndarray, boundary_layer: float) -> np.ndarray:
    """``s / ||s||`` of eqs. (25)/(35), defined as 0 at s = 0, with an optional boundary layer.

    With ``boundary_layer = phi > 0`` the term is ``s / max(||s||, phi)``: continuous, equal to
    the unit vector outside the ball ``||s|| <= phi`` and linear inside it (less chattering).
    """
    norm = math.sqrt(float(s @ s))
    denominator = max(norm, boundary_layer)
    if denominator == 0.0:
        return np.zeros_like(s)
    return s / denominator
