"""The statistics of a campaign report: success rates, quantiles and paired win rates with CIs.

Pure functions of arrays. A run that did not finish (diverged or failed) has an *effective*
RMSE of ``inf``: it counts as not tracked, sorts last in quantiles and loses every pairwise
comparison against a run that finished (two unfinished runs tie).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

#: Bootstrap resamples of the paired win-rate intervals.
BOOTSTRAP_RESAMPLES = 2000


def wilson_interval(successes: int, trials: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a binomial proportion (``scipy.stats.binomtest``).

    E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
    J. Am. Stat. Assoc. 22 (1927) 209-212. Unlike the normal approximation it stays inside
    [0, 1] and is honest at 0 or n successes. No trial: the whole of [0, 1].
    """
    if trials == 0:
        return (0.0, 1.0)
    interval = stats.binomtest(successes, trials).proportion_ci(confidence_level=0.95,
                                                                method="wilson")
    return float(interval.low), float(interval.high)


def quantiles(values: np.ndarray, probabilities: tuple[float, ...] = (0.5, 0.9, 1.0)) -> list[float]:
    """Empirical quantiles without interpolation (so an ``inf`` stays ``inf``, never NaN)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return [math.nan] * len(probabilities)
    return [float(np.quantile(values, p, method="inverted_cdf")) for p in probabilities]


def paired_wins(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per sample: 1 if ``a`` is lower than ``b``, 0.5 on a tie, 0 otherwise."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.where(a < b, 1.0, np.where(a == b, 0.5, 0.0))


def win_rate(a: np.ndarray, b: np.ndarray, *, seed: int = 0,
             resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float, float]:
    """``(rate, low, high)``: how often ``a`` beats ``b`` on the same samples, with a 95 % CI.

    The interval is the percentile bootstrap over samples (``scipy.stats.bootstrap``; B. Efron,
    R. Tibshirani, "An Introduction to the Bootstrap", Chapman & Hall 1993, ch. 13), seeded, so
    a report is the same every time it is written.
    """
    wins = paired_wins(a, b)
    if wins.size == 0:
        return (math.nan, math.nan, math.nan)
    if wins.size == 1:  # one pair: the bootstrap has nothing to resample
        return (float(wins[0]), float(wins[0]), float(wins[0]))
    interval = stats.bootstrap((wins,), np.mean, n_resamples=resamples, method="percentile",
                               confidence_level=0.95, vectorized=True,
                               random_state=np.random.default_rng(seed)).confidence_interval
    return float(wins.mean()), float(interval.low), float(interval.high)
