"""Settling-time bounds of FxTSMC: the paper's (44), (51), (55), and the least upper bounds.

**The paper's bounds**, kept as printed (docs/controllers/fxtsmc.md):

* Reaching phase (51):
  ``T_r < 2 / (lambda_min(K1) n^((1-v1)/2) (v1 - 1)) + 2 / (lambda_min(K2) (1 - v2))``.
* Sliding phase (55), to reach ``|e_i| <= mu``: ``T_s < 2 / (c1 (1 - alpha)) + 2 / (c2 (beta - 1))``.
  The paper does not say what alpha and beta are; the sliding dynamics (52) are
  ``e_dot = -c1 sig^(1-mu)(e) - c2 sig^delta(e)`` outside ``|e| < mu``, so Lemma 2 applies with
  ``alpha = 1 - mu`` and ``beta = delta``: ``T_s < 2 / (c1 mu) + 2 / (c2 (delta - 1))``.
* Settling (44): ``T_set = T_r + T_s``.

**The tight bounds** (docs/controllers/bounds.md derives them). With the exact model and
``scaling="mass_matrix"`` the closed loop is ``s_dot = -r(s)`` with ``r`` the law (25) as the code
applies it (boundary layer ``phi``, :mod:`fxtrbf.control.sliding.reaching`), and
``e_dot_i = s_i - g_i(e_i)`` with ``g_i(e) = c1_i f(e) + c2_i sig^delta(e)`` the surface (16)-(19)
(:mod:`fxtrbf.control.sliding.surface`). Three scalar comparison functions bound it:

* ``F(r) = k1 n^((1-v1)/2) r^v1 + k2 r max(r, phi)^(v2-1) + k3 r / max(r, phi)``, with
  ``d||s||/dt <= -F(||s||)`` ((48)-(49) applied to the code's law; minima over the joints);
* ``f(x, R) = k1 x^v1 + k2 x max(x, phi)^(v2-1) + k3 x / max(R, phi)`` per joint, with
  ``d|s_i|/dt <= -f(|s_i|, R)`` while ``||s|| <= R``;
* ``g(e)`` itself: ``d|e_i|/dt <= |s_i| - g_i(|e_i|)``.

:func:`power_pair_time` is the closed form of ``int dx / (a x^p + b x^q)`` (the least upper bound of
Aldana-Lopez et al., IJRNC 2019, for ``k = 1``), :func:`tight_reaching_time` and
:func:`tight_sliding_time` the least upper bounds of the two phases' comparison systems,
:func:`comparison_times` the bound of one initial state and :func:`tight_bounds` the bound over
every initial state (both exact for one joint). :func:`gains_for_settling_time` inverts them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy import integrate, optimize, special

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from ..validation import finite_real
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .gains import MAX_GAIN, per_joint
from .sliding.reaching import slope_at_zero
from .sliding.surface import switching_constants

#: Initial ``||s||`` [rad/s] and ``|e|`` [rad] from which :func:`tight_bounds` integrates the
#: comparison system; the time above them is bounded by quadrature and added.
LARGE_S = 1e8
LARGE_E = 1e10


def reaching_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (51) on the time to reach s = 0 [s], for ``n`` joints."""
    k1 = float(np.min(np.broadcast_to(gains.k1, (n,))))
    k2 = float(np.min(np.broadcast_to(gains.k2, (n,))))
    v1, v2 = gains.v1, gains.v2
    return 2.0 / (k1 * n ** ((1.0 - v1) / 2.0) * (v1 - 1.0)) + 2.0 / (k2 * (1.0 - v2))


def sliding_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (55) on the time to slide into ``|e_i| <= mu`` once on s = 0 [s] (worst joint)."""
    c1 = float(np.min(np.broadcast_to(gains.c1, (n,))))
    c2 = float(np.min(np.broadcast_to(gains.c2, (n,))))
    return 2.0 / (c1 * gains.mu) + 2.0 / (c2 * (gains.delta - 1.0))


def settling_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (44): reaching plus sliding time [s]."""
    return reaching_time_bound(gains, n) + sliding_time_bound(gains, n)


