"""Monte Carlo campaigns of the transposition co-simulation on Dask: ``satfmu montecarlo``.

The paper checks robustness on a few deterministic model-uncertainty levels only; random
measurement noise and disturbances are its future work. A campaign runs the SSP package many
times with parameters drawn at random, under one or more controllers, and reports statistics
(the campaign file for users: docs/campaign.md).

One module a concern, each importing only the ones above it:

* ``campaign.py``: what a campaign is (its schema, :class:`Spec`, :class:`Campaign`,
  :data:`DEFAULT_CAMPAIGN`, loading a JSON or TOML file);
* ``draws.py``: the campaign resolved against a package's parameters and each run's values drawn
  from the seed, reproducibly per (seed, index, name);
* ``runs.py``: the campaign's folder: ``campaign.json``, the columns and rows of ``runs.csv``,
  writing it one row at a time, reading and resuming it (:class:`Prepared`, :func:`prepare`);
* ``report.py``: ``summary.json``, ``summary.md`` and ``figures/`` from ``runs.csv`` alone;
* ``execution.py``: one run on a worker, the executors (Dask LocalCluster, an existing
  scheduler, this process), timeouts, :func:`run_campaign` and :func:`replay`;
* ``cli.py``: the ``satfmu montecarlo`` sub-command.

The names below are this package's public interface; import them from here.
"""
from __future__ import annotations

from .campaign import DEFAULT_CAMPAIGN, DISTRIBUTIONS, SEED_MAX, SENSOR_SEED, Campaign, CampaignError, Spec
from .cli import campaign_from_args
from .draws import Variable, draw_parameters, parameter_catalogue, resolve, stream_key
from .execution import Cluster, package_copy, replay, run_campaign, run_task
from .report import summarize, write_report
from .runs import HEAD, TAIL, Prepared, RunsFile, check_folder, prepare, read_description, read_runs, row_cells

__all__ = [
    "DEFAULT_CAMPAIGN", "DISTRIBUTIONS", "SEED_MAX", "SENSOR_SEED", "Campaign", "CampaignError", "Spec",
    "campaign_from_args",
    "Variable", "draw_parameters", "parameter_catalogue", "resolve", "stream_key",
    "Cluster", "package_copy", "replay", "run_campaign", "run_task",
    "summarize", "write_report",
    "HEAD", "TAIL", "Prepared", "RunsFile", "check_folder", "prepare", "read_description", "read_runs", "row_cells",
]
