"""Gain tuning with optuna on robust objectives over sampled plants (``fxtrbf tune``).

A study (:func:`load_study`) tunes one controller of a campaign's scenario on training plants
drawn as in the campaign, scores each trial by a quantile of its cost over the plants, prunes
infeasible trials with their reason, and validates the best gains on held-out plants
(:func:`run_tuning`). See ``docs/tuning.md``. The names are imported on first use
(:mod:`fxtrbf.app.lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..lazy import lazy_exports

__all__ = ["DEFAULT_RANGES", "PART_RANGES", "GainRange", "SearchSpace", "TuneSpec", "load_study",
           "packaged_studies", "run_tuning"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "run_tuning": ".run",
    "DEFAULT_RANGES": ".space", "PART_RANGES": ".space", "GainRange": ".space",
    "SearchSpace": ".space",
    "TuneSpec": ".spec", "load_study": ".spec", "packaged_studies": ".spec",
})

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from .run import run_tuning
    from .space import DEFAULT_RANGES, PART_RANGES, GainRange, SearchSpace
    from .spec import TuneSpec, load_study, packaged_studies
