"""Benchmark: the reference robot's plant FMU built from its URDF (general tree core, ``satfmu build --urdf``)
against the CombinedSystem plant FMU (the same core, its tree made at initialisation from the FMU's
parameter values by fmu_src/core/sattree_reference.c instead of compiled in), FMI 2.0 Co-Simulation, the
same inputs (the joints of bench_plant_fmu.py's smooth motion, mapped in the reference's q order) and the
built-in disturbance on in both, 10 ms steps.

Prints the wall-clock time per communication step of each and their ratio (tree / CombinedSystem), and
the largest difference of the base pose between the two at the end.

    .venv/bin/python bench/bench_tree_fmu.py [--build-dir build] [--seconds 10] [--repeat 3]
"""
from __future__ import annotations

import time

import numpy as np

from bench_cli import bench_arguments
from bench_plant_fmu import H, JOINTS, joint_inputs, names
from satfmu.fmu_src.plant_fmu.build import FMU_NAMES, build, build_tree
from satfmu.fmu_src.plant_fmu.tree import element_names
from satfmu.plant import load_parameters
from satfmu.plant.actuators import actuators_from_dict, actuators_dict
from satfmu.plant.robot import from_parameters
from satfmu.ssp.fmi import initialize

POSE = names("base.r", 3) + names("base.euler", 3)


def run(path, joint_names: list[str], rows: np.ndarray, disturbance: dict) -> tuple[float, np.ndarray]:
    """Seconds per step and the last base pose of one run with the joint inputs `rows` (FMI 2 Co-Simulation)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), instanceName="plant",
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    vars_ = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setBoolean([vars_["dist.builtin"]], [True])
    fmu.setReal([vars_[n] for n in disturbance], list(disturbance.values()))
    initialize(fmu, 2)
    joint_vrs, pose_vrs = [vars_[n] for n in joint_names], [vars_[n] for n in POSE]
    t0 = time.perf_counter()
    for n, row in enumerate(rows):
        fmu.setReal(joint_vrs, list(row))
        fmu.doStep(currentCommunicationPoint=n * H, communicationStepSize=H)
    dt = (time.perf_counter() - t0) / len(rows)
    pose = np.array(fmu.getReal(pose_vrs))
    fmu.terminate()
    fmu.freeInstance()
    return dt, pose


def main() -> None:
    args = bench_arguments(__doc__, build,
                           ("--seconds", dict(type=float, default=10.0, help="simulated time (default 10 s)")),
                           ("--repeat", dict(type=int, default=3, help="best of this many runs")))
    params = load_parameters()
    reference = args.build_dir / "fmus" / FMU_NAMES[2]
    robot = from_parameters(params)
    (tree, _), _ = build_tree(robot, actuators_from_dict(actuators_dict(params)), args.build_dir / "fmus" / "tree")
    joints, _ = element_names(robot)
    tree_names = [f"{j}.{k}" for k in ("q", "qd", "qdd") for j in joints]
    rows = joint_inputs(int(round(args.seconds / H)))
    d = params.disturbance   # the CombinedSystem plant's built-in disturbance, in both
    disturbance = {"dist.period": d.period} | {f"dist.{key}[{j + 1}]": float(v[j]) for key, v in (
        ("F0", d.force_d0), ("F1", d.force_d1), ("T0", d.torque_d0), ("T1", d.torque_d1)) for j in range(3)}
    best = {"CombinedSystem": np.inf, "tree": np.inf}
    for _ in range(args.repeat):
        dt_ref, pose_ref = run(reference, JOINTS, rows, disturbance)
        dt_tree, pose_tree = run(tree, tree_names, rows, disturbance)
        best["CombinedSystem"], best["tree"] = min(best["CombinedSystem"], dt_ref), min(best["tree"], dt_tree)
    for name, dt in best.items():
        print(f"{name:>15}: {dt * 1e6:8.1f} us per 10 ms step")
    print(f"ratio tree / CombinedSystem: {best['tree'] / best['CombinedSystem']:.2f}")
    print(f"largest base pose difference after {args.seconds:g} s: {np.abs(pose_tree - pose_ref).max():.2e}")


if __name__ == "__main__":
    main()
