"""The plant FMUs of URDF robots (``satfmu build --urdf``, fmu_src/plant_fmu/tree.py): built once for the three
test robots and the reference robot written as URDF, they pass fmpy's validation, conserve momentum without
actuation, give the tree core's accelerations, run alike in fmpy (CS and ME) and libcosim, and the reference
robot's equals the CombinedSystem plant FMU."""
from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from importer_checks import libcosim_run, relative_differences
from plant_fmu_harness import Plant, cs_rows, names
from satfmu.fmu_src.plant_fmu.build import build_tree
from satfmu.fmu_src.plant_fmu.tree import TreeBuildError, element_names, fmi_name, tree_spec
from satfmu.plant import ParameterError, load_parameters
from satfmu.plant.actuators import Actuators, actuators_from_dict, load_actuators, write_actuators
from satfmu.plant.ctree import TreeDynamics
from satfmu.plant.robot import from_parameters
from satfmu.plant.rotations import euler_xyz_to_matrix, euler_zyx_to_matrix, quat_to_matrix
from satfmu.plant.urdf import load_urdf, write_urdf

ROBOTS = Path(__file__).with_name("robots")
H = 0.01
#: branched: two thrusters and a spinning wheel, idle (momentum is still conserved, the wheel's spin included)
BRANCHED_ACTUATORS = {"thrusters": [{"r": [0.3, 0.0, 0.2], "u": [0, 1, 0], "Fmax": 2.0},
                                    {"r": [-0.3, 0.1, 0.0], "u": [0, 0, 1], "Fmax": 2.0}],
                      "wheels": [{"axis": [0, 0, 1], "J": 0.05, "tau_max": 1.0, "speed_max": 600.0, "speed0": 40.0}]}
BASE = names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
MOMENTUM = names("momentum.P", 3) + names("momentum.L", 3)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """{robot: (Robot, {2: FMI 2 path, 3: FMI 3 path})}: the test robots (torque-driven, prismatic_mimic mixed)
    and the reference robot through `satfmu model --urdf` / `--actuators` (prescribed), built once."""
    tmp = tmp_path_factory.mktemp("tree_fmus")
    params = load_parameters()
    write_urdf(from_parameters(params), tmp / "reference.urdf")
    write_actuators(params, tmp / "reference_actuators.json")
    robots = {
        "serial7": (load_urdf(ROBOTS / "serial7.urdf", default_mode="torque"), Actuators()),
        "branched": (load_urdf(ROBOTS / "branched.urdf", default_mode="torque"), actuators_from_dict(BRANCHED_ACTUATORS)),
        "prismatic_mimic": (load_urdf(ROBOTS / "prismatic_mimic.urdf", {"turret_yaw": "prescribed"}, "torque"),
                            Actuators()),
        "reference": (load_urdf(tmp / "reference.urdf"), load_actuators(tmp / "reference_actuators.json")),
    }
    from satfmu.cli import main

    def through_the_command_line():   # serial7 as `satfmu build --urdf` builds it
        assert main(["build", "--urdf", str(ROBOTS / "serial7.urdf"), "--default-mode", "torque",
                     "--out", str(tmp / "serial7")]) == 0
        return [(tmp / "serial7" / name, True) for name in ("serial7.fmu", "serial7_fmi3.fmu")]

    with ThreadPoolExecutor(max_workers=2) as pool:
        jobs = {name: pool.submit(build_tree, robot, act, tmp / name) for name, (robot, act) in robots.items()
                if name != "serial7"}
        jobs["serial7"] = pool.submit(through_the_command_line)
        return {name: (robots[name][0], {v: path for v, (path, _) in zip((2, 3), job.result())})
                for name, job in jobs.items()}


