"""Gains as users give them: diagonal gains per joint, their checks, and the gain scaling.

Every law of :mod:`fxtrbf.control` takes its gains through these checks (a scalar setting
through :func:`check_number`, a named option through :func:`check_choice`, both from
:mod:`fxtrbf.validation`), and every gain given as an acceleration goes through
:func:`gain_scale` (see :mod:`fxtrbf.control.base` for the three scalings and why raw torque
gains do not transfer between robots).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from ..validation import check_choice, check_number

__all__ = ["MAX_GAIN", "SCALINGS", "Gain", "Scaling", "check_choice", "check_gains_type",
           "check_number", "check_positive_gain", "check_scaling", "gain_scale", "per_joint"]

Scaling = Literal["none", "inertia", "mass_matrix"]
SCALINGS = ("none", "inertia", "mass_matrix")
#: A diagonal gain: one number for every joint, or one per joint.
Gain = float | tuple[float, ...]


def per_joint(name: str, value, n: int, *, allow_zero: bool = False) -> np.ndarray:
    """A scalar or a length-n sequence as a positive per-joint array (a diagonal gain)."""
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError) as error:
        raise InvalidParameter(
            f"{name} must be a number or {n} numbers (one per joint), got {value!r}"
        ) from error
    ok = array >= 0 if allow_zero else array > 0
    if not np.all(np.isfinite(array)) or not np.all(ok):
        bound = ">= 0" if allow_zero else "> 0 (positive definite)"
        raise InvalidParameter(f"{name} must be {bound} on every joint, got {array}")
    return array


#: Largest gain accepted: beyond it the torque overflows for errors of a physical size.
MAX_GAIN = 1e12


def check_positive_gain(name: str, value, *, allow_zero: bool = False) -> Any:
    """``value`` as a gain, or :class:`InvalidParameter`: a number or a flat list of numbers.

    Numbers are Python's or numpy's real ones (``np.float32(2.0)``, an integer array, a
    read-only or strided one-dimensional array, a length-one array): an array comes back as a
    tuple of floats, a numpy scalar or a zero-dimensional array as a float, so that gains
    compare, hash and serialise as plain numbers. All must be > 0 (or >= 0 with
    ``allow_zero``) and at most :data:`MAX_GAIN`.
    """
    if isinstance(value, np.ndarray) and value.ndim <= 1 and value.dtype.kind in "iuf":
        value = float(value) if value.ndim == 0 else tuple(float(x) for x in value)
    elif isinstance(value, np.generic) and value.dtype.kind in "iuf":
        value = float(value)
    items = value if isinstance(value, (tuple, list)) else (value,)
    if any(isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer,
                                                                 np.floating))
           for x in items):
        raise InvalidParameter(f"{name} must be a number or a list of numbers (one per joint), "
                               f"got {value!r}")
    try:
        array = np.asarray(items, dtype=float)
    except OverflowError:
        array = np.full(len(items), np.inf)
    ok = array >= 0 if allow_zero else array > 0
    if array.size == 0 or not np.all(np.isfinite(array)) or not np.all(ok):
        bound = ">= 0" if allow_zero else "> 0 (a positive definite diagonal gain)"
        raise InvalidParameter(f"{name} must be {bound}, got {value!r}")
    if np.any(array > MAX_GAIN):
        raise InvalidParameter(f"{name} must be at most {MAX_GAIN:g} (a larger gain overflows the "
                               f"torque), got {value!r}")
    if isinstance(value, (tuple, list)):
        return type(value)(float(x) if isinstance(x, (np.integer, np.floating)) else x
                           for x in value)
    return float(value) if isinstance(value, (np.integer, np.floating)) else value


def check_gains_type(owner: str, gains: Any, cls: type) -> Any:
    """``gains``, or a default ``cls()`` for None; :class:`InvalidParameter` for another type."""
    if gains is None:
        return cls()
    if not isinstance(gains, cls):
        raise InvalidParameter(f"{owner} takes gains of type {cls.__name__} (None: the defaults), "
                               f"got {type(gains).__name__}: {gains!r}")
    return gains


def check_scaling(scaling: str) -> None:
    """Raise unless ``scaling`` is one of :data:`SCALINGS` (a string: an array is refused too)."""
    check_choice("scaling", scaling, SCALINGS)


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
