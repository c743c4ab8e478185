"""``muarc campaign``: many runs of a case over grids and random draws, on Dask.

``muarc campaign CAMPAIGN --out DIR [--runs N] [--workers N] [--scheduler ADDR]
[--resume] [--quiet] [--no-report]`` runs a campaign (a TOML file or a shipped name)
and writes ``DIR/results.parquet`` (one row per run) and ``DIR/report.html``;
``muarc campaign --list`` names the shipped campaigns.
"""

from __future__ import annotations

import argparse

from muarc.cli._common import integer_at_least


def load_studies() -> None:
    """Register the cases and campaigns of installed plug-ins and of muarc's own studies.

    Entry points (group ``muarc.campaigns``) cover installed packages; the
    ``campaigns`` module of every ``muarc.studies`` package is imported too,
    so a source checkout works without reinstalling.
    """
    import importlib
    import importlib.util
    import pkgutil

    import muarc.studies
    from muarc.campaign.registry import load_providers

    load_providers()
    for info in pkgutil.iter_modules(muarc.studies.__path__, prefix="muarc.studies."):
        name = f"{info.name}.campaigns"
        if info.ispkg and importlib.util.find_spec(name) is not None:
            importlib.import_module(name)


def resolve_campaign(campaign: str):
    """The spec of a TOML file or shipped name (studies are imported only when needed)."""
    from pathlib import Path

    from muarc.campaign.errors import CampaignSpecError
    from muarc.campaign.spec import load_spec

    if Path(campaign).is_file():
        try:
            return load_spec(campaign)
        except CampaignSpecError:  # perhaps a case of a study not imported yet
            pass
    load_studies()
    return load_spec(campaign)


def _list() -> int:
    from muarc.campaign.registry import shipped_campaigns
    from muarc.campaign.spec import load_spec

    shipped = shipped_campaigns()
    if not shipped:
        print("no shipped campaigns")
        return 0
    width = max(map(len, shipped))
    for name, path in shipped.items():
        spec = load_spec(path)
        size = f"{spec.runs} x {spec.n_points} = {spec.n_runs} runs"
        print(f"{name:<{width}}  {size:<24} {spec.description}")
    return 0


def run(args: argparse.Namespace) -> int:
    from muarc.errors import MuarcInputError

    if args.list:
        load_studies()
        return _list()
    if args.campaign is None:
        raise MuarcInputError("give a CAMPAIGN (a TOML file or a shipped name) or --list")
    if args.out is None:
        raise MuarcInputError("--out DIR is required (the folder of results and report)")
    from muarc.campaign.executors import tune_malloc
    from muarc.campaign.runner import run_campaign

    tune_malloc()  # the serial runs of this process, as the workers' (see its docstring)
    spec = resolve_campaign(args.campaign)
    if args.runs is not None:
        spec = spec.with_runs(args.runs)
    res = run_campaign(
        spec,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        quiet=args.quiet,
        connect_timeout=args.connect_timeout,
        batch_size=args.batch_size,
        report=not args.no_report,
    )
    print(
        f"results: {res.results} ({res.n_done} of {res.n_runs} runs; {res.n_diverged} "
        f"diverged, {res.n_failed} failed; {res.n_computed} computed now)"
    )
    if res.report_html is not None:
        print(f"report: {res.report_html}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "campaign",
        help="run a campaign (grids and random draws of a case) serially or on Dask",
        description=(
            "Run CAMPAIGN (a TOML file or the name of a shipped campaign, see --list) and write "
            "OUT/results.parquet (one row per run, written as batches complete) and "
            "OUT/report.html. Runs go to a local Dask cluster of one worker process per core "
            "(pip install 'muarc[dask]'; without it, serially), or to --scheduler."
        ),
    )
    p.add_argument("campaign", nargs="?", metavar="CAMPAIGN", help="TOML file or shipped name")
    p.add_argument("--list", action="store_true", help="name the shipped campaigns and exit")
    p.add_argument("--out", metavar="DIR", help="output folder (empty, new, or with --resume)")
    p.add_argument(
        "--runs",
        type=int,
        metavar="N",
        help="random draws per grid point (overrides the file's runs)",
    )
    p.add_argument(
        "--workers",
        type=integer_at_least(1),
        metavar="N",
        help="worker processes of the local cluster (default: one per core; "
        "1: serially in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="an existing Dask cluster: tcp://HOST:PORT or a scheduler file (.json)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the campaign in --out: compute only the missing runs",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    p.add_argument(
        "--no-report",
        action="store_true",
        help="write OUT/results.parquet only, no report (quicker, e.g. for a batch of "
        "campaigns summarised elsewhere)",
    )
    p.add_argument(
        "--batch-size",
        type=integer_at_least(1),
        metavar="N",
        help="runs per task (default: about 8 tasks per worker, at most 250)",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds to wait for --scheduler (default %(default)s)",
    )
    p.set_defaults(func=run)
