"""The distributions a campaign draws an uncertain quantity from: uniform, normal, log-normal.

Each maps a number ``u`` in ``(0, 1)`` (one coordinate of a Sobol, Latin-hypercube or plain
random point, :mod:`fxtrbf.app.campaign.sampling`) to a value by the inverse of its cumulative
distribution, restricted to ``[low, high]``: truncation is exact (no rejection), so a
quasi-random design keeps its balance after truncation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidParameter

#: The distribution names of a campaign file.
DISTRIBUTIONS = ("uniform", "normal", "lognormal")


@dataclass(frozen=True)
class Distribution:
    """One quantity's distribution, truncated to ``[low, high]``.

    Attributes:
        kind: ``"uniform"`` (on ``[low, high]``), ``"normal"`` (``mean``, ``std``) or
            ``"lognormal"`` (``log x ~ N(log median, sigma)``).
        low: Lower bound (``-inf`` for none; required finite for ``"uniform"``).
        high: Upper bound (``inf`` for none; required finite for ``"uniform"``).
        mean: Mean of ``"normal"``.
        std: Standard deviation of ``"normal"``, > 0.
        median: Median of ``"lognormal"``, > 0.
        sigma: Standard deviation of ``log x`` for ``"lognormal"``, > 0.
    """

    kind: str
    low: float = -math.inf
    high: float = math.inf
    mean: float = 0.0
    std: float = 1.0
    median: float = 1.0
    sigma: float = 0.1

    def __post_init__(self) -> None:
        if self.kind not in DISTRIBUTIONS:
            raise InvalidParameter(f"distribution must be one of {', '.join(DISTRIBUTIONS)}, "
                                   f"got {self.kind!r}")
        if math.isnan(self.low) or math.isnan(self.high) or not self.low < self.high:
            raise InvalidParameter(f"distribution bounds need low < high, got low={self.low}, "
                                   f"high={self.high}")
        if self.kind == "uniform" and not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise InvalidParameter("a uniform distribution needs finite low and high")
        if self.kind == "normal" and not (math.isfinite(self.mean) and self.std > 0):
            raise InvalidParameter(f"a normal distribution needs a finite mean and std > 0, "
                                   f"got mean={self.mean}, std={self.std}")
        if self.kind == "lognormal" and not (self.median > 0 and math.isfinite(self.median)
                                             and self.sigma > 0):
            raise InvalidParameter(f"a lognormal distribution needs median > 0 and sigma > 0, "
                                   f"got median={self.median}, sigma={self.sigma}")
        if self.mass_in_bounds() < 1e-9:
            raise InvalidParameter(f"the bounds [{self.low}, {self.high}] hold almost none of the "
                                   f"{self.kind} distribution: widen them or move the distribution")

    @property
    def support(self) -> tuple[float, float]:
        """The smallest and largest value a draw can take."""
        if self.kind == "lognormal":
            return max(self.low, 0.0), self.high
        return self.low, self.high

    def _frozen(self):
        from scipy import stats  # 0.7 s to import: paid by a campaign, not by every command

        if self.kind == "normal":
            return stats.norm(self.mean, self.std)
        if self.kind == "lognormal":
            return stats.lognorm(self.sigma, scale=self.median)
        return stats.uniform(self.low, self.high - self.low)

    def mass_in_bounds(self) -> float:
        """The probability of ``[low, high]`` under the untruncated distribution."""
        frozen = self._frozen()
        return float(frozen.cdf(self.high) - frozen.cdf(self.low))

    def values(self, u: np.ndarray) -> np.ndarray:
        """The values at the unit coordinates ``u`` (inverse CDF of the truncated distribution)."""
        frozen = self._frozen()
        lower, upper = frozen.cdf(self.low), frozen.cdf(self.high)
        x = frozen.ppf(lower + np.asarray(u, dtype=float) * (upper - lower))
        return np.clip(x, *self.support)

    def describe(self) -> str:
        """A short text for reports (``U(0, 4)``, ``N(1, 0.1) on [0.7, 1.3]``)."""
        if self.kind == "uniform":
            return f"U({self.low:g}, {self.high:g})"
        body = (f"N({self.mean:g}, {self.std:g})" if self.kind == "normal"
                else f"LogN(median {self.median:g}, sigma {self.sigma:g})")
        if math.isfinite(self.low) or math.isfinite(self.high):
            body += f" on [{self.low:g}, {self.high:g}]"
        return body
