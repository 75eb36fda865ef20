"""Benchmark of the BaseController: planning at initialisation and the cost of one control step.

Prints
* the planning time of the 60 s mission (inverse kinematics of both arms at every
  10 ms sample, warm-started, on the C core's kinematics; then central
  differences), cold (plan cache emptied), best and median of --repeat runs;
  goal: under 2 s;
* one control step in Python (BaseController.step) for FF+PD, PD and Backstepping;
* the same in C (controller/ccontroller.py NativeController on fmu_src/core/satctl.c): planning of
  the 60 s mission (goal: under 50 ms) and one step through ``step_x`` (goal: under 8 us), each with
  its ratio to the Python time;
* the controller FMU's wall time per doStep (FMI 2.0 and 3.0) with FF+PD, through
  ctypes with prebuilt arrays, at communication points along the mission, and the
  full importer cycle per step (16 inputs set, doStep, 79 outputs read);
  goal: doStep under 100 microseconds, Newton-Euler feedforward included.

    .venv/bin/python bench/bench_controller.py [--build-dir build] [--repeat 3] [--steps 6000] [--no-fmu]
"""
from __future__ import annotations

import ctypes
import statistics
import time
from pathlib import Path

import numpy as np

from bench_cli import bench_parser, build_fmus
from satfmu.controller import base_controller as bc
from satfmu.controller.ccontroller import NativeController
from satfmu.fmu_src.controller_fmu.build import FMU_NAMES, build
from satfmu.fmu_src.controller_fmu.variables import VARIABLES
from satfmu.ssp.fmi import open_slave

H = 0.01
INPUTS = [v.name for v in VARIABLES if v.causality == "input"]
OUTPUTS = [v.name for v in VARIABLES if v.causality == "output"]


def base_state(n_steps: int) -> np.ndarray:
    """(n_steps, 16) controller inputs: measured base states of plausible size (sub-mm, sub-mrad),
    varying smoothly, then the four wheel.ok flags (all wheels working)."""
    t = H * np.arange(n_steps)[:, None]
    s = np.sin(0.7 * t + np.arange(12)[None, :])
    x = s * np.r_[[1e-4] * 3, [2e-4] * 3, [1e-5] * 3, [3e-5] * 3]
    return np.hstack([x, np.ones((n_steps, len(INPUTS) - 12))])


