"""``fxtrbf.campaign``: robustness campaigns (Monte-Carlo over the plant, paired, resumable).

The implementation is in the application layer, :mod:`fxtrbf.app.campaign`, since a campaign is
built on scenario files; this module is its public name. See ``docs/campaigns.md``.
"""

from .app.campaign import *  # noqa: F403
from .app.campaign import __all__  # noqa: F401
