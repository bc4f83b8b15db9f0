"""The paper's settling-time bounds, eqs. (44), (51) and (55), as functions of the gains.

* Reaching phase (51):
  ``T_r < 2 / (lambda_min(K1) n^((1-v1)/2) (v1 - 1)) + 2 / (lambda_min(K2) (1 - v2))``.
* Sliding phase (55), to reach ``|e_i| <= mu``: ``T_s < 2 / (c1 (1 - alpha)) + 2 / (c2 (beta - 1))``.
  The paper does not say what alpha and beta are; the sliding dynamics (52) are
  ``e_dot = -c1 sig^(1-mu)(e) - c2 sig^delta(e)`` outside ``|e| < mu``, so Lemma 2 applies with
  ``alpha = 1 - mu`` and ``beta = delta``: ``T_s < 2 / (c1 mu) + 2 / (c2 (delta - 1))``.
* Settling (44): ``T_set = T_r + T_s``.

Note that (50) drops the inertia from ``V1 = 1/2 s^T M s``: the reaching bound holds for
``s_dot = -K1 E^v1(s) - ...`` (unit inertia). With ``scaling="inertia"`` the closed loop is
``M s_dot = -D (...)``, and the bound is evaluated with ``lambda_min(K) = min_i k_i`` (the
acceleration gains). ``docs/controllers/fxtsmc.md`` compares these bounds with measured times
(``examples/measure_bounds.py``).
"""

from __future__ import annotations

import numpy as np

from .fxtsmc import FixedTimeGains


def reaching_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (51) on the time to reach s = 0 [s], for ``n`` joints."""
    k1 = float(np.min(np.broadcast_to(gains.k1, (n,))))
    k2 = float(np.min(np.broadcast_to(gains.k2, (n,))))
    v1, v2 = gains.v1, gains.v2
    return 2.0 / (k1 * n ** ((1.0 - v1) / 2.0) * (v1 - 1.0)) + 2.0 / (k2 * (1.0 - v2))


def sliding_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (55) on the time to slide into ``|e_i| <= mu`` once on s = 0 [s] (worst joint)."""
    c1 = float(np.min(np.broadcast_to(gains.c1, (n,))))
    c2 = float(np.min(np.broadcast_to(gains.c2, (n,))))
    return 2.0 / (c1 * gains.mu) + 2.0 / (c2 * (gains.delta - 1.0))


def settling_time_bound(gains: FixedTimeGains, n: int) -> float:
    """Bound (44): reaching plus sliding time [s]."""
    return reaching_time_bound(gains, n) + sliding_time_bound(gains, n)
