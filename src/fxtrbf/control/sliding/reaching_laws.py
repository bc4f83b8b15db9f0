"""Reaching laws: the robust term ``r(s)`` that drives the sliding variable to 0.

The controller commands ``e_ddot = -d - r(s)`` (through the nominal model, :mod:`.surfaces`),
so with the exact model ``s_dot = -g r(s)``. With ``sat(x) = clip(x, -1, 1)`` and a boundary
layer ``phi`` (``sat(s/phi)``; ``phi = 0`` is ``sign(s)``, the law as printed):

======================  ======================================================  =============
law                     ``r(s)`` per joint                                      citation
======================  ======================================================  =============
:class:`ConstantRate`   ``k sat(s/phi)``                                        Gao, Hung 1993
:class:`Exponential`    ``k sat(s/phi) + kd s``                                 Gao, Hung 1993
:class:`PowerRate`      ``k sig^a(s)``, linear inside ``|s| < phi``             Gao, Hung 1993
:class:`FixedTime`      ``K1 E^v1(s) + K2 E^v2(s) + K3 s/||s||`` (25)            the paper
:class:`SuperTwisting`  ``k1 |s|^(1/2) sat(s/phi) + nu``, ``nu_dot = k2 sat(s/phi)``  Levant 1993
======================  ======================================================  =============

(Gao and Hung, "Variable structure control of nonlinear systems: a new approach", IEEE TIE
40(1), 1993; Levant, "Sliding order and sliding accuracy in sliding mode control", IJC 58(6),
1993.) The super-twisting law is the only one with a state: ``nu`` (the negative of the usual
``w`` in ``u = -k1 |s|^(1/2) sign(s) + w``), advanced over the real elapsed time between ticks
with the previous tick's ``s`` (explicit Euler), from 0 at reset. It is continuous, and with
``phi = 0`` it reaches ``s = s_dot = 0`` in finite time against any disturbance whose rate
is bounded by ``L`` when ``k2 > L`` and ``k1`` is large enough (e.g. ``k1 = 1.5 sqrt(L)``,
``k2 = 1.1 L``, Levant 2003). It needs ``s_dot`` to be affected by the control with a constant
gain: a surface with ``unit_input_gain`` (:mod:`.surfaces`).

The gains are accelerations applied through M(q) with ``scaling="mass_matrix"``, accelerations
times the apparent inertias with ``"inertia"``, torques [N m] with ``"none"``
(:mod:`fxtrbf.control.base`). Each law is a frozen dataclass and a compiled kernel;
:func:`reaching_value` dispatches on :attr:`ReachingLaw.code`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ...jit import jit
from ..gains import Gain, check_number, check_positive_gain, per_joint
from .reaching import (
    Smoothing,
    check_settings,
    fractional_power,
    reaching_law,
    slope_at_zero,
    smoothing_code,
)
from .surface import sign_of

#: Codes of the reaching laws in the compiled tick.
CONSTANT_RATE, EXPONENTIAL, POWER_RATE, FIXED_TIME, SUPER_TWISTING = range(5)


# ---------------------------------------------------------------------------------- kernels
@jit
def saturation(s, boundary_layer):  # pragma: no cover - compiled
    """``sat(s / phi)`` (``clip`` to [-1, 1]); ``sign(s)`` when ``phi = 0``."""
    if boundary_layer > 0.0:
        ratio = s / boundary_layer
        return 1.0 if ratio > 1.0 else (-1.0 if ratio < -1.0 else ratio)
    return sign_of(s)


@jit
def constant_rate(s, k, boundary_layer):  # pragma: no cover - compiled
    """``k sat(s/phi)``."""
    return k * saturation(s, boundary_layer)


@jit
def exponential(s, k, kd, boundary_layer):  # pragma: no cover - compiled
    """``kd s + k sat(s/phi)``."""
    return kd * s + k * saturation(s, boundary_layer)


@jit
def power_rate(s, k, power, boundary_layer):  # pragma: no cover - compiled
    """``k sig^a(s)``, made linear (``k phi^(a-1) s``) inside ``|s| < phi``."""
    return k * fractional_power(s, power, boundary_layer, True)


@jit
def super_twisting(s, k1, nu, boundary_layer):  # pragma: no cover - compiled
    """``k1 |s|^(1/2) sat(s/phi) + nu``."""
    return k1 * math.sqrt(abs(s)) * saturation(s, boundary_layer) + nu


@jit
def advance_twist(nu, s, k2, boundary_layer, elapsed):  # pragma: no cover - compiled
    """``nu += elapsed k2 sat(s/phi)`` per joint: the integral term of super-twisting."""
    for i in range(nu.shape[0]):
        nu[i] += elapsed * k2[i] * saturation(s[i], boundary_layer)


@jit(inline=True)
def reaching_value(code, s, nu, ka, kb, kc, v1, v2, boundary_layer, smoothing, linear_fractional,
                   power, out):  # pragma: no cover - compiled
    """The robust term of the law ``code`` for every joint, written into ``out``.

    Args:
        code: One of :data:`CONSTANT_RATE` ... :data:`SUPER_TWISTING`.
        s: Sliding variable.
        nu: Super-twisting integral state (read only here).
        ka: First gain row: k (constant, exponential, power rate), K1 (fixed time), k1 (twisting).
        kb: Second: kd (exponential), K2 (fixed time), k2 (twisting, used by
            :func:`advance_twist`).
        kc: Third: K3 (fixed time).
        v1: Exponent v1 of (25).
        v2: Exponent v2 of (25).
        boundary_layer: ``phi``, >= 0.
        smoothing: Code of the smoothing of ``s/||s||`` (:mod:`fxtrbf.control.sliding.reaching`).
        linear_fractional: Whether sig^v2 is linear inside ``|s_i| < phi`` (fixed time).
        power: Exponent ``a`` of the power rate law.
        out: Output, one entry per joint.
    """
    if code == FIXED_TIME:
        reaching_law(s, ka, kb, kc, v1, v2, boundary_layer, smoothing, linear_fractional, out)
        return
    for i in range(s.shape[0]):
        if code == CONSTANT_RATE:
            out[i] = constant_rate(s[i], ka[i], boundary_layer)
        elif code == EXPONENTIAL:
            out[i] = exponential(s[i], ka[i], kb[i], boundary_layer)
        elif code == POWER_RATE:
            out[i] = power_rate(s[i], ka[i], power, boundary_layer)
        else:
            out[i] = super_twisting(s[i], ka[i], nu[i], boundary_layer)


# ---------------------------------------------------------------------------------- parts
def _layer(law: ReachingLaw) -> None:
    """Check ``law.boundary_layer`` (a finite number >= 0) and keep it as a float."""
    object.__setattr__(law, "boundary_layer", check_number(
        "boundary_layer", law.boundary_layer, low=0.0, unit="units of s"))


@dataclass(frozen=True)
class ReachingLaw:
    """Base class of the reaching laws.

    Attributes:
        name: The law as scenario files spell it (``reaching.type``).
        code: Its code in the compiled tick.
        has_state: Whether the law has an integrator state (super-twisting).
        needs_unit_input_gain: Whether the surface must have ``ds/de_dot = 1`` everywhere.
    """

    name: ClassVar[str] = "reaching"
    code: ClassVar[int] = -1
    has_state: ClassVar[bool] = False
    needs_unit_input_gain: ClassVar[bool] = False

    if TYPE_CHECKING:
        # Each law declares ``boundary_layer`` as a dataclass field after its gains, with its
        # default; declared here for the type checker only, so that it stays out of the base's
        # fields (which would come first in every law's positional arguments).
        @property
        def boundary_layer(self) -> float:
            """``phi`` [units of s], >= 0."""

    def rows(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The unscaled per-joint gains ``(ka, kb, kc)`` of :func:`reaching_value`."""
        raise NotImplementedError

    def scalars(self) -> dict[str, float]:
        """Scalar settings of :func:`reaching_value` (``v1``, ``v2``, ``power``, ...)."""
        return {}

    def slope(self, ka: np.ndarray, kb: np.ndarray, kc: np.ndarray) -> np.ndarray | None:
        """The largest slope ``dr/ds`` near ``s = 0`` per joint, for scaled gains; None if infinite."""
        raise NotImplementedError

    def evaluate(self, s, nu=None) -> np.ndarray:
        """``r(s)`` for a whole arm with the unscaled gains (``nu``: super-twisting's state)."""
        s = np.asarray(s, dtype=float)
        n = len(s)
        nu = np.zeros(n) if nu is None else np.asarray(nu, dtype=float)
        ka, kb, kc = self.rows(n)
        settings = {"v1": 1.5, "v2": 0.5, "smoothing": 0, "linear_fractional": True, "power": 0.5,
                    **self.scalars()}
        out = np.empty(n)
        reaching_value(self.code, s, nu, ka, kb, kc, settings["v1"], settings["v2"],
                       float(self.boundary_layer), int(settings["smoothing"]),
                       bool(settings["linear_fractional"]), settings["power"], out)
        return out


