"""Robustness campaigns: many sampled plants, every controller on each, stored and reported.

Define a campaign in TOML (:func:`load_campaign`), run it on this machine or a Dask cluster
(:func:`run_campaign`, resumable), read it back (:func:`load_results`) and report it. See
``docs/campaigns.md``.

The names below are imported on first use (as in :mod:`fxtrbf`), so that the command line,
which only lists the packaged campaigns, does not pay for scipy.stats and the executors.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..lazy import lazy_exports

__all__ = ["PARAMETERS", "CampaignInterrupted", "CampaignResults", "CampaignSpec", "Distribution",
           "Uncertainty", "campaign_path", "load_campaign", "load_results", "packaged_campaigns",
           "run_campaign", "write_report"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "CampaignInterrupted": "..executors",
    "Distribution": ".distributions",
    "campaign_path": ".load", "load_campaign": ".load", "packaged_campaigns": ".load",
    "write_report": ".report",
    "CampaignResults": ".results", "load_results": ".results",
    "run_campaign": ".run",
    "PARAMETERS": ".spec", "CampaignSpec": ".spec", "Uncertainty": ".spec",
})

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from ..executors import CampaignInterrupted
    from .distributions import Distribution
    from .load import campaign_path, load_campaign, packaged_campaigns
    from .report import write_report
    from .results import CampaignResults, load_results
    from .run import run_campaign
    from .spec import PARAMETERS, CampaignSpec, Uncertainty
