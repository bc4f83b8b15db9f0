"""Sliding surfaces: ``s(e, e_dot)`` and the known part ``d`` of its derivative, per joint.

Every surface here is written in one form: with the error ``e = q - q_d`` [rad] (13),

.. math::
    \\dot s = g(e, \\dot e)\\,(\\ddot e + d(e, \\dot e)),

so that commanding the error acceleration ``e_ddot = -d - r(s)`` (the model term of the
controller, ``a_ref = qdd_d - d``, and a reaching law ``r``) gives ``s_dot = -g r(s)``. ``g`` is
the *input gain* of the surface: 1 for every surface whose ``s`` holds ``e_dot`` linearly
(relative degree one everywhere), ``(rho / beta) |e_dot|^(rho - 1)`` for the nonsingular
terminal surface, which vanishes at ``e_dot = 0``.

=========================  ====================================================  ==========
surface                    ``s``                                                 units of s
=========================  ====================================================  ==========
:class:`Linear`            ``e_dot + lam e``                                     rad/s
:class:`Integral`          ``e_dot + 2 lam e + lam^2 int e dt``                  rad/s
:class:`Terminal`          ``e_dot + beta sig^gamma(e)``                         rad/s
:class:`NonsingularTerminal` ``e + sig^rho(e_dot) / beta``                       rad
:class:`FastTerminal`      ``e_dot + alpha e + beta sig^gamma(e)``               rad/s
:class:`FixedTime`         ``e_dot + C1 F(e) + C2 E^delta(e)``, (19)             rad/s
=========================  ====================================================  ==========

``sig^p(x) = |x|^p sign(x)``. The (fast) terminal surfaces have ``d = beta gamma |e|^(gamma-1)
e_dot``, infinite at ``e = 0`` with ``e_dot != 0`` (the singularity Feng, Yu and Man (2002)
remove with the nonsingular form). Here ``sig^gamma`` is made linear inside ``|e| < guard``
(``guard^(gamma-1) e``, continuous at ``|e| = guard``, the same blend as the reaching law's
``linear_fractional``, :func:`fxtrbf.control.sliding.reaching.fractional_power`), which keeps
``d`` finite; the paper's fixed-time surface does the same with its switch at ``|e| = mu`` (16)-(18).

Each surface is a frozen dataclass (its gains, checked at construction) and a compiled
per-joint kernel (:mod:`fxtrbf.jit`); :func:`surface_value` dispatches on the surface's
:attr:`Surface.code` inside the sliding-mode tick (:mod:`fxtrbf.control.sliding_mode`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...errors import InvalidParameter
from ...jit import jit
from ...validation import finite_real
from ..gains import Gain, check_number, check_positive_gain, per_joint
from .reaching import fractional_power
from .surface import check_mu, sign_of, surface_joint, switching_constants

#: Codes of the surfaces in the compiled tick.
LINEAR, INTEGRAL, TERMINAL, NONSINGULAR_TERMINAL, FAST_TERMINAL, FIXED_TIME = range(6)


# ---------------------------------------------------------------------------------- kernels
@jit
def fractional_slope(x, power, guard):  # pragma: no cover - compiled
    """``d/dx`` of :func:`~.reaching.fractional_power` with a linear core ``|x| < guard``."""
    a = abs(x)
    if a < guard:
        return guard ** (power - 1.0)
    return power * a ** (power - 1.0)


@jit
def linear_surface(e, e_dot, lam):  # pragma: no cover - compiled
    """``s = e_dot + lam e``, ``d = lam e_dot`` (Slotine and Li 1991, eq. 7.3)."""
    return e_dot + lam * e, lam * e_dot


@jit
def integral_surface(e, e_dot, integral, lam):  # pragma: no cover - compiled
    """``s = e_dot + 2 lam e + lam^2 int e``, ``d = 2 lam e_dot + lam^2 e``; ``integral`` [rad s]."""
    return (e_dot + 2.0 * lam * e + lam * lam * integral,
            2.0 * lam * e_dot + lam * lam * e)


@jit
def terminal_surface(e, e_dot, beta, gamma, guard):  # pragma: no cover - compiled
    """``s = e_dot + beta sig^gamma(e)`` (linear inside ``|e| < guard``), ``d = beta sig' e_dot``."""
    return (e_dot + beta * fractional_power(e, gamma, guard, True),
            beta * fractional_slope(e, gamma, guard) * e_dot)


