"""Compensated arm tracking, the estimated base acceleration, the wheel flags and the nonlinear
Backstepping attitude law of the controller (C numerics; the Python references agree with them
step by step in tests/test_controller_core.py)."""
import math

import numpy as np
import pytest

from satfmu.controller.ccontroller import NativeController
from satfmu.controller.laws import BACKSTEPPING, backstepping_gains, backstepping_torque, euler_rate_matrix
from satfmu.controller.planning import target_frame
from satfmu.controller.sensor import AccelerationEstimate
from satfmu.controller.settings import ControllerSettings
from satfmu.controller.tracking import rotate
from satfmu.plant.cdynamics import CoreModel
from satfmu.plant.rotations import euler_xyz_to_matrix, matrix_to_euler_xyz, rotation_error


@pytest.fixture(scope="module")
def core(params):
    return CoreModel(params)


def controller(params, **settings):
    c = NativeController(ControllerSettings.from_parameters(params, **settings), params)
    c.initialize()
    return c


def base_pose(t):
    """A base drifting and turning as the FF+PD base does, 10x larger: mm and 0.5 degree."""
    r = np.array([2e-3, -1e-3, 3e-3]) * math.sin(0.1 * t)
    e = np.radians([0.3, -0.5, 0.4]) * math.sin(0.1 * t + 0.3)
    return r, e


def base_state(t, d=1e-4):
    r, e = base_pose(t)
    v = (base_pose(t + d)[0] - base_pose(t - d)[0]) / (2 * d)
    R = euler_xyz_to_matrix(e)
    dR = (euler_xyz_to_matrix(base_pose(t + d)[1]) - euler_xyz_to_matrix(base_pose(t - d)[1])) / (2 * d)
    W = dR @ R.T
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    return r, e, v, w


def test_compensated_joints_put_the_target_on_its_plan(params, core):
    """With the base 0.5 degree and 3 mm off its desired pose the planned joints miss the target's
    plan by millimetres (the lever arm); the compensated ones put the target centroid on it to 1e-9 m
    and 1e-9 rad and keep Arm-b's camera on its desired point and axis (lead 0: the command is for t)."""
    planned = controller(params, arm_tracking=0)
    comp = controller(params, arm_tracking=1, arm_lead=0)
    for t in (5.0, 24.0, 37.5, 55.0):
        r, e, v, w = base_state(t)
        R = euler_xyz_to_matrix(e)
        X = planned.step(t, r, e, v, w).target.copy()
        Rt_d, pt_d = target_frame(X)
        miss = core.target_pose(r, R, planned.outputs.q).p - pt_d
        assert np.linalg.norm(miss) > 1e-3                    # the lever arm: millimetres
        o = comp.step(t, r, e, v, w)
        np.testing.assert_array_equal(o.target, X)
        pose = core.target_pose(r, R, o.q)
        assert np.linalg.norm(pose.p - pt_d) < 1e-9
        assert np.linalg.norm(rotation_error(pose.R, Rt_d)) < 1e-9
        cam = core.monitoring_pose(r, R, o.q)
        (_, _), (Rm_d, pm_d) = desired_camera(comp, X)
        assert np.linalg.norm(cam.p - pm_d) < 1e-9
        assert np.dot(cam.R[:, 0], Rm_d[:, 0]) > 1 - 1e-15     # the optical axis on its desired direction
        assert comp.failed_arms == 0


def desired_camera(c, X):
    from satfmu.controller.planning import TipOffsets, desired_tips
    from satfmu.plant import build_model
    return desired_tips(TipOffsets.from_model(build_model(c.params)), X)


def test_compensated_rates_are_the_derivatives_of_the_joint_command(params):
    """Along a smoothly moving base, the commanded qd and qdd are the time derivatives of the commanded
    q (central differences of the command at +-10 ms with the base where it is then): within 1 % of the
    correction the compensation adds to the plan's rates, which the plant would otherwise not see."""
    comp = controller(params, arm_tracking=1, arm_lead=0)
    d = 0.01
    for t in (12.0, 30.0, 47.0):
        qs = []
        for tk in (t - d, t, t + d):
            r, e, v, w = base_state(tk)
            comp.step(tk, r, e, v, w)
            qs.append((comp.outputs.q.copy(), comp.outputs.qd.copy()))
        r, e, v, w = base_state(t)
        o = comp.step(t, r, e, v, w)
        plan_q, plan_qd, plan_qdd = comp.joints_at(t)
        fd = (qs[2][0] - qs[0][0]) / (2 * d)
        fdd = (qs[2][1] - qs[0][1]) / (2 * d)
        correction = np.max(np.abs(o.qd - plan_qd))
        assert correction > 1e-6
        assert np.max(np.abs(o.qd - fd)) < 0.01 * correction
        fd_plan = (comp.joints_at(t + d)[0] - comp.joints_at(t - d)[0]) / (2 * d)
        assert np.max(np.abs(plan_qd - fd_plan)) < 1e-6          # the plan itself is consistent
        # qdd: without the base acceleration (ff.base_accel = 0) the command's acceleration misses the
        # base's; the rates' differences stay within the size of that term
        assert np.max(np.abs(o.qdd - fdd)) < 10 * np.max(np.abs(fdd - plan_qdd)) + 1e-9


