"""``satfmu montecarlo``: the sub-command's options (:func:`register`), the campaign they describe
(:func:`campaign_from_args`), running or resuming it, rewriting its report, replaying one run."""
from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

from satfmu.ssp.cases import METHODS

from .campaign import DEFAULT_CAMPAIGN, Campaign, CampaignError
from .execution import replay, run_campaign
from .report import statistics_table, write_report
from .runs import TAIL, prepare, read_runs, row_cells


def campaign_from_args(args: argparse.Namespace) -> Campaign:
    """The campaign of ``satfmu montecarlo``'s options: the ``--campaign`` file (else the built-in
    campaign) with the options given over it, and ``--set`` / ``--params`` as fixed values of every run.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (:func:`register`).

    Returns
    -------
    Campaign
        The campaign to run.

    Raises
    ------
    CampaignError
        For a bad campaign file, option value or parameter file.
    """
    d = {}
    if args.campaign is not None:
        base = Campaign.from_file(args.campaign).to_dict()
    else:
        base = copy.deepcopy(DEFAULT_CAMPAIGN)
    for key in ("runs", "seed", "stop", "step", "master", "fmi", "controller"):
        value = getattr(args, key)
        if value is not None:
            d[key] = value
    if args.methods:
        d["methods"] = args.methods
    from satfmu.ssp.cli import parameter_values
    from satfmu.ssp.overrides import ParameterFileError

    try:
        fixed = parameter_values(args)      # --params / --set: fixed values of every run, over the campaign's
    except ParameterFileError as exc:
        raise CampaignError(str(exc)) from None
    if fixed:
        d["parameters"] = {**base.get("parameters", {}), **fixed}
    return Campaign.from_dict({**base, **d}, str(args.campaign or "campaign"))


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from satfmu.ssp.run import default_ssp

    try:
        campaign = campaign_from_args(args)
    except CampaignError as exc:
        print(f"satfmu montecarlo: {exc}", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 0:
        print(f"satfmu montecarlo: --workers {args.workers}: must be >= 0", file=sys.stderr)
        return 2
    if args.workers is not None and args.scheduler:
        print("satfmu montecarlo: --workers and --scheduler exclude each other (the cluster has its own workers)",
              file=sys.stderr)
        return 2
    ssp = args.ssp
    if ssp is None:
        from satfmu.build import ensure_built
        ensure_built()
        ssp = default_ssp()
    out = args.out
    try:
        if args.replay is not None:
            return _replay_cli(campaign, args.replay, args.methods or list(campaign.methods), ssp, out)
        if args.report_only:
            write_report(out, prepare(campaign, ssp))
            print(f"written: {out / 'summary.md'}, {out / 'summary.json'}")
            return 0
        res = run_campaign(campaign, out, ssp=ssp, workers=args.workers, scheduler=args.scheduler,
                           fresh=args.fresh, progress=not args.no_progress, run_timeout=args.run_timeout)
    except (CampaignError, FileNotFoundError) as exc:
        print(f"satfmu montecarlo: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"satfmu montecarlo: interrupted; finished runs are in {out / 'runs.csv'}; run the same command "
              f"again to resume", file=sys.stderr)
        return 130
    print(f"{res['executed']} runs executed ({res['failed']} failed), {res['skipped']} already done, "
          f"{res['elapsed_s']:.1f} s")
    if res["summary"] is not None:
        print(statistics_table(res["summary"]))
    print(f"written: {out / 'runs.csv'}, {out / 'summary.json'}, {out / 'summary.md'}, {out / 'figures'}")
    return 0


def _replay_cli(campaign: Campaign, index: int, methods: list[str], ssp, out: Path) -> int:
    recorded = {}
    if (out / "runs.csv").exists():
        recorded = {(int(r["index"]), r["method"]): r for r in read_runs(out / "runs.csv")}
    prepared = prepare(campaign, ssp)
    columns = [c for c in prepared.columns if c not in TAIL]
    same = True
    for method in methods:
        row = replay(campaign, index, method, prepared=prepared)
        cells = row_cells(row, prepared.columns)
        print(f"run {index}, {method}: {row['status']}" + (f" ({row['error']})" if row["error"] else ""))
        for c, v in zip(columns, cells):
            print(f"  {c:40s} {v}")
        if (index, method) in recorded:
            old = recorded[(index, method)]
            match = [old[c] for c in columns] == cells
            same &= match
            print(f"  matches its row in {out / 'runs.csv'}: {'yes' if match else 'NO'}")
    return 0 if same else 1


def register(sub) -> None:
    """Add ``satfmu montecarlo`` to the command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``satfmu`` (satfmu/cli.py ``COMMANDS``).
    """
    from satfmu.ssp.cli import add_controller_option, add_parameter_options, add_run_options

    p = sub.add_parser(
        "montecarlo", help="Monte Carlo campaign on Dask: random model error, sensor noise, delay, disturbances",
        description="Run the transposition co-simulation many times with parameters drawn per run from a seed "
                    "(model error per mass and inertia, sensor noise, bias and delay, disturbance amplitudes and "
                    "period; the campaign format: docs/campaign.md), under one or more controllers, "
                    "on a Dask LocalCluster (default) or an existing cluster. Streams one row per run to "
                    "<out>/runs.csv (resumable), then writes summary.json, summary.md and figures/. Run again "
                    "with the same options to resume an interrupted campaign.")
    p.add_argument("--campaign", type=Path, default=None, metavar="FILE",
                   help="campaign file (JSON or .toml); options given here override it (default: the built-in "
                        "campaign)")
    p.add_argument("--runs", type=int, default=None, metavar="N", help="number of draws (each under every method)")
    p.add_argument("--methods", nargs="+", choices=list(METHODS), default=None,
                   help="controllers (default: the campaign's; built-in: ffpd pd backstepping)")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="campaign seed (default 0)")
    add_run_options(p, unset=True)
    add_controller_option(p, default=None)
    add_parameter_options(p, "every run of the campaign (a fixed value; it replaces the campaign's entry "
                             "of that name)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="LocalCluster worker processes (default: one per core); 0 = run in this process, no Dask")
    p.add_argument("--out", type=Path, default=Path("build/montecarlo"), metavar="DIR",
                   help="output folder (default build/montecarlo)")
    p.add_argument("--ssp", type=Path, default=None, help="the SSP package (default: build it, build/ssp/Transposition.ssp)")
    p.add_argument("--fresh", action="store_true", help="discard the runs already in --out and start over")
    p.add_argument("--run-timeout", type=float, default=None, metavar="S",
                   help="wall-clock limit per run in s: a run that outruns it is recorded with status timeout "
                        "(default: none)")
    p.add_argument("--replay", type=int, default=None, metavar="INDEX",
                   help="run this index alone in this process, print its row and compare it with runs.csv")
    p.add_argument("--report-only", action="store_true", help="only rewrite summary and figures from runs.csv")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_montecarlo)
