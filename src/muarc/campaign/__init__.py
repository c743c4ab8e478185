"""Campaigns: many runs of a case over parameter grids and random draws, on Dask.

A campaign file (TOML, see :mod:`muarc.campaign.spec`) names a *case* (what
one run computes, registered by a provider: :mod:`muarc.campaign.registry`),
fixed settings, a grid and random parameters.  :func:`run_campaign` runs it
serially or on Dask (``pip install "muarc[dask]"``), writes every completed
batch to ``DIR/results.parquet`` at once (resumable), and writes
``DIR/report.html``.

Modules
-------
registry   Case, register_case, shipped campaigns, entry points
spec       TOML -> CampaignSpec (validated once, every problem listed)
distributions  random laws, seeds of draws, the usample hook
runner     run plan, batches, run_campaign
executors  serial, local Dask cluster, existing Dask scheduler
store      output folder check, manifest, Parquet dataset
report     summary tables, figures, paired comparison heat maps

Examples
--------
>>> from muarc.campaign import Case, register_case, parse_spec
>>> def line(settings, params, seed):
...     return {"y": settings["a"] * params["x"] + settings["b"]}
>>> _ = register_case(Case("doc-line", line, settings={"a": 1.0, "b": 0.0, "x": 0.0},
...                        metrics=("y",)))
>>> spec = parse_spec({"case": "doc-line", "runs": 10, "grid": {"a": [1.0, 2.0]},
...                    "random": {"x": {"normal": [0.0, 1.0]}}})
>>> spec.n_runs
20
"""

from muarc.campaign.errors import (
    CampaignError,
    CampaignFolderError,
    CampaignSpecError,
    SchedulerError,
)
from muarc.campaign.registry import (
    Case,
    get_case,
    known_cases,
    load_providers,
    register_campaigns,
    register_case,
    register_case_reference,
    shipped_campaigns,
)
from muarc.campaign.runner import CampaignResult, run_batch, run_campaign
from muarc.campaign.spec import CampaignSpec, Distribution, load_spec, parse_spec
from muarc.campaign.store import read_results

__all__ = [
    "CampaignError",
    "CampaignFolderError",
    "CampaignResult",
    "CampaignSpec",
    "CampaignSpecError",
    "Case",
    "Distribution",
    "SchedulerError",
    "get_case",
    "known_cases",
    "load_spec",
    "load_providers",
    "parse_spec",
    "read_results",
    "register_campaigns",
    "register_case",
    "register_case_reference",
    "run_batch",
    "run_campaign",
    "shipped_campaigns",
]
