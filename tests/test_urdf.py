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
from satfmu.plant.robot import RobotError, frame_pose, from_parameters, link_poses
from satfmu.plant.rotations import euler_xyz_to_matrix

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


def test_frame_pose_unknown_name(reference):
    with pytest.raises(RobotError, match="no link or frame named 'nowhere'"):
        frame_pose(reference[1], np.zeros(3), np.eye(3), np.zeros(17), "nowhere")
