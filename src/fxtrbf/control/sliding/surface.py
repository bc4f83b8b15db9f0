"""The fixed-time sliding surface, eqs. (13)-(24), written once (compiled by :mod:`fxtrbf.jit`).

.. math::
    s = \\dot e + C_1 F(e) + C_2 E^{\\delta}(e)                             \\quad (19)

    \\dot s = \\ddot e + C_1 H(e) \\dot e + C_2\\, \\delta N^{\\delta-1}(e) \\dot e  \\quad (20)

with ``e = q - q_d`` (13). The printed (20)/(24) writes ``N^{delta-1}`` without the factor
``delta``: the derivative of ``sig^delta(e)`` is ``delta |e|^(delta-1)``, used here.

:func:`surface_joint` is the equation for one joint; the sliding-mode tick calls it in its loop
over joints, and :class:`fxtrbf.control.sliding.surfaces.FixedTime` (the part of a composition,
with its gains) evaluates it for a whole arm.
"""

from __future__ import annotations

import math

from ...errors import InvalidParameter
from ...jit import jit


def switching_constants(mu: float) -> tuple[float, float]:
    """``K_a, K_b`` of eq. (18), which make f and h continuous at ``|e| = mu``."""
    check_mu(mu)
    denominator = 1.0 - mu - mu * math.log(mu)
    return (-1.0 - math.log(mu)) / denominator, mu ** (-2.0 * mu) / denominator


def check_mu(mu: float) -> None:
    """Raise unless ``0 < mu < exp(-1)`` (the range stated under eq. (17))."""
    if isinstance(mu, bool) or not (isinstance(mu, (int, float)) and 0.0 < mu < math.exp(-1.0)):
        raise InvalidParameter(f"mu must lie in (0, exp(-1)) = (0, 0.3679), got {mu!r}")


@jit
def sign_of(x):  # pragma: no cover - compiled
    """``sign(x)``: -1, 0 or +1."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@jit
def f_and_h(e, mu, ka, kb):  # pragma: no cover - compiled
    """``f(e)`` (16) and ``h(e) = df/de`` (17) of one joint's error ``e`` [rad].

    Inside ``|e| < mu`` the surface is the non-singular blend ``K_a sig^(2-mu) + K_b mu^|e| e``;
    outside it is ``sig^(1-mu)``. Only the branch in use is evaluated, so the result is finite
    for every finite ``e`` (including 0 and ``|e| = mu``).
    """
    a = abs(e)
    root = a ** (1.0 - mu)  # |e|^(1-mu); |e|^(2-mu) = |e| root and |e|^(-mu) = root / |e|
    if a < mu:
        log_mu = math.log(mu)
        mu_a = math.exp(a * log_mu)  # mu^|e|
        f = ka * a * root * sign_of(e) + kb * mu_a * e
        h = ka * (2.0 - mu) * root + kb * (a * log_mu + 1.0) * mu_a
        return f, h
    return root * sign_of(e), (1.0 - mu) * root / a


@jit
def surface_joint(e, e_dot, c1, c2, mu, ka, kb, delta):  # pragma: no cover - compiled
    """The surface of one joint: ``(s, d)``.

    Args:
        e: Position error ``q - q_d`` [rad].
        e_dot: Velocity error ``v - qd_d`` [rad/s].
        c1: Gain of F(e) [1/s].
        c2: Gain of E^delta(e) [1/s].
        mu: Switching threshold of (16).
        ka: ``K_a`` of (18).
        kb: ``K_b`` of (18).
        delta: Exponent of E^delta, > 1.

    Returns:
        ``s`` of (19) [rad/s] and ``d = c1 h(e) e_dot + c2 delta |e|^(delta-1) e_dot``
        [rad/s^2], the known part of (20): ``s_dot = e_ddot + d``.
    """
    f, h = f_and_h(e, mu, ka, kb)
    a = abs(e)
    power = a**delta
    # |e|^(delta-1) = |e|^delta / |e| (0 at e = 0, as delta > 1): one power, not two
    slope = power / a if a > 0.0 else 0.0
    s = e_dot + c1 * f + c2 * power * sign_of(e)
    d = (c1 * h + c2 * delta * slope) * e_dot
    return s, d
