"""Torque saturation at the effort limits, compiled (:mod:`fxtrbf.jit`)."""

from __future__ import annotations

import math

import numpy as np

from ..jit import jit


@jit(inline=True)
def clip_in_place(tau, limit):  # pragma: no cover - compiled
    """Clip ``tau`` [N m] to ``[-limit, limit]`` in place.

    Returns 1 if an entry was clipped, 0 if none was, -1 if an entry is not finite (then
    ``tau`` is left as it was from that entry on).
    """
    clipped = 0
    for i in range(tau.shape[0]):
        if not math.isfinite(tau[i]):
            return -1
        if tau[i] > limit[i]:
            tau[i] = limit[i]
            clipped = 1
        elif tau[i] < -limit[i]:
            tau[i] = -limit[i]
            clipped = 1
    return clipped


def warm_up() -> None:
    """Compile (or load from the cache) :func:`clip_in_place`."""
    clip_in_place(np.zeros(1), np.ones(1))