@dataclass(frozen=True)
class ConstantRate(ReachingLaw):
    """The constant-rate law ``r = k sat(s/phi)`` (Gao and Hung 1993, eq. 6).

    Attributes:
        k: Switching gain, > 0 (an acceleration unless ``scaling="none"``).
        boundary_layer: ``phi`` [units of s], >= 0 (0: ``k sign(s)``).
    """

    name: ClassVar[str] = "constant_rate"
    code: ClassVar[int] = CONSTANT_RATE
    k: Gain = 3.0
    boundary_layer: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", check_positive_gain("k", self.k))
        _layer(self)

    def rows(self, n):
        """``(k, 0, 0)``."""
        return per_joint("k", self.k, n), np.zeros(n), np.zeros(n)

    def slope(self, ka, kb, kc):
        """``k / phi``."""
        return None if self.boundary_layer <= 0 else ka / self.boundary_layer


@dataclass(frozen=True)
class Exponential(ReachingLaw):
    """The exponential law ``r = k sat(s/phi) + kd s`` (Gao and Hung 1993, eq. 7).

    With the linear surface and the nominal model it is today's SMC
    (:class:`~fxtrbf.control.SlidingModeControl`, Slotine and Li 1991).

    Attributes:
        k: Switching gain, > 0.
        kd: Linear gain [1/s], >= 0.
        boundary_layer: ``phi`` [units of s], >= 0.
    """

    name: ClassVar[str] = "exponential"
    code: ClassVar[int] = EXPONENTIAL
    k: Gain = 2.0
    kd: Gain = 20.0
    boundary_layer: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", check_positive_gain("k", self.k))
        object.__setattr__(self, "kd", check_positive_gain("kd", self.kd, allow_zero=True))
        _layer(self)

    def rows(self, n):
        """``(k, kd, 0)``."""
        return per_joint("k", self.k, n), per_joint("kd", self.kd, n, allow_zero=True), np.zeros(n)

    def slope(self, ka, kb, kc):
        """``kd + k / phi``."""
        return None if self.boundary_layer <= 0 else kb + ka / self.boundary_layer


