"""Mission planning and inverse kinematics of the BaseController (docs/reference-model.md §6)."""
import math

import numpy as np
import pytest

from satfmu.controller.base_controller import BaseController, ControllerSettings, SettingsError
from satfmu.controller.ik import DualArmIK, IKError, NumpyKinematics
from satfmu.controller.planning import (Mission, PlanningError, TipOffsets, central_differences, desired_tips,
                                        quintic, target_trajectory)
from satfmu.plant import kinematics as kin
from satfmu.plant.rotations import rotation_error

from reference_data import PLAN_SNAPSHOT as SNAPSHOT, PLAN_TOLERANCE_DEG


@pytest.fixture(scope="module")
def plan():
    """The reference mission's plan (cached per process by the controller)."""
    controller = BaseController(ControllerSettings.from_parameters())
    return controller.initialize()


def test_quintic_profile_ends_and_derivatives():
    assert quintic(0.0) == (0.0, 0.0, 0.0)
    assert quintic(1.0) == (1.0, 0.0, 0.0)
    # just inside the ends: rate ~ 30 tau^2 and acceleration ~ 60 tau vanish continuously
    for tau in (1e-6, 1.0 - 1e-6):
        s, ds, dds = quintic(tau)
        assert abs(ds) < 1e-10 and abs(dds) < 1e-4
    # ds, dds are the derivatives of s (central differences, error O(h^2) ~ 1e-10)
    h = 1e-5
    for tau in np.linspace(0.05, 0.95, 19):
        s_m, ds_m, _ = quintic(tau - h)
        s_p, ds_p, _ = quintic(tau + h)
        _, ds, dds = quintic(tau)
        assert (s_p - s_m) / (2 * h) == pytest.approx(ds, abs=1e-8)
        assert (ds_p - ds_m) / (2 * h) == pytest.approx(dds, abs=1e-8)
    # peak acceleration 5.7735 at tau = 0.2113 (docs/reference-model.md §6.1)
    tau_peak = 0.5 - math.sqrt(3.0) / 6.0
    assert quintic(tau_peak)[2] == pytest.approx(10.0 / math.sqrt(3.0), rel=1e-12)


def test_target_trajectory_is_the_reference_mission(model):
    mission = Mission.from_parameters(model)
    X0, V0, A0 = target_trajectory(mission, 0.0)
    Xf, Vf, Af = target_trajectory(mission, mission.tf)
    np.testing.assert_array_equal(X0, mission.initial)
    np.testing.assert_allclose(Xf, mission.final, rtol=0, atol=1e-15)
    for v in (V0, A0, Vf, Af):
        np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_allclose(target_trajectory(mission, 30.0)[0], 0.5 * (mission.initial + mission.final),
                               rtol=0, atol=1e-15)


def test_plan_matches_its_snapshot(plan):
    """The plan's samples (tests/data/plan_snapshot.json; docs/reference-model.md §6.3 prints them rounded)."""
    for t, a, b in zip(SNAPSHOT["t_s"], SNAPSHOT["arm_a_deg"], SNAPSHOT["arm_b_deg"]):
        k = int(round(t / plan.dt))
        assert plan.t[k] == pytest.approx(t, abs=1e-12)
        got = np.degrees(plan.q[k])
        assert np.max(np.abs(got - np.array(a + b))) < PLAN_TOLERANCE_DEG, (t, got - np.array(a + b))
    assert plan.t[-1] == SNAPSHOT["t_s"][-1]


def test_snapshot_is_the_cold_solved_minimum_norm_ik(model, q0):
    """The independent route behind the plan snapshot: each sample solved alone from q(0) by the Python IK on
    the numpy kinematics (not the C core, no warm start along the path) is the snapshot's (measured 2.1e-10 deg
    at 48 s; the IK's fixed point is the argmin of ||q - q(0)|| on the task, docs/reference-model.md §6.3)."""
    ik = DualArmIK(model, NumpyKinematics(model, np.zeros(3), np.eye(3)), q0)
    mission = Mission.from_parameters(model)
    for t, a, b in zip(SNAPSHOT["t_s"], SNAPSHOT["arm_a_deg"], SNAPSHOT["arm_b_deg"]):
        q = ik.solve_pose(target_trajectory(mission, t)[0], q0)
        assert np.max(np.abs(np.degrees(q) - np.array(a + b))) < PLAN_TOLERANCE_DEG, t


