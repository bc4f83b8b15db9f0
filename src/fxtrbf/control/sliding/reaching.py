"""The fixed-time reaching law of eq. (25), with its boundary layer, written once.

.. math::
    r(s) = K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}, \\qquad
    E^{p}(s) = [\\,|s_i|^{p} \\operatorname{sign}(s_i)\\,]_i

The printed law has two terms of infinite slope at s = 0: ``s/||s||`` (undefined at 0) and
``sig^v2`` (``0 < v2 < 1``). A sampled loop then chatters in a period-2 limit cycle with
``|s| ~ (dt k2 / 2)^2``. With a boundary layer ``phi > 0`` the choices a researcher meets in the
literature are all here, each explicit:

* ``smoothing="max"`` (default): ``s / max(||s||, phi)``: the unit vector outside the ball
  ``||s|| <= phi``, linear (``s / phi``) inside it; continuous.
* ``smoothing="add"``: ``s / (||s|| + phi)``: smooth everywhere, never quite the unit vector.
* ``linear_fractional=True`` (default): ``sig^v2(s_i) -> phi^(v2-1) s_i`` for ``|s_i| < phi``
  (continuous at ``|s_i| = phi``); ``False`` keeps ``sig^v2`` as printed.

With ``phi = 0`` the law is (25) as printed, with ``s/||s|| = 0`` at ``s = 0``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from ...errors import InvalidParameter
from ...jit import jit
from ...validation import check_choice, check_number
from .surface import sign_of

Smoothing = Literal["max", "add"]
#: Codes of the smoothing of ``s/||s||`` in the compiled law.
SMOOTHINGS: dict[str, int] = {"max": 0, "add": 1}


def smoothing_code(smoothing: str) -> int:
    """The compiled code of a smoothing name; raises :class:`InvalidParameter` if unknown."""
    return SMOOTHINGS[check_choice("smoothing", smoothing, SMOOTHINGS,
                                   meaning="s/max(||s||, phi) or s/(||s|| + phi)")]


def check_settings(v1: float, v2: float, boundary_layer: float, smoothing: str,
                   linear_fractional: bool) -> None:
    """Refuse settings of the law (25) out of range.

    They are finite numbers ``v1 > 1``, ``0 < v2 < 1``, a boundary layer ``phi >= 0``, a
    known smoothing, and ``linear_fractional`` true or false.

    Raises:
        InvalidParameter: Naming the setting and its range.
    """
    check_number("v1", v1, low=1.0, low_open=True)
    check_number("v2", v2, low=0.0, high=1.0, low_open=True, high_open=True)
    check_number("boundary_layer", boundary_layer, low=0.0, unit="rad/s")
    smoothing_code(smoothing)
    if not isinstance(linear_fractional, bool):
        raise InvalidParameter(f"linear_fractional must be true or false, got {linear_fractional!r}")


def slope_at_zero(k2, k3, v2: float, boundary_layer: float, linear_fractional: bool):
    """The slope of (25) at ``s = 0`` per joint, or None without a boundary layer.

    ``k3 / phi + k2 phi^(v2 - 1)``, the second term only with ``linear_fractional``; without a
    boundary layer the law has no finite slope.
    """
    if boundary_layer <= 0:
        return None
    slope = k3 / boundary_layer
    if linear_fractional:
        slope = slope + k2 * boundary_layer ** (v2 - 1.0)
    return slope


@jit
def unit_denominator(norm, boundary_layer, smoothing):  # pragma: no cover - compiled
    """The denominator of the unit term: ``max(||s||, phi)`` (code 0) or ``||s|| + phi`` (1)."""
    if smoothing == 1:
        return norm + boundary_layer
    return max(norm, boundary_layer)


@jit
def fractional_power(x, power, boundary_layer, linear):  # pragma: no cover - compiled
    """``sig^power(x)``, made linear (``phi^(power-1) x``) inside ``|x| < phi`` when ``linear``."""
    a = abs(x)
    if linear and boundary_layer > 0.0 and a < boundary_layer:
        return boundary_layer ** (power - 1.0) * x
    return a**power * sign_of(x)


@jit
def reaching_law(
    s, k1, k2, k3, v1, v2, boundary_layer, smoothing, linear_fractional, out
):  # pragma: no cover - compiled
    """The robust term ``r(s)`` of (25), per joint, written into ``out``; returns ``||s||``.

    Args:
        s: Sliding variable [rad/s].
        k1: Diagonal of K1 (scaled by the caller).
        k2: Diagonal of K2.
        k3: Diagonal of K3.
        v1: Exponent of E^v1, > 1.
        v2: Exponent of E^v2, in (0, 1).
        boundary_layer: ``phi`` [rad/s], >= 0.
        smoothing: 0 for ``s/max(||s||, phi)``, 1 for ``s/(||s|| + phi)``.
        linear_fractional: Make ``sig^v2`` linear inside ``|s_i| < phi``.
        out: Output array, one entry per joint.
    """
    n = s.shape[0]
    norm2 = 0.0
    for i in range(n):
        norm2 += s[i] * s[i]
    norm = math.sqrt(norm2)
    denominator = unit_denominator(norm, boundary_layer, smoothing)
    for i in range(n):
        unit = s[i] / denominator if denominator > 0.0 else 0.0
        out[i] = (k1[i] * abs(s[i]) ** v1 * sign_of(s[i])
                  + k2[i] * fractional_power(s[i], v2, boundary_layer, linear_fractional)
                  + k3[i] * unit)
    return norm


def unit_direction(s: np.ndarray, boundary_layer: float, smoothing: Smoothing = "max") -> np.ndarray:
    """``s / ||s||`` of eqs. (25)/(35), 0 at s = 0, with the boundary layer of this module."""
    s = np.asarray(s, dtype=float)
    norm = float(np.sqrt(s @ s))
    denominator = unit_denominator(norm, float(boundary_layer), smoothing_code(smoothing))
    return s / denominator if denominator > 0.0 else np.zeros_like(s)
