"""Benchmark of the pythonfmu controller FMUs' per-step cost as a master sees it: set the 16 inputs,
doStep, get every output, through fmpy's low-level FMI functions (ctypes, arrays built once).

Prints, for BaseController.fmu (FMI 2.0) and BaseController_fmi3.fmu (FMI 3.0), the per-step time of
the whole cycle and of its parts (set, doStep, get): median over --repeat runs of --steps steps each
(FF+PD, a varying measured state). With --baseline DIR (an earlier build's ``fmus/`` folder, e.g. one
built before the vectorised accessors) the same for those FMUs and the ratio baseline / now.
Nothing is asserted; goal: the cycle under 40 us.

    .venv/bin/python bench/bench_controller_fmu_io.py [--build-dir build] [--baseline DIR] [--steps 3000]
"""
from __future__ import annotations

import ctypes
import shutil
import statistics
import time
from pathlib import Path

import numpy as np

from bench_cli import bench_arguments
from satfmu.ssp.fmi import open_slave

H = 0.01
NAMES = {2: "BaseController.fmu", 3: "BaseController_fmi3.fmu"}


def base_states(n: int) -> np.ndarray:
    """Measured base states and the four wheel.ok flags (all working), one row per step."""
    t = H * np.arange(n)[:, None]
    x = np.sin(0.7 * t + np.arange(12)[None, :]) * np.r_[[1e-4] * 3, [2e-4] * 3, [1e-5] * 3, [3e-5] * 3]
    return np.hstack([x, np.ones((n, 4))])


def cycle_times(path: Path, version: int, states: np.ndarray) -> dict[str, float]:
    """Mean wall time per step (us) of set, doStep, get and the whole cycle, one run."""
    md, unzip, fmu = open_slave(path, "bench")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]   # the 12 base states, 4 wheel.ok
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    n_in, n_out = len(inputs), len(outputs)
    in_vr = (ctypes.c_uint32 * n_in)(*[vr[n] for n in inputs])
    out_vr = (ctypes.c_uint32 * n_out)(*[vr[n] for n in outputs])
    in_val = (ctypes.c_double * n_in)()
    out_val = (ctypes.c_double * n_out)()
    c = ctypes.c_void_p(fmu.component)
    if version == 2:
        set_, step_, get_ = fmu.dll.fmi2SetReal, fmu.dll.fmi2DoStep, fmu.dll.fmi2GetReal
        step_.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]

        def put():
            return set_(c, in_vr, ctypes.c_size_t(n_in), in_val)

        def step(t):
            return step_(c, t, H, 1)

        def take():
            return get_(c, out_vr, ctypes.c_size_t(n_out), out_val)
    else:
        set_, step_, get_ = fmu.dll.fmi3SetFloat64, fmu.dll.fmi3DoStep, fmu.dll.fmi3GetFloat64
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        refs = [ctypes.byref(f) for f in flags] + [ctypes.byref(last)]

        def put():
            return set_(c, in_vr, ctypes.c_size_t(n_in), in_val, ctypes.c_size_t(n_in))

        def step(t):
            return step_(c, ctypes.c_double(t), ctypes.c_double(H), ctypes.c_bool(True), *refs)

        def take():
            return get_(c, out_vr, ctypes.c_size_t(n_out), out_val, ctypes.c_size_t(n_out))
    clock = time.perf_counter
    t_set = t_step = t_get = 0.0
    for k, x in enumerate(states):
        in_val[:] = x
        t0 = clock()
        s1 = put()
        t1 = clock()
        s2 = step(k * H)
        t2 = clock()
        s3 = take()
        t3 = clock()
        t_set += t1 - t0
        t_step += t2 - t1
        t_get += t3 - t2
        if s1 or s2 or s3:
            raise RuntimeError(f"{path.name}: status {s1}, {s2}, {s3} at step {k}")
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    n = len(states)
    return {"set": 1e6 * t_set / n, "doStep": 1e6 * t_step / n, "get": 1e6 * t_get / n,
            "cycle": 1e6 * (t_set + t_step + t_get) / n, "outputs": n_out}


def measure(fmu_dir: Path, version: int, states: np.ndarray, repeat: int) -> dict[str, float]:
    runs = [cycle_times(fmu_dir / NAMES[version], version, states) for _ in range(repeat)]
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def main() -> None:
    from satfmu.fmu_src.controller_fmu.build import build
    args = bench_arguments(__doc__, build,
                           ("--baseline", dict(type=Path, default=None, metavar="DIR",
                                               help="a folder with earlier BaseController*.fmu builds to compare with")),
                           ("--steps", dict(type=int, default=3000)), ("--repeat", dict(type=int, default=3)))
    states = base_states(args.steps)
    fmu_dir = args.build_dir / "fmus"
    print(f"\nper step (us, median of {args.repeat} runs of {args.steps} steps, FF+PD): set 16 inputs + doStep "
          f"+ get all outputs, fmpy's ctypes functions with prebuilt arrays; goal cycle < 40 us")
    header = f"  {'FMU':<38} {'set':>7} {'doStep':>8} {'get':>7} {'cycle':>8}"
    print(header + ("   baseline cycle   ratio" if args.baseline else ""))
    for version in (2, 3):
        now = measure(fmu_dir, version, states, args.repeat)
        line = (f"  {NAMES[version] + ' (' + str(int(now['outputs'])) + ' outputs)':<38} {now['set']:7.1f} "
                f"{now['doStep']:8.1f} {now['get']:7.1f} {now['cycle']:8.1f}")
        if args.baseline:
            base = measure(args.baseline, version, states, args.repeat)
            line += f"   {base['cycle']:14.1f}   {base['cycle'] / now['cycle']:5.2f}x"
            line += (f"\n  {'  baseline parts':<38} {base['set']:7.1f} {base['doStep']:8.1f} {base['get']:7.1f} "
                     f"{base['cycle']:8.1f}")
        print(line)


if __name__ == "__main__":
    main()
