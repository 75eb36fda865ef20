"""Benchmark of ``satfmu montecarlo``: speed-up of a 2-worker Dask LocalCluster over a 1-worker one.

For each cluster size it prints
* the cluster's start-up (scheduler and worker processes);
* a *cold* campaign: the first one the workers see, so each worker process also unpacks the
  package, creates its FMU instances and plans the mission (~30 ms of inverse kinematics in C);
  this is what one `satfmu montecarlo` invocation pays;
* a *warm* campaign on the same workers (another seed): instances reused with reset, i.e. the
  throughput of a long campaign;
and the speed-ups of 2 workers over 1 (goal: at least 1.6 cold, 1.8 warm on this 2-core machine).
Each campaign is the built-in one (model error, sensor noise, bias, delay, disturbances drawn per
run) with FF+PD only, on the controller FMU of --controller (default: the native one).

    .venv/bin/python bench/bench_montecarlo.py [--runs 8] [--stop 20] [--controller c|python]
                                               [--ssp build/ssp/Transposition.ssp]
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from satfmu.analysis.montecarlo import DEFAULT_CAMPAIGN, Campaign, Cluster, run_campaign
from satfmu.ssp.cases import CONTROLLERS, DEFAULT_CONTROLLER
from satfmu.ssp.run import default_ssp


def campaign_times(ssp: Path, workers: int, runs: int, stop: float, controller: str) -> dict:
    t0 = time.perf_counter()
    cluster = Cluster(None, workers)
    out = {"startup_s": time.perf_counter() - t0}
    try:
        with tempfile.TemporaryDirectory(prefix="satfmu_bench_mc_") as tmp:
            for label, seed in (("cold", 1), ("warm", 2)):
                c = Campaign.from_dict({**DEFAULT_CAMPAIGN, "runs": runs, "seed": seed, "stop": stop,
                                        "methods": ["ffpd"], "controller": controller})
                res = run_campaign(c, Path(tmp) / label, ssp=ssp, client=cluster.client, progress=False,
                                   report=False)
                if res["failed"]:
                    raise SystemExit(f"{res['failed']} runs failed: see {Path(tmp) / label / 'runs.csv'}")
                out[label] = res["elapsed_s"]
    finally:
        cluster.close()
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ssp", type=Path, default=default_ssp())
    ap.add_argument("--runs", type=int, default=8, help="runs per campaign (default 8)")
    ap.add_argument("--stop", type=float, default=20.0, help="stop time of each run in s (default 20)")
    ap.add_argument("--controller", choices=CONTROLLERS, default=DEFAULT_CONTROLLER, help="controller FMU")
    args = ap.parse_args()
    if not args.ssp.is_file():
        raise SystemExit(f"{args.ssp}: run `satfmu build` first")
    print(f"{args.runs} runs of {args.stop:g} s (h = 10 ms), FF+PD, {args.controller} controller FMU, the built-in "
          f"campaign's draws; "
          f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    times = {n: campaign_times(args.ssp, n, args.runs, args.stop, args.controller) for n in (1, 2)}
    print(f"{'workers':>8} {'start-up s':>11} {'cold campaign s':>16} {'warm campaign s':>16} {'warm s/run':>11}")
    for n, t in times.items():
        print(f"{n:>8} {t['startup_s']:>11.2f} {t['cold']:>16.2f} {t['warm']:>16.2f} {t['warm'] / args.runs:>11.3f}")
    cold = times[1]["cold"] / times[2]["cold"]
    warm = times[1]["warm"] / times[2]["warm"]
    print(f"speed-up of 2 workers over 1: cold campaign {cold:.2f} (goal >= 1.6), warm campaign {warm:.2f} "
          f"(goal >= 1.8)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