def joint_start(robot, seed: int) -> dict:
    """Start values that move every joint: q0, qd0 of a torque joint; q, qd, qdd of a prescribed one."""
    rng = np.random.default_rng(seed)
    prefixes, _ = element_names(robot)
    out = {}
    for k, prefix in zip(robot.independent, prefixes):
        scale = 0.05 if robot.joints[k].type == "prismatic" else 0.4
        if robot.joints[k].mode == "torque":
            out |= {f"{prefix}.q0": scale * rng.uniform(-1, 1), f"{prefix}.qd0": 0.2 * scale * rng.uniform(-1, 1)}
        else:
            out |= {f"{prefix}.q": scale * rng.uniform(-1, 1), f"{prefix}.qd": 0.2 * scale * rng.uniform(-1, 1),
                    f"{prefix}.qdd": 0.1 * scale * rng.uniform(-1, 1)}
    return out | {"base.v0[1]": 0.01, "base.w0[2]": 0.02, "base.w0[3]": -0.01}


def cs_run(path, start: dict, outputs: list[str], steps: int) -> np.ndarray:
    return cs_rows(path, start, outputs, steps, H)


@pytest.mark.parametrize("robot", ["serial7", "branched", "prismatic_mimic", "reference"])
@pytest.mark.parametrize("version", [2, 3])
def test_fmus_pass_fmpy_validation_and_name_the_robot(fmus, robot, version):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    r, paths = fmus[robot]
    assert validate_fmu(str(paths[version])) == []
    variables = {v.name: v for v in read_model_description(str(paths[version])).modelVariables}
    joints, frames = element_names(r)
    for k, prefix in zip(r.independent, joints):
        torque = r.joints[k].mode == "torque"
        assert variables[f"{prefix}.q"].causality == ("output" if torque else "input")
        assert (f"{prefix}.tau" in variables) == torque and (f"{prefix}.qdd" in variables) == (not torque)
    assert all(f"{f}.r[3]" in variables and f"{f}.euler[3]" in variables for f in frames)
    n_thrusters = sum(1 for n in variables if n.startswith("thruster.F["))
    assert n_thrusters == {"branched": 2, "reference": 12}.get(robot, 0)


@pytest.mark.parametrize("robot", ["serial7", "branched", "prismatic_mimic"])
def test_momentum_is_conserved_without_actuation(fmus, robot):
    """No external wrench, torque-free joints (prescribed ones moving): P and L (about the inertial origin, the
    wheel's spin included) stay constant. The error control holds each step's local error to rtol = atol = 1e-10
    of every state; over 30 steps the momentum may drift by some 1e-9 of its size, not more."""
    r, paths = fmus[robot]
    for version in (2, 3):
        rows = cs_run(paths[version], joint_start(r, 1), MOMENTUM + BASE, 30)
        P, L = rows[:, :3], rows[:, 3:6]
        assert np.abs(rows[-1, 6:9] - rows[0, 6:9]).max() > 1e-5           # the base did move
        for what, m in (("P", P), ("L", L)):
            scale = np.abs(m).max()
            print(f"{robot} FMI {version}: {what} drifts by {np.abs(m - m[0]).max() / scale:.1e} of its size")
            assert scale > 1e-3 and np.abs(m - m[0]).max() <= 1e-8 * scale


def states_and_derivatives(plant) -> tuple[dict, dict]:
    """A Model Exchange instance's continuous states and their derivatives, by the states' names."""
    variables = plant.md.modelVariables
    state_names = [v.name for v in variables if v.derivative is None and any(
        d.derivative is not None and d.derivative.name == v.name for d in variables)]
    derivative_of = {d.derivative.name: d.name for d in variables if d.derivative is not None}
    return (dict(zip(state_names, plant.states())),
            dict(zip([derivative_of[n] for n in state_names], plant.derivatives())))


def wheel_momentum(plant, x: dict) -> np.ndarray:
    """The wheels' spin momentum h_w (base frame) at the states x: branched's one wheel about z, else none."""
    if "wheel.J[1]" not in plant.vars:
        return np.zeros(3)
    return BRANCHED_ACTUATORS["wheels"][0]["J"] * x["wheel.speed[1]"] * np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("robot", ["serial7", "branched", "prismatic_mimic"])