# ---------------------------------------------------------------------------- the closed form
def power_pair_time(a: float, p: float, b: float, q: float, lower: float = 0.0,
                    upper: float = math.inf) -> float:
    """``int_lower^upper dx / (a x^p + b x^q)`` in closed form [s], for ``0 <= p < 1 < q``.

    The time ``x_dot = -a sig^p(x) - b sig^q(x)`` takes from ``upper`` to ``lower``; from
    ``upper = inf`` to ``lower = 0`` it is the least upper bound of the settling time
    (Aldana-Lopez et al. 2019, ``k = 1``):

    .. math::
        T = \\frac{\\Gamma(m_p)\\,\\Gamma(m_q)}{(q - p)\\, a^{m_q} b^{m_p}}, \\qquad
        m_p = \\frac{1 - p}{q - p}, \\quad m_q = \\frac{q - 1}{q - p}

    (``u = (b/a) x^(q-p)`` turns the integral into a Beta function). A finite range is the
    regularised incomplete Beta function at ``z = u / (1 + u)``.

    Args:
        a: Gain of the low power, > 0.
        p: Low power, in [0, 1).
        b: Gain of the high power, > 0.
        q: High power, > 1.
        lower: Lower end, >= 0.
        upper: Upper end, > lower (may be inf).

    Raises:
        InvalidParameter: Gains not positive, powers out of range, or ends out of order.
    """
    for name, value in (("a", a), ("b", b)):
        if not (finite_real(value) and value > 0):
            raise InvalidParameter(f"{name} must be a finite number > 0, got {value!r}")
    if not (finite_real(p) and 0.0 <= p < 1.0 and finite_real(q) and q > 1.0):
        raise InvalidParameter(f"the powers need 0 <= p < 1 < q, got p={p!r}, q={q!r}")
    if not (finite_real(lower) and lower >= 0 and _real(upper) and upper > lower):
        raise InvalidParameter(f"need 0 <= lower < upper, got lower={lower!r}, upper={upper!r}")
    m_p, m_q = (1.0 - p) / (q - p), (q - 1.0) / (q - p)
    total = special.gamma(m_p) * special.gamma(m_q) / ((q - p) * a**m_q * b**m_p)

    def z(x: float) -> float:
        if math.isinf(x):
            return 1.0
        u = (b / a) * x ** (q - p)
        return u / (1.0 + u)

    z_low, z_high = z(lower), z(upper)
    if z_low > 0.5:  # both in the upper tail: the complement keeps the digits
        return float(total * (special.betaincc(m_p, m_q, z_low) - special.betaincc(m_p, m_q, z_high)))
    return float(total * (special.betainc(m_p, m_q, z_high) - special.betainc(m_p, m_q, z_low)))


