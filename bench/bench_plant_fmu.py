"""Benchmark of the CombinedSystem plant FMU (FMI 2.0 and 3.0 Co-Simulation, Model Exchange).

Prints, for the 60 s mission length at the communication step h = 10 ms and
the plant's default integration (solver.method, solver.rtol, solver.atol; see
bench/bench_work_precision.py for the other methods):
* simulated seconds per wall-clock second with the importer's work of a real
  master: all 51 joint inputs set and 25 outputs read at every step (through
  fmpy's low-level fmi2*/fmi3* functions with prebuilt ctypes arrays);
* the same with doStep alone, the cost per communication step and the derivative
  evaluations (base forward dynamics) per step (the plant's solver.evaluations);
* one Model Exchange derivative evaluation (fmi2GetDerivatives);
* with ``--against DIR``: the same Co-Simulation cases for the FMUs of DIR (a folder holding
  CombinedSystem.fmu and CombinedSystem_fmi3.fmu, e.g. copied from a build of an earlier commit; not
  rebuilt), run in turn with this build's (the machine's other load hits both alike), best of
  ``--repeat``, and the ratio this / DIR.

The joint inputs follow a smooth motion of a few degrees (periods 5-12 s); the
plant's cost does not depend on the trajectory.

    .venv/bin/python bench/bench_plant_fmu.py [--build-dir build] [--seconds 60] [--repeat 3] [--against DIR]
"""
from __future__ import annotations

import ctypes
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

from bench_cli import bench_arguments
from satfmu.fmu_src.plant_fmu.build import FMU_NAMES, build
from satfmu.fmu_src.plant_fmu.variables import SOLVER_ATOL_DEFAULT, SOLVER_METHOD_DEFAULT, SOLVER_RTOL_DEFAULT
from satfmu.plant import load_parameters
from satfmu.ssp.fmi import initialize, open_slave

H = 0.01


def names(prefix, n):
    return [f"{prefix}[{i}]" for i in range(1, n + 1)]


JOINTS = (names("armA.q", 7) + names("armB.q", 10) + names("armA.qd", 7) + names("armB.qd", 10)
          + names("armA.qdd", 7) + names("armB.qdd", 10))
OUTPUTS = (names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
           + names("target.r", 3) + names("target.euler", 3) + names("reaction.F", 3) + names("wheel.speed", 4))


def joint_inputs(n_steps: int) -> np.ndarray:
    """(n_steps, 51) joint inputs, continuously differentiable as the plant extrapolates them."""
    p = load_parameters()
    q = np.concatenate([p.mission.arm_a_initial, p.mission.arm_b_initial])
    qd = np.zeros(17)
    amp = np.radians(np.r_[3, 4, 2, 5, 3, 4, 2, [2.0] * 10])
    om = 2 * np.pi / np.linspace(5, 12, 17)
    rows = np.empty((n_steps, 51))
    for n in range(n_steps):
        qdd = amp * om ** 2 * np.cos(om * n * H)
        rows[n] = np.concatenate([q, qd, qdd])
        q, qd = q + qd * H + 0.5 * qdd * H * H, qd + qdd * H
    return rows


def run_cs(path: Path, version: int, n_steps: int, inputs: np.ndarray | None) -> tuple[float, float]:
    """Wall time of n_steps communication steps (inputs None: doStep only) and the derivative evaluations."""
    md, _, fmu = open_slave(path, "bench")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    c = fmu.component
    in_vr = (ctypes.c_uint32 * 51)(*[vr[n] for n in JOINTS])
    out_vr = (ctypes.c_uint32 * len(OUTPUTS))(*[vr[n] for n in OUTPUTS])
    in_val = (ctypes.c_double * 51)()
    out_val = (ctypes.c_double * len(OUTPUTS))()
    n_out = len(OUTPUTS)
    if version == 2:
        set_, get_ = fmu.fmi2SetReal, fmu.fmi2GetReal
        step = lambda t: fmu.fmi2DoStep(c, t, H, 1)  # noqa: E731
    else:
        set_, get_ = fmu.fmi3SetFloat64, fmu.fmi3GetFloat64
        b1, b2, b3, last = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()
        step = lambda t: fmu.fmi3DoStep(c, t, H, True, ctypes.byref(b1), ctypes.byref(b2),  # noqa: E731
                                        ctypes.byref(b3), ctypes.byref(last))
    t0 = time.perf_counter()
    for n in range(n_steps):
        if inputs is not None:
            in_val[:] = inputs[n]
            if version == 2:
                set_(c, in_vr, 51, in_val)
            else:
                set_(c, in_vr, 51, in_val, 51)
        step(n * H)
        if inputs is not None:
            if version == 2:
                get_(c, out_vr, n_out, out_val)
            else:
                get_(c, out_vr, n_out, out_val, n_out)
    wall = time.perf_counter() - t0
    (evaluations,) = (fmu.getReal if version == 2 else fmu.getFloat64)([vr["solver.evaluations"]])
    fmu.terminate()
    fmu.freeInstance()
    return wall, evaluations


