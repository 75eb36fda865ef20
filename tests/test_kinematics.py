"""Kinematics: Euler conventions, the reference poses, Jacobians against finite differences."""
import numpy as np
import pytest

from satfmu.controller.planning import Mission, TipOffsets, desired_tips
from satfmu.plant import kinematics as kin
from satfmu.plant.rotations import (rot_x, rot_y, rot_z, euler_xyz_to_matrix, euler_zyx_to_matrix, matrix_to_euler_xyz,
                                    matrix_to_euler_zyx, matrix_to_quat, quat_to_matrix, rotation_error)

from reference_data import ARM_A_FINAL_DEG, ARM_B_FINAL_DEG


def test_euler_conventions_roundtrip_and_order():
    rng = np.random.default_rng(1)
    for _ in range(50):
        angles = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        assert np.allclose(matrix_to_euler_xyz(euler_xyz_to_matrix(angles)), angles, atol=1e-12)
        assert np.allclose(matrix_to_euler_zyx(euler_zyx_to_matrix(angles)), angles, atol=1e-12)
        R = euler_xyz_to_matrix(angles)
        assert np.allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=1e-14)
    # the closed form of the X-Y-Z convention is the product of its elementary rotations
    for a, b, c in rng.uniform(-3.0, 3.0, (20, 3)):
        assert np.allclose(euler_xyz_to_matrix([a, b, c]), rot_x(a) @ rot_y(b) @ rot_z(c), rtol=0, atol=1e-15)
    # the reference model's mount of Arm-b: X-Y-Z (-90, 0, 0) gives x_b0 = +x0, z_b0 = +y0, y_b0 = -z0
    R = euler_xyz_to_matrix(np.radians([-90, 0, 0]))
    assert np.allclose(R[:, 0], [1, 0, 0]) and np.allclose(R[:, 2], [0, 1, 0]) and np.allclose(R[:, 1], [0, 0, -1])
    # Arm-a mount: X-Y-Z (0, 90, 0) gives z_a0 = +x0, x_a0 = -z0
    R = euler_xyz_to_matrix(np.radians([0, 90, 0]))
    assert np.allclose(R[:, 2], [1, 0, 0]) and np.allclose(R[:, 0], [0, 0, -1])


# The parameter file prints the initial angles to 1e-6 deg: a half unit, 8.7e-9 rad, on each of 7 joints
# at up to 3.4 m (Arm-a's reach) or 10 joints at up to 2 m (Arm-b) moves a tip by at most 2.1e-7 m and
# turns it by at most 6.1e-8 rad (measured: 2.2e-8 m and 1.5e-8 rad for the target, 9.9e-8 m for the camera).
ROUNDED_Q0_M, ROUNDED_Q0_RAD = 3e-7, 1e-7


def test_initial_and_final_joints_put_the_target_on_the_mission_poses(model, q0):
    """docs/reference-model.md §6.2: FK of the initial angles (printed to 1e-6 deg) and of the plan's
    final angles (the snapshot, full precision: measured 1.6e-16) reproduces the mission's target poses."""
    mission = model.params.mission
    qf = np.radians(ARM_A_FINAL_DEG + ARM_B_FINAL_DEG)
    for q, p_ref, e_ref, tol_m, tol_rad in (
            (q0, mission.target_initial_position, mission.target_initial_euler_zyx, ROUNDED_Q0_M, ROUNDED_Q0_RAD),
            (qf, mission.target_final_position, mission.target_final_euler_zyx, 1e-12, 1e-12)):
        pose = kin.target_pose(model, np.zeros(3), np.eye(3), q)
        assert np.max(np.abs(pose.p - p_ref)) < tol_m
        assert np.linalg.norm(rotation_error(pose.R, euler_zyx_to_matrix(e_ref))) < tol_rad