@jit
def nonsingular_terminal_surface(e, e_dot, beta, rho):  # pragma: no cover - compiled
    """``s = e + sig^rho(e_dot) / beta`` [rad], ``d = (beta / rho) sig^(2 - rho)(e_dot)``.

    Feng, Yu and Man (2002), eq. (7) with ``rho = p/q``: ``s_dot = (rho/beta) |e_dot|^(rho-1)
    (e_ddot + d)``; ``d`` has no negative power of ``e`` or ``e_dot`` (1 < rho < 2).
    """
    a = abs(e_dot)
    return e + a**rho * sign_of(e_dot) / beta, beta / rho * a ** (2.0 - rho) * sign_of(e_dot)


@jit
def fast_terminal_surface(e, e_dot, alpha, beta, gamma, guard):  # pragma: no cover - compiled
    """``s = e_dot + alpha e + beta sig^gamma(e)``, ``d = (alpha + beta sig') e_dot``."""
    return (e_dot + alpha * e + beta * fractional_power(e, gamma, guard, True),
            (alpha + beta * fractional_slope(e, gamma, guard)) * e_dot)


@jit
def surface_value(code, e, e_dot, integral, a, b, exponent, guard, mu, ka, kb,
                  delta):  # pragma: no cover - compiled
    """``(s, d)`` of the surface ``code`` for one joint.

    Args:
        code: One of :data:`LINEAR` ... :data:`FIXED_TIME`.
        e: Position error [rad].
        e_dot: Velocity error [rad/s].
        integral: ``int e dt`` [rad s] (the integral surface only).
        a: First gain: lam, beta (terminal, nonsingular), alpha (fast terminal) or C1 [1/s].
        b: Second gain: beta (fast terminal) or C2 [1/s]; unused otherwise.
        exponent: gamma (terminal, fast terminal) or rho (nonsingular terminal).
        guard: Half-width of the linear core of sig^gamma [rad].
        mu: ``mu`` of (16).
        ka: ``K_a`` of (18).
        kb: ``K_b`` of (18).
        delta: Exponent of E^delta (19).
    """
    if code == LINEAR:
        return linear_surface(e, e_dot, a)
    if code == INTEGRAL:
        return integral_surface(e, e_dot, integral, a)
    if code == TERMINAL:
        return terminal_surface(e, e_dot, a, exponent, guard)
    if code == NONSINGULAR_TERMINAL:
        return nonsingular_terminal_surface(e, e_dot, a, exponent)
    if code == FAST_TERMINAL:
        return fast_terminal_surface(e, e_dot, a, b, exponent, guard)
    return surface_joint(e, e_dot, a, b, mu, ka, kb, delta)


# ---------------------------------------------------------------------------------- parts
@dataclass(frozen=True)
class Surface:
    """Base class of the surfaces: what the sliding-mode tick needs to know about one.

    Attributes:
        name: The surface as scenario files spell it (``surface.type``).
        code: Its code in the compiled tick.
        unit_input_gain: Whether ``ds/de_dot = 1`` everywhere (relative degree one with a
            constant input gain ``g = 1``): what super-twisting needs.
        has_integral: Whether ``s`` holds ``int e dt`` (an integrator state).
    """

    name: ClassVar[str] = "surface"
    code: ClassVar[int] = -1
    unit_input_gain: ClassVar[bool] = True
    has_integral: ClassVar[bool] = False

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The per-joint gains ``(a, b)`` of :func:`surface_value` for ``n`` joints."""
        raise NotImplementedError

    def scalars(self) -> dict[str, float]:
        """The scalar settings of :func:`surface_value` (``exponent``, ``guard``, ``mu``, ...)."""
        return {}

    def input_gain_bound(self) -> float:
        """An upper bound of ``g`` for the period check (1 unless documented otherwise)."""
        return 1.0

    def evaluate(self, e, e_dot, integral=None) -> tuple[np.ndarray, np.ndarray]:
        """``(s, d)`` for a whole arm (plain arrays; ``integral`` is ``int e dt`` [rad s]).

        Args:
            e: Position error ``q - q_d`` [rad], one per joint.
            e_dot: Velocity error [rad/s], one per joint.
            integral: ``int e dt`` [rad s] (the integral surface; zeros when None).
        """
        e, e_dot = np.asarray(e, dtype=float), np.asarray(e_dot, dtype=float)
        n = len(e)
        integral = np.zeros(n) if integral is None else np.asarray(integral, dtype=float)
        a, b = self.rows(n)
        settings = {"exponent": 0.0, "guard": 0.0, "mu": 0.1, "ka": 0.0, "kb": 0.0, "delta": 1.5,
                    **self.scalars()}
        s, d = np.empty(n), np.empty(n)
        for i in range(n):
            s[i], d[i] = surface_value(self.code, e[i], e_dot[i], integral[i], a[i], b[i],
                                       settings["exponent"], settings["guard"], settings["mu"],
                                       settings["ka"], settings["kb"], settings["delta"])
        return s, d


def _exponent(name: str, value: float, low: float, high: float) -> None:
    check_number(name, value, low=low, high=high, low_open=True, high_open=True)


def _guard(value: float) -> None:
    if not finite_real(value) or not value > 0:
        raise InvalidParameter(
            f"guard must be a positive number of radians, got {value!r}: a terminal surface with "
            "guard = 0 has d = beta gamma |e|^(gamma-1) e_dot, infinite at e = 0 (use a small "
            "guard such as 0.01 rad, or the nonsingular terminal surface)")


@dataclass(frozen=True)
class Linear(Surface):
    """The conventional linear surface (Slotine and Li, *Applied Nonlinear Control*, 1991, 7.1).

    .. math::  s = \\dot e + \\Lambda e, \\qquad d = \\Lambda \\dot e

    Attributes:
        lam: Slope Lambda [1/s], > 0, one number or one per joint.
    """

    name: ClassVar[str] = "linear"
    code: ClassVar[int] = LINEAR
    lam: Gain = 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "lam", check_positive_gain("lam", self.lam))

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lam, 0)``."""
        return per_joint("lam", self.lam, n), np.zeros(n)