def test_lead_carries_the_base_forward(params):
    """arm.lead = k: the command at t is the lead-0 command at t + k h for the base carried forward
    at its measured rates (here: the base moving at constant v and w, so exactly where it will be)."""
    h = params.controller.control_period
    lead = controller(params, arm_tracking=1, arm_lead=2)
    now = controller(params, arm_tracking=1, arm_lead=0)
    r0, e0 = np.array([1e-3, 2e-3, -1e-3]), np.radians([0.2, -0.1, 0.3])
    v, w = np.array([1e-4, -2e-4, 5e-5]), np.array([3e-4, -1e-4, 2e-4])
    t = 20.0
    a = lead.step(t, r0, e0, v, w)
    R_later = rotate(euler_xyz_to_matrix(e0), w, 2 * h)
    b = now.step(t + 2 * h, r0 + v * 2 * h, matrix_to_euler_xyz(R_later), v, w)
    np.testing.assert_allclose(a.target, b.target, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.qd, b.qd, rtol=0, atol=1e-11)


def test_unreachable_compensation_falls_back_to_the_plan(params):
    """A measured base 2 m from its desired pose: no joint angles reach the target's plan; the arms
    follow the plan and the step says how many could not be solved."""
    comp = controller(params, arm_tracking=1, arm_lead=0)
    planned = controller(params)
    far = np.array([2.0, -1.5, 1.0])
    o = comp.step(30.0, far, np.zeros(3), np.zeros(3), np.zeros(3))
    assert comp.failed_arms >= 1
    p = planned.step(30.0, far, np.zeros(3), np.zeros(3), np.zeros(3))
    if comp.failed_arms == 2:
        np.testing.assert_array_equal(o.q, p.q)
    assert np.all(np.isfinite(o.thrust)) and np.all(np.isfinite(o.wheel_tau))


# ------------------------------------------------------------------ base acceleration


def test_acceleration_estimate_converges_to_a_constant_acceleration():
    """Rates ramping at a constant acceleration: the differences are exact, and the filter reaches the
    value geometrically, (tau / (tau + h))^k of it left after k steps."""
    h, tau = 0.01, 0.05
    a = np.array([1e-3, -2e-3, 5e-4, 1e-4, 0.0, -3e-4])
    est = AccelerationEstimate(tau)
    for k in range(200):
        out = est.estimate(k * h, a * k * h)
    left = (tau / (tau + h)) ** 199
    np.testing.assert_allclose(out, a * (1 - left), rtol=1e-9)
    assert np.all(np.abs(out - a) <= np.abs(a) * 1e-15 * 1e2 + np.abs(a) * left * 1.01)


