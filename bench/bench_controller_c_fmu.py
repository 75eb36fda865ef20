"""Benchmark of the native controller FMUs BaseControllerC.fmu (FMI 2.0) and BaseControllerC_fmi3.fmu
(FMI 3.0), FF+PD (the Newton-Euler feedforward included), over the 60 s mission at h = 10 ms.

Prints, per FMI version,
* initialisation: instantiate to the end of exitInitializationMode (satctl_init and the C plan of
  the mission);
* one control step as an importer does it: the 16 inputs set, doStep, the 79 outputs read, through
  fmpy's low-level fmi2SetReal / fmi2DoStep / fmi2GetReal (fmi3SetFloat64 / fmi3DoStep /
  fmi3GetFloat64) with prebuilt ctypes arrays; goal: at most 10 us;
* the same through the bare ctypes function pointers (without fmpy's call wrapper), and doStep alone;
and, for comparison, one step of the same C numerics through the binding (NativeController.step_x).
Times per step are the median and the best of --repeat runs of the whole mission.

    .venv/bin/python bench/bench_controller_c_fmu.py [--build-dir build] [--repeat 5] [--steps 6000]
"""
from __future__ import annotations

import ctypes
import statistics
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from bench_cli import bench_arguments
from bench_controller import H, INPUTS, OUTPUTS, base_state   # the same mission inputs as bench_controller
from satfmu.controller.ccontroller import NativeController
from satfmu.controller.settings import ControllerSettings
from satfmu.fmu_src.controller_c_fmu.build import FMU_NAMES, build
from satfmu.ssp.fmi import initialize


class Instance:
    """One initialised instance and the three calls of a step, as fmpy's methods and as bare pointers."""

    def __init__(self, path: Path, version: int):
        md = read_model_description(str(path))
        self.version = version
        self.fmu = (FMU2Slave if version == 2 else FMU3Slave)(
            guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bench")
        vr = {v.name: v.valueReference for v in md.modelVariables}
        t0 = time.perf_counter()
        self.fmu.instantiate()
        initialize(self.fmu, version)
        self.init_time = time.perf_counter() - t0
        self.c = self.fmu.component
        self.in_vr = (ctypes.c_uint32 * len(INPUTS))(*[vr[n] for n in INPUTS])
        self.out_vr = (ctypes.c_uint32 * len(OUTPUTS))(*[vr[n] for n in OUTPUTS])
        self.in_val = (ctypes.c_double * len(INPUTS))()
        self.out_val = (ctypes.c_double * len(OUTPUTS))()
        self.flags = [ctypes.c_bool() for _ in range(3)]
        self.last = ctypes.c_double()

    def loop(self, states: np.ndarray, bare: bool, io: bool) -> float:
        """Wall time of one step per row of states from t = 0 (io False: doStep only)."""
        c, fmu, n_in, n_out = self.c, self.fmu, len(INPUTS), len(OUTPUTS)
        in_vr, out_vr, in_val, out_val = self.in_vr, self.out_vr, self.in_val, self.out_val
        prefix = "fmi2" if self.version == 2 else "fmi3"
        names = ("SetReal", "DoStep", "GetReal") if self.version == 2 else ("SetFloat64", "DoStep", "GetFloat64")
        set_, step_, get_ = (fmu._functions[prefix + n] if bare else getattr(fmu, prefix + n) for n in names)
        if self.version == 2:
            def one(t):
                if io:
                    set_(c, in_vr, n_in, in_val)
                step_(c, t, H, 1)
                if io:
                    get_(c, out_vr, n_out, out_val)
        else:
            b1, b2, b3 = (ctypes.byref(f) for f in self.flags)
            last = ctypes.byref(self.last)

            def one(t):
                if io:
                    set_(c, in_vr, n_in, in_val, n_in)
                step_(c, t, H, True, b1, b2, b3, last)
                if io:
                    get_(c, out_vr, n_out, out_val, n_out)
        rows = [list(x) for x in states]
        t0 = time.perf_counter()
        for n, x in enumerate(rows):
            in_val[:] = x
            one(n * H)
        return time.perf_counter() - t0

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


#: (label, bare ctypes pointers instead of fmpy's methods, inputs and outputs too)
FIGURES = (("fmpy low-level: 16 inputs set, doStep, 79 outputs read", False, True),
           ("bare ctypes pointers: 16 inputs set, doStep, 79 outputs read", True, True),
           ("bare ctypes pointers: doStep only", True, False))


def native_step(states: np.ndarray) -> float:
    c = NativeController(ControllerSettings.from_parameters())
    c.initialize()
    x = np.zeros(states.shape[1])
    t0 = time.perf_counter()
    for n, row in enumerate(states):
        x[:] = row
        c.step_x(n * H, x)
    return time.perf_counter() - t0


def us(times: list[float], n: int) -> str:
    return f"{1e6 * statistics.median(times) / n:8.2f} {1e6 * min(times) / n:8.2f}"


def main() -> None:
    args = bench_arguments(__doc__, build,
                           ("--repeat", dict(type=int, default=5, help="runs of the whole mission per figure")),
                           ("--steps", dict(type=int, default=6000, help="steps per run (6000: the 60 s mission)")))
    states = base_state(args.steps)
    n = args.steps
    print(f"\n{n} steps of h = {H * 1e3:g} ms per run, {args.repeat} runs; FF+PD; times per step in us "
          f"(median, best); goal of the importer's step: <= 10 us")
    print(f"{'FMU':<26} {'what':<58} {'median':>8} {'best':>8}")
    for version in (2, 3):
        name = FMU_NAMES[version]
        inits = []
        for label, bare, io in FIGURES:
            times = []
            for _ in range(args.repeat):          # each run a fresh instance, from t = 0
                inst = Instance(args.build_dir / "fmus" / name, version)
                inits.append(inst.init_time)
                times.append(inst.loop(states, bare, io))
                inst.free()
            print(f"{name:<26} {label:<58} {us(times, n)}")
        print(f"{name:<26} {'instantiate + initialisation (satctl_init, C plan), ms':<58} "
              f"{1e3 * statistics.median(inits):8.1f} {1e3 * min(inits):8.1f}")
    times = [native_step(states) for _ in range(args.repeat)]
    print(f"{'(binding)':<26} {'NativeController.step_x: the same C step through ctypes':<58} {us(times, n)}")


if __name__ == "__main__":
    main()
