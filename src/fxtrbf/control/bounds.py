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
#: Periods :func:`gains_for_settling_time` leaves for the sampled loop by default (it settled
#: up to 5.7 ms after the continuous-time bound at 1 kHz on Panda, benchmarks/bounds.py).
MARGIN_PERIODS = 10.0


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
    from scipy import special  # imported on use: scipy is slow to import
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
        gains: The gains (exponents, boundary layer, smoothing, mu, delta).
        k1: Diagonal of K1, per joint.
        k2: Diagonal of K2, per joint.
        k3: Diagonal of K3, per joint [rad/s^2].
        c1: Diagonal of C1, per joint [1/s].
        c2: Diagonal of C2, per joint [1/s].
        slowest: The smallest k1, k2, k3, c1, c2 over the joints (the paper's lambda_min).
    """

    n: int
    gains: FixedTimeGains
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    slowest: dict[str, float]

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
        slowest = {name: float(np.min(value)) for name, value in arrays.items()}
        return cls(n=n, gains=gains, slowest=slowest, **arrays)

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

    def unit_denominator(self, norm: float) -> float:
        """``max(||s||, phi)`` (or ``||s|| + phi``): the K3 term is ``k3 s_i / this``."""
        phi = self.phi
        return norm + phi if self.gains.smoothing == "add" else max(norm, phi)

    def vector_rate(self, r: float) -> float:
        """``F(r)`` [rad/s^2]: ``d||s||/dt <= -F(||s||)``, from (48)-(49) on the code's law."""
        if r <= 0:
            return 0.0
        g, low = self.gains, self.slowest
        if g.linear_fractional and g.boundary_layer > 0:
            fractional = r * max(r, g.boundary_layer) ** (g.v2 - 1.0)
        else:
            fractional = r**g.v2
        return (low["k1"] * self.n ** ((1.0 - g.v1) / 2.0) * r**g.v1 + low["k2"] * fractional
                + low["k3"] * r / self.unit_denominator(r))

    def joint_rate(self, x: np.ndarray, norm: float) -> np.ndarray:
        """``f(x, R)`` per joint [rad/s^2]: ``d|s_i|/dt <= -f(|s_i|, R)`` while ``||s|| <= R``."""
        denominator = self.unit_denominator(norm)
        unit = x / denominator if denominator > 0 else np.zeros_like(x)
        return self.k1 * x**self.gains.v1 + self.k2 * self.fractional(x) + self.k3 * unit

    def surface_rate(self, e: Any) -> Any:
        """``g_i(e) = c1_i f(e) + c2_i e^delta`` per joint, for ``e >= 0`` [rad/s] ((16), (19))."""
        return _surface(e, self.c1, self.c2, self.gains.mu, self.gains.delta)

    def slowest_surface_rate(self, e: float) -> float:
        """``g(e)`` with the smallest c1 and c2 over the joints [rad/s]."""
        mu, delta = self.gains.mu, self.gains.delta
        if e < mu:
            ka, kb = switching_constants(mu)
            f = ka * e ** (2.0 - mu) + kb * mu**e * e
        else:
            f = e ** (1.0 - mu)
        return self.slowest["c1"] * f + self.slowest["c2"] * e**delta


def _surface(e: Any, c1: Any, c2: Any, mu: float, delta: float) -> Any:
    """``c1 f(e) + c2 e^delta`` for ``e >= 0``: f of (16) with its switch at ``mu``."""
    ka, kb = switching_constants(mu)
    e = np.asarray(e, dtype=float)
    inner = ka * e ** (2.0 - mu) + kb * mu**e * e
    return c1 * np.where(e < mu, inner, e ** (1.0 - mu)) + c2 * e**delta


# ---------------------------------------------------------------------------- each phase alone
def tight_reaching_time(gains: FixedTimeGains, n: int, s0: float = math.inf,
                        target: float | None = None) -> float:
    """Least upper bound [s] of the reaching comparison system ``r_dot = -F(r)`` from ``s0``.

    ``int_target^s0 dr / F(r)``, ``F`` the vector comparison function (module docstring): the
    time the scalar system ``r_dot = -F(r)`` takes from ``r = s0`` to ``r = target``; with
    ``s0 = inf`` its least upper bound over every initial state (the tight form of (51)). For
    ``n = 1`` it is the time of the closed loop itself. By quadrature: ``F`` has three terms,
    and the closed form (:func:`power_pair_time`) holds only without K3 and the boundary layer.

    Args:
        gains: The gains (``scaling="mass_matrix"``).
        n: Number of joints.
        s0: Initial ``||s||`` [rad/s], > 0 (inf: the least upper bound).
        target: Where the phase ends [rad/s] (default: the boundary layer phi, inside which the
            law is linear and ``s = 0`` is reached only asymptotically; 0 without a layer).

    Returns:
        The time [s]; inf for ``target = 0`` when the law is linear near 0 (a boundary layer
        with ``linear_fractional``).
    """
    law = ComparisonLaw.of(gains, n)
    target = law.phi if target is None else _non_negative("target [rad/s]", target)
    s0 = _positive("s0 [rad/s]", s0, allow_inf=True)
    if s0 <= target:
        return 0.0
    if target == 0 and law.phi > 0 and gains.linear_fractional:
        return math.inf
    return _quad(lambda r: 1.0 / law.vector_rate(r), target, s0, (law.phi, 1.0))


def tight_sliding_time(gains: FixedTimeGains, n: int, e0: float = math.inf,
                       target: float | None = None) -> float:
    """Least upper bound [s] of the sliding dynamics (52) on s = 0, from ``|e| = e0`` to ``target``.

    ``int_target^e0 de / g(e)`` with ``g(e) = c1 f(e) + c2 e^delta`` (the slowest joint's
    surface): above ``mu`` it is :func:`power_pair_time` with ``p = 1 - mu``, ``q = delta`` (the
    tight form of (55)); below ``mu`` (the blend of (16)) by quadrature. ``g`` is linear at 0
    (slope ``c1 K_b``), so ``target = 0`` takes forever: (54) is asymptotic stability only.

    Args:
        gains: The gains.
        n: Number of joints.
        e0: Initial ``|e|`` [rad], > 0 (inf: the least upper bound).
        target: Where the phase ends [rad] (default ``mu``, the paper's ``D_mu``).
    """
    law = ComparisonLaw.of(gains, n)
    mu = gains.mu
    target = mu if target is None else _non_negative("target [rad]", target)
    e0 = _positive("e0 [rad]", e0, allow_inf=True)
    if e0 <= target:
        return 0.0
    if target == 0:
        return math.inf
    total = 0.0
    if e0 > mu:
        total += power_pair_time(float(np.min(law.c1)), 1.0 - mu, float(np.min(law.c2)),
                                 gains.delta, max(target, mu), e0)
    if target < mu:
        total += _quad(lambda e: 1.0 / law.slowest_surface_rate(e), target, min(e0, mu), ())
    return total


# ---------------------------------------------------------------------------- the closed loop
@dataclass(frozen=True)
class ComparisonTimes:
    """Bounds of the closed loop's phases [s].

    Attributes:
        reach: Time until ``||s|| <= phi`` (the boundary layer; ``s = 0`` without one).
        settle: Time after which every ``|e_i| <= mu`` for good.
    """

    reach: float
    settle: float


@dataclass(frozen=True)
class TightBounds:
    """The settling-time bounds of FxTSMC over every initial state [s].

    Attributes:
        reach: Upper bound of the time to enter ``||s|| <= phi`` from any state: the comparison
            system integrated from infinity (the least bound for one joint; for the default
            gains within 0.3 % of a time the loop attains for 2, 6 and 7 joints).
        settle: Upper bound of the time after which ``|e_i| <= mu`` for good, from any state
            (the least for one joint).
        slide: ``settle - reach``: from entering the layer to settled (the layer's linear decay
            of ``s`` included).
        reaching_lub: ``int_phi^inf dr / F(r)``: the vector comparison system's least upper
            bound (the tight (51); ``>= reach``).
        sliding_lub: The least upper bound of (52) on s = 0 from infinity to mu (the tight (55)).
    """

    reach: float
    settle: float
    slide: float
    reaching_lub: float
    sliding_lub: float

    @property
    def two_phase(self) -> float:
        """``reaching_lub + sliding_lub``: the structure of (44) with each term tight [s]."""
        return self.reaching_lub + self.sliding_lub


def comparison_times(gains: FixedTimeGains, e0: Any, s0: Any = None) -> ComparisonTimes:
    """Bounds of the closed loop from one initial state: the comparison system integrated.

    The state ``(R, sigma_i, E_i)`` follows

    .. math::
        \\dot R = -F(R), \\quad \\dot\\sigma_i = -f_i(\\sigma_i, R), \\quad
        \\dot E_i = \\min(R, \\sigma_i) - g_i(E_i)

    from ``R = ||s0||``, ``sigma_i = |s0_i|``, ``E_i = |e0_i|``; then ``||s(t)|| <= min(R,
    ||sigma||)`` and ``|e_i(t)| <= E_i(t)`` (comparison lemma; docs/controllers/bounds.md). For
    one joint, with ``s0`` and ``e0`` of one sign (a start at rest), it is the closed loop itself.

    Args:
        gains: The gains (``scaling="mass_matrix"``).
        e0: Initial error ``q - q_d`` [rad], one per joint.
        s0: Initial sliding variable [rad/s] (default: at rest, ``e_dot = 0``: the surface (19)
            at ``e0``).
    """
    e0 = _vector("e0 [rad]", e0)
    law = ComparisonLaw.of(gains, len(e0))
    size = np.abs(e0)
    s = law.surface_rate(size) if s0 is None else np.abs(_vector("s0 [rad/s]", s0, len(e0)))
    return _integrate(law, float(np.linalg.norm(s)), s, size)


def tight_bounds(gains: FixedTimeGains, n: int) -> TightBounds:
    """The bounds over every initial state: :func:`comparison_times` from infinity.

    The comparison system starts at ``R = sigma_i = LARGE_S`` and ``E_i = LARGE_E``; the time
    any state takes to get below them is bounded by quadrature (``int_LARGE_S^inf dr / F`` and
    ``int_LARGE_E^inf de / (g - LARGE_S)``, 3e-5 s for the default gains) and added, which makes
    ``reach`` and ``settle`` upper bounds for every initial state (the comparison system is
    cooperative: its times grow with its initial state).

    Raises:
        InvalidParameter: Gains of another type or scaling, or ``n`` not a positive integer.
    """
    law = ComparisonLaw.of(gains, n)
    tail_s = _quad(lambda r: 1.0 / law.vector_rate(r), LARGE_S, math.inf, ())
    tail_e = _quad(lambda e: 1.0 / (law.slowest_surface_rate(e) - LARGE_S), LARGE_E, math.inf, ())
    times = _integrate(law, LARGE_S, np.full(n, LARGE_S), np.full(n, LARGE_E))
    reach = tail_s + times.reach
    settle = tail_s + tail_e + times.settle
    return TightBounds(reach=reach, settle=settle, slide=settle - reach,
                       reaching_lub=tight_reaching_time(gains, n),
                       sliding_lub=tight_sliding_time(gains, n))


def _integrate(law: ComparisonLaw, r0: float, sigma0: np.ndarray, e0: np.ndarray) -> ComparisonTimes:
    """Integrate the comparison system from ``(r0, sigma0, e0)``; the two crossing times."""
    from scipy import integrate  # imported on use: scipy is slow to import
    n, mu = law.n, law.gains.mu
    phi = law.phi
    settled_level = law.surface_rate(np.full(n, mu))  # below it, |e_i| <= mu cannot be left

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        r = max(y[0], 0.0)
        sigma = np.maximum(y[1:n + 1], 0.0)
        size = np.maximum(y[n + 1:], 0.0)
        return np.concatenate(([-law.vector_rate(r)], -law.joint_rate(sigma, r),
                               np.minimum(r, sigma) - law.surface_rate(size)))

    def reached(t: float, y: np.ndarray) -> float:
        return min(y[0], float(np.linalg.norm(np.maximum(y[1:n + 1], 0.0)))) - phi

    def outside(t: float, y: np.ndarray) -> float:
        return float(np.max(y[n + 1:])) - mu

    y0 = np.concatenate(([r0], sigma0, e0))
    t0, horizon = 0.0, _horizon(law, r0, e0)
    reach = 0.0 if reached(0.0, y0) <= 0 else math.nan
    settle = 0.0
    for _ in range(40):
        solution = integrate.solve_ivp(rhs, (t0, t0 + horizon), y0, method="LSODA",
                                       events=(reached, outside), rtol=1e-9, atol=1e-12)
        if not solution.success:  # pragma: no cover - LSODA does not fail on these smooth laws
            raise RuntimeError(f"the comparison system did not integrate: {solution.message}")
        if math.isnan(reach) and len(solution.t_events[0]):
            reach = float(solution.t_events[0][0])
        if len(solution.t_events[1]):
            settle = float(solution.t_events[1][-1])
        y0, t0 = solution.y[:, -1], float(solution.t[-1])
        level = np.minimum(max(y0[0], 0.0), np.maximum(y0[1:n + 1], 0.0))
        if outside(t0, y0) <= 0 and bool(np.all(level < settled_level)) and not math.isnan(reach):
            return ComparisonTimes(reach=reach, settle=settle)
        horizon *= 2.0
    raise RuntimeError("the comparison system did not settle")  # pragma: no cover - see _horizon


def _horizon(law: ComparisonLaw, r0: float, e0: np.ndarray) -> float:
    """A time [s] by which the comparison system from ``(r0, ., e0)`` has settled for good.

    Once ``R <= eps = g(mu) / 2`` (and ``<= phi``), ``E_dot <= eps - g(E)`` brings every
    ``E_i`` below mu; ``E`` never exceeds ``max(e0, g^-1(r0))``.
    """
    eps = 0.5 * law.slowest_surface_rate(law.gains.mu)
    level = min(eps, law.phi) if law.phi > 0 else eps
    t_r = _quad(lambda r: 1.0 / law.vector_rate(r), level, r0, (law.phi,)) if r0 > level else 0.0
    top = max(float(np.max(e0)), _inverse(law.slowest_surface_rate, r0))
    t_s = (_quad(lambda e: 1.0 / (law.slowest_surface_rate(e) - eps), law.gains.mu, top, ())
           if top > law.gains.mu else 0.0)
    return 1.1 * (t_r + t_s) + 1e-3


def _inverse(function: Any, value: float) -> float:
    """``x >= 0`` with ``function(x) = value`` for an increasing ``function`` with value 0 at 0."""
    from scipy import optimize  # imported on use: scipy is slow to import
    if value <= 0:
        return 0.0
    high = 1.0
    while function(high) < value:
        high *= 10.0
    return float(optimize.brentq(lambda x: function(x) - value, 0.0, high, xtol=1e-12, rtol=1e-12))


def _quad(function: Any, lower: float, upper: float, breaks: tuple[float, ...]) -> float:
    """``int_lower^upper function`` by adaptive quadrature, split at ``breaks`` and every decade.

    A last piece ``[a, inf)`` is integrated as ``int_0^1 function(a / u^2) 2 a / u^3 du``, smooth
    for the power tails here.
    """
    from scipy import integrate  # imported on use: scipy is slow to import
    if not upper > lower:
        return 0.0
    decades = [10.0**k for k in range(-12, 13)]
    points = sorted({lower, upper, *(b for b in (*breaks, *decades) if lower < b < upper)})
    total = 0.0
    for a, b in zip(points[:-1], points[1:]):
        if math.isinf(b):
            def piece(u: float, a: float = a) -> float:
                return function(a / (u * u)) * 2.0 * a / (u * u * u) if u > 0 else 0.0
            a, b, integrand = 0.0, 1.0, piece
        else:
            integrand = function
        total += integrate.quad(integrand, a, b, limit=200, epsabs=1e-15, epsrel=1e-11)[0]
    return float(total)


# ---------------------------------------------------------------------------- input checks
def _real(value: Any) -> bool:
    """A real number (inf allowed; not bool, not NaN)."""
    return (not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer,
                                                                             np.floating))
            and not math.isnan(float(value)))


