"""The URDF robot's FMUs in third-party hands (issue 16; docs/robots.md, docs/urdf-plant.md): the .ssp
package that `satfmu build --urdf` writes runs in libcosim (ssp/libcosim.py) and Ecos (ssp/ecos.py) to our
Jacobi master's traces; the tree controller FMU and the plant FMU with torque joints pass valgrind in the
plain C hosts; fmpy's rebuilds of both binaries from their sources give the same outputs."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from importer_checks import rebuilt_from_sources, relative_differences, valgrind_c_host
from plant_fmu_harness import Plant, names
from satfmu.plant.urdf import load_urdf
from satfmu.ssp.reader import read_ssp
from satfmu.ssp.run import run_system
from test_tree_controller import ACTUATORS, ROBOTS, TORQUE

H = 0.01
STOP = 3.0                      # the quintic starts at 0.5 s: 2.5 s of motion
VARIANT = "SystemStructure.ssd"  # FF+PD, FMI 2, the tree controller FMU
BASE = names("plant.base.r", 3) + names("plant.base.euler", 3)
JOINTS = ["controller.elbow.tau", "controller.wrist_roll.tau", "controller.shoulder_roll.qdd",
          "controller.wrist_yaw.q"]
RECORD = BASE + JOINTS


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The serial7 set as `satfmu build --urdf ... --quintic ... --mode elbow=torque` builds it (the
    closed-loop robot of tests/test_tree_controller.py), and our Jacobi master's run of its package."""
    from satfmu.cli import main

    folder = tmp_path_factory.mktemp("tree_exchange")
    (folder / "act.json").write_text(json.dumps(ACTUATORS))
    robot = load_urdf(ROBOTS / "serial7.urdf", {j: "torque" for j in TORQUE}, "prescribed")
    joints = [robot.joints[k].name for k in robot.independent]
    (folder / "q.json").write_text(json.dumps({"t0": 0.5, "T": 4.0, "qf": {n: 0.1 for n in joints}}))
    args = ["build", "--urdf", str(ROBOTS / "serial7.urdf"), "--actuators", str(folder / "act.json"),
            "--quintic", str(folder / "q.json"), "--out", str(folder / "fmus")]
    for j in TORQUE:
        args += ["--mode", f"{j}=torque"]
    assert main(args) == 0
    out = folder / "fmus"
    ours = run_system(read_ssp(out / "serial7.ssp", VARIANT), master="jacobi", step=H, stop=STOP, progress=False)
    return out, ours


def same_trace(time, columns, ours):
    """A third-party Jacobi run against ours: same scheme, same FMUs, same step, so only round-off
    separates them. Measured (libcosim): <= 4.2e-13 of each base column's size, 2.6e-14 on the joint
    torques -- not bit-equal, and largest on the base, whose small deviation (~1e-5 m) is the difference
    of the arm's reaction and the feedforward that cancels it. 1e-9 of the column's size, as
    test_ecos.py's same_base_trace: three orders above that round-off, seven below the difference
    Gauss-Seidel makes (8e-3 to 0.15 of the size), so another coupling would fail it."""
    np.testing.assert_allclose(time, ours.time, rtol=0, atol=1e-12)
    reference = np.column_stack([ours[n] for n in RECORD])
    assert np.all(np.abs(reference).max(axis=0) > 0)          # every column moved
    worst = relative_differences(columns, reference)
    print("largest relative difference to our Jacobi master:", worst.max())
    assert worst.max() <= 1e-9


def test_libcosim_runs_the_package_to_our_jacobi_trace(built):
    pytest.importorskip("libcosimpy")
    from satfmu.ssp.libcosim import run_libcosim

    fmus, ours = built
    r = run_libcosim(fmus / "serial7.ssp", VARIANT, step=H, stop=STOP, record=RECORD)
    same_trace(r.time, np.column_stack([r[n] for n in RECORD]), ours)


_ECOS = """
import json, sys
import numpy as np
from satfmu.ssp.ecos import EcosError, ecos_version, run_ecos
a = json.loads(sys.argv[1])
try:
    ecos_version()
except EcosError as err:
    print(err)
    sys.exit(4)
r = run_ecos(a["ssp"], a["variant"], step=a["step"], stop=a["stop"], record=a["record"])
np.savez(a["out"], time=r.time, data=np.column_stack([r[n] for n in a["record"]]))
print(json.dumps(r.info))
"""


def test_ecos_runs_the_package_to_our_jacobi_trace(built, tmp_path):
    """In a subprocess, as test_ecos.py runs Ecos (an exception inside an Ecos step aborts the process)."""
    fmus, ours = built
    out = tmp_path / "ecos.npz"
    proc = subprocess.run([sys.executable, "-c", _ECOS, json.dumps(
        {"ssp": str(fmus / "serial7.ssp"), "variant": VARIANT, "step": H, "stop": STOP, "record": RECORD,
         "out": str(out)})], capture_output=True, text=True, timeout=300)
    if proc.returncode == 4:
        pytest.skip(proc.stdout.strip())
    assert proc.returncode == 0, proc.stderr[-4000:]
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    # Ecos applied the package's parameter sets, with no warning
    assert info["completed"] and info["ecos_warnings"] == [] and info["parameter_sets_not_applied"] == []
    saved = np.load(out)
    same_trace(saved["time"], saved["data"], ours)


