"""The robot description from the parameter set and through URDF (plant/robot.py, plant/urdf.py).

Tolerances: the robot's forward kinematics and the D-H chains of plant/kinematics.py compose the
same rotations in a different grouping (constant origin then motion, vs Rz(q) Rx(alpha)), over at
most 60 rows of unit-norm matrices and metre lever arms; each product adds a few 1e-16 of rounding,
so 1e-12 is met with three orders of margin and still catches any wrong sign, offset or order.
"""
from __future__ import annotations

import numpy as np
import pytest

from satfmu.plant import kinematics
from satfmu.plant.model import build_model
from satfmu.plant.robot import Frame, Joint, Link, Mimic, Robot, RobotError, frame_pose, from_parameters, link_poses
from satfmu.plant.rotations import euler_xyz_to_matrix, rot_y, rot_z
from satfmu.plant.urdf import UrdfError, load_urdf, to_urdf_string, write_urdf

FK_TOL = 1e-12


@pytest.fixture(scope="module")
def reference():
    return build_model(), from_parameters()


def _random_states(n: int, seed: int = 16):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.normal(size=3), euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-1.5, 1.5, 17)


def _assert_same_kinematics(model, robot):
    for r, R, q in _random_states(8):
        for name, reference_pose in (("armA_tip", kinematics.arm_a_tip), ("target", kinematics.target_pose),
                                     ("armB_monitoring", kinematics.monitoring_pose)):
            pose = reference_pose(model, r, R, q)
            R_f, p_f = frame_pose(robot, r, R, q, name)
            np.testing.assert_allclose(R_f, pose.R, rtol=0, atol=FK_TOL, err_msg=name)
            np.testing.assert_allclose(p_f, pose.p, rtol=0, atol=FK_TOL, err_msg=name)
        arm_b_last = kinematics.chain_frames(model.arm_b, r, R, q)
        R_f, p_f = frame_pose(robot, r, R, q, "armB_tip")
        np.testing.assert_allclose(R_f, arm_b_last.R[-1], rtol=0, atol=FK_TOL)
        np.testing.assert_allclose(p_f, arm_b_last.p[-1], rtol=0, atol=FK_TOL)


def _total_com(robot, r, R, q):
    Rs, ps = link_poses(robot, r, R, q)
    weighted = sum(link.mass * (p + Ri @ link.com) for link, Ri, p in zip(robot.links, Rs, ps))
    return weighted / robot.total_mass


def _reference_com(model, r, R, q):
    frames = kinematics.body_poses(model, r, R, q)
    weighted = model.base.mass * (r + R @ model.base.com)
    for chain in model.chains:
        f = frames[chain.name]
        for i, row in enumerate(chain.rows):
            weighted = weighted + row.body.mass * (f.p[i + 1] + f.R[i + 1] @ row.body.com)
    return weighted / model.total_mass


def test_reference_robot_structure(reference):
    model, robot = reference
    assert robot.n_q == model.n_q == 17
    assert len(robot.joints) == 7 + model.params.arm_b.n_rows
    names = [robot.joints[k].name for k in robot.independent]
    assert names == [f"armA_joint{i}" for i in range(1, 8)] + [
        f"armB_s{s}_uj1_{a}" for s in range(1, 6) for a in ("pitch", "yaw")]
    # the mimic couplings are the reference's C matrix (docs/reference-model.md §4.1): exact 0/1 entries
    G, g = robot.coupling_matrix()
    np.testing.assert_array_equal(G[7:, 7:], model.coupling_matrix())
    np.testing.assert_array_equal(g, 0.0)
    # masses are copied, their sum reordered: a few ulp of 2560 kg
    assert robot.total_mass == pytest.approx(model.total_mass, rel=1e-14)


def test_reference_robot_kinematics(reference):
    _assert_same_kinematics(*reference)


def test_reference_robot_com(reference):
    model, robot = reference
    for r, R, q in _random_states(4, seed=3):
        np.testing.assert_allclose(_total_com(robot, r, R, q), _reference_com(model, r, R, q), rtol=0, atol=FK_TOL)