@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_derivatives_are_the_tree_cores(fmus, robot, version):
    """Model Exchange at a moving state with joint torques and a spinning wheel: the derivatives are the tree
    core's forward dynamics at that state (the same C core through its binding: equal to round-off)."""
    r, paths = fmus[robot]
    start = joint_start(r, 2)
    joints, _ = element_names(r)
    torque = {c: r.joints[k].mode == "torque" for c, k in enumerate(r.independent)}
    start |= {f"{p}.tau": 0.3 * (c + 1) * (-1) ** c for c, p in enumerate(joints) if torque[c]}
    plant = Plant(paths[version], interface="ME", start=start)
    x, dx = states_and_derivatives(plant)
    vec = lambda prefix, n=3: np.array([x[f"{prefix}[{i}]"] for i in range(1, n + 1)])  # noqa: E731
    R = quat_to_matrix(vec("base.quat", 4))
    q = np.array([x[f"{p}.q"] if torque[c] else start[f"{p}.q"] for c, p in enumerate(joints)])
    qd = np.array([x[f"{p}.qd"] if torque[c] else start[f"{p}.qd"] for c, p in enumerate(joints)])
    u = np.array([start[f"{p}.tau"] if torque[c] else start[f"{p}.qdd"] for c, p in enumerate(joints)])
    h = wheel_momentum(plant, x)
    acc, qdd = TreeDynamics(r).forward_dynamics(vec("base.r"), R, vec("base.v"), vec("base.w"), q, qd, u,
                                                np.zeros(6), h)
    got = np.array([dx[f"der(base.v[{i}])"] for i in (1, 2, 3)] + [dx[f"der(base.w[{i}])"] for i in (1, 2, 3)])
    assert np.abs(acc).max() > 1e-4
    np.testing.assert_allclose(got, acc, rtol=1e-12, atol=1e-14 * np.abs(acc).max())
    for c, p in enumerate(joints):
        if torque[c]:
            assert dx[f"der({p}.q)"] == x[f"{p}.qd"]
            np.testing.assert_allclose(dx[f"der({p}.qd)"], qdd[c], rtol=1e-12, atol=1e-14 * np.abs(qdd).max())
    plant.free()


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_state_restores_the_torque_joints(fmus, version):
    """A serialized FMU state taken mid-run (torque joints and wheel as states) brings the run back exactly."""
    r, paths = fmus["branched"]
    plant = Plant(paths[version], start=joint_start(r, 6) | {"wheel.tau[1]": 0.1})
    outputs = BASE + [f"{p}.q" for p in element_names(r)[0]] + names("wheel.speed", 1)
    for _ in range(3):
        plant.step(H)
    state = plant.get_state()
    saved = plant.deserialize(plant.serialize(state))
    first = [plant.step(H) or plant.get(outputs) for _ in range(3)]
    plant.set_state(saved)
    plant.time -= 3 * H
    again = [plant.step(H) or plant.get(outputs) for _ in range(3)]
    np.testing.assert_array_equal(np.array(again), np.array(first))
    plant.free_state(state)
    plant.free_state(saved)
    plant.free()


def test_model_exchange_run_in_fmpy_follows_co_simulation(fmus):
    """fmpy integrates the Model Exchange FMU (CVode, rtol 1e-10) to the Co-Simulation FMU's result: both
    integrate the same right-hand side to about 1e-10 relative, so 1e-7 of the motion bounds their difference."""
    from fmpy import simulate_fmu

    r, paths = fmus["branched"]
    start = joint_start(r, 3)
    steps = 20
    cs = cs_run(paths[2], start, BASE, steps)[-1]
    me = simulate_fmu(str(paths[2]), fmi_type="ModelExchange", stop_time=steps * H, output_interval=H,
                      relative_tolerance=1e-10, start_values=start, output=BASE)
    me = np.array([me[n][-1] for n in BASE])
    motion = np.abs(cs - cs_run(paths[2], start, BASE, 1)[0]).max()
    assert motion > 1e-5 and np.abs(me - cs).max() <= 1e-7 * max(motion, np.abs(cs).max())


