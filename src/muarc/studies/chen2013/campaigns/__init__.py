"""Campaigns of the study: the ``paper`` case and the shipped campaign files.

Importing this module registers, with :mod:`muarc.campaign.registry`:

* the case ``paper`` by reference (:func:`~muarc.campaign.registry.register_case_reference`):
  :mod:`.paper_case`, which defines it, is imported when a campaign first
  looks the case up, so the discovery of plug-ins by a process running
  another case imports neither python-control nor the study;
* the campaign files beside this module (``muarc campaign --list``).

:data:`METRICS`, :data:`PAPER_CASE`, :func:`run_paper`, ``prepare_paper`` and
``check_paper`` are those of :mod:`.paper_case`, imported on first access (a
module ``__getattr__``).

Examples
--------
>>> from muarc.campaign import get_case
>>> import muarc.studies.chen2013.campaigns  # registers "paper"
>>> case = get_case("paper")
>>> m = case.run({**case.settings, "controller": "C2", "speed": "high", "duration": 1.0,
...               "final_window": 0.5, "start_dwell": 0.1}, {}, seed=1)
>>> sorted(m)
['L2e', 'L2u', 'c_u', 'eF', 'eM', 'eS']
"""

from __future__ import annotations

from pathlib import Path

from muarc.campaign.registry import register_campaigns, register_case_reference

__all__ = ["CAMPAIGN_DIR", "METRICS", "PAPER_CASE", "run_paper"]

#: folder of the shipped campaign files
CAMPAIGN_DIR = Path(__file__).parent

_LAZY = ("METRICS", "PAPER_CASE", "check_paper", "prepare_paper", "run_paper")


def __getattr__(name: str):
    if name in _LAZY:
        from muarc.studies.chen2013.campaigns import paper_case

        return getattr(paper_case, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


register_case_reference("paper", "muarc.studies.chen2013.campaigns.paper_case:PAPER_CASE")
register_campaigns(CAMPAIGN_DIR)
