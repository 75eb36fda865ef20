"""Benchmark of the co-simulation master on the study's SSP package.

Prints, for the 60 s FF+PD mission at h = 10 ms (6000 communication steps), for each controller
FMU (--controllers, default both: the native C FMU and the pythonfmu one):
* the wall time of the whole co-simulation with our Jacobi and Gauss-Seidel masters (best and
  median of --repeat runs; the first run also pays the controller's mission planning, later runs
  reuse the instances, reset, and the per-process plan cache);
* the time spent inside the two FMUs: their doSteps alone, and their set/get calls;
* the master's own overhead per communication step (loop time minus every FMU call), goal:
  under 10 microseconds per step, and the whole mission under 5 s; with ``--loops c python`` for
  both hot loops (master_loop.c, the default, and the Python one) and their overhead ratio;
* the same package in libcosim (the FMI 2 variant of each controller FMU, ``ffpd_c.ssd`` /
  ``ffpd.ssd``; run in a subprocess) and the ratio of our wall time to libcosim's, for the
  stepping loop and for the whole run, with the same controller FMU (goals: at most 0.2 with the
  native controller, 0.35 with the Python one).

    .venv/bin/python bench/bench_master.py [--ssp build/ssp/Transposition.ssp] [--repeat 3] [--stop 60]
                                           [--controllers c python] [--loops c python]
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
from satfmu.ssp.cases import CONTROLLERS, Case
from satfmu.ssp.master import LOOPS
from satfmu.ssp.run import default_ssp

_LIBCOSIM = """
import json, sys, time
from satfmu.ssp.libcosim import run_libcosim
t0 = time.perf_counter()
r = run_libcosim(sys.argv[1], sys.argv[4], step=float(sys.argv[2]), stop=float(sys.argv[3]),
                 record=["plant.base.r[1]"])
info = dict(r.info, total_s=time.perf_counter() - t0)
print(json.dumps(info))
"""


def ours(ssp: Path, stop: float, h: float, repeat: int, algorithm: str, controller: str,
         loop: str = "c") -> list[dict]:
    runs = []
    with Master(load_case("ffpd", ssp=ssp, controller=controller), loop=loop) as m:
        for _ in range(repeat):
            t0 = time.perf_counter()
            r = m.run(stop_time=stop, step=h, algorithm=algorithm, progress=False)
            info = dict(r.info, total_s=time.perf_counter() - t0)
            runs.append(info)
    return runs


def libcosim(ssp: Path, stop: float, h: float, controller: str) -> dict | str:
    variant = Case("ffpd").variant(2, controller)
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(ssp), repr(h), repr(stop), variant],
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
    ap.add_argument("--loops", nargs="+", choices=LOOPS, default=["c"],
                    help="the master's hot loop(s) to time: c (master_loop.c, the default) and/or python")
    args = ap.parse_args()
    if not args.ssp.is_file():
        print(f"{args.ssp}: no package; run `satfmu build` first", file=sys.stderr)
        return 2
    n = round(args.stop / args.step)
    print(f"FF+PD mission, 0 to {args.stop:g} s at h = {args.step * 1e3:g} ms ({n} steps), {args.ssp}")
    best, first, overhead = {}, {}, {}
    for controller, loop, algorithm in ((c, lp, a) for c in args.controllers for lp in args.loops
                                        for a in ("jacobi", "gauss-seidel")):
        runs = ours(args.ssp, args.stop, args.step, args.repeat, algorithm, controller, loop)
        first[controller, loop, algorithm] = runs[0]
        walls = [r["wall_time_s"] for r in runs]
        loops = [r["loop_time_s"] for r in runs]
        b = min(runs, key=lambda r: r["loop_time_s"])
        best[controller, loop, algorithm] = b
        step_s = b["fmu_step_time_s"]
        io_s = b["fmu_io_time_s"]
        overheads = [r["master_overhead_us_per_step"] for r in runs]
        overhead[controller, loop, algorithm] = min(overheads)
        print(f"\nour master, {algorithm}, {controller} controller FMU, {loop} loop ({args.repeat} runs)")
        print(f"  whole run         first {walls[0]:7.3f} s (includes mission planning {runs[0]['init_time_s']:.2f} s),"
              f" best {min(walls):7.3f} s, median {statistics.median(walls):7.3f} s")
        print(f"  stepping loop     best {min(loops):7.3f} s   = {min(loops) / n * 1e6:7.1f} us/step")
        for comp in step_s:
            print(f"  {comp:11s} doStep {step_s[comp]:7.3f} s   = {step_s[comp] / n * 1e6:7.1f} us/step;"
                  f"  set/get {io_s[comp]:6.3f} s = {io_s[comp] / n * 1e6:6.1f} us/step")
        print(f"  FMU doSteps alone {sum(step_s.values()):7.3f} s")
        print(f"  master overhead   best {min(overheads):6.1f} us/step, median {statistics.median(overheads):6.1f}"
              f" us/step (goal < 10: {'met' if min(overheads) < 10 else 'NOT met'})")
        print(f"  whole mission under 5 s: {'yes' if min(walls) < 5.0 else 'no'} (best {min(walls):.2f} s)")
    if len(args.loops) == 2:
        for controller in args.controllers:
            c, py = overhead[controller, "c", "jacobi"], overhead[controller, "python", "jacobi"]
            print(f"\nmaster overhead, {controller} controller, Jacobi: C loop {c:.2f} us/step, Python loop "
                  f"{py:.2f} us/step (Python / C = {py / c:.1f})")
    if args.no_libcosim:
        return 0
    status = 0
    for controller in args.controllers:
        lc = libcosim(args.ssp, args.stop, args.step, controller)
        print(f"\nlibcosim (same package, {Case('ffpd').variant(2, controller)}, subprocess)")
        if isinstance(lc, str):
            print(f"  {lc}")
            status = 1
            continue
        per_step = lc["loop_time_s"] / max(lc["loop_steps"], 1)
        print(f"  whole run         {lc['wall_time_s']:7.3f} s (first step with initialisation "
              f"{lc['first_step_time_s']:.2f} s, loading {lc['load_time_s']:.2f} s)")
        print(f"  stepping loop     {lc['loop_time_s']:7.3f} s   = {per_step * 1e6:7.1f} us/step")
        loop = args.loops[0]
        j = best[controller, loop, "jacobi"]
        goal = 0.2 if controller == "c" else 0.35
        ratio = j["loop_time_s"] / n / per_step
        # whole run: our first Jacobi run also plans the mission, as libcosim's single run does
        print(f"  ratio ours (Jacobi, {controller} controller, {loop} loop) / libcosim: stepping loop {ratio:.2f} "
              f"(goal <= {goal}: {'met' if ratio <= goal else 'NOT met'}), whole run with initialisation "
              f"{first[controller, loop, 'jacobi']['wall_time_s'] / lc['wall_time_s']:.2f}")
    return status


if __name__ == "__main__":
    sys.exit(main())