def test_libcosim_runs_a_tree_fmu_like_fmpy(fmus):
    """libcosim (FMI Library) drives the FMI 2 FMU to fmpy's numbers: the same binary, inputs and steps."""
    r, paths = fmus["branched"]
    start = joint_start(r, 4) | {"thruster.F[1]": 0.5, "wheel.tau[1]": 0.2}
    outputs = BASE + MOMENTUM + names("wheel.speed", 1) + [f"{p}.q" for p in element_names(r)[0]]
    libcosim = libcosim_run(paths[2], "plant", start, outputs, 20, H)
    assert relative_differences(libcosim, cs_run(paths[2], start, outputs, 20)).max() <= 1e-12


@pytest.mark.parametrize("version", [2, 3])
def test_reference_robot_through_urdf_equals_the_combined_system_plant(fmus, plant_fmus, version):
    """The tree plant of `satfmu model --urdf` (with `--actuators`) and the CombinedSystem plant, same inputs
    (joint i of the reference's q is the tree's i-th coordinate), thrusters and wheels active, the built-in
    disturbance on in both: every common output to 1e-12 of its vector's size over 50 steps (two cores, the
    same physics: they agree to round-off, a median ~1e-15), the target's pose as the frame "target"."""
    params = load_parameters()
    robot, paths = fmus["reference"]
    joints, _ = element_names(robot)
    rng = np.random.default_rng(5)
    q0 = np.concatenate([params.mission.arm_a_initial, params.mission.arm_b_initial])
    qd, qdd = rng.normal(0, 0.02, 17), rng.normal(0, 0.01, 17)
    common = {"thruster.F[1]": 1.2, "thruster.F[9]": 0.7, "wheel.tau[3]": 0.4, "base.w0[1]": 0.001,
              "wheel.speed0[2]": 3.0}
    ref_start, tree_start = dict(common), dict(common)
    for i, reference_name in enumerate(names("armA.q", 7) + names("armB.q", 10)):
        arm, index = reference_name.split(".q")
        ref_start |= {f"{arm}.q{index}": q0[i], f"{arm}.qd{index}": qd[i], f"{arm}.qdd{index}": qdd[i]}
        tree_start |= {f"{joints[i]}.q": q0[i], f"{joints[i]}.qd": qd[i], f"{joints[i]}.qdd": qdd[i]}
    d = params.disturbance
    tree_start |= {"dist.builtin": True, "dist.period": d.period}
    for key, values in (("F0", d.force_d0), ("F1", d.force_d1), ("T0", d.torque_d0), ("T1", d.torque_d1)):
        tree_start |= {f"dist.{key}[{j + 1}]": values[j] for j in range(3)}
    outputs = (BASE + MOMENTUM + names("system.com", 3) + names("reaction.F", 3) + names("reaction.T", 3)
               + names("control.F", 3) + names("control.T", 3) + names("wheel.speed", 4)
               + names("wheel.tau_applied", 4) + names("thruster.F_applied", 12) + names("target.r", 3))
    steps = 50
    ref = cs_run(plant_fmus[version], ref_start, outputs + names("target.euler", 3), steps)
    tree = cs_run(paths[version], tree_start, outputs + names("target.euler", 3), steps)
    n = len(outputs)
    # each component against the size of its vector (base.r, reaction.F, ...: one scale per variable group)
    group = np.array([o.split("[")[0] for o in outputs])
    scale = np.array([np.abs(ref[:, :n][:, group == g]).max() for g in group])
    rel = np.abs(tree[:, :n] - ref[:, :n]) / np.maximum(scale, 1e-300)
    worst = rel.max()
    print(f"FMI {version}: largest relative difference tree - CombinedSystem over {steps} steps: {worst:.2e} "
          f"({outputs[int(np.argmax(rel.max(axis=0)))]}), median over the outputs {np.median(rel.max(axis=0)):.1e}")
    assert np.abs(ref[-1, :3]).max() > 1e-5 and worst <= 1e-12
    for a, b in zip(ref[:, n:], tree[:, n:]):   # Z-Y-X there, X-Y-Z here: the same rotation
        assert np.abs(euler_zyx_to_matrix(a) - euler_xyz_to_matrix(b)).max() <= 1e-12


