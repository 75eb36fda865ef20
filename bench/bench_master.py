"""Benchmark of the co-simulation master on the study's SSP package.

Prints, for the 60 s FF+PD mission at h = 10 ms (6000 communication steps), for each controller
FMU (--controllers, default both: the native C FMU and the pythonfmu one):
* the wall time of the whole co-simulation with our Jacobi and Gauss-Seidel masters (best and
  median of --repeat runs; the first run also pays the controller's mission planning, later runs
  reuse the instances, reset, and the per-process plan cache);
* the time spent inside the two FMUs: their doSteps alone, and their set/get calls;
* the master's own overhead per communication step (loop time minus every FMU call), goal:
  under 20 microseconds per step, and the whole mission under 5 s;
* the same package in libcosim (SystemStructure.ssd: FMI 2, the native controller; run in a
  subprocess) and the ratio of our wall time to libcosim's, for the stepping loop and for the whole
  run, with the same controller FMU.

    .venv/bin/python bench/bench_master.py [--ssp build/ssp/Transposition.ssp] [--repeat 3] [--stop 60]
                                           [--controllers c python]
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from satfmu.ssp import Master, load_case
from satfmu.ssp.cases import CONTROLLERS, DEFAULT_CONTROLLER
from satfmu.ssp.run import default_ssp

_LIBCOSIM = """
import json, sys, time
from satfmu.ssp.libcosim import run_libcosim
t0 = time.perf_counter()
r = run_libcosim(sys.argv[1], "SystemStructure.ssd", step=float(sys.argv[2]), stop=float(sys.argv[3]),
                 record=["plant.base.r[1]"])
info = dict(r.info, total_s=time.perf_counter() - t0)
print(json.dumps(info))
"""


def ours(ssp: Path, stop: float, h: float, repeat: int, algorithm: str, controller: str) -> list[dict]:
    runs = []
    with Master(load_case("ffpd", ssp=ssp, controller=controller)) as m:
        for _ in range(repeat):
            t0 = time.perf_counter()
            r = m.run(stop_time=stop, step=h, algorithm=algorithm, progress=False)
            info = dict(r.info, total_s=time.perf_counter() - t0)
            runs.append(info)
    return runs


def libcosim(ssp: Path, stop: float, h: float) -> dict | str:
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(ssp), repr(h), repr(stop)],
                          capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        return f"libcosim failed (exit {proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ssp", type=Path, default=default_ssp())
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stop", type=float, default=60.0)
    ap.add_argument("--step", type=float, default=0.01)
    ap.add_argument("--no-libcosim", action="store_true")
    ap.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=list(CONTROLLERS))
    args = ap.parse_args()
    if not args.ssp.is_file():
        print(f"{args.ssp}: no package; run `satfmu build` first", file=sys.stderr)
        return 2
    n = round(args.stop / args.step)
    print(f"FF+PD mission, 0 to {args.stop:g} s at h = {args.step * 1e3:g} ms ({n} steps), {args.ssp}")
    best, first = {}, {}
    for controller, algorithm in ((c, a) for c in args.controllers for a in ("jacobi", "gauss-seidel")):
        runs = ours(args.ssp, args.stop, args.step, args.repeat, algorithm, controller)
        first[controller, algorithm] = runs[0]
        walls = [r["wall_time_s"] for r in runs]
        loops = [r["loop_time_s"] for r in runs]
        b = min(runs, key=lambda r: r["loop_time_s"])
        best[controller, algorithm] = b
        step_s = b["fmu_step_time_s"]
        io_s = b["fmu_io_time_s"]
        overheads = [r["master_overhead_us_per_step"] for r in runs]
        print(f"\nour master, {algorithm}, {controller} controller FMU ({args.repeat} runs)")
        print(f"  whole run         first {walls[0]:7.3f} s (includes mission planning {runs[0]['init_time_s']:.2f} s),"
              f" best {min(walls):7.3f} s, median {statistics.median(walls):7.3f} s")
        print(f"  stepping loop     best {min(loops):7.3f} s   = {min(loops) / n * 1e6:7.1f} us/step")
        for comp in step_s:
            print(f"  {comp:11s} doStep {step_s[comp]:7.3f} s   = {step_s[comp] / n * 1e6:7.1f} us/step;"
                  f"  set/get {io_s[comp]:6.3f} s = {io_s[comp] / n * 1e6:6.1f} us/step")
        print(f"  FMU doSteps alone {sum(step_s.values()):7.3f} s")
        print(f"  master overhead   best {min(overheads):6.1f} us/step, median {statistics.median(overheads):6.1f}"
              f" us/step (goal < 20)")
        print(f"  whole mission under 5 s: {'yes' if min(walls) < 5.0 else 'no'} (best {min(walls):.2f} s)")
    if args.no_libcosim or DEFAULT_CONTROLLER not in args.controllers:
        return 0
    lc = libcosim(args.ssp, args.stop, args.step)
    print("\nlibcosim (same package, FMI 2 variant, subprocess)")
    if isinstance(lc, str):
        print(f"  {lc}")
        return 1
    per_step = lc["loop_time_s"] / max(lc["loop_steps"], 1)
    print(f"  whole run         {lc['wall_time_s']:7.3f} s (first step with initialisation {lc['first_step_time_s']:.2f} s,"
          f" loading {lc['load_time_s']:.2f} s)")
    print(f"  stepping loop     {lc['loop_time_s']:7.3f} s   = {per_step * 1e6:7.1f} us/step")
    j = best[DEFAULT_CONTROLLER, "jacobi"]
    ours_per_step = j["loop_time_s"] / n
    # whole run: both in a fresh process-like state (our first Jacobi run also plans the mission,
    # unless the Gauss-Seidel runs came first: they do not, Jacobi runs first above)
    print(f"\nratio ours (Jacobi, {DEFAULT_CONTROLLER} controller) / libcosim: stepping loop "
          f"{ours_per_step / per_step:.2f}, whole run with initialisation "
          f"{first[DEFAULT_CONTROLLER, 'jacobi']['wall_time_s'] / lc['wall_time_s']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
