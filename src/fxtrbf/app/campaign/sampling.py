"""Drawing a campaign's samples: unit points from :mod:`scipy.stats.qmc`, mapped per column.

``sobol`` is a scrambled Sobol sequence (balanced in every column and every pair of columns;
best for a few hundred samples), ``latin_hypercube`` stratifies each column, ``random`` is
plain Monte-Carlo. All are seeded: the same file and seed give the same samples on any machine.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import qmc

from .spec import CampaignSpec


def unit_points(sampler: str, count: int, dimension: int, seed: int) -> np.ndarray:
    """``count`` points in ``(0, 1)^dimension`` from ``sampler``, seeded by ``seed``."""
    rng = np.random.default_rng(seed)
    if sampler == "random":
        return rng.random((count, dimension))
    engine = (qmc.Sobol(dimension, scramble=True, seed=rng) if sampler == "sobol"
              else qmc.LatinHypercube(dimension, seed=rng))
    with warnings.catch_warnings():  # Sobol warns when count is not a power of 2: balance is
        warnings.simplefilter("ignore", UserWarning)  # then approximate, which is fine here
        return engine.random(count)


def draw_samples(spec: CampaignSpec) -> np.ndarray:
    """The campaign's samples: one row per sample, one column per uncertainty (file order)."""
    points = unit_points(spec.sampler, spec.samples, len(spec.uncertainties), spec.seed)
    columns = [u.distribution.values(points[:, j]) for j, u in enumerate(spec.uncertainties)]
    return np.column_stack(columns)
