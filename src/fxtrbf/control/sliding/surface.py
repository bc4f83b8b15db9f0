"""The fixed-time sliding surface, eqs. (13)-(24), written once (compiled by :mod:`fxtrbf.jit`).

.. math::
    s = \\dot e + C_1 F(e) + C_2 E^{\\delta}(e)                             \\quad (19)

    \\dot s = \\ddot e + C_1 H(e) \\dot e + C_2\\, \\delta N^{\\delta-1}(e) \\dot e  \\quad (20)

with ``e = q - q_d`` (13). The printed (20)/(24) writes ``N^{delta-1}`` without the factor
``delta``: the derivative of ``sig^delta(e)`` is ``delta |e|^(delta-1)``, used here.

:func:`surface_joint` is the equation for one joint; the controllers' ticks call it in their
loop over joints, and :class:`FixedTimeSurface` evaluates it for a whole arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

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
    if a < mu:
        mu_a = mu**a
        f = ka * a ** (2.0 - mu) * sign_of(e) + kb * mu_a * e
        h = ka * (2.0 - mu) * a ** (1.0 - mu) + kb * (a * math.log(mu) + 1.0) * mu_a
        return f, h
    return a ** (1.0 - mu) * sign_of(e), (1.0 - mu) * a ** (-mu)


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
    s = e_dot + c1 * f + c2 * a**delta * sign_of(e)
    d = (c1 * h + c2 * delta * a ** (delta - 1.0)) * e_dot
    return s, d


@jit
def surface(e, e_dot, c1, c2, mu, ka, kb, delta, s_out, d_out):  # pragma: no cover - compiled
    """:func:`surface_joint` for every joint, written into ``s_out`` and ``d_out``."""
    for i in range(e.shape[0]):
        s_out[i], d_out[i] = surface_joint(e[i], e_dot[i], c1[i], c2[i], mu, ka, kb, delta)


@dataclass(frozen=True)
class FixedTimeSurface:
    """The surface (19) with its parameters, for ``n`` joints.

    Attributes:
        c1: Gain of F(e), diagonal of C1, one per joint [1/s], > 0.
        c2: Gain of E^delta(e), diagonal of C2, one per joint [1/s], > 0.
        mu: Switching threshold of (16), in (0, exp(-1)) [rad].
        delta: Exponent of E^delta, > 1.
        ka: ``K_a`` of (18), derived from mu.
        kb: ``K_b`` of (18), derived from mu.
    """

    c1: np.ndarray
    c2: np.ndarray
    mu: float
    delta: float
    ka: float = field(init=False, default=0.0)
    kb: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        check_mu(self.mu)
        if isinstance(self.delta, bool) or not (isinstance(self.delta, (int, float))
                                                and self.delta > 1.0):
            raise InvalidParameter(f"delta must be > 1, got {self.delta!r}")
        for name in ("c1", "c2"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim != 1 or not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise InvalidParameter(
                    f"{name} must be positive (a positive definite diagonal matrix), got {value}"
                )
            object.__setattr__(self, name, value)
        if self.c1.shape != self.c2.shape:
            raise InvalidParameter(f"c1 and c2 need the same length, got {self.c1} and {self.c2}")
        ka, kb = switching_constants(self.mu)
        object.__setattr__(self, "ka", ka)
        object.__setattr__(self, "kb", kb)

    def evaluate(self, e: np.ndarray, e_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The surface and the known part of its derivative, ``(s, d)`` (see :func:`surface_joint`).

        Args:
            e: Position error ``q - q_d`` [rad], one per joint.
            e_dot: Velocity error ``qd - qd_d`` [rad/s], one per joint.
        """
        e = np.asarray(e, dtype=float)
        e_dot = np.asarray(e_dot, dtype=float)
        s, d = np.empty_like(e), np.empty_like(e)
        surface(e, e_dot, self.c1, self.c2, self.mu, self.ka, self.kb, float(self.delta), s, d)
        return s, d