@dataclass(frozen=True)
class PowerRate(ReachingLaw):
    """The power-rate law ``r = k |s|^a sign(s)`` (Gao and Hung 1993, eq. 8).

    Inside ``|s| < phi`` it is linear, ``k phi^(a-1) s`` (continuous at ``|s| = phi``), so that
    its slope at 0 is finite (:func:`fxtrbf.control.sliding.reaching.fractional_power`).

    Attributes:
        k: Gain, > 0.
        power: Exponent ``a``, in (0, 1).
        boundary_layer: ``phi`` [units of s], >= 0 (0: the law as printed).
    """

    name: ClassVar[str] = "power_rate"
    code: ClassVar[int] = POWER_RATE
    k: Gain = 10.0
    power: float = 0.5
    boundary_layer: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", check_positive_gain("k", self.k))
        object.__setattr__(self, "power", check_number("power", self.power, low=0.0, high=1.0,
                                                       low_open=True, high_open=True))
        _layer(self)

    def rows(self, n):
        """``(k, 0, 0)``."""
        return per_joint("k", self.k, n), np.zeros(n), np.zeros(n)

    def scalars(self):
        """``power``."""
        return {"power": float(self.power)}

    def slope(self, ka, kb, kc):
        """``k phi^(a-1)``."""
        phi = self.boundary_layer
        return None if phi <= 0 else ka * phi ** (self.power - 1.0)


