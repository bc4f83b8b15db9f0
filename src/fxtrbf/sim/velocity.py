"""Velocity from sampled positions: finite differences, a low-pass filter, Levant's differentiator.

Many drives report only positions (an encoder); the controller's sliding variable needs
velocity. Each estimator here is a small stateful object with one call per sample,

    v_hat = estimator.update(t, q)

that uses the real time between samples (so jitter is handled), returns a new array, and starts
from zero velocity at its first sample (``reset()`` restarts it). They work in a loop of your own
as in the simulator (:class:`fxtrbf.sim.sensing.SensorModel` builds them).

* :class:`FiniteDifference`: ``(q_k - q_(k-1)) / (t_k - t_(k-1))``. Noise on q of standard
  deviation ``sigma`` becomes velocity noise ``sqrt(2) sigma / dt``.
* :class:`LowPassDifference`: the difference through a first-order low-pass of cutoff ``f_c``
  [Hz], ``v += a (diff - v)`` with ``a = 1 - exp(-2 pi f_c dt)`` (exact discretisation of
  ``tau v_dot = diff - v``, ``tau = 1 / (2 pi f_c)``). Less noise, a lag of about ``tau``.
* :class:`LevantDifferentiator`: Levant's first-order robust exact differentiator (A. Levant,
  "Robust exact differentiation via sliding mode technique", Automatica 34(3), 1998),

  .. math::
      \\dot z_0 = -\\lambda_1 L^{1/2} |z_0 - q|^{1/2} \\operatorname{sign}(z_0 - q) + z_1,
      \\qquad \\dot z_1 = -\\lambda_0 L \\operatorname{sign}(z_0 - q),

  with ``lambda_1 = 1.5``, ``lambda_0 = 1.1`` (Levant's values) and ``L`` a bound on
  ``|q_ddot|`` [rad/s^2]; ``v_hat = z_1``. Exact for noise-free signals after a finite time;
  with noise of size ``eps`` its error is ``O(sqrt(L eps))``, and of the sampling ``O(L dt)``.
  Integrated by explicit Euler over the sample interval (its standard discrete form).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidParameter, InvalidState
from ..jit import jit
from ..validation import check_time, check_vector, finite_real

#: Levant's parameters of the first-order differentiator (Levant 1998, 2003).
LEVANT_LAMBDA_1 = 1.5
LEVANT_LAMBDA_0 = 1.1


#: Estimator codes of :func:`estimator_start` and :func:`estimator_advance`.
MEASURED, DIFFERENCE, LOW_PASS, LEVANT = range(4)


@jit
def estimator_start(previous, q):  # pragma: no cover - compiled
    """The first sample: remember ``q`` (the previous sample, or Levant's ``z_0``)."""
    for i in range(q.shape[0]):
        previous[i] = q[i]


@jit
def estimator_advance(code, previous, estimate, q, dt, cutoff, lipschitz):  # pragma: no cover
    """Advance an estimator over ``dt`` > 0 [s] to the sample ``q``, in place.

    ``previous`` is the last sample (``DIFFERENCE``, ``LOW_PASS``) or Levant's ``z_0``;
    ``estimate`` the velocity estimate [rad/s] (Levant's ``z_1``); ``cutoff`` [Hz] and
    ``lipschitz`` (one L per joint) [rad/s^2] as in the module docstring.
    """
    if code == LEVANT:
        for i in range(q.shape[0]):
            error = previous[i] - q[i]
            sign = 1.0 if error > 0 else (-1.0 if error < 0 else 0.0)
            z1 = estimate[i]
            previous[i] = previous[i] + dt * (
                -LEVANT_LAMBDA_1 * math.sqrt(lipschitz[i]) * (math.sqrt(abs(error)) * sign) + z1)
            estimate[i] = z1 - dt * LEVANT_LAMBDA_0 * lipschitz[i] * sign
        return
    alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    for i in range(q.shape[0]):
        difference = (q[i] - previous[i]) / dt
        previous[i] = q[i]
        if code == LOW_PASS:
            estimate[i] = estimate[i] + alpha * (difference - estimate[i])
        else:
            estimate[i] = difference


def warm_up() -> None:
    """Compile (or load from the cache) the estimator kernels."""
    x = np.zeros(1)
    estimator_start(x, x)
    for code in (DIFFERENCE, LOW_PASS, LEVANT):
        estimator_advance(code, np.zeros(1), np.zeros(1), np.ones(1), 1e-3, 100.0, np.ones(1))


class VelocityEstimator:
    """Base class: velocity from positions sampled at increasing times.

    Args:
        n: Number of joints.
    """

    #: The kernel code of :func:`estimator_advance`.
    code = MEASURED

    def __init__(self, n: int) -> None:
        if type(self).code == MEASURED:
            raise TypeError("VelocityEstimator is a base class: use FiniteDifference, "
                            "LowPassDifference or LevantDifferentiator")
        if isinstance(n, bool) or not (isinstance(n, int) and n >= 1):
            raise InvalidParameter(f"n must be a number of joints >= 1, got {n!r}")
        self.n = n
        self._last_time: float | None = None
        self._estimate = np.zeros(n)
        self._previous = np.zeros(n)
        self._cutoff = 0.0
        self._lipschitz = np.zeros(n)

    def reset(self) -> None:
        """Forget the past: the next sample starts again from zero velocity."""
        self._last_time = None
        self._estimate[:] = 0.0

    def update(self, t: float, q: np.ndarray) -> np.ndarray:
        """The velocity estimate [rad/s] after the sample ``q`` [rad] at time ``t`` [s].

        Raises:
            InvalidState: ``t`` is not a finite time or is earlier than the previous sample's,
                or ``q`` is not a finite real vector of length ``n``.
        """
        t = check_time(t)
        q = check_vector("q", q, self.n, owner=type(self).__name__)
        if self._last_time is None:
            estimator_start(self._previous, q)
        else:
            dt = t - self._last_time
            if dt < 0:
                raise InvalidState(f"{type(self).__name__}: time went backward ({t} after "
                                   f"{self._last_time}); call reset() to restart")
            if dt > 0:
                estimator_advance(self.code, self._previous, self._estimate, q, dt,
                                  self._cutoff, self._lipschitz)
        self._last_time = t
        return self._estimate.copy()



class FiniteDifference(VelocityEstimator):
    """The backward difference ``(q_k - q_(k-1)) / dt``."""

    code = DIFFERENCE


class LowPassDifference(FiniteDifference):
    """The backward difference through a first-order low-pass filter.

    Args:
        n: Number of joints.
        cutoff: Cutoff frequency ``f_c`` [Hz], > 0.
    """

    code = LOW_PASS

    def __init__(self, n: int, cutoff: float) -> None:
        super().__init__(n)
        _check_positive("cutoff", cutoff, "Hz")
        self._cutoff = float(cutoff)

    @property
    def cutoff(self) -> float:
        """Cutoff frequency ``f_c`` [Hz]."""
        return self._cutoff


class LevantDifferentiator(VelocityEstimator):
    """Levant's first-order robust exact differentiator (see the module docstring).

    Its ``z_0`` is kept where the differences keep the previous sample.

    Args:
        n: Number of joints.
        lipschitz: ``L``, a bound on ``|q_ddot|`` [rad/s^2], > 0 (per joint or one for all).
    """

    code = LEVANT

    def __init__(self, n: int, lipschitz: float | np.ndarray) -> None:
        super().__init__(n)
        values = lipschitz if isinstance(lipschitz, (list, tuple, np.ndarray)) else [lipschitz]
        values = list(np.ravel(values)) if isinstance(values, np.ndarray) else list(values)
        if len(values) == 1:
            values = values * n
        if len(values) != n or not all(finite_real(v) and v > 0 for v in values):
            raise InvalidParameter(f"lipschitz (L) must be one number or {n} numbers > 0 "
                                   f"[rad/s^2], got {lipschitz!r}")
        bound = np.array(values, dtype=float)
        self._lipschitz = bound

    @property
    def lipschitz(self) -> np.ndarray:
        """``L`` per joint [rad/s^2]."""
        return self._lipschitz.copy()


def _check_positive(name: str, value: float, unit: str) -> None:
    if not (finite_real(value) and value > 0):
        raise InvalidParameter(f"{name} must be a finite number > 0 [{unit}], got {value!r}")