# ---------------------------------------------------------------------------- names, actuators, command line

def test_names_become_fmi_identifiers_and_clashes_are_refused():
    import dataclasses

    assert fmi_name("left-arm/joint 1") == "left_arm_joint_1" and fmi_name("2nd") == "_2nd"
    robot = load_urdf(ROBOTS / "serial7.urdf")
    renamed = list(robot.joints)
    renamed[0] = dataclasses.replace(renamed[0], name="arm-1")
    renamed[1] = dataclasses.replace(renamed[1], name="arm.1")
    with pytest.raises(TreeBuildError, match=r"joint 'arm\.1' and joint 'arm-1' both become the FMI name 'arm_1'"):
        tree_spec(dataclasses.replace(robot, joints=tuple(renamed)), Actuators())
    frames = (dataclasses.replace(robot.frames[0], name="momentum"),)
    with pytest.raises(TreeBuildError, match="frame 'momentum' would name variables momentum"):
        tree_spec(dataclasses.replace(robot, frames=frames), Actuators())
    with pytest.raises(TreeBuildError, match="no moving joint"):
        tree_spec(dataclasses.replace(robot, links=robot.links[:1], joints=(), frames=()), Actuators())


def test_actuators_file_round_trip_and_errors(tmp_path):
    params = load_parameters()
    back = load_actuators(write_actuators(params, tmp_path / "a.json"))
    assert len(back.thrusters) == 12 and len(back.wheels) == 4
    for a, b in zip(back.thrusters, params.thrusters):
        np.testing.assert_allclose(a.direction, b.direction, rtol=0, atol=1e-15)   # normalised twice: 1 ulp
        assert np.array_equal(a.position, b.position) and a.max_thrust == b.max_thrust
    assert load_actuators(None) == Actuators() and actuators_from_dict({}) == Actuators()
    bad = tmp_path / "bad.json"
    for data, message in (({"wheels": [{"axis": [0, 0, 1], "J": -1, "tau_max": 1, "speed_max": 1}]},
                           r"bad\.json: wheels\[0\]\.J: must be > 0, got -1"),
                          ({"thrusters": [{"r": [0, 0, 0], "u": [0, 0, 0], "Fmax": 1}]},
                           r"thrusters\[0\]\.u: expected a unit direction"),
                          ({"pumps": []}, "pumps: unknown key")):
        bad.write_text(json.dumps(data))
        with pytest.raises(ParameterError, match=message):
            load_actuators(bad)


def test_command_line_writes_the_actuators_and_refuses_urdf_options_alone(tmp_path, capsys):
    from satfmu.cli import main

    assert main(["model", "--actuators", str(tmp_path / "a.json")]) == 0
    assert len(json.loads((tmp_path / "a.json").read_text())["wheels"]) == 4
    assert main(["build", "--actuators", str(tmp_path / "a.json"), "--out", str(tmp_path)]) != 0
    assert "go with --urdf" in capsys.readouterr().err
    assert main(["build", "--urdf", str(ROBOTS / "serial7.urdf"), "--mode", "elbow", "--out", str(tmp_path)]) != 0
    assert "expected JOINT=MODE" in capsys.readouterr().err


# ----------------------------------------------------------------------------
# joint effort limits: <joint>.tau_max (the URDF effort) and <joint>.tau_applied
# ----------------------------------------------------------------------------