@dataclass(frozen=True)
class FixedTime(ReachingLaw):
    """The paper's fixed-time law (25) (:func:`fxtrbf.control.sliding.reaching.reaching_law`, reused as is).

    .. math::  r(s) = K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}

    The only law here that couples the joints (through ``||s||``).

    Attributes:
        k1, k2, k3: Diagonals of K1, K2, K3, > 0.
        v1: Exponent, > 1.
        v2: Exponent, in (0, 1).
        boundary_layer: ``phi`` [rad/s], >= 0.
        smoothing: ``"max"`` or ``"add"`` (:mod:`fxtrbf.control.sliding.reaching`).
        linear_fractional: Make ``sig^v2`` linear inside ``|s_i| < phi``.
    """

    name: ClassVar[str] = "fixed_time"
    code: ClassVar[int] = FIXED_TIME
    k1: Gain = 20.0
    k2: Gain = 20.0
    k3: Gain = 2.0
    v1: float = 1.5
    v2: float = 0.5
    boundary_layer: float = 1.0
    smoothing: Smoothing = "max"
    linear_fractional: bool = True

    def __post_init__(self) -> None:
        for name in ("k1", "k2", "k3"):
            object.__setattr__(self, name, check_positive_gain(name, getattr(self, name)))
        check_settings(self.v1, self.v2, self.boundary_layer, self.smoothing,
                       self.linear_fractional)

    def rows(self, n):
        """``(k1, k2, k3)``."""
        return per_joint("k1", self.k1, n), per_joint("k2", self.k2, n), per_joint("k3", self.k3, n)

    def scalars(self):
        """``v1``, ``v2``, the smoothing code and ``linear_fractional``."""
        return {"v1": float(self.v1), "v2": float(self.v2),
                "smoothing": smoothing_code(self.smoothing),
                "linear_fractional": self.linear_fractional}

    def slope(self, ka, kb, kc):
        """The slope of (25) at s = 0 (:func:`~fxtrbf.control.sliding.reaching.slope_at_zero`)."""
        return slope_at_zero(kb, kc, self.v2, self.boundary_layer, self.linear_fractional)


@dataclass(frozen=True)
class SuperTwisting(ReachingLaw):
    """The super-twisting law (Levant 1993), a continuous second-order sliding mode.

    .. math::  r(s) = k_1 |s|^{1/2}\\,\\mathrm{sat}(s/\\phi) + \\nu, \\qquad
               \\dot\\nu = k_2\\,\\mathrm{sat}(s/\\phi)

    (``u = -r`` is Levant's ``u = -k1 |s|^(1/2) sign(s) + w``, ``w_dot = -k2 sign(s)``, with
    ``w = -nu``.) ``nu`` absorbs a slowly varying disturbance: the control stays continuous
    while ``s`` and ``s_dot`` go to 0.

    Attributes:
        k1: Gain of the square-root term, > 0 [units of r / sqrt(units of s)].
        k2: Gain of the integral term, > 0 [units of r per second]; a sufficient condition
            against a disturbance of rate ``<= L``: ``k2 > L``, ``k1 >= 1.5 sqrt(L)``.
        boundary_layer: ``phi`` [units of s], >= 0 (0: ``sign``, the law as printed).
    """

    name: ClassVar[str] = "super_twisting"
    code: ClassVar[int] = SUPER_TWISTING
    has_state: ClassVar[bool] = True
    needs_unit_input_gain: ClassVar[bool] = True
    k1: Gain = 6.0
    k2: Gain = 20.0
    boundary_layer: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "k1", check_positive_gain("k1", self.k1))
        object.__setattr__(self, "k2", check_positive_gain("k2", self.k2))
        _layer(self)

    def rows(self, n):
        """``(k1, k2, 0)``."""
        return per_joint("k1", self.k1, n), per_joint("k2", self.k2, n), np.zeros(n)

    def slope(self, ka, kb, kc):
        """``1.5 k1 / sqrt(phi)``: the slope of the square-root term at ``|s| = phi``.

        The integral term adds the mode ``sqrt(k2 / phi)`` (checked by the controller).
        """
        phi = self.boundary_layer
        return None if phi <= 0 else 1.5 * ka / math.sqrt(phi)


#: Every reaching law, by the name scenario files use.
REACHING_LAWS: dict[str, type[ReachingLaw]] = {cls.name: cls for cls in (
    ConstantRate, Exponential, PowerRate, FixedTime, SuperTwisting)}
