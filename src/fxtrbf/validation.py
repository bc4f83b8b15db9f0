"""Checks of user input shared by the layers: numbers, names and arrays as finite floats or refused.

One checked conversion per kind of value: :func:`check_number` (a scalar in a range),
:func:`check_choice` (one of a few names), :func:`real_array` (numbers of any shape),
:func:`check_vector` and :func:`check_matrix` (states). Each refuses with fxtrbf's own error,
naming the parameter and what to give instead.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from .errors import FxtrbfError, InvalidParameter, InvalidState

#: Python types accepted as one entry of a state vector (bool, str and complex are refused).
_REAL = (int, float, np.integer, np.floating)
#: The longest vector :func:`check_vector` checks entry by entry in Python rather than in numpy.
SHORT_VECTOR = 32


def check_vector(name: str, x: Any, n: int, *, owner: str = "robot") -> np.ndarray:
    """Return ``x`` as a float array of shape ``(n,)``, or raise :class:`InvalidState`.

    Accepted: a float or integer numpy array, or a sequence of real numbers. Refused, with a
    message naming ``name``: strings, booleans, complex numbers, a wrong length, NaN or inf.
    """
    if isinstance(x, np.ndarray):
        if x.dtype == np.float64 and x.shape == (n,):  # the common case, kept cheap (~0.5 us)
            # a joint vector: Python's isfinite over its few floats beats numpy's call; a long
            # one (a run's 25 001 tick times) is numpy's (1.5 ms -> 0.02 ms)
            if not (all(map(math.isfinite, x.tolist())) if n <= SHORT_VECTOR
                    else np.isfinite(x).all()):
                raise InvalidState(f"{name} has NaN or inf entries: {x}")
            return x
        if x.dtype.kind not in "fiu":
            raise InvalidState(f"{name} must hold real numbers, got an array of dtype {x.dtype}")
        array = x.astype(float, copy=False)
    else:
        items = list(x) if isinstance(x, (list, tuple)) else None
        if items is None or any(isinstance(v, bool) or not isinstance(v, _REAL) for v in items):
            raise InvalidState(f"{name} must be a vector of {n} real numbers, got {x!r}")
        try:
            array = np.array(items, dtype=float)
        except OverflowError as error:
            raise InvalidState(f"{name} has an entry too large for a float: {x!r}") from error
    if array.shape != (n,):
        raise InvalidState(
            f"{name} must have shape ({n},) for {owner} ({n} joints), got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        raise InvalidState(f"{name} has NaN or inf entries: {array}")
    return array


def check_time(t: Any, name: str = "t") -> float:
    """Return ``t`` as a finite float [s], or raise :class:`InvalidState` (bools and strings too)."""
    if not isinstance(t, bool) and isinstance(t, _REAL):
        try:
            value = float(t)
        except OverflowError:  # an int too large for a float
            value = math.inf
        if math.isfinite(value):
            return value
    raise InvalidState(f"{name} must be a finite time in seconds, got {t!r}")


def finite_real(x: Any) -> bool:
    """Whether ``x`` is a real number (not a bool) with a finite float value."""
    if isinstance(x, bool) or not isinstance(x, _REAL):
        return False
    try:
        return math.isfinite(float(x))
    except OverflowError:
        return False


def shown(value: Any, width: int = 80) -> str:
    """``repr(value)``, cut to ``width`` characters (an int of 400 digits stays readable)."""
    text = repr(value)
    return text if len(text) <= width else f"{text[:width - 20]}...({len(text)} characters)"


def _bound(low: float, high: float, low_open: bool, high_open: bool) -> str:
    """``"be > 1"``, ``"be >= 0"``, ``"lie in (0, 1)"``: the range, as messages state it."""
    above = f"{'>' if low_open else '>='} {low:g}"
    below = f"{'<' if high_open else '<='} {high:g}"
    if math.isinf(low) and math.isinf(high):
        return "be a finite number"
    if math.isinf(high):
        return f"be {above}"
    if math.isinf(low):
        return f"be {below}"
    return f"lie in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def check_number(name: str, value: Any, *, low: float = -math.inf, high: float = math.inf,
                 low_open: bool = False, high_open: bool = False, unit: str = "",
                 error: type[FxtrbfError] = InvalidParameter) -> float:
    """``value`` as a finite float in the range, or ``error`` naming ``name`` and the range.

    Accepted: Python's and numpy's integers and floats. Refused: booleans, strings, complex
    numbers, None, arrays, NaN, inf, an integer too large for a float (``10**400``) and a
    number outside ``low .. high`` (open ends with ``low_open``, ``high_open``). The message
    reads ``"{name} must be > 1 [unit], got ..."``: the range says how to fix it.
    """
    reason = ""
    number = math.nan
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _REAL):
        reason = f" (a {type(value).__name__}, not a real number)"
    else:
        try:
            number = float(value)
        except OverflowError:
            reason = " (too large for a float)"
        else:
            if not math.isfinite(number):
                reason = " (not finite)"
    inside = (number > low if low_open else number >= low) and (
        number < high if high_open else number <= high)
    if reason or not inside:
        units = f" [{unit}]" if unit else ""
        raise error(f"{name} must {_bound(low, high, low_open, high_open)}{units}, got "
                    f"{shown(value)}{reason}")
    return number


def check_choice(name: str, value: Any, choices, *, error: type[FxtrbfError] = InvalidParameter,
                 meaning: str = "") -> str:
    """``value`` if it is one of the strings ``choices``, or ``error`` listing them.

    Only strings are compared: an array or a list (``value in choices`` would raise numpy's
    "truth value ... is ambiguous" or "unhashable type") is refused like an unknown name.
    ``meaning`` follows the list in the message (what the choices do).
    """
    if isinstance(value, str) and value in choices:
        return value
    extra = f" ({meaning})" if meaning else ""
    raise error(f"{name} must be one of {', '.join(choices)}{extra}, got {shown(value)}")


def _real_leaves(value: Any) -> str:
    """Why ``value`` (a number, or nested lists, tuples and arrays) is not all real numbers, or ""."""
    if isinstance(value, np.ndarray):
        return "" if value.dtype.kind in "iuf" else f"an array of dtype {value.dtype}"
    if isinstance(value, (list, tuple)):
        return next((why for why in map(_real_leaves, value) if why), "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _REAL):
        return f"{shown(value, 40)} is a {type(value).__name__}, not a real number"
    return ""


def real_array(name: str, value: Any, *, ndim: int | None = None, allow_inf: bool = False,
               error: type[FxtrbfError] = InvalidParameter, fix: str = "") -> np.ndarray:
    """``value`` (a number, a sequence or a numpy array) as a finite float array, or ``error``.

    The one conversion of a user's numbers to an array: it refuses, naming ``name``, strings,
    booleans, complex numbers and None anywhere in it (numpy would read ``"2"`` and ``True``
    as numbers and drop an imaginary part), ragged lists (``[1.0, []]``), integers too large
    for a float (``10**400``), NaN, inf (unless ``allow_inf``: a limit that is none) and, with
    ``ndim``, another number of dimensions. ``fix`` ends the message (what to give instead).
    """
    why = _real_leaves(value)
    array = np.zeros(0)
    if not why:
        try:
            array = np.array(value, dtype=float)
        except OverflowError:
            why = "an integer too large for a float"
        except (TypeError, ValueError):
            why = "a ragged table (rows of different lengths)"
    if not why and ndim is not None and array.ndim != ndim:
        why = f"{array.ndim} dimensions instead of {ndim}"
    if not why and np.isnan(array).any():
        why = "NaN entries"
    if not why and not allow_inf and np.isinf(array).any():
        why = "inf entries"
    if why:
        kind = "real numbers" if allow_inf else "finite real numbers"
        raise error(f"{name} must be {kind}, got {shown(value)}: {why}"
                    + (f"; {fix}" if fix else ""))
    return array


def check_matrix(name: str, x: Any, n: int, *, owner: str = "robot") -> np.ndarray:
    """Return ``x`` as a float array of shape ``(N, n)``, or raise :class:`InvalidState`.

    The rows are checked like :func:`check_vector`'s vectors: real numbers only, finite.
    """
    if isinstance(x, np.ndarray):
        if x.dtype.kind not in "fiu":
            raise InvalidState(f"{name} must hold real numbers, got an array of dtype {x.dtype}")
        array = x.astype(float, copy=False)
    else:
        rows = list(x) if isinstance(x, (list, tuple)) else None
        if rows is None or not all(isinstance(row, (list, tuple, np.ndarray)) for row in rows):
            raise InvalidState(f"{name} must be a list of vectors of {n} real numbers (shape "
                               f"(N, {n})), got {x!r}")
        array = np.array([check_vector(f"{name}[{k}]", row, n, owner=owner)
                          for k, row in enumerate(rows)]).reshape(len(rows), n)
    if array.ndim != 2 or array.shape[1] != n:
        raise InvalidState(f"{name} must have shape (N, {n}) for {owner} ({n} joints), got shape "
                           f"{array.shape}")
    if not np.isfinite(array).all():
        raise InvalidState(f"{name} has NaN or inf entries")
    return array


def check_finite_result(what: str, result: np.ndarray) -> np.ndarray:
    """Return ``result``, or raise :class:`InvalidState` if it has a NaN or inf entry.

    Finite inputs can overflow (a velocity of 1e300 rad/s squares to inf): the caller gets an
    error, never a silent NaN.
    """
    if not np.isfinite(result).all():
        raise InvalidState(f"{what} is not finite for these (finite) inputs: they are too large "
                           "(an overflow); give values of a physical size")
    return result


#: The largest joint quantities that are still physical, by unit: a thousand turns, a thousand
#: turns a second, 1e7 rad/s^2. Beyond, a value is a unit or source error.
PHYSICAL_LIMITS = {"rad": 1e4, "rad/s": 1e4, "rad/s^2": 1e7}


def check_physical(name: str, vector: np.ndarray, unit: str, *, owner: str = "robot") -> np.ndarray:
    """``vector`` unless an entry is beyond :data:`PHYSICAL_LIMITS` for ``unit`` (:class:`InvalidState`)."""
    limit = PHYSICAL_LIMITS[unit]
    values = vector.tolist()  # a joint vector is short: Python's max is ~10x numpy's here
    if values and max(map(abs, values)) > limit:
        j = int(np.argmax(np.abs(vector)))
        raise InvalidState(f"{owner}: {name}[{j}] = {vector[j]:g} {unit} is beyond anything an arm "
                           f"does (|{name}| <= {limit:g} {unit}); check the units and the source "
                           "of the value")
    return vector


def available_memory() -> float | None:
    """Bytes of memory this machine can still give (``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(needed: float, what: str, fix: str) -> None:
    """Refuse (:class:`InvalidParameter`) work whose arrays need more than 80 % of free memory.

    Checked before anything is allocated, so that a long run is refused with the reason rather
    than ending in a ``MemoryError`` after it started.
    """
    free = available_memory()
    if free is not None and needed > 0.8 * free:
        raise InvalidParameter(f"{what} needs about {needed / 2**30:.3g} GiB of memory and this "
                               f"machine has {free / 2**30:.3g} GiB free: {fix}")