@dataclass(frozen=True)
class Integral(Surface):
    """The integral surface ``s = (d/dt + lam)^2 int e dt`` (Slotine and Li 1991, eq. 7.4).

    .. math::  s = \\dot e + 2\\Lambda e + \\Lambda^2 \\int_0^t e\\,dt, \\qquad
               d = 2\\Lambda \\dot e + \\Lambda^2 e

    On ``s = 0`` the error obeys ``(d/dt + lam)^2 int e = 0``: a constant disturbance that
    leaves a steady error with the linear surface (``s`` held at ``-delta / k``) is absorbed by
    ``int e`` instead, and ``e -> 0``. The integral is advanced over the real elapsed time
    between ticks with the previous tick's error (explicit Euler) and starts at 0.

    Attributes:
        lam: Lambda [1/s], > 0, one number or one per joint.
    """

    name: ClassVar[str] = "integral"
    code: ClassVar[int] = INTEGRAL
    has_integral: ClassVar[bool] = True
    lam: Gain = 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "lam", check_positive_gain("lam", self.lam))

    rows = Linear.rows  # (lam, 0), as the linear surface


@dataclass(frozen=True)
class Terminal(Surface):
    """The terminal surface (Zhihong, Paplinski and Wu, IEEE TAC 39(12), 1994).

    .. math::  s = \\dot e + \\beta\\,\\mathrm{sig}^{\\gamma}(e), \\qquad
               d = \\beta \\gamma |e|^{\\gamma - 1} \\dot e, \\qquad 0 < \\gamma < 1

    with ``sig^gamma`` linear inside ``|e| < guard`` (module docstring). On ``s = 0`` the error
    reaches 0 in the finite time ``|e_0|^(1-gamma) / (beta (1-gamma))`` (outside the guard).

    Attributes:
        beta: Gain [rad^(1-gamma)/s], > 0, one number or one per joint.
        gamma: Exponent ``q/p``, in (0, 1).
        guard: Half-width of the linear core [rad], > 0.
    """

    name: ClassVar[str] = "terminal"
    code: ClassVar[int] = TERMINAL
    beta: Gain = 5.0
    gamma: float = 0.6
    guard: float = 0.01

    def __post_init__(self) -> None:
        object.__setattr__(self, "beta", check_positive_gain("beta", self.beta))
        _exponent("gamma", self.gamma, 0.0, 1.0)
        _guard(self.guard)

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(beta, 0)``."""
        return per_joint("beta", self.beta, n), np.zeros(n)

    def scalars(self) -> dict[str, float]:
        """``gamma`` and ``guard``."""
        return {"exponent": float(self.gamma), "guard": float(self.guard)}


@dataclass(frozen=True)
class NonsingularTerminal(Surface):
    """The nonsingular terminal surface (Feng, Yu and Man, Automatica 38(12), 2002, eq. 7).

    .. math::  s = e + \\frac{1}{\\beta}\\mathrm{sig}^{\\rho}(\\dot e), \\qquad
               d = \\frac{\\beta}{\\rho}\\mathrm{sig}^{2-\\rho}(\\dot e), \\qquad
               \\dot s = \\frac{\\rho}{\\beta}|\\dot e|^{\\rho-1}(\\ddot e + d),
               \\qquad 1 < \\rho = p/q < 2

    ``s`` is in rad (not rad/s): the reaching law's gains are then in 1/s^2 (``kd``) and
    rad/s^2 (``k``) and its boundary layer in rad. The input gain ``g = (rho/beta)
    |e_dot|^(rho-1)`` vanishes at ``e_dot = 0`` (relative degree not one there), so
    super-twisting is refused with it; the period check uses ``g`` at ``|e_dot| = 1 rad/s``.

    Attributes:
        beta: Gain [rad^(1-rho) s^-rho... i.e. (rad/s)^rho / rad], > 0, one number or one per joint.
        rho: Exponent ``p/q``, in (1, 2).
    """

    name: ClassVar[str] = "nonsingular_terminal"
    code: ClassVar[int] = NONSINGULAR_TERMINAL
    unit_input_gain: ClassVar[bool] = False
    beta: Gain = 5.0
    rho: float = 5.0 / 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "beta", check_positive_gain("beta", self.beta))
        _exponent("rho", self.rho, 1.0, 2.0)

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(beta, 0)``."""
        return per_joint("beta", self.beta, n), np.zeros(n)

    def scalars(self) -> dict[str, float]:
        """``rho`` (as ``exponent``)."""
        return {"exponent": float(self.rho)}

    def input_gain_bound(self) -> float:
        """``rho / min(beta)``: ``g`` at ``|e_dot| = 1 rad/s`` (larger for faster errors)."""
        return float(self.rho) / float(np.min(np.atleast_1d(np.asarray(self.beta, dtype=float))))