def test_other_parameter_set():
    """Another Arm-b (2 segments of 3 universal joints, another mount): q = 7 + 4 coordinates, same poses."""
    import dataclasses
    from satfmu.plant import load_parameters

    params = load_parameters()
    arm_b = dataclasses.replace(params.arm_b, segments=2, joints_per_segment=3,
                                mount_euler_xyz=np.array([0.3, -0.2, 1.1]))
    params = dataclasses.replace(params, arm_b=arm_b)
    model, robot = build_model(params), from_parameters(params)
    assert robot.n_q == model.n_q == 11 and len(robot.joints) == 7 + 12
    for r, R, q in _random_states(3, seed=9):
        pose = kinematics.monitoring_pose(model, r, R, q[:11])
        R_f, p_f = frame_pose(robot, r, R, q[:11], "armB_monitoring")
        np.testing.assert_allclose(R_f, pose.R, rtol=0, atol=FK_TOL)
        np.testing.assert_allclose(p_f, pose.p, rtol=0, atol=FK_TOL)


def test_matrix_to_rpy_at_gimbal_lock():
    """URDF rpy rebuilds the rotation to rounding, at pitch = +-90 deg too (the reference's Arm-a mount)."""
    from satfmu.plant.rotations import euler_zyx_to_matrix, matrix_to_rpy

    for psi, theta, phi in ((0.3, np.pi / 2, 1.1), (0.3, -np.pi / 2, -2.1), (-2.0, np.pi / 2 - 1e-9, 0.4),
                            (1.0, 0.2, -0.3)):
        R = euler_zyx_to_matrix([psi, theta, phi])
        roll, pitch, yaw = matrix_to_rpy(R)
        np.testing.assert_allclose(euler_zyx_to_matrix([yaw, pitch, roll]), R, rtol=0, atol=1e-15)


def test_frame_pose_unknown_name(reference):
    with pytest.raises(RobotError, match="no link or frame named 'nowhere'"):
        frame_pose(reference[1], np.zeros(3), np.eye(3), np.zeros(17), "nowhere")


# ---------------------------------------------------------------- URDF round trips

def _assert_same_robot(a: Robot, b: Robot, tol: float = 0.0):
    """Same names, structure, modes and limits exactly; poses and inertias to ``tol``."""
    assert a.name == b.name
    assert [l.name for l in a.links] == [l.name for l in b.links]
    for la, lb in zip(a.links, b.links):
        scale = np.abs(la.inertia).max()
        assert la.mass == pytest.approx(lb.mass, rel=tol, abs=0)
        np.testing.assert_allclose(lb.com, la.com, rtol=0, atol=tol)
        np.testing.assert_allclose(lb.inertia, la.inertia, rtol=0, atol=tol * scale)
    for ja, jb in zip(a.joints, b.joints, strict=True):
        assert (ja.name, ja.type, ja.parent, ja.mimic, ja.mode, ja.lower, ja.upper, ja.effort, ja.velocity) == \
               (jb.name, jb.type, jb.parent, jb.mimic, jb.mode, jb.lower, jb.upper, jb.effort, jb.velocity)
        for x, y in ((ja.origin_R, jb.origin_R), (ja.origin_p, jb.origin_p), (ja.axis, jb.axis)):
            np.testing.assert_allclose(y, x, rtol=0, atol=tol)
    for fa, fb in zip(a.frames, b.frames, strict=True):
        assert (fa.name, fa.link) == (fb.name, fb.link)
        np.testing.assert_allclose(fb.R, fa.R, rtol=0, atol=tol)
        np.testing.assert_allclose(fb.p, fa.p, rtol=0, atol=tol)


def test_reference_robot_round_trip(reference, tmp_path):
    """Floats are written with repr (exact) and rpy rebuilt to rounding: 1e-15 relative holds."""
    model, robot = reference
    back = load_urdf(write_urdf(robot, tmp_path / "reference.urdf"))
    _assert_same_robot(robot, back, tol=1e-15)
    _assert_same_kinematics(model, back)