def test_planned_joints_reproduce_the_desired_tips(model, plan):
    """Forward kinematics (numpy, independent of the C core used by the IK) along the whole path."""
    offsets = TipOffsets.from_model(model)
    r0, R0 = np.zeros(3), np.eye(3)
    worst = np.zeros(4)
    for k in range(0, len(plan.t), 10):
        (R7, p7), (Rm, pm) = desired_tips(offsets, plan.target[k])
        tip = kin.arm_a_tip(model, r0, R0, plan.q[k])
        mon = kin.monitoring_pose(model, r0, R0, plan.q[k])
        axis_angle = math.acos(min(1.0, float(mon.R[:, 0] @ Rm[:, 0])))
        worst = np.maximum(worst, [np.linalg.norm(tip.p - p7), np.linalg.norm(rotation_error(tip.R, R7)),
                                   np.linalg.norm(mon.p - pm), axis_angle])
    assert worst[0] < 1e-6 and worst[2] < 1e-6, worst
    assert worst[1] < 1e-5 and worst[3] < 1e-5, worst


def test_planned_rates_by_central_differences(plan):
    q, dt = plan.q, plan.dt
    np.testing.assert_allclose(plan.qd[1:-1], (q[2:] - q[:-2]) / (2 * dt), rtol=0, atol=1e-15)
    np.testing.assert_allclose(plan.qdd[1:-1], (q[2:] - 2 * q[1:-1] + q[:-2]) / dt ** 2, rtol=0, atol=1e-12)
    # at rest at both ends: the quintic starts and stops with zero rate and acceleration
    # (the first sample's difference sees s(dt/tf) = 10 (dt/tf)^3 ~ 5e-11 of the motion)
    peak_qd = np.max(np.abs(plan.qd))
    assert np.max(np.abs(plan.qd[[0, -1]])) < 1e-6 * peak_qd
    assert np.max(np.abs(plan.qdd[[0, -1]])) < 1e-3 * np.max(np.abs(plan.qdd))
    # the reference model's peak joint rates: Arm-a <= 0.85 deg/s, Arm-b <= 0.21 deg/s
    assert np.degrees(np.max(np.abs(plan.qd[:, :7]))) <= 0.85
    assert np.degrees(np.max(np.abs(plan.qd[:, 7:]))) <= 0.21


def test_central_differences_of_a_cubic_are_exact():
    dt = 0.1
    t = dt * np.arange(50)
    q = np.stack([t ** 3, -2 * t ** 3], axis=1)
    qd, qdd = central_differences(q, dt)
    # central differences of t^3: 3 t^2 + dt^2 (rate) and exactly 6 t (acceleration)
    for col, c in ((0, 1.0), (1, -2.0)):
        np.testing.assert_allclose(qd[1:-1, col], c * (3 * t[1:-1] ** 2 + dt ** 2), rtol=1e-12)
        np.testing.assert_allclose(qdd[1:-1, col], c * 6 * t[1:-1], rtol=1e-10, atol=1e-10)


def test_joint_interpolation_between_samples(plan):
    q, qd, qdd = np.empty(17), np.empty(17), np.empty(17)
    plan.joints_at(12.0, q, qd, qdd)
    np.testing.assert_array_equal(q, plan.q[1200])
    plan.joints_at(12.0 - 1e-13, q, qd, qdd)       # a time a rounding error off a sample is that sample
    np.testing.assert_array_equal(q, plan.q[1200])
    plan.joints_at(12.0025, q, qd, qdd)
    np.testing.assert_allclose(q, 0.75 * plan.q[1200] + 0.25 * plan.q[1201], rtol=1e-14)
    plan.joints_at(-1.0, q, qd, qdd)
    np.testing.assert_array_equal(q, plan.q[0])
    assert not qd.any() and not qdd.any()
    plan.joints_at(100.0, q, qd, qdd)
    np.testing.assert_array_equal(q, plan.q[-1])
    assert not qd.any() and not qdd.any()


def test_plan_is_cached_per_settings(plan):
    again = BaseController(ControllerSettings.from_parameters(method=2, uncertainty=0.1)).initialize()
    assert again is plan      # the plan does not depend on the law or on the model uncertainty


def test_unreachable_target_pose_fails_with_a_clear_message(model):
    q0 = np.concatenate([model.params.mission.arm_a_initial, model.params.mission.arm_b_initial])
    ik = DualArmIK(model, NumpyKinematics(model, np.zeros(3), np.eye(3)), q0)
    mission = Mission.from_parameters(model)
    far = mission.initial.copy()
    far[0] += 3.0          # 3 m further out: beyond Arm-a's 3.4 m reach from the shoulder
    with pytest.raises(IKError, match="Arm-a.*out of reach"):
        ik.solve_pose(far, q0)


def test_bad_mission_settings_are_rejected():
    with pytest.raises(PlanningError, match="mission.tf"):
        Mission(0.0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(SettingsError, match=r"mission.tf = -5.0"):
        BaseController(ControllerSettings.from_parameters(tf=-5.0))
    with pytest.raises(SettingsError, match=r"mission.targetf.r"):
        BaseController(ControllerSettings.from_parameters(target_final_position=np.array([1.0, np.nan, 0.0])))