@dataclass(frozen=True)
class FastTerminal(Surface):
    """The fast terminal surface (Yu and Man, IEEE TCAS-I 49(2), 2002).

    .. math::  s = \\dot e + \\alpha e + \\beta\\,\\mathrm{sig}^{\\gamma}(e), \\qquad
               d = (\\alpha + \\beta\\gamma|e|^{\\gamma-1})\\,\\dot e, \\qquad 0 < \\gamma < 1

    Linear far from 0 (fast), terminal near 0 (finite time); ``sig^gamma`` linear inside
    ``|e| < guard`` as for :class:`Terminal`.

    Attributes:
        alpha: Linear gain [1/s], > 0, one number or one per joint.
        beta: Terminal gain [rad^(1-gamma)/s], > 0, one number or one per joint.
        gamma: Exponent, in (0, 1).
        guard: Half-width of the linear core [rad], > 0.
    """

    name: ClassVar[str] = "fast_terminal"
    code: ClassVar[int] = FAST_TERMINAL
    alpha: Gain = 5.0
    beta: Gain = 2.0
    gamma: float = 0.6
    guard: float = 0.01

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", check_positive_gain("alpha", self.alpha))
        object.__setattr__(self, "beta", check_positive_gain("beta", self.beta))
        _exponent("gamma", self.gamma, 0.0, 1.0)
        _guard(self.guard)

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(alpha, beta)``."""
        return per_joint("alpha", self.alpha, n), per_joint("beta", self.beta, n)

    def scalars(self) -> dict[str, float]:
        """``gamma`` and ``guard``."""
        return {"exponent": float(self.gamma), "guard": float(self.guard)}


@dataclass(frozen=True)
class FixedTime(Surface):
    """The paper's fixed-time surface, eqs. (13)-(24) (:mod:`fxtrbf.control.sliding.surface`, reused as is).

    .. math::  s = \\dot e + C_1 F(e) + C_2 E^{\\delta}(e), \\qquad
               d = (C_1 h(e) + C_2\\,\\delta |e|^{\\delta-1})\\,\\dot e

    Attributes:
        c1: Diagonal of C1 [1/s], > 0.
        c2: Diagonal of C2 [1/s], > 0.
        mu: Switching threshold of (16), in (0, exp(-1)) [rad].
        delta: Exponent of E^delta, > 1.
    """

    name: ClassVar[str] = "fixed_time"
    code: ClassVar[int] = FIXED_TIME
    c1: Gain = 5.0
    c2: Gain = 1.0
    mu: float = 0.1
    delta: float = 1.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "c1", check_positive_gain("c1", self.c1))
        object.__setattr__(self, "c2", check_positive_gain("c2", self.c2))
        check_mu(self.mu)
        object.__setattr__(self, "delta", check_number("delta", self.delta, low=1.0,
                                                       low_open=True))

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(c1, c2)``."""
        return per_joint("c1", self.c1, n), per_joint("c2", self.c2, n)

    def scalars(self) -> dict[str, float]:
        """``mu``, ``K_a``, ``K_b`` (18) and ``delta``."""
        ka, kb = switching_constants(self.mu)
        return {"mu": float(self.mu), "ka": ka, "kb": kb, "delta": float(self.delta)}


#: Every surface, by the name scenario files use.
SURFACES: dict[str, type[Surface]] = {cls.name: cls for cls in (
    Linear, Integral, Terminal, NonsingularTerminal, FastTerminal, FixedTime)}