def _small_robot() -> Robot:
    """A branched robot with every joint kind: prismatic, continuous, limited revolute, a mimic with gain and
    offset, torque and prescribed modes, a frame, rotated origins (one at gimbal lock)."""
    def link(name, m, c):
        return Link(name, m, np.array(c, float), np.diag([0.3, 0.4, 0.5]) * m + 0.01 * m * np.ones((3, 3)))

    links = (link("body", 10.0, [0.0, 0.0, 0.0]), link("slider", 1.0, [0.1, 0.0, 0.0]),
             link("wheel", 2.0, [0.0, 0.0, 0.05]), link("finger_a", 0.5, [0.0, 0.1, 0.0]),
             link("finger_b", 0.5, [0.0, -0.1, 0.0]))
    z = np.array([0.0, 0.0, 1.0])
    joints = (Joint("slide", "prismatic", 0, rot_y(np.pi / 2), np.array([0.5, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]),
                    mode="torque", lower=-0.2, upper=0.3, effort=50.0, velocity=1.0),
              Joint("spin", "continuous", 1, rot_z(0.3) @ rot_y(-0.7), np.array([0.0, 0.2, 0.1]), z, mode="torque"),
              Joint("grip", "revolute", 0, np.eye(3), np.array([-0.5, 0.0, 0.0]), np.array([0.0, 0.6, 0.8]),
                    lower=-1.0, upper=1.0),
              Joint("grip_b", "revolute", 0, rot_z(np.pi), np.array([-0.5, 0.0, 0.0]), np.array([0.0, 0.6, 0.8]),
                    Mimic(2, -2.0, 0.25)))
    return Robot("small", links, joints, (Frame("tool", 2, rot_y(0.2), np.array([0.0, 0.0, 0.3])),))


def test_small_robot_round_trip(tmp_path):
    robot = _small_robot()
    back = load_urdf(write_urdf(robot, tmp_path / "small.urdf"), modes={"slide": "torque", "spin": "torque"})
    _assert_same_robot(robot, back, tol=1e-15)
    # and the kinematics agree at a random configuration (1e-12: see the module docstring)
    rng = np.random.default_rng(5)
    q = rng.uniform(-1, 1, robot.n_q)
    for name in ("finger_b", "tool", "wheel"):
        for x, y in zip(frame_pose(robot, np.zeros(3), np.eye(3), q, name),
                        frame_pose(back, np.zeros(3), np.eye(3), q, name)):
            np.testing.assert_allclose(y, x, rtol=0, atol=FK_TOL)


def test_infinite_limits_are_written_finite():
    """urdfdom (Pinocchio's parser) needs finite effort and velocity: infinity is written as the largest double."""
    text = to_urdf_string(_small_robot())
    assert "inf" not in text and "1.7976931348623157e+308" in text


# ---------------------------------------------------------------- reading: fixed joints merged

def _inertia(ixx, iyy, izz, ixy=0.0, ixz=0.0, iyz=0.0):
    return f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'


def _link(name, mass=1.0, xyz="0 0 0", rpy="0 0 0", inertia=None):
    inertia = inertia or _inertia(0.1, 0.1, 0.1)
    return (f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>{inertia}'
            f'</inertial></link>')


def _joint(name, parent, child, kind="revolute", extra='<axis xyz="0 0 1"/><limit lower="-1" upper="1" '
           'effort="1" velocity="1"/>', origin=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{origin}{extra}'
            '</joint>')


def _write(tmp_path, *elements, name="t.urdf"):
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?><robot name="t">{"".join(elements)}</robot>', encoding="utf-8")
    return path


