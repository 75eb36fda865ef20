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

# Check samples of docs/reference-model.md §6.3 (degrees, printed to 1e-4)
ARM_A_SAMPLES = {
    12: [2.3807, 41.2932, -6.8732, -105.4761, -3.8989, 64.0413, 4.7099],
    24: [3.0225, 37.7647, -8.4040, -99.5972, 0.5163, 59.8696, 4.6520],
    30: [3.4912, 35.1181, -9.5458, -94.9982, 3.9147, 56.6407, 4.3510],
    36: [3.9577, 32.2952, -10.7883, -89.9628, 7.6414, 53.1604, 3.7814],
    48: [4.5741, 27.8813, -12.8443, -81.9180, 13.7597, 47.7420, 2.3654],
}
ARM_B_SAMPLES = {
    12: [2.1954, 8.3753, -6.7387, 1.9871, -10.5048, -5.5950, -4.6233, -7.8270, 5.5770, -4.0002],
    30: [2.1163, 6.2051, -7.2275, 1.7812, -9.7181, -5.7742, -2.3640, -7.6548, 7.9255, -3.5426],
    48: [1.8115, 3.3416, -6.4425, 1.2230, -7.9924, -5.7016, -0.0982, -6.3866, 10.4389, -0.4519],
}
from reference_data import ARM_A_FINAL_DEG as ARM_A_FINAL, ARM_B_FINAL_DEG as ARM_B_FINAL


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


def test_plan_matches_reference_check_samples(plan):
    for t, want in ARM_A_SAMPLES.items():
        k = int(round(t / plan.dt))
        assert plan.t[k] == pytest.approx(t)
        got = np.degrees(plan.q[k, :7])
        assert np.max(np.abs(got - want)) < 1e-3, (t, got - want)
    for t, want in ARM_B_SAMPLES.items():
        k = int(round(t / plan.dt))
        got = np.degrees(plan.q[k, 7:])
        assert np.max(np.abs(got - want)) < 1e-3, (t, got - want)
    # the final angles are printed to 1e-6 degree: the optimum is the same to that level
    assert np.max(np.abs(np.degrees(plan.q[-1, :7]) - ARM_A_FINAL)) < 1e-5
    assert np.max(np.abs(np.degrees(plan.q[-1, 7:]) - ARM_B_FINAL)) < 1e-5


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