def test_feedforward_with_the_acceleration_is_the_base_alone_loop(params):
    """With the base acceleration in the feedforward, the arms' reaction the law cancels includes the
    inertial part: ff(a) - ff(0) = -(H - M_b) a to first order, H the composite inertia about the base
    CoM and M_b the base's own (the arms and target, locked)."""
    c = controller(params, ff_base_accel=1)
    q, qd, qdd = c.joints_at(0.0)
    core = CoreModel(params)
    R = np.eye(3)
    H = core.composite_inertia(R, q)
    Mb = np.zeros((6, 6))
    Mb[:3, :3] = params.base.mass * np.eye(3)
    Mb[3:, 3:] = params.base.inertia
    a = np.array([1e-4, -2e-4, 1e-4, 3e-5, -1e-5, 2e-5])
    d = c.feedforward(np.zeros(3), R, np.zeros(3), np.zeros(3), q, np.zeros(17), np.zeros(17), a) \
        - c.feedforward(np.zeros(3), R, np.zeros(3), np.zeros(3), q, np.zeros(17), np.zeros(17))
    np.testing.assert_allclose(d, -(H - Mb) @ a, rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------ wheel flags


def test_reported_wheel_failure_switches_to_the_backup_allocation(params):
    """wheel.ok[k] = 0 (k = 1..3) from the plant gives the outputs of wheel.failed = k; a failed backup
    wheel (4) changes nothing while 1..3 work; a set wheel.failed wins over the flags."""
    x = (np.array([1e-4, -2e-4, 0.0]), np.radians([0.01, -0.02, 0.03]), np.array([1e-5, 0, 0]),
         np.array([0, 2e-5, -1e-5]))
    nominal = controller(params)
    ref = nominal.step(10.0, *x).wheel_tau.copy()
    for k in (1, 2, 3):
        ok = np.ones(4)
        ok[k - 1] = 0.0
        got = nominal.step(10.0, *x, wheel_ok=ok).wheel_tau.copy()
        want = controller(params, wheel_failed=k).step(10.0, *x).wheel_tau
        np.testing.assert_array_equal(got, want)
        assert got[k - 1] == 0.0 and got[3] != 0.0
    np.testing.assert_array_equal(nominal.step(10.0, *x, wheel_ok=[1, 1, 1, 0]).wheel_tau, ref)
    set2 = controller(params, wheel_failed=2)
    np.testing.assert_array_equal(set2.step(10.0, *x, wheel_ok=[0, 1, 1, 1]).wheel_tau,
                                  set2.step(10.0, *x).wheel_tau)
    assert nominal.failed_wheel([1, 0.2, 0, 1]) == 2 and nominal.failed_wheel([1, 1, 1, 1]) == 0


# ------------------------------------------------------------------ Backstepping on the nonlinear kinematics


def test_nonlinear_backstepping_is_the_linear_law_at_small_angles(params):
    """At 1e-4 rad and 1e-4 rad/s the nonlinear attitude torque equals -J_b[(1 + c1 c2) e + (c1 + c2) w]
    to second order (relative 1e-3); the C and numpy versions agree to round-off at any angle."""
    b = params.controller.backstepping
    J = params.base.inertia
    g = backstepping_gains(params.base.mass, J, b.c1_p, b.c2_p, b.c1_o, b.c2_o)
    c = controller(params, method=BACKSTEPPING)
    rng = np.random.default_rng(3)
    for _ in range(20):
        e, w = rng.normal(0, 1e-4, 3), rng.normal(0, 1e-4, 3)
        T = backstepping_torque(e, w, np.zeros(3), J, b.c1_o, b.c2_o)
        lin = -(g.Kp_o @ e + g.Kd_o @ w)
        assert np.linalg.norm(T - lin) <= 1e-3 * np.linalg.norm(lin)
        E, W = rng.normal(0, 0.6, 3), rng.normal(0, 0.05, 3)
        np.testing.assert_allclose(c.backstepping_torque(E, W),
                                   backstepping_torque(E, W, np.zeros(3), J, b.c1_o, b.c2_o), rtol=1e-12,
                                   atol=1e-12 * np.linalg.norm(J) * (1 + np.linalg.norm(E)))


def _rigid_attitude(euler0, law, J, t_end=60.0, h=0.01):
    """The base alone as a rigid body, J_I dw/dt + w x J_I w = T (inertial), its X-Y-Z Euler angles
    integrated through E^-1 w; RK4. Returns times, Euler angles, rates."""
    def f(x):
        e, w = x[:3], x[3:]
        R = euler_xyz_to_matrix(e)
        JI = R @ J @ R.T
        T = law(e, w)
        return np.concatenate([np.linalg.solve(euler_rate_matrix(e), w), np.linalg.solve(JI, T - np.cross(w, JI @ w))])
    x = np.concatenate([euler0, np.zeros(3)])
    out = [x]
    for _ in range(int(round(t_end / h))):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


def test_nonlinear_backstepping_decreases_its_lyapunov_function_from_large_angles(params):
    """From 40 / -30 / 50 degree (far beyond small angles) the closed loop with the base alone makes
    V = (|z1|^2 + |z2|^2) / 2 decrease at every step (z1 = e, z2 = w + c1 E z1), with
    dV/dt = -c1 |z1|^2 - c2 |z2|^2 to the integrator's accuracy, and the error shrink without
    overshoot."""
    b = params.controller.backstepping
    J = params.base.inertia
    law = lambda e, w: backstepping_torque(e, w, np.zeros(3), J, b.c1_o, b.c2_o)    # noqa: E731
    xs = _rigid_attitude(np.radians([40.0, -30.0, 50.0]), law, J)
    z1 = xs[:, :3]
    z2 = xs[:, 3:] + b.c1_o * np.einsum("kij,kj->ki", np.array([euler_rate_matrix(e) for e in z1]), z1)
    V = 0.5 * (np.sum(z1 ** 2, axis=1) + np.sum(z2 ** 2, axis=1))
    assert np.all(np.diff(V) < 0)
    dV = np.diff(V) / 0.01
    pred = -(b.c1_o * np.sum(z1 ** 2, axis=1) + b.c2_o * np.sum(z2 ** 2, axis=1))
    # trapezoidal rule on the 10 ms samples: local error ~ (h lambda)^2 / 12 <= 1e-2 for the fastest rate
    # lambda ~ 30 1/s of the first 0.1 s (measured 0.9 %), ~1e-5 afterwards
    np.testing.assert_allclose(dV, 0.5 * (pred[1:] + pred[:-1]), rtol=1e-2, atol=1e-12)
    # c1 = 0.024 1/s is the slow pole: exp(-0.024 * 60) = 0.24 of the error left, no overshoot past zero
    assert np.linalg.norm(z1[-1]) < 0.3 * np.linalg.norm(z1[0])
    assert np.all(np.sign(z1[-1]) == np.sign(z1[0]))
