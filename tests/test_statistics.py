"""The campaign report's statistics on scipy.stats, compared with the formulas restated here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fxtrbf.app.campaign.statistics import paired_wins, quantiles, wilson_interval, win_rate


def wilson_by_hand(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson (1927), restated."""
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_by_hand(wins: np.ndarray, seed: int = 0, resamples: int = 2000) -> tuple[float, float]:
    """The percentile bootstrap of the mean, restated with the same random draws."""
    rng = np.random.default_rng(seed)
    means = wins[rng.integers(0, wins.size, size=(resamples, wins.size))].mean(axis=1)
    low, high = np.quantile(means, [0.025, 0.975])
    return float(low), float(high)


@pytest.mark.parametrize(("successes", "trials"), [(0, 10), (3, 10), (10, 10), (31, 64), (1, 1),
                                                   (500, 1000)])
def test_wilson_interval_is_the_formula(successes, trials):
    np.testing.assert_allclose(wilson_interval(successes, trials),
                               wilson_by_hand(successes, trials), rtol=0, atol=1e-12)


def test_wilson_interval_without_trials_is_everything():
    assert wilson_interval(0, 0) == (0.0, 1.0)


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_win_rate_is_the_percentile_bootstrap(seed):
    rng = np.random.default_rng(100 + seed)
    a, b = rng.normal(size=37), rng.normal(size=37)
    b[:5] = a[:5]  # some ties count half
    rate, low, high = win_rate(a, b, seed=seed)
    wins = paired_wins(a, b)
    assert rate == pytest.approx(wins.mean())
    assert (low, high) == pytest.approx(bootstrap_by_hand(wins, seed), abs=1e-12)


def test_win_rate_edge_cases():
    assert all(math.isnan(x) for x in win_rate(np.array([]), np.array([])))
    assert win_rate(np.array([1.0]), np.array([2.0])) == (1.0, 1.0, 1.0)
    assert win_rate(np.array([np.inf, 1.0]), np.array([np.inf, np.inf]))[0] == 0.75


def test_quantiles_keep_inf():
    assert quantiles(np.array([1.0, 2.0, np.inf]), (0.5, 1.0)) == [2.0, np.inf]