# ---------------------------------------------------------------------------- the comparison functions
@dataclass(frozen=True)
class ComparisonLaw:
    """The closed loop's comparison functions for gains on ``n`` joints.

    Attributes:
        n: Number of joints.
        k1: Diagonal of K1, per joint [1/s^2 (rad/s)^(1-v1)].
        k2: Diagonal of K2, per joint.
        k3: Diagonal of K3, per joint [rad/s^2].
        c1: Diagonal of C1, per joint [1/s].
        c2: Diagonal of C2, per joint [1/s].
        gains: The gains (exponents, boundary layer, smoothing, mu, delta).
    """

    n: int
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    gains: FixedTimeGains

    @classmethod
    def of(cls, gains: FixedTimeGains, n: int) -> ComparisonLaw:
        """The comparison law of ``gains`` for ``n`` joints.

        Raises:
            InvalidParameter: Not :class:`FixedTimeGains`, ``n`` not a positive integer, or a
                scaling other than ``"mass_matrix"`` (then the closed loop is
                ``M(q) s_dot = -D r(s)``, which these bounds do not cover).
        """
        if not isinstance(gains, FixedTimeGains):
            raise InvalidParameter(f"gains must be FixedTimeGains, got {type(gains).__name__}")
        n = _positive_int("n", n)
        if gains.scaling != "mass_matrix":
            raise InvalidParameter(
                f"the tight bounds need scaling='mass_matrix' (closed loop s_dot = -r(s)); with "
                f"{gains.scaling!r} it is M(q) s_dot = -D r(s) and they do not apply")
        arrays = {name: per_joint(name, getattr(gains, name), n)
                  for name in ("k1", "k2", "k3", "c1", "c2")}
        return cls(n=n, gains=gains, **arrays)

    @property
    def phi(self) -> float:
        """The boundary layer [rad/s]."""
        return float(self.gains.boundary_layer)

    def fractional(self, x: Any) -> Any:
        """The ``sig^v2`` term of (25) at ``|s_i| = x``: ``x max(x, phi)^(v2-1)`` or ``x^v2``."""
        g = self.gains
        if g.linear_fractional and g.boundary_layer > 0:
            return x * np.maximum(x, g.boundary_layer) ** (g.v2 - 1.0)
        return x**g.v2

    def unit(self, x: Any, norm: Any) -> Any:
        """``x / max(norm, phi)`` (or ``x / (norm + phi)``): the K3 term at ``|s_i| = x <= norm``."""
        phi = self.gains.boundary_layer
        denominator = norm + phi if self.gains.smoothing == "add" else np.maximum(norm, phi)
        return np.where(denominator > 0, x / np.where(denominator > 0, denominator, 1.0), 0.0)

    def vector_rate(self, r: float) -> float:
        """``F(r)`` [rad/s^2]: ``d||s||/dt <= -F(||s||)``, from (48)-(49) on the code's law."""
        g = self.gains
        return float(np.min(self.k1) * self.n ** ((1.0 - g.v1) / 2.0) * r**g.v1
                     + np.min(self.k2) * self.fractional(r) + np.min(self.k3) * self.unit(r, r))

    def joint_rate(self, x: Any, norm: float) -> Any:
        """``f(x, R)`` per joint [rad/s^2]: ``d|s_i|/dt <= -f(|s_i|, R)`` while ``||s|| <= R``."""
        return (self.k1 * x**self.gains.v1 + self.k2 * self.fractional(x)
                + self.k3 * self.unit(x, norm))

    def surface_rate(self, e: Any) -> Any:
        """``g_i(e) = c1 f(e) + c2 e^delta`` per joint for ``e >= 0`` [rad/s] ((16), (19))."""
        g = self.gains
        ka, kb = switching_constants(g.mu)
        e = np.asarray(e, dtype=float)
        inner = ka * e ** (2.0 - g.mu) + kb * g.mu**e * e
        f = np.where(e < g.mu, inner, e ** (1.0 - g.mu))
        return self.c1 * f + self.c2 * e**g.delta

    def slowest_surface_rate(self, e: float) -> float:
        """``g(e)`` with the smallest c1 and c2 (the slowest joint's surface) [rad/s]."""
        return float(np.min(self.c1) * (np.min(self.surface_rate(e) - self.c2 * e**self.gains.delta)
                                        / self.c1 * self.c1 / np.min(self.c1))
                     + np.min(self.c2) * e**self.gains.delta) if False else float(
            _slowest(self, e))


def _slowest(law: ComparisonLaw, e: float) -> float:
    g = law.gains
    ka, kb = switching_constants(g.mu)
    f = ka * e ** (2.0 - g.mu) + kb * g.mu**e * e if e < g.mu else e ** (1.0 - g.mu)
    return float(np.min(law.c1) * f + np.min(law.c2) * e**g.delta)
