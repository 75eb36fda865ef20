"""Benchmark of `satfmu analyze`: where the time of the linear analysis goes.

Prints the wall time of
* one linearisation of the plant FMU (FMI 2.0 and 3.0; 17 states, 22 inputs,
  12 outputs: 78 derivative evaluations by central differences) and the number
  of Model Exchange evaluations per second;
* the margins of the six loop-at-a-time channels (frequency response by 6x6
  algebra on the 12-state plant) against the same on python-control's 54-state
  loops (ratio);
* the sensitivity sweeps, the Eq. 44 closed loop on the FMU (seconds of
  simulated time per wall second), the thrust-pulse check, and the whole report.

    .venv/bin/python bench/bench_analysis.py [--fmu-dir build/fmus] [--repeat 3]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from satfmu.analysis import channels as ch
from satfmu.analysis.error_bound import constant_disturbance, settle
from satfmu.analysis.plant_fmu import base_plant, fmu_path, initial_operating_point, linearize_plant, pulse_check
from satfmu.analysis.report import write_report
from satfmu.analysis.sensitivity import analyse_sensitivity
from satfmu.plant import load_parameters


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, min(times), statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    params = load_parameters()
    op = initial_operating_point(params)
    asm = ch.LoopAssumptions.from_parameters(params)
    lins = {}
    for v in (2, 3):
        path = fmu_path(v, args.fmu_dir)
        lin, best, med = timed(lambda: linearize_plant(params, op, path), args.repeat)
        lins[v] = lin
        n_eval = 1 + 2 * (len(lin.states) + len(lin.inputs))
        print(f"linearisation FMI {v}: best {best * 1e3:.1f} ms, median {med * 1e3:.1f} ms "
              f"({n_eval} evaluations, {n_eval / best:.0f} per s)")
    plant = base_plant(lins[2])
    Kp, Kd = ch.gain_matrices(params)
    mimo = ch.mimo_loops(plant, Kp, Kd, asm)
    _, fast, _ = timed(lambda: [ch.loop_margins(mimo.loop(i)) for i in range(6)], args.repeat)
    _, slow, _ = timed(lambda: [ch.loop_margins(mimo.loop_ss(i)) for i in range(6)], 1)
    print(f"six loop-at-a-time margins: {fast:.3f} s (6x6 algebra) vs {slow:.3f} s (54-state python-control "
          f"loops): ratio {slow / fast:.1f}")
    _, best, _ = timed(lambda: ch.analyse_channels(plant, params, asm), args.repeat)
    print(f"analyse_channels (six channels, five variants each): {best:.3f} s")
    _, best, _ = timed(lambda: analyse_sensitivity(params, asm, plant.inertia), args.repeat)
    print(f"sensitivity sweeps: {best:.3f} s")
    duration = 30.0
    _, best, _ = timed(lambda: settle(params, fmu_path(2, args.fmu_dir), constant_disturbance(params), duration), 1)
    print(f"PD closed loop on the FMU: {duration:g} s simulated in {best:.2f} s ({duration / best:.1f} x real time)")
    _, best, _ = timed(lambda: pulse_check(params, fmu_path(2, args.fmu_dir), lins[2]), 1)
    print(f"thrust-pulse check (20 s open loop + linear run): {best:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        _, best, _ = timed(lambda: write_report(tmp, fmu_dir=args.fmu_dir), 1)
    print(f"whole report (analysis, 4 mission times, 7 figures, HTML): {best:.1f} s")


if __name__ == "__main__":
    main()