def test_reference_configuration_facts(model, q0):
    """docs/reference-model.md §6.2: capture point, approach axis, camera position at t = 0 ([3.50, -0.30,
    0.55] m, z7 = +x0, [2.05, 0.50, 0.80] m there): forward kinematics of q(0) against the tips the planner
    derives from the mission's initial target pose and the grasp and camera offsets (controller/planning.py)."""
    (R7, p7), (Rm, pm) = desired_tips(TipOffsets.from_model(model), Mission.from_parameters(model).initial)
    tip = kin.arm_a_tip(model, np.zeros(3), np.eye(3), q0)
    assert np.max(np.abs(tip.p - p7)) < ROUNDED_Q0_M
    assert np.linalg.norm(rotation_error(tip.R, R7)) < ROUNDED_Q0_RAD
    cam = kin.monitoring_pose(model, np.zeros(3), np.eye(3), q0)
    assert np.max(np.abs(cam.p - pm)) < ROUNDED_Q0_M
    # the optical axis (x of the monitoring frame) points at the capture point to 0.006 deg
    # (docs/reference-model.md §5)
    los = (tip.p - cam.p) / np.linalg.norm(tip.p - cam.p)
    assert np.degrees(np.arccos(np.clip(los @ cam.R[:, 0], -1, 1))) < 0.01
    # passive rows mirror the active ones: all 6 pitch rows of a segment share p_i and all 6 yaw rows y_i
    # (docs/reference-model.md §4.1); each row's D-H angle read back from its frames, R_i^T R_i+1 =
    # Rz(theta) Rx(alpha), is q0's (round-off of 60 chained rotations: ~1e-14 rad)
    frames = kin.chain_frames(model.arm_b, np.zeros(3), np.eye(3), q0)
    b = model.params.arm_b
    assert frames.p.shape == (2 * b.segments * b.joints_per_segment + 1, 3)
    rel = np.einsum("kji,kjl->kil", frames.R[:-1], frames.R[1:])
    theta = np.arctan2(rel[:, 1, 0], rel[:, 0, 0]).reshape(b.segments, b.joints_per_segment, 2)
    want = q0[7:].reshape(b.segments, 1, 2)     # [p1, y1, ..., p5, y5]
    assert np.max(np.abs(theta - want)) < 1e-13
    # 30 links of 0.06 m: the polyline through the frames is 1.80 m long however the arm bends
    assert np.isclose(np.sum(np.linalg.norm(np.diff(frames.p, axis=0), axis=1)), 1.80, rtol=1e-12)


def test_straight_arm_b_lies_along_mount_x(model):
    q = np.zeros(17)
    frames = kin.chain_frames(model.arm_b, np.zeros(3), np.eye(3), q)
    assert np.allclose(frames.p[-1], model.arm_b.mount_position + np.array([1.80, 0, 0]), atol=1e-12)
    # positive pitch bends the tip towards -z0, positive yaw towards +y0 (docs/reference-model.md §4.1)
    for idx, axis, sign in ((7, 2, -1), (8, 1, +1)):
        q = np.zeros(17)
        q[idx] = 0.05
        tip = kin.chain_frames(model.arm_b, np.zeros(3), np.eye(3), q).p[-1]
        assert sign * (tip[axis] - model.arm_b.mount_position[axis]) > 0


def _fd_jacobian(pose_fn, q, idx, h=1e-6):
    J = np.zeros((6, len(idx)))
    for c, i in enumerate(idx):
        dq = np.zeros_like(q)
        dq[i] = h
        plus, minus = pose_fn(q + dq), pose_fn(q - dq)
        J[:3, c] = (plus.p - minus.p) / (2 * h)
        J[3:, c] = rotation_error(plus.R, minus.R) / (2 * h)
    return J


@pytest.mark.parametrize("name", ["arm_a_tip", "target", "arm_b_tip"])
def test_jacobians_match_finite_differences(model, q0, name):
    rng = np.random.default_rng(7)
    R_b = euler_xyz_to_matrix(rng.uniform(-0.5, 0.5, 3))
    r_b = rng.uniform(-1, 1, 3)
    q = q0 + rng.uniform(-0.2, 0.2, 17)
    if name == "arm_a_tip":
        J = kin.arm_a_tip_jacobian(model, r_b, R_b, q)
        fn, idx = (lambda x: kin.arm_a_tip(model, r_b, R_b, x)), range(7)
    elif name == "target":
        J = kin.target_jacobian(model, r_b, R_b, q)
        fn, idx = (lambda x: kin.target_pose(model, r_b, R_b, x)), range(7)
    else:
        J = kin.arm_b_tip_jacobian(model, r_b, R_b, q)
        fn, idx = (lambda x: kin.monitoring_pose(model, r_b, R_b, x)), range(7, 17)
    J_fd = _fd_jacobian(fn, q, list(idx))
    # central differences: truncation ~h^2 |p'''| ~ 1e-11, round-off ~1e-16 * 5 m / 1e-6 ~ 5e-10
    assert np.max(np.abs(J - J_fd)) < 1e-8