def test_fixed_joints_are_merged_as_by_hand(tmp_path):
    """base (2 kg, CoM [0.1, 0, 0], diag(1, 2, 3)) carries a fixed child "tool" at [0, 0, 1], turned by
    Rz(90 deg); the tool's CoM is at [0.5, 0, 0] in its frame with its inertia diag(0.1, 0.2, 0.25) given in
    an inertial frame turned by Ry(90 deg); a massless "tip" hangs on the tool, a revolute joint on the tip."""
    path = _write(tmp_path, _link("base", 2.0, "0.1 0 0", inertia=_inertia(1, 2, 3)),
                  _link("tool", 1.0, "0.5 0 0", f"0 {np.pi / 2!r} 0", _inertia(0.1, 0.2, 0.25)),
                  '<link name="tip"/>', _link("arm"),
                  _joint("mount", "base", "tool", "fixed", "", f'<origin xyz="0 0 1" rpy="0 0 {np.pi / 2!r}"/>'),
                  _joint("tip_joint", "tool", "tip", "fixed", "", '<origin xyz="0 0 0.2"/>'),
                  _joint("j1", "tip", "arm", origin='<origin xyz="0.1 0 0"/>'))
    robot = load_urdf(path)
    assert [l.name for l in robot.links] == ["base", "arm"] and [f.name for f in robot.frames] == ["tool", "tip"]
    # by hand: the tool's CoM in the base frame is Rz(90) [0.5, 0, 0] + [0, 0, 1]; its inertia turned by
    # Ry(90) then Rz(90) is diag(0.2, 0.25, 0.1); then the parallel-axis theorem about the common CoM
    c1, c2 = np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.5, 1.0])
    c = (2.0 * c1 + 1.0 * c2) / 3.0
    def shift(m, d):
        return m * (d @ d * np.eye(3) - np.outer(d, d))
    inertia = np.diag([1.0, 2.0, 3.0]) + shift(2.0, c1 - c) + np.diag([0.2, 0.25, 0.1]) + shift(1.0, c2 - c)
    base = robot.links[0]
    # rounding only: sums and products of O(1) numbers and of cos(pi/2) ~ 6e-17
    assert base.mass == 3.0
    np.testing.assert_allclose(base.com, c, rtol=0, atol=1e-15)
    np.testing.assert_allclose(base.inertia, inertia, rtol=0, atol=1e-14)
    np.testing.assert_allclose(robot.frames[1].p, [0.0, 0.0, 1.2], rtol=0, atol=1e-15)
    # the revolute joint hangs on the tip: its origin is composed through both fixed joints
    np.testing.assert_allclose(robot.joints[0].origin_p, [0.0, 0.1, 1.2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.joints[0].origin_R, rot_z(np.pi / 2), rtol=0, atol=1e-15)


def test_mimic_chain_is_resolved_and_modes_applied(tmp_path):
    """c mimics b (2 q_b + 0.1), b mimics a (-q_a + 0.5): c = -2 q_a + 1.1, and both have a's mode."""
    path = _write(tmp_path, _link("base"), _link("A"), _link("B"), _link("C"), _joint("a", "base", "A"),
                  _joint("c", "base", "C", extra='<axis xyz="0 0 2"/><mimic joint="b" multiplier="2" offset="0.1"/>'),
                  _joint("b", "base", "B", extra='<axis xyz="1 0 0"/><mimic joint="a" multiplier="-1" offset="0.5"/>'))
    robot = load_urdf(path, modes={"a": "torque"})
    assert robot.n_q == 1 and robot.joints[1].mimic == Mimic(0, -2.0, 1.1)
    assert [j.mode for j in robot.joints] == ["torque"] * 3
    np.testing.assert_array_equal(robot.joints[1].axis, [0.0, 0.0, 1.0])   # normalised on load
    assert robot.joints[1].lower == -np.inf                                   # no <limit>: unbounded


# ---------------------------------------------------------------- reading: errors name the element

_GOOD = (_link("base"), _link("l1"), _joint("j1", "base", "l1"))

BAD = {
    "xml": (("<link name='a'>",), "not valid XML"),
    "root element": (None, "the root element is <robt>"),
    "no root": ((_link("a"), _link("b"), _joint("j1", "a", "b"), _joint("j2", "b", "a")), "no root link"),
    "several roots": ((_link("a"), _link("b")), "several root links ('a', 'b')"),
    "cycle": ((_link("r"), _link("a"), _link("b"), _joint("j1", "a", "b"), _joint("j2", "b", "a"),
               _link("c"), _joint("j3", "r", "c")), "links 'a', 'b' form a cycle"),
    "two parents": ((_link("a"), _link("b"), _link("c"), _joint("j1", "a", "b"), _joint("j2", "a", "c"),
                     _joint("j3", "b", "c")), "link 'c' has two parents (joints 'j2' and 'j3')"),
    "undefined link": ((_link("a"), _joint("j1", "a", "ghost")), "joint 'j1': link 'ghost' is not defined"),
    "massless moving link": ((_link("a"), '<link name="b"/>', _joint("j1", "a", "b")),
                             "link 'b' (moved by joint 'j1'): no mass"),
    "no mass element": ((_link("a"), f'<link name="b"><inertial>{_inertia(1, 1, 1)}</inertial></link>',
                         _joint("j1", "a", "b")), "link 'b' <inertial>: no <mass>"),
    "negative mass": ((_link("base"), _link("l1", mass=-1.0), _joint("j1", "base", "l1")),
                      "link 'l1' <inertial>: mass -1.0 is negative"),
    "not positive definite": ((_link("base"), _link("l1", inertia=_inertia(1, 1, -0.5)), _joint("j1", "base", "l1")),
                              "link 'l1' <inertial>: inertia tensor must be positive definite"),
    "triangle": ((_link("base"), _link("l1", inertia=_inertia(1, 1, 3)), _joint("j1", "base", "l1")),
                 "link 'l1' <inertial>: principal moments"),
    "missing inertia entry": ((_link("base", inertia='<inertia ixx="1" iyy="1" izz="1"/>'),),
                              "link 'base' <inertia>: no ixy attribute"),
    "bad number": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", origin='<origin xyz="1 2"/>')),
                   "joint 'j1' <origin> xyz='1 2': expected 3 finite numbers"),
    "floating": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", "floating", "")),
                 "joint 'j1': type 'floating' is not supported"),
    "planar": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", "planar", "")),
               "joint 'j1': type 'planar' is not supported"),
    "unknown type": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", "hinge", "")),
                     "joint 'j1': unknown type 'hinge'"),
    "crossed limits": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", extra='<limit lower="1" upper="-1" '
                        'effort="1" velocity="1"/>')), "joint 'j1': lower limit 1.0 is above the upper -1.0"),
    "zero axis": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", extra='<axis xyz="0 0 0"/>')),
                  "joint 'j1' <axis>: the axis is zero"),
    "mimic loop": ((_link("base"), _link("l1"), _link("l2"),
                    _joint("j1", "base", "l1", extra='<mimic joint="j2"/>'),
                    _joint("j2", "base", "l2", extra='<mimic joint="j1"/>')), "mimic loop j1 -> j2 -> j1"),
    "mimic unknown": ((_link("base"), _link("l1"), _joint("j1", "base", "l1", extra='<mimic joint="nope"/>')),
                      "joint 'j1' <mimic>: joint 'nope' is not defined"),
    "no name": ((_link("base"), "<link/>"), "a <link> has no name attribute"),
    "no parent": ((_link("base"), '<joint name="j1" type="fixed"><child link="base"/></joint>'),
                  "joint 'j1': no <parent link=...>"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_is_one_line_naming_the_element(case, tmp_path):
    elements, message = BAD[case]
    if elements is None:
        path = tmp_path / "t.urdf"
        path.write_text('<robt name="t"/>', encoding="utf-8")
    else:
        path = _write(tmp_path, *elements)
    with pytest.raises(UrdfError) as info:
        load_urdf(path)
    text = str(info.value)
    assert message in text and text.startswith(str(path)) and "\n" not in text


@pytest.mark.parametrize("modes, message", [
    ({"j1": "servo"}, "mode of 'j1': 'servo' is not one of prescribed, torque"),
    ({"nope": "torque"}, "modes: no joint named 'nope'"),
])
def test_bad_modes(modes, message, tmp_path):
    with pytest.raises(UrdfError, match=message):
        load_urdf(_write(tmp_path, *_GOOD), modes=modes)


def test_mode_of_a_mimic_is_refused(tmp_path):
    path = _write(tmp_path, *_GOOD, _link("l2"), _joint("j2", "base", "l2", extra='<mimic joint="j1"/>'))
    with pytest.raises(UrdfError, match="joint 'j2' mimics 'j1'"):
        load_urdf(path, modes={"j2": "torque"})


def test_missing_file(tmp_path):
    with pytest.raises(UrdfError, match="no such URDF file"):
        load_urdf(tmp_path / "absent.urdf")


def test_geometry_is_ignored(tmp_path):
    """Visuals, collisions and materials are not the dynamics' business: a broken mesh does not stop a load."""
    path = _write(tmp_path, _link("base").replace("</link>", '<visual><geometry><mesh filename="nowhere.stl" '
                  'scale="x"/></geometry></visual></link>'), '<material name="m"><color rgba="bad"/></material>')
    assert load_urdf(path).links[0].name == "base"


# ---------------------------------------------------------------- the command line

def test_cli_model_writes_and_reads_urdf(tmp_path, capsys):
    """`satfmu model --urdf` writes from_parameters() as URDF; `--from-urdf` summarises it (in process: fast)."""
    from satfmu.cli import main

    out = tmp_path / "reference.urdf"
    assert main(["model", "--urdf", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    _assert_same_robot(from_parameters(), load_urdf(out), tol=1e-15)
    assert main(["model", "--from-urdf", str(out), "--json"]) == 0
    s = __import__("json").loads(capsys.readouterr().out)
    assert len(s["coordinates"]) == 17 and s["joints"] == {"by_type": {"revolute": 67}, "mimic": 50}
    assert s["mass_kg"]["total"] == pytest.approx(build_model().total_mass, rel=1e-14)
    assert main(["model", "--from-urdf", str(tmp_path / "absent.urdf")]) == 2
    assert "no such URDF file" in capsys.readouterr().err


# ---------------------------------------------------------------- an independent reader: Pinocchio (urdfdom)

@pytest.mark.parametrize("which", ["reference", "small"])
def test_pinocchio_reads_the_written_urdf_alike(which, reference, tmp_path):
    """The written file is standard URDF: Pinocchio's parser (urdfdom, mimic joints included) gives the same
    link inertias and frame poses. Tolerances: inertias pass through repr-exact text and two rotations,
    1e-15 relative; poses as in the module docstring."""
    pin = pytest.importorskip("pinocchio")
    robot = reference[1] if which == "reference" else _small_robot()
    model = pin.buildModelFromUrdf(str(write_urdf(robot, tmp_path / "r.urdf")), pin.JointModelFreeFlyer(), mimic=True)
    assert model.nv == 6 + robot.n_q
    for link, joint in zip(robot.links, ("root_joint",) + tuple(j.name for j in robot.joints)):
        inertia = model.inertias[model.getJointId(joint)]
        assert inertia.mass == pytest.approx(link.mass, rel=1e-15)
        np.testing.assert_allclose(inertia.lever, link.com, rtol=0, atol=1e-15)
        np.testing.assert_allclose(inertia.inertia, link.inertia, rtol=0, atol=1e-15 * np.abs(link.inertia).max())
    data = model.createData()
    for r, R, q in _random_states(3, seed=7):
        q = q[:robot.n_q]
        q_pin = np.concatenate([r, pin.Quaternion(R).coeffs(), np.zeros(model.nq - 7)])
        for value, k in zip(q, robot.independent):
            joint = model.joints[model.getJointId(robot.joints[k].name)]
            # a continuous joint is (cos q, sin q) in Pinocchio
            q_pin[joint.idx_q:joint.idx_q + joint.nq] = [value] if joint.nq == 1 else [np.cos(value), np.sin(value)]
        pin.framesForwardKinematics(model, data, q_pin)
        for name in [f.name for f in robot.frames] + [l.name for l in robot.links[1:]]:
            R_f, p_f = frame_pose(robot, r, R, q, name)
            placement = data.oMf[model.getFrameId(name)]
            np.testing.assert_allclose(placement.rotation, R_f, rtol=0, atol=FK_TOL, err_msg=name)
            np.testing.assert_allclose(placement.translation, p_f, rtol=0, atol=FK_TOL, err_msg=name)
