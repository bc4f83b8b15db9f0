"""Robustness campaigns: many sampled plants, every controller on each, stored and reported.

Define a campaign in TOML (:func:`load_campaign`), run it on this machine or a Dask cluster
(:func:`run_campaign`, resumable), read it back (:func:`load_results`) and report it. See
``docs/campaigns.md``.
"""

from ..executors import CampaignInterrupted
from .distributions import Distribution
from .load import campaign_path, load_campaign, packaged_campaigns
from .report import write_report
from .results import CampaignResults, load_results
from .run import run_campaign
from .spec import PARAMETERS, CampaignSpec, Uncertainty

__all__ = [
    "PARAMETERS",
    "CampaignInterrupted",
    "CampaignResults",
    "CampaignSpec",
    "Distribution",
    "Uncertainty",
    "campaign_path",
    "load_campaign",
    "load_results",
    "packaged_campaigns",
    "run_campaign",
    "write_report",
]