def torque_joints(robot) -> list[tuple[int, int, str]]:
    """(coordinate, joint index, FMI prefix) of every torque-driven coordinate."""
    joints, _ = element_names(robot)
    return [(c, k, p) for c, (k, p) in enumerate(zip(robot.independent, joints)) if robot.joints[k].mode == "torque"]


@pytest.mark.parametrize("version", [2, 3])
def test_torque_limits_are_the_urdf_efforts_in_the_model_description(fmus, version):
    """Every torque joint has the parameter <joint>.tau_max, started at its URDF effort (a mimic source's own:
    prismatic_mimic's boom_stage1 drives boom_stage2 too), and the output <joint>.tau_applied, in tau's unit;
    a prescribed joint has neither."""
    from fmpy import read_model_description

    for robot in ("serial7", "branched", "prismatic_mimic"):
        r, paths = fmus[robot]
        variables = {v.name: v for v in read_model_description(str(paths[version])).modelVariables}
        torque = torque_joints(r)
        assert torque
        for c, k, p in torque:
            limit, applied = variables[f"{p}.tau_max"], variables[f"{p}.tau_applied"]
            assert limit.causality == "parameter" and float(limit.start) == r.joints[k].effort
            assert applied.causality == "output" and limit.unit == applied.unit == variables[f"{p}.tau"].unit
        prescribed = set(element_names(r)[0]) - {p for _, _, p in torque}
        assert not any(f"{p}.tau_max" in variables or f"{p}.tau_applied" in variables for p in prescribed)


def test_a_joint_without_effort_gets_the_never_limit():
    """No URDF effort (inf): tau_max starts at the finite sentinel 1e300, which no command reaches."""
    from dataclasses import replace

    from satfmu.fmu_src.plant_fmu.tree import UNLIMITED_EFFORT, tree_table

    robot = load_urdf(ROBOTS / "serial7.urdf", default_mode="torque")
    robot = replace(robot, joints=[replace(robot.joints[0], effort=np.inf), *robot.joints[1:]])
    starts = {g.name: g.start(None) for g in tree_table(robot, 0, 0) if g.name.endswith(".tau_max")}
    p0 = element_names(robot)[0][0]
    assert UNLIMITED_EFFORT == 1e300 and starts[f"{p0}.tau_max"] == UNLIMITED_EFFORT
    assert [v for n, v in starts.items() if n != f"{p0}.tau_max"] == [j.effort for j in robot.joints[1:]
                                                                       if j.mimic is None]


def limited_start(robot) -> tuple[dict, np.ndarray]:
    """Start values commanding every other torque joint beyond its (lowered) limit and the rest within it, and the
    generalized forces the plant must apply (the commands clamped)."""
    joints, _ = element_names(robot)
    start = joint_start(robot, 7)
    u = np.array([start.get(f"{p}.qdd", 0.0) for p in joints])
    for i, (c, _, p) in enumerate(torque_joints(robot)):
        tau = 0.4 * (c + 1) * (-1) ** c
        tau_max = 0.5 * abs(tau) if i % 2 == 0 else 2.0 * abs(tau)
        start |= {f"{p}.tau": tau, f"{p}.tau_max": tau_max}
        u[c] = np.clip(tau, -tau_max, tau_max)
    return start, u