def planning_time(repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        bc._PLAN_CACHE.clear()
        c = bc.BaseController(bc.ControllerSettings.from_parameters())
        t0 = time.perf_counter()
        c.initialize()
        times.append(time.perf_counter() - t0)
    return times


def python_step(method: int, states: np.ndarray) -> float:
    c = bc.BaseController(bc.ControllerSettings.from_parameters(method=method))
    c.initialize()
    t0 = time.perf_counter()
    for n, x in enumerate(states):
        c.step(n * H, x[0:3], x[3:6], x[6:9], x[9:12])
    return (time.perf_counter() - t0) / len(states)


def native_planning_time(repeat: int) -> list[float]:
    """NativeController.initialize (C plan, then central differences and the target in numpy)."""
    times = []
    for _ in range(repeat):
        c = NativeController(bc.ControllerSettings.from_parameters())
        t0 = time.perf_counter()
        c.initialize()
        times.append(time.perf_counter() - t0)
    return times


def native_step(method: int, states: np.ndarray, repeat: int = 3, **settings) -> float:
    """Mean time of NativeController.step_x over the states (one input array, as an FMU passes it);
    the best of ``repeat`` passes."""
    c = NativeController(bc.ControllerSettings.from_parameters(method=method, **settings))
    c.initialize()
    x = np.empty(states.shape[1])
    rows = [np.ascontiguousarray(r) for r in states]
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for n, row in enumerate(rows):
            x[:] = row
            c.step_x(n * H, x)
        best = min(best, (time.perf_counter() - t0) / len(rows))
    # the copy into x is the caller's: time it alone and take it off
    t0 = time.perf_counter()
    for row in rows:
        x[:] = row
    return best - (time.perf_counter() - t0) / len(rows)


def fmu_steps(path: Path, version: int, states: np.ndarray) -> tuple[list[float], float]:
    """Per-call wall times of doStep, and the mean time of a full set-step-get cycle."""
    md, _, fmu = open_slave(path, "bench")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    c = fmu.component
    n_in, n_out = len(INPUTS), len(OUTPUTS)
    in_vr = (ctypes.c_uint32 * n_in)(*[vr[n] for n in INPUTS])
    out_vr = (ctypes.c_uint32 * n_out)(*[vr[n] for n in OUTPUTS])
    in_val = (ctypes.c_double * n_in)()
    out_val = (ctypes.c_double * n_out)()
    if version == 2:
        do_step = fmu.dll.fmi2DoStep
        do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        do_step.restype = ctypes.c_int
        set_, get_ = fmu.dll.fmi2SetReal, fmu.dll.fmi2GetReal

        def step(t):
            return do_step(c, t, H, 1)

        def put():
            set_(ctypes.c_void_p(c), in_vr, ctypes.c_size_t(n_in), in_val)

        def take():
            get_(ctypes.c_void_p(c), out_vr, ctypes.c_size_t(n_out), out_val)
    else:
        do_step = fmu.dll.fmi3DoStep
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        set_, get_ = fmu.dll.fmi3SetFloat64, fmu.dll.fmi3GetFloat64

        def step(t):
            return do_step(ctypes.c_void_p(c), ctypes.c_double(t), ctypes.c_double(H), ctypes.c_bool(True),
                           *(ctypes.byref(f) for f in flags), ctypes.byref(last))

        def put():
            set_(ctypes.c_void_p(c), in_vr, ctypes.c_size_t(n_in), in_val, ctypes.c_size_t(n_in))

        def take():
            get_(ctypes.c_void_p(c), out_vr, ctypes.c_size_t(n_out), out_val, ctypes.c_size_t(n_out))
    per_call = []
    cycle_total = 0.0
    for n, x in enumerate(states):
        in_val[:] = x
        c0 = time.perf_counter()
        put()
        t0 = time.perf_counter()
        status = step(n * H)
        t1 = time.perf_counter()
        take()
        cycle_total += time.perf_counter() - c0
        per_call.append(t1 - t0)
        if status != 0:
            raise RuntimeError(f"doStep at t = {n * H:g} s returned status {status}")
    fmu.terminate()
    fmu.freeInstance()
    return per_call, cycle_total / len(states)


def main() -> None:
    ap = bench_parser(__doc__)
    ap.add_argument("--repeat", type=int, default=3, help="planning runs (best and median are printed)")
    ap.add_argument("--steps", type=int, default=6000, help="control steps timed (default: the 60 s mission)")
    ap.add_argument("--no-fmu", action="store_true", help="skip building and timing the controller FMUs")
    args = ap.parse_args()

    plans = planning_time(args.repeat)
    plan = bc.BaseController(bc.ControllerSettings.from_parameters()).initialize()
    print(f"planning of the {plan.mission.tf:g} s mission ({len(plan.t)} samples, both arms, "
          f"{plan.ik_iterations / len(plan.t):.2f} IK iterations per sample):")
    print(f"  best {min(plans):.3f} s, median {statistics.median(plans):.3f} s of {args.repeat} "
          f"(goal < 2 s: {'met' if min(plans) < 2.0 else 'NOT met'})")

    states = base_state(args.steps)
    print(f"\none control step in Python (BaseController.step), mean of {args.steps}:")
    py_steps = {}
    for method, name in ((1, "FF+PD"), (2, "PD"), (3, "Backstepping")):
        py_steps[method] = python_step(method, states)
        print(f"  {name:<13} {1e6 * py_steps[method]:8.1f} us")

    native_plans = native_planning_time(max(args.repeat, 5))
    print("\nC controller (NativeController, fmu_src/core/satctl.c):")
    print(f"  planning of the {plan.mission.tf:g} s mission: best {1e3 * min(native_plans):.1f} ms, median "
          f"{1e3 * statistics.median(native_plans):.1f} ms of {len(native_plans)} "
          f"(goal < 50 ms: {'met' if min(native_plans) < 0.05 else 'NOT met'}); "
          f"Python / C = {min(plans) / min(native_plans):.0f}")
    print(f"  one step, step_x, mean of {args.steps} (best of 3 passes), goal < 8 us:")
    for method, name in ((1, "FF+PD"), (2, "PD"), (3, "Backstepping")):
        t = native_step(method, states)
        print(f"    {name:<13} {1e6 * t:8.2f} us   Python / C = {py_steps[method] / t:5.1f}"
              f"   {'met' if t < 8e-6 else 'NOT met'}")
    planned = native_step(1, states)
    print("  FF+PD variants, step_x (ratio to the planned FF+PD step):")
    for label, extra in (("compensated arm tracking", dict(arm_tracking=1)),
                         ("estimated base acceleration", dict(ff_base_accel=1))):
        t = native_step(1, states, **extra)
        print(f"    {label:<28} {1e6 * t:8.2f} us   x {t / planned:5.1f}")
    if args.no_fmu:
        return

    build_fmus(build, args.build_dir)
    print(f"\ncontroller FMU, FF+PD, {args.steps} steps of h = {H * 1e3:g} ms:")
    print(f"  {'FMU':<26} {'doStep mean':>12} {'median':>9} {'p99':>9} {'set+step+get':>13}   goal doStep < 100 us")
    for version in (2, 3):
        path = args.build_dir / "fmus" / FMU_NAMES[version]
        per_call, cycle = fmu_steps(path, version, states)
        us = 1e6 * np.array(per_call)
        mean = us.mean()
        print(f"  {path.name:<26} {mean:10.1f}us {np.median(us):7.1f}us {np.percentile(us, 99):7.1f}us "
              f"{1e6 * cycle:11.1f}us   {'met' if mean < 100 else 'NOT met'}"
              f" (doStep / Python step = {mean / (1e6 * python_step(1, states[:1000])):.2f})")


if __name__ == "__main__":
    main()
