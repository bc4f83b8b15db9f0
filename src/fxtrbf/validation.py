"""Checks of user input shared by the layers: state vectors as finite float arrays."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InvalidState

#: Python types accepted as one entry of a state vector (bool, str and complex are refused).
_REAL = (int, float, np.integer, np.floating)


def check_vector(name: str, x: Any, n: int, *, owner: str = "robot") -> np.ndarray:
    """Return ``x`` as a float array of shape ``(n,)``, or raise :class:`InvalidState`.

    Accepted: a float or integer numpy array, or a sequence of real numbers. Refused, with a
    message naming ``name``: strings, booleans, complex numbers, a wrong length, NaN or inf.
    """
    if isinstance(x, np.ndarray):
        if x.dtype == np.float64 and x.shape == (n,):  # the common case, kept cheap (~0.5 us)
            if not all(map(math.isfinite, x.tolist())):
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