@pytest.mark.parametrize("robot", ["branched", "prismatic_mimic"])
@pytest.mark.parametrize("version", [2, 3])
def test_a_torque_beyond_its_limit_applies_the_limit(fmus, robot, version):
    """Model Exchange: <joint>.tau_applied is the command clamped to +-tau_max, bit for bit (the clamp returns
    tau_max itself or the command), and the accelerations are the tree core's at the clamped forces (the same C
    core through its binding: equal to round-off, 1e-12); Co-Simulation applies the same after a step."""
    r, paths = fmus[robot]
    start, u = limited_start(r)
    torque = torque_joints(r)
    applied_names = [f"{p}.tau_applied" for _, _, p in torque]
    expected = np.array([u[c] for c, _, _ in torque])
    assert any(abs(start[f"{p}.tau"]) > start[f"{p}.tau_max"] for _, _, p in torque)      # some are limited
    assert any(abs(start[f"{p}.tau"]) < start[f"{p}.tau_max"] for _, _, p in torque)      # some are not
    plant = Plant(paths[version], interface="ME", start=start)
    joints, _ = element_names(r)
    x, dx = states_and_derivatives(plant)
    np.testing.assert_array_equal(plant.get(applied_names), expected)
    vec = lambda prefix, n=3: np.array([x[f"{prefix}[{i}]"] for i in range(1, n + 1)])  # noqa: E731
    is_torque = {c for c, _, _ in torque}
    q = np.array([x[f"{p}.q"] if c in is_torque else start[f"{p}.q"] for c, p in enumerate(joints)])
    qd = np.array([x[f"{p}.qd"] if c in is_torque else start[f"{p}.qd"] for c, p in enumerate(joints)])
    h = wheel_momentum(plant, x)
    base = (vec("base.r"), quat_to_matrix(vec("base.quat", 4)), vec("base.v"), vec("base.w"), q, qd)
    qdd = TreeDynamics(r).forward_dynamics(*base, u, np.zeros(6), h)[1]
    got = np.array([dx[f"der({p}.qd)"] for _, _, p in torque])
    want = np.array([qdd[c] for c, _, _ in torque])
    commanded = np.array([start[f"{p}.tau"] if c in is_torque else u[c] for c, p in enumerate(joints)])
    unclamped = TreeDynamics(r).forward_dynamics(*base, commanded, np.zeros(6), h)[1]
    assert np.abs(unclamped[list(is_torque)] - want).max() > 1e-3 * np.abs(want).max()   # the clamp matters
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())
    plant.free()
    cs = Plant(paths[version], start=start)
    cs.step(H)
    np.testing.assert_array_equal(cs.get(applied_names), expected)
    cs.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("value", [0.0, -2.0])
def test_a_bad_torque_limit_is_refused_by_name(fmus, version, value):
    """tau_max <= 0 fails the initialization, naming the parameter (as every other limit)."""
    from plant_fmu_harness import FMICallException

    r, paths = fmus["prismatic_mimic"]
    p = torque_joints(r)[1][2]
    plant = Plant(paths[version], start={f"{p}.tau_max": value}, initialize=False)
    with pytest.raises(FMICallException):
        plant.initialize()
    assert f"{p}.tau_max = {value:g}: must be > 0" in plant.last_message, plant.last_message
    plant.free()


def test_the_run_metrics_count_the_joints_saturation():
    """satfmu run's metrics pair each <joint>.tau command with the plant's <joint>.tau_applied (Jacobi: step k
    applies row k's command, recorded in row k + 1) in the thrusters' and wheels' code: here the second joint is
    limited to 2 N.m in 2 of the 4 steps, the first never, so the share is exactly 1/2 and there is one warning."""
    from satfmu.ssp.results import Result, compute_metrics

    cmd = np.array([[0.5, 1.0], [0.5, 3.0], [-0.5, -2.5], [0.5, 1.5], [0.0, 0.0]])
    applied = np.vstack([np.zeros(2), np.clip(cmd[:-1], -2.0, 2.0)])
    columns = ["controller.a.tau", "controller.b.tau", "plant.a.tau_applied", "plant.b.tau_applied"]
    result = Result(np.arange(5) * H, columns, np.hstack([cmd, applied]), {"master": "jacobi"},
                    {"plant.a.tau_applied": "N.m", "plant.b.tau_applied": "N.m"})
    m = compute_metrics(result)
    assert m["joint_torque_saturation_share"] == 0.5
    assert m["warnings"] == ["joints saturated during 50 % of the run; the applied joint torque is limited to 2 N.m "
                             "(commanded up to 3 N.m)"]
    assert "thrust_saturation_share" not in m and "wheel_saturation_share" not in m