def test_valgrind_finds_nothing_in_the_tree_plant_with_torque_joints(built, tmp_path):
    """The plant driver's arm input is elbow.tau here (a torque joint), so the torque path is exercised."""
    fmu = built[0] / "serial7.fmu"
    p = Plant(fmu, initialize=False)
    vr = {n: str(p.vars[n].valueReference)
          for n in ("thruster.F[1]", "elbow.tau", "base.r[1]", "solver.h", "wheel.fail_time[1]")}
    n_states = p.md.numberOfContinuousStates
    p.free()
    stderr = valgrind_c_host("plant_fmu_driver.c", fmu, tmp_path,
                             [vr["thruster.F[1]"], vr["elbow.tau"], vr["base.r[1]"], vr["solver.h"], "200",
                              vr["wheel.fail_time[1]"], str(n_states)], timeout=300)
    assert 'input "thruster.F[1]" = nan is not a finite number' in stderr


def test_valgrind_finds_nothing_in_the_tree_controller(built, tmp_path):
    fmu = built[0] / "serial7_controller.fmu"
    c = Plant(fmu, name="controller", initialize=False)
    vr = {n: str(c.vars[n].valueReference) for n in ("method", "base.r[1]", "thruster.F[1]")}
    # the driver reads 12 contiguous base inputs and the thrusts as contiguous outputs
    assert [c.vars[n].valueReference for n in BASE_INPUTS] == list(range(int(vr["base.r[1]"]),
                                                                          int(vr["base.r[1]"]) + 12))
    n_thrusters = len(ACTUATORS["thrusters"])
    c.free()
    stderr = valgrind_c_host("controller_c_fmu_driver.c", fmu, tmp_path,
                             [vr["method"], "-", "-", vr["base.r[1]"], vr["thruster.F[1]"], "100",
                              str(n_thrusters)], timeout=300)
    assert "method = 7: unknown control law" in stderr
    assert 'input "base.r[1]" = nan is not a finite number' in stderr


BASE_INPUTS = names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
CONTROLLER_OUTPUTS = (["elbow.tau", "wrist_roll.tau", "shoulder_roll.qdd", "wrist_yaw.q"]
                      + names("thruster.F", 6) + names("wheel.tau", 3) + names("cmd.F", 3) + names("ff.T", 3))


def controller_rows(fmu, xs) -> np.ndarray:
    """The tree controller's outputs after a step from each row of ``xs`` (base state, then the torque
    joints' q and qd)."""
    c = Plant(fmu, name="controller")
    inputs = BASE_INPUTS + [f"{j}.{s}" for j in TORQUE for s in ("q", "qd")]
    rows = []
    for x in xs:
        c.set(dict(zip(inputs, x)))
        c.step(H)
        rows.append(c.get(CONTROLLER_OUTPUTS))
    c.free()
    return np.array(rows)


def test_fmpy_rebuilds_the_tree_controller_from_its_sources(built, tmp_path):
    """Over the quintic's start (t = 0.5 s to 1.5 s) with a varying measured state: the rebuilt binary
    compiles the same sources with the same compiler, so the outputs agree to round-off (1e-12 of each
    output's size, as for the reference controller in test_controller_c_fmu.py)."""
    fmu = built[0] / "serial7_controller.fmu"
    unzipped = rebuilt_from_sources(fmu, tmp_path, "serial7_controller")
    t = H * np.arange(150)[:, None]
    s = np.sin(0.7 * t + np.arange(16))
    xs = np.hstack([1e-4 * s[:, :3], 2e-4 * s[:, 3:6], 1e-5 * s[:, 6:9], 3e-5 * s[:, 9:12], 1e-2 * s[:, 12:]])
    original, rebuilt = controller_rows(fmu, xs), controller_rows(unzipped, xs)
    assert np.abs(original[:, 0]).max() > 1.0                 # the elbow's torque did act
    assert relative_differences(rebuilt, original).max() <= 1e-12


def test_fmpy_rebuilds_the_tree_plant_from_its_sources(built, tmp_path):
    """Plant with thrust, a torque joint driven and a prescribed joint moving: the rebuilt binary gives
    the same outputs to round-off (1e-12 of each output's size, as in test_plant_fmu_importers.py)."""
    from plant_fmu_harness import cs_rows

    fmu = built[0] / "serial7.fmu"
    start = {"thruster.F[1]": 1.2, "elbow.tau": 0.8, "shoulder_roll.qdd": 0.01, "wheel.tau[2]": 0.3}
    outputs = names("base.r", 3) + names("base.euler", 3) + names("base.w", 3) + ["elbow.q", "wrist_roll.qd"]
    unzipped = rebuilt_from_sources(fmu, tmp_path, "serial7")
    original, rebuilt = cs_rows(fmu, start, outputs, 50, H), cs_rows(unzipped, start, outputs, 50, H)
    assert np.abs(original[-1, outputs.index("elbow.q")]) > 1e-4    # the torque joint moved
    assert relative_differences(rebuilt, original).max() <= 1e-12
