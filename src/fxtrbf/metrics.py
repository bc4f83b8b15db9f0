"""Performance metrics, pure functions of a :class:`~fxtrbf.result.Result`.

Windows are ``(t_start, t_end)`` in seconds, inclusive of the start and exclusive of the end;
``None`` means the whole run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidParameter
from .result import Result

Window = tuple[float, float] | None


def _mask(result: Result, window: Window) -> np.ndarray:
    if window is None:
        return np.ones(len(result.t), dtype=bool)
    start, end = window
    mask = (result.t >= start) & (result.t < end)
    if not np.any(mask):
        raise InvalidParameter(
            f"the window {window} s holds no sample of the run ({result.t[0]:.3f} to "
            f"{result.t[-1]:.3f} s)"
        )
    return mask


def rmse(result: Result, window: Window = None) -> np.ndarray:
    """Root mean square position error per joint [rad] over ``window``."""
    e = result.e[_mask(result, window)]
    return np.sqrt(np.mean(e**2, axis=0))


def max_error(result: Result, window: Window = None) -> np.ndarray:
    """Largest absolute position error per joint [rad]."""
    return np.max(np.abs(result.e[_mask(result, window)]), axis=0)


def settling_time(result: Result, tolerance: float, t_start: float = 0.0) -> float:
    """First time [s] after which every joint error stays within ``tolerance`` [rad].

    ``inf`` if the run ends outside the band.
    """
    after = result.t >= t_start
    outside = np.any(np.abs(result.e) > tolerance, axis=1) & after
    if not np.any(outside):
        return float(t_start)
    last = int(np.flatnonzero(outside)[-1])
    return float(result.t[last + 1]) if last + 1 < len(result.t) else float("inf")


def rms_torque(result: Result, window: Window = None) -> np.ndarray:
    """Root mean square applied torque per joint [N m]."""
    tau = result.tau[_mask(result, window)]
    return np.sqrt(np.mean(tau**2, axis=0))


def chattering_index(result: Result, window: Window = None) -> np.ndarray:
    """Mean absolute torque change per control tick, per joint [N m]: ``mean |tau_k - tau_k-1|``."""
    tau = result.tau[_mask(result, window)]
    if len(tau) < 2:
        return np.zeros(result.n)
    return np.mean(np.abs(np.diff(tau, axis=0)), axis=0)


def time_saturated(result: Result, window: Window = None) -> float:
    """Time during which the torque was clipped at an effort limit [s]."""
    return float(np.sum(result.saturated[_mask(result, window)]) * result.dt)


def summary(result: Result, window: Window = None, tolerance: float = 1e-2) -> dict[str, Any]:
    """All metrics of a run as a JSON-ready dict."""
    return {
        "rmse": rmse(result, window).tolist(),
        "max_error": max_error(result, window).tolist(),
        "settling_time": settling_time(result, tolerance),
        "rms_torque": rms_torque(result, window).tolist(),
        "chattering": chattering_index(result, window).tolist(),
        "time_saturated": time_saturated(result, window),
    }
