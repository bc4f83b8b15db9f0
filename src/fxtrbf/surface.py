"""The fixed-time sliding surface, eqs. (13)-(24), vectorised over joints.

.. math::
    s = \\dot e + C_1 F(e) + C_2 E^{\\delta}(e)                             \\quad (19)

    \\dot s = \\ddot e + C_1 H(e) \\dot e + C_2\\, \\delta N^{\\delta-1}(e) \\dot e  \\quad (20)

with ``e = q - q_d`` (13). The printed (20)/(24) writes ``N^{delta-1}`` without the factor
``delta``: the derivative of ``sig^delta(e)`` is ``delta |e|^(delta-1)``, used here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidParameter


def sig(x: np.ndarray, power: float) -> np.ndarray:
    """``sig^p(x) = |x|^p sign(x)``, eq. (15), elementwise; 0 at x = 0."""
    return np.abs(x) ** power * np.sign(x)


def switching_constants(mu: float) -> tuple[float, float]:
    """``K_a, K_b`` of eq. (18), which make f and h continuous at ``|e| = mu``."""
    check_mu(mu)
    denominator = 1.0 - mu - mu * math.log(mu)
    return (-1.0 - math.log(mu)) / denominator, mu ** (-2.0 * mu) / denominator


def check_mu(mu: float) -> None:
    """Raise unless ``0 < mu < exp(-1)`` (the range stated under eq. (17))."""
    if not (isinstance(mu, (int, float)) and 0.0 < mu < math.exp(-1.0)):
        raise InvalidParameter(f"mu must lie in (0, exp(-1)) = (0, 0.3679), got {mu!r}")


def f_and_h(e: np.ndarray, mu: float, ka: float, kb: float) -> tuple[np.ndarray, np.ndarray]:
    """``f(e)`` (16) and ``h(e) = df/de`` (17), elementwise.

    Inside ``|e| < mu`` the surface is the non-singular blend ``K_a sig^(2-mu) + K_b mu^|e| e``;
    outside it is ``sig^(1-mu)``. Both branches are evaluated on safe arguments, so the result is
    finite for every finite ``e`` (including 0 and ``|e| = mu``).
    """
    a = np.abs(e)
    inside = a < mu
    a_out = np.maximum(a, mu)  # keeps |e|^-mu finite where the outer branch is not used
    mu_a = mu**a
    f_in = ka * a ** (2.0 - mu) * np.sign(e) + kb * mu_a * e
    h_in = ka * (2.0 - mu) * a ** (1.0 - mu) + kb * (a * math.log(mu) + 1.0) * mu_a
    f_out = a_out ** (1.0 - mu) * np.sign(e)
    h_out = (1.0 - mu) * a_out ** (-mu)
    return np.where(inside, f_in, f_out), np.where(inside, h_in, h_out)


@dataclass(frozen=True)
class FixedTimeSurface:
    """The surface (19) with its parameters, for ``n`` joints.

    Attributes:
        c1: Gain of F(e), diagonal of C1, one per joint [1/s], > 0.
        c2: Gain of E^delta(e), diagonal of C2, one per joint [1/s], > 0.
        mu: Switching threshold of (16), in (0, exp(-1)) [rad].
        delta: Exponent of E^delta, > 1.
    """

    c1: np.ndarray
    c2: np.ndarray
    mu: float
    delta: float

    def __post_init__(self) -> None:
        check_mu(self.mu)
        if not (isinstance(self.delta, (int, float)) and self.delta > 1.0):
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
        object.__setattr__(self, "_ka", ka)
        object.__setattr__(self, "_kb", kb)

    @property
    def ka(self) -> float:
        """``K_a`` of eq. (18)."""
        return self._ka  # type: ignore[attr-defined]

    @property
    def kb(self) -> float:
        """``K_b`` of eq. (18)."""
        return self._kb  # type: ignore[attr-defined]

    def evaluate(self, e: np.ndarray, e_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The surface and the known part of its derivative.

        Args:
            e: Position error ``q - q_d`` [rad].
            e_dot: Velocity error ``qd - qd_d`` [rad/s].

        Returns:
            ``(s, d)``: ``s`` of (19) [rad/s] and ``d = C1 H(e) e_dot + C2 delta N(e) e_dot``
            [rad/s^2], so that ``s_dot = e_ddot + d`` (20).
        """
        f, h = f_and_h(e, self.mu, self.ka, self.kb)
        a = np.abs(e)
        s = e_dot + self.c1 * f + self.c2 * a**self.delta * np.sign(e)
        d = (self.c1 * h + self.c2 * self.delta * a ** (self.delta - 1.0)) * e_dot
        return s, d