def _positive(name: str, value: Any, *, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``), or :class:`InvalidParameter`."""
    if not (_real(value) and value > 0 and (allow_inf or math.isfinite(value))):
        kind = "a number > 0 (inf allowed)" if allow_inf else "a finite number > 0"
        raise InvalidParameter(f"{name} must be {kind}, got {value!r}")
    return float(value)


def _non_negative(name: str, value: Any) -> float:
    if not (finite_real(value) and value >= 0):
        raise InvalidParameter(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidParameter(f"{name} must be a positive integer (the number of joints), got "
                               f"{value!r}")
    return int(value)


def _box(value: Any, n: int) -> np.ndarray:
    """A half-width [rad]: one number > 0 or one per joint, as an array of ``n``."""
    if isinstance(value, (tuple, list, np.ndarray)):
        array = _vector("largest_error [rad]", value, n)
    else:
        array = np.full(n, _positive("largest_error [rad]", value))
    if not np.all(array > 0):
        raise InvalidParameter(f"largest_error must be > 0 on every joint [rad], got {value!r}")
    return array


def _vector(name: str, value: Any, n: int | None = None) -> np.ndarray:
    """A one-dimensional array of finite real numbers (of length ``n`` when given)."""
    items = np.atleast_1d(np.asarray(value, dtype=object)) if not isinstance(value, str) else None
    if (items is None or items.ndim != 1 or len(items) == 0
            or not all(finite_real(x) for x in items)):
        raise InvalidParameter(f"{name} must be a vector of finite real numbers, got {value!r}")
    array = items.astype(float)
    if n is not None and len(array) != n:
        raise InvalidParameter(f"{name} needs {n} entries (one per joint), got {len(array)}")
    return array


# ---------------------------------------------------------------------------- gains from times
def gains_for_settling_time(reach: float, slide: float, n: int, base: FixedTimeGains | None = None,
                            *, period: float = 1e-3, robot: RobotModel | None = None,
                            reference: Any = None, largest_error: Any = None,
                            margin: float | None = None) -> FixedTimeGains:
    """Gains whose tight bounds are ``reach`` and ``reach + slide`` [s]: ``base`` scaled.

    * ``k1, k2, k3`` are ``base``'s times ``lambda = reach_base / reach`` (``reach`` of
      :func:`tight_bounds`, over every initial state): the whole law (25) scaled by lambda
      scales every reaching time by exactly 1/lambda (scaling k1 and k2 alone would not: the
      K3 term would stay).
    * ``c1, c2`` are ``base``'s times the kappa (Brent's method) that makes the settling bound
      ``reach + slide``: over every initial state (:func:`tight_bounds`), or with
      ``largest_error`` over the starts at rest in the box ``|e_i| <= largest_error``
      (:func:`comparison_times` from its corner, which bounds the whole box). (52) scaled by
      kappa is exactly 1/kappa times faster; the closed loop's settling nearly so.

    Everything else (exponents, mu, the boundary layer) is ``base``'s. The bounds are of the
    continuous-time loop; the sampled loop (zero-order hold at ``period``) settled up to 6
    periods later on the paper's arm, UR5 and Panda (docs/controllers/bounds.md), so both are
    designed ``margin`` earlier.

    Args:
        reach: Asked bound on the time to enter the boundary layer ``||s|| <= phi`` [s], > 0.
        slide: Asked bound on the time from then until ``|e_i| <= mu`` for good [s], > 0.
        n: Number of joints.
        base: The gains to scale (default :class:`FixedTimeGains`; ``scaling="mass_matrix"``).
        period: Control period [s] the sampled loop runs at.
        robot: The arm: then the gains also pass ``FixedTimeSMC(robot, gains, period)``'s
            period check, and with ``largest_error`` the effort limits.
        reference: The constant reference ``q_d`` [rad] for the torque check (default: the
            robot's neutral configuration).
        largest_error: Largest initial error [rad], one number or one per joint: the gains
            are designed for starts at rest in ``|e_i| <= largest_error`` (None: for every
            initial state) and checked against the sampled loop and the torque there.
        margin: What the sampled loop may add [s], >= 0 (default: :data:`MARGIN_PERIODS`
            periods); the bounds are ``reach - margin`` and ``reach + slide - margin``.

    Raises:
        InvalidParameter: An input of the wrong type or out of range, or no gains meet the
            times: the sampled loop would be unstable at ``period`` (the slope of (25) at
            ``s = 0``, the surface's slope ``c1 K_b`` at ``e = 0``, or with ``largest_error`` the
            secant ``r(s0)/s0`` at the largest initial s, times ``period``, must stay below 2),
            or the starting torque from a corner of the box exceeds an effort limit. The
            message gives the shortest times reachable with the same split.
    """
    reach = _positive("reach [s]", reach)
    slide = _positive("slide [s]", slide)
    n = _positive_int("n", n)
    base = FixedTimeGains() if base is None else base
    ComparisonLaw.of(base, n)  # type, scaling
    period = _positive("period [s]", period)
    margin = MARGIN_PERIODS * period if margin is None else _non_negative("margin [s]", margin)
    if reach <= margin:
        raise InvalidParameter(f"reach {reach:g} s leaves nothing after the sampled loop's margin "
                               f"{margin:g} s: ask more than {margin:g} s, or a smaller margin")
    if robot is not None and not isinstance(robot, RobotModel):
        raise InvalidParameter(f"robot must be a RobotModel, got {type(robot).__name__}")
    if robot is not None and robot.n != n:
        raise InvalidParameter(f"n = {n} but {robot.name} has {robot.n} joints")
    if largest_error is not None:
        largest_error = _box(largest_error, n)
    q_d = None
    if robot is not None:
        q_d = (robot.neutral() if reference is None
               else _vector("reference [rad]", reference, robot.n))
    elif reference is not None:
        raise InvalidParameter("reference applies with a robot (it places the torque check)")
    bounds = tight_bounds(base, n)

    def check(gains: FixedTimeGains) -> str | None:
        return _infeasible(gains, n, period, robot, q_d, largest_error)

    corner = None if largest_error is None else np.asarray(largest_error, dtype=float)
    gains, kappa = _scaled_for(base, bounds, n, reach - margin, slide, corner)
    why = check(gains)
    if why is None:
        return gains

    def about(theta: float) -> FixedTimeGains:
        """The gains of theta (reach, slide): k exact, c as if settling scaled like (52)."""
        settle = reach + slide - margin
        return _scaled(base, bounds.reach / (theta * reach - margin),
                       kappa * settle / (theta * (reach + slide) - margin))

    def exact(theta: float) -> bool:
        return check(_scaled_for(base, bounds, n, theta * reach - margin, theta * slide,
                                 corner)[0]) is None

    low, high = 1.0, 2.0
    while check(about(high)) is not None:
        low, high = high, 2.0 * high
        if high > 1e9:
            raise InvalidParameter(f"no gains meet reach {reach:g} s, slide {slide:g} s: {why}")
    while high / low > 1.001:
        middle = math.sqrt(low * high)
        low, high = (low, middle) if check(about(middle)) is None else (middle, high)
    theta = high
    if exact(theta):
        while theta / 1.01 > 1.0 and exact(theta / 1.01):
            theta /= 1.01
    else:
        theta *= 1.01
        while not exact(theta):
            theta *= 1.01
    where = f" on {robot.name}" if robot is not None else ""
    raise InvalidParameter(
        f"no gains meet reach {reach:g} s, slide {slide:g} s{where} at a {period * 1e3:g} ms "
        f"period: {why}; the shortest with this split is reach {theta * reach:.4g} s, slide "
        f"{theta * slide:.4g} s (settling {theta * (reach + slide):.4g} s)")


def _scaled(gains: FixedTimeGains, reaching: float, sliding: float) -> FixedTimeGains:
    """``gains`` with k1, k2, k3 times ``reaching`` and c1, c2 times ``sliding``."""
    def times(value: Any, factor: float) -> Any:
        if isinstance(value, (tuple, list)):
            return tuple(float(x) * factor for x in value)
        return float(value) * factor

    try:
        return replace(gains, k1=times(gains.k1, reaching), k2=times(gains.k2, reaching),
                       k3=times(gains.k3, reaching), c1=times(gains.c1, sliding),
                       c2=times(gains.c2, sliding))
    except InvalidParameter as error:  # beyond MAX_GAIN
        raise InvalidParameter(f"the gains for these times exceed {MAX_GAIN:g}: {error}") from None


def _scaled_for(base: FixedTimeGains, bounds: TightBounds, n: int, reach: float, slide: float,
                corner: np.ndarray | None) -> tuple[FixedTimeGains, float]:
    """``base`` scaled to the asked times (see :func:`gains_for_settling_time`), and kappa.

    k1, k2, k3 by ``bounds.reach / reach`` (exact); c1, c2 by the kappa for which the settling
    bound (over every initial state, or from ``corner`` at rest) is ``reach + slide``.
    """
    from scipy import optimize  # imported on use: scipy is slow to import
    factor = bounds.reach / reach
    settle = reach + slide

    def settling(kappa: float) -> float:
        gains = _scaled(base, factor, kappa)
        if corner is None:
            return tight_bounds(gains, n).settle
        return comparison_times(gains, corner).settle

    if corner is not None and np.all(corner <= base.mu):
        return _scaled(base, factor, 1.0), 1.0  # every start is inside |e_i| <= mu: no sliding
    kappa = bounds.sliding_lub / settle  # the sliding bound scales as 1/kappa
    if corner is not None:
        kappa *= tight_sliding_time(base, n, float(np.max(corner))) / bounds.sliding_lub
    low, high = 0.5 * kappa, 1.5 * kappa
    while settling(low) < settle:
        low *= 0.5
    while settling(high) > settle:
        high *= 2.0
    kappa = optimize.brentq(lambda k: settling(k) - settle, low, high, xtol=1e-12, rtol=1e-7)
    return _scaled(base, factor, kappa), kappa


def _infeasible(gains: FixedTimeGains, n: int, period: float, robot: RobotModel | None,
                q_d: np.ndarray | None, largest_error: np.ndarray | None) -> str | None:
    """Why ``gains`` cannot run at ``period`` (None if they can): the sampled loop, the torque."""
    law = ComparisonLaw.of(gains, n)
    ka, kb = switching_constants(gains.mu)
    slope = slope_at_zero(law.k2, law.k3, gains.v2, gains.boundary_layer, gains.linear_fractional)
    rates = {"the slope of (25) at s = 0 (FixedTimeSMC's period check)":
             None if slope is None else float(np.max(slope)),
             "the surface's slope c1 K_b at e = 0": float(np.max(law.c1)) * kb}
    if largest_error is not None:
        s0 = law.surface_rate(largest_error)
        norm = float(np.linalg.norm(s0))
        secant = law.joint_rate(s0, norm) / s0
        rates["r(s0)/s0 at the largest initial s"] = float(np.max(secant))
    for name, rate in rates.items():
        if rate is not None and period * rate >= 2.0:
            return (f"{name} is {rate:.4g} 1/s and a sampled loop needs period x rate < 2 (here "
                    f"{period * rate:.3g})")
    if robot is None:
        return None
    try:
        controller = FixedTimeSMC(robot, gains, period, saturate=False)
    except InvalidParameter as error:
        return str(error)
    if largest_error is None or q_d is None:
        return None
    worst, corner = starting_torque(controller, q_d, largest_error)
    ratio = np.abs(worst) / robot.effort_limit
    j = int(np.argmax(ratio))
    if ratio[j] > 1.0:
        return (f"starting at rest from e0 = {np.round(corner, 4).tolist()} rad the law asks "
                f"{abs(worst[j]):.4g} N m of {robot.joint_names[j]}, beyond its effort limit "
                f"{robot.effort_limit[j]:.4g} N m")
    return None


def starting_torque(controller: FixedTimeSMC, q_d: Any, largest_error: Any
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The torque the law asks at rest from the corner of ``|e_i| <= largest_error`` that needs most.

    The corners of the box (where every ``|s_i|``, and so the law's acceleration, is largest);
    at most 4096 of them (seeded) for more than 12 joints. The most is the largest
    ``max_i |tau_i| / effort_i``.

    Args:
        controller: The controller (its model, gains and period).
        q_d: The constant reference [rad].
        largest_error: Half-width of the box [rad]: one number, or one per joint.

    Returns:
        ``(torque [N m], e0 [rad])`` of that corner.
    """
    model = controller.model
    n = model.n
    q_d = _vector("reference [rad]", q_d, n)
    half_width = _box(largest_error, n)
    if n <= 12:
        signs = np.array(np.meshgrid(*[(-1.0, 1.0)] * n, indexing="ij")).reshape(n, -1).T
    else:
        signs = np.random.default_rng(0).choice((-1.0, 1.0), (4096, n))
    zero = np.zeros(n)
    best: tuple[float, np.ndarray, np.ndarray] = (-1.0, zero, zero)
    limit = np.where(np.isfinite(model.effort_limit), model.effort_limit, np.inf)
    for sign in signs:
        e0 = sign * half_width
        torque = controller.preview(0.0, q_d + e0, zero, q_d, zero, zero).commanded
        need = float(np.max(np.abs(torque) / limit)) if np.any(np.isfinite(limit)) else float(
            np.max(np.abs(torque)))
        if need > best[0]:
            best = (need, torque, e0)
    return best[1], best[2]