def derivative_call(path: Path, n_calls: int = 20000) -> float:
    md = read_model_description(str(path))
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="bench-me")
    fmu.instantiate()
    initialize(fmu, 2)
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    dx = (ctypes.c_double * 17)()
    call, c = fmu.fmi2GetDerivatives, fmu.component
    t0 = time.perf_counter()
    for _ in range(n_calls):
        call(c, dx, 17)
    wall = time.perf_counter() - t0
    fmu.terminate()
    fmu.freeInstance()
    return wall / n_calls


def main() -> None:
    args = bench_arguments(__doc__, build,
                           ("--seconds", dict(type=float, default=60.0, help="simulated time (default: the 60 s mission)")),
                           ("--repeat", dict(type=int, default=3, help="best of this many runs")),
                           ("--against", dict(type=Path, default=None,
                                              help="a folder of other plant FMUs to compare with, in turn")))
    n_steps = round(args.seconds / H)
    inputs = joint_inputs(n_steps)
    print(f"\n{args.seconds:g} s simulated, h = {H * 1e3:g} ms ({n_steps} steps), default integration "
          f"(solver.method {SOLVER_METHOD_DEFAULT}, rtol {SOLVER_RTOL_DEFAULT:g}, atol {SOLVER_ATOL_DEFAULT:g}), "
          f"best of {args.repeat}")
    print(f"{'FMU':<28} {'case':<34} {'wall (s)':>9} {'sim-s / wall-s':>15} {'us / step':>10} {'evals / step':>13}")
    for version in (2, 3):
        path = args.build_dir / "fmus" / FMU_NAMES[version]
        for label, data in (("51 inputs set + 25 outputs read", inputs), ("doStep only", None)):
            wall, evaluations = min(run_cs(path, version, n_steps, data) for _ in range(args.repeat))
            print(f"{path.name:<28} {label:<34} {wall:9.3f} {args.seconds / wall:15.1f} "
                  f"{1e6 * wall / n_steps:10.2f} {evaluations / n_steps:13.2f}")
    d = min(derivative_call(args.build_dir / "fmus" / FMU_NAMES[2]) for _ in range(args.repeat))
    print(f"\nModel Exchange: one fmi2GetDerivatives call (through ctypes) {d * 1e6:.2f} us")
    if args.against is not None:
        compare(args.build_dir / "fmus", args.against, n_steps, inputs, args.repeat)


def compare(ours: Path, other: Path, n_steps: int, inputs: np.ndarray, repeat: int) -> None:
    """Print this build's and `other`'s us per step and their ratio, each case run in turn with both."""
    print(f"\nagainst {other} (in turn, best of {repeat}):")
    for version in (2, 3):
        for label, data in (("51 inputs set + 25 outputs read", inputs), ("doStep only", None)):
            best = {ours: np.inf, other: np.inf}
            for _ in range(repeat):
                for folder in best:
                    best[folder] = min(best[folder], run_cs(folder / FMU_NAMES[version], version, n_steps, data)[0])
            a, b = (1e6 * best[f] / n_steps for f in (ours, other))
            print(f"FMI {version}  {label:<34} {a:8.2f} us / step against {b:8.2f}: ratio {a / b:.3f}")


if __name__ == "__main__":
    main()
