"""The controller numerics in C (fmu_src/core/satctl.c, through controller/ccontroller.py) against the
Python reference (controller/*.py): quintic, rotation error and inverse kinematics, the whole plan,
the planned joint motion at any time, feedforward, laws, allocation, the random generator and the
sensor, full step sequences, and the validation messages.

Tolerances: the C code follows the reference's order of operations, but numpy's small matrix
products go through BLAS (other summation orders, FMA), so single results differ by a few ulp;
each test states the bound it uses and why."""
import ctypes
import math
import subprocess
import sys

import numpy as np
import pytest

from satfmu.controller import ccontroller as cc
from satfmu.controller.allocation import Allocator
from satfmu.controller.base_controller import BaseController
from satfmu.controller.ccontroller import NativeController
from satfmu.controller.ik import CoreKinematics, DualArmIK
from satfmu.controller.internal_model import InternalModel, scaled_parameters
from satfmu.controller.laws import BACKSTEPPING, FF_PD, PD
from satfmu.controller.planning import PlanningError, TipOffsets, central_differences, desired_tips, quintic
from satfmu.controller.settings import ControllerSettings, SettingsError
from satfmu.plant import build_model
from satfmu.plant import newton_euler as ne
from satfmu.plant.rotations import euler_xyz_to_matrix, euler_zyx_to_matrix, rotation_error

EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def settings(params):
    return ControllerSettings.from_parameters(params)


@pytest.fixture(scope="module")
def reference(settings):
    """The Python BaseController, planned (Python IK on the C core's kinematics)."""
    c = BaseController(settings)
    c.initialize()
    return c


@pytest.fixture(scope="module")
def native(settings, params):
    c = NativeController(settings, params)
    c.initialize()
    return c


def python_solver(reference, settings):
    q_rest = np.concatenate([reference.params.mission.arm_a_initial, reference.params.mission.arm_b_initial])
    kin = CoreKinematics(reference.internal.core, settings.base_desired_position,
                         euler_xyz_to_matrix(settings.base_desired_euler_xyz))
    return DualArmIK(reference.model, kin, q_rest)


def test_binding_imports_no_scipy():
    """The pythonfmu runtime imports the binding: no SciPy anywhere in its import chain."""
    code = ("import sys; import satfmu.controller.ccontroller as c; import satfmu.controller.settings; "
            "assert 'scipy' not in sys.modules, sorted(m for m in sys.modules if 'scipy' in m); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_struct_mirrors_match_the_library():
    lib = cc.load_controller_library()
    assert lib.satctl_robot_size() == ctypes.sizeof(cc.SatctlRobot)
    assert lib.satctl_settings_size() == ctypes.sizeof(cc.SatctlSettings)
    assert lib.satctl_sensor_size() == ctypes.sizeof(cc.SatctlSensor)


# ------------------------------------------------------------------ planning

def test_quintic_is_the_reference_bit_for_bit():
    """Same polynomial, same operations (no BLAS involved): identical doubles, including the clamps."""
    taus = np.concatenate([np.random.default_rng(1).uniform(-0.2, 1.2, 500), [0.0, 1.0, 0.5, -0.0, 1e-300]])
    for tau in taus:
        assert cc.quintic(float(tau)) == quintic(float(tau))


def test_rotation_error_is_the_reference():
    """Random rotations at angles from 1e-14 to pi - 1e-12 (both branches of Shepperd's method): C and
    numpy within 1e-12 rad (the product R_a R_d^T is a BLAS product in numpy, a few ulp apart, and the
    quaternion route's sensitivity to them is O(1) at every angle); exactly zero for equal rotations."""
    rng = np.random.default_rng(2)
    near_pi = math.pi - np.array([1e-3, 1e-7, 1e-10, 1e-12])
    for angle in np.concatenate([[1e-14, 1e-9, 1e-6, 1e-3], rng.uniform(0.0, 3.0, 60), near_pi]):
        Rd = euler_zyx_to_matrix(rng.uniform(-3, 3, 3))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        Ra = (np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K) @ Rd
        c, ref = cc.rotation_error(Ra, Rd), rotation_error(Ra, Rd)
        assert np.max(np.abs(c - ref)) < 1e-12
        assert abs(np.linalg.norm(c) - angle) < 1e-9
    R = euler_zyx_to_matrix([0.3, -0.2, 0.1])
    assert not np.any(cc.rotation_error(R, R))


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-6, 0.5, 2.0, 3.0, math.pi - 1e-7, math.pi - 1e-12, math.pi])
def test_rotation_error_is_scipys_rotation_vector_up_to_pi(angle):
    """Against scipy.spatial.transform.Rotation (an independent implementation): the rotation vector of
    R_a R_d^T, 100 random axes and desired attitudes per angle, within 4e-15 rad (a few ulp of pi; the
    old acos-of-the-trace route was 1 % off at pi - 1e-7 and returned 0 at pi). At exactly pi the two
    directions of the axis are the same rotation: either is accepted."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(11)
    for _ in range(100):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        Rd = Rotation.random(random_state=rng).as_matrix()
        Ra = Rotation.from_rotvec(axis * angle).as_matrix() @ Rd
        want = (Rotation.from_matrix(Ra) * Rotation.from_matrix(Rd).inv()).as_rotvec()
        for got in (rotation_error(Ra, Rd), cc.rotation_error(Ra, Rd)):
            if angle == math.pi and np.dot(got, want) < 0:
                want = -want
            assert np.max(np.abs(got - want)) < 4e-15, (angle, got, want)


def test_one_pose_matches_the_python_ik(native, reference, settings, params):
    """One pose from the same guess: both solvers iterate the same Newton steps, their results agree to
    1e-12 rad (the brief's bound; measured ~1e-15: a few ulp of the angles, from BLAS's summation order),
    with the same iteration count. Rotation error: the task residual check of the IK at the solution."""
    rng = np.random.default_rng(3)
    solver = python_solver(reference, settings)
    plan = reference.plan
    for k in (0, 700, 1500, 3000, 4500, 6000):
        X = plan.target[k] + rng.normal(0, 1e-3, 6)
        guess = plan.q[max(k - 1, 0)] + rng.normal(0, 1e-4, 17)
        solver.iterations = 0
        q_py = solver.solve_pose(X, guess)
        q_c, it = native.solve_pose(X, guess)
        assert it == solver.iterations
        assert np.max(np.abs(q_c - q_py)) < 1e-12
        # the C tips are at the desired poses: kinematics of the result in numpy's rotation error
        (R7, p7), _ = desired_tips(TipOffsets.from_model(reference.model), X)
        pose, _ = reference.internal.core.arm_a_tip_and_jacobian(settings.base_desired_position,
                                                                 euler_xyz_to_matrix(settings.base_desired_euler_xyz),
                                                                 q_c)
        assert np.linalg.norm(rotation_error(R7, pose.R)) < 1e-11
        assert np.linalg.norm(pose.p - p7) < 1e-11


def test_whole_plan_matches_the_python_plan(native, reference, settings):
    """The default 60 s plan (6001 samples).

    Before t = 40 s the plans agree to a few ulp (measured q 7e-16, qd 1e-13, qdd 5e-11 rad/s^2). From
    ~40 s on the reference's own warm start (quadratic extrapolation 3 q[k-1] - 3 q[k-2] + q[k-3], with
    the slow null-space convergence of the late samples) amplifies round-off-level differences up to the
    IK's convergence tolerance (~5e-12 rad): the Python plan re-solved after a 1-ulp perturbation of three
    samples moves by as much (q 4.8e-12, qd 4.4e-10, qdd 1.7e-7 measured), which this test reproduces
    and uses as the bound (x 4) for the whole mission; q stays within the brief's 1e-10 rad."""
    c, p = native.plan, reference.plan
    assert c.q.shape == p.q.shape == (6001, 17)
    np.testing.assert_array_equal(c.t, p.t)
    np.testing.assert_array_equal(c.target, p.target)
    early = p.t < 40.0
    assert np.max(np.abs(c.q[early] - p.q[early])) < 1e-14
    assert np.max(np.abs(c.qd[early] - p.qd[early])) < 1e-12
    assert np.max(np.abs(c.qdd[early] - p.qdd[early])) < 1e-10
    # the rates and accelerations are the central differences of q
    qd, qdd = central_differences(c.q, c.dt)
    np.testing.assert_array_equal(c.qd, qd)
    np.testing.assert_array_equal(c.qdd, qdd)
    # the reference against itself: three samples moved by one ulp, re-solved to the end
    solver = python_solver(reference, settings)
    Q = p.q.copy()
    k0 = 3900
    Q[k0 - 3:k0] *= 1.0 + EPS * np.random.default_rng(0).choice([-1.0, 1.0], size=(3, 17))
    for k in range(k0, len(p.t)):
        Q[k] = solver.solve_pose(p.target[k], 3.0 * (Q[k - 1] - Q[k - 2]) + Q[k - 3])
    Qd, Qdd = central_differences(Q, p.dt)
    self_q, self_qd, self_qdd = (np.max(np.abs(a - b)) for a, b in ((Q, p.q), (Qd, p.qd), (Qdd, p.qdd)))
    assert self_q > 1e-13          # the amplification is real (else the bound below would be loose)
    dq, dqd, dqdd = (np.max(np.abs(a - b)) for a, b in ((c.q, p.q), (c.qd, p.qd), (c.qdd, p.qdd)))
    print(f"C vs Python plan: q {dq:.2e}, qd {dqd:.2e}, qdd {dqdd:.2e}; Python vs Python(1 ulp): "
          f"q {self_q:.2e}, qd {self_qd:.2e}, qdd {self_qdd:.2e}")
    assert dq < 1e-10 and dq < 4 * self_q
    assert dqd < 4 * self_qd
    assert dqdd < 4 * self_qdd
    # the iteration counts differ only where the paths have drifted apart by ~1e-12
    assert abs(c.ik_iterations - p.ik_iterations) < 0.01 * p.ik_iterations


def test_joints_at_is_plan_joints_at(native, reference):
    """Same snapping, same interpolation on the same samples: the C plan's joints_at equals
    Plan.joints_at of the C plan bit for bit (random times, sample instants +-1e-12, before 0, after
    tf), and the Python plan's to the plan bound above."""
    plan = native.plan
    rng = np.random.default_rng(4)
    k = rng.integers(0, len(plan.t), 60)
    times = np.concatenate([rng.uniform(-1.0, 61.0, 300), plan.t[k], plan.t[k] + 1e-12, plan.t[k] - 1e-12,
                            [-5.0, -1e-12, 0.0, 1e-12, 0.005, 59.995, 60.0 - 1e-12, 60.0, 60.0 + 1e-12, 1e6]])
    out = [np.empty(17) for _ in range(3)]
    for t in times:
        plan.joints_at(float(t), *out)
        q, qd, qdd = native.joints_at(float(t))
        np.testing.assert_array_equal(q, out[0])
        np.testing.assert_array_equal(qd, out[1])
        np.testing.assert_array_equal(qdd, out[2])
    reference.plan.joints_at(30.004, *out)
    q, qd, qdd = native.joints_at(30.004)
    assert np.max(np.abs(q - out[0])) < 1e-14 and np.max(np.abs(qdd - out[2])) < 1e-10


def test_unreachable_target_raises_planning_error_naming_arm_and_sample(params):
    """The target carried 20 m away in 2 s: the IK fails at a sample of the path; the C message is the
    reference's (same arm, same sample: both paths are identical to round-off until the failure). The
    residual is printed to 3 digits; it is compared to 1e-6 relative (it comes out of 100 iterations of
    each implementation; a target that fails with a residual at round-off level prints different noise)."""
    import re
    s = ControllerSettings.from_parameters(params, tf=2.0)
    s.target_final_position = s.target_initial_position + np.array([0.0, 20.0, 0.0])
    with pytest.raises(PlanningError, match=r"^Arm-[ab] \(sample \d+ of the path\): the inverse kinematics did "
                                            r"not converge in 100 iterations") as c_err:
        NativeController(s, params).initialize()
    with pytest.raises(PlanningError) as py_err:
        BaseController(s, params).initialize()
    number = r"task residual ([0-9.e+-]+)"
    assert re.sub(number, "", str(c_err.value)) == re.sub(number, "", str(py_err.value))
    res_c, res_py = (float(re.search(number, str(e.value)).group(1)) for e in (c_err, py_err))
    assert res_c > 1e-6 and res_c == pytest.approx(res_py, rel=1e-6)


def test_joint_beyond_its_limit_is_the_reference_message(params):
    """Arm-b's joint limit cut to 2 deg: the plan is feasible kinematically but not within the limits."""
    import dataclasses
    tight = dataclasses.replace(params, arm_b=dataclasses.replace(params.arm_b, joint_limit=math.radians(2.0)))
    s = ControllerSettings.from_parameters(tight, tf=5.0)
    with pytest.raises(PlanningError, match=r"^joint armB\.q\[\d+\] reaches .* beyond its limit of 2\.0 deg") as c_err:
        NativeController(s, tight).initialize()
    with pytest.raises(PlanningError) as py_err:
        BaseController(s, tight).initialize()
    assert str(c_err.value) == str(py_err.value)


# ------------------------------------------------------------------ feedforward, laws, allocation

def random_motion(rng, q0):
    q = q0 + rng.normal(0, 0.05, 17)
    qd, qdd = rng.normal(0, 0.02, 17), rng.normal(0, 0.01, 17)
    r, R = rng.normal(0, 1e-3, 3), euler_xyz_to_matrix(rng.normal(0, 1e-2, 3))
    v, w = rng.normal(0, 1e-3, 3), rng.normal(0, 1e-3, 3)
    return r, R, v, w, q, qd, qdd


def test_feedforward_is_the_perturbed_models_reaction(params, q0):
    """Eq. 20 with random per-body errors: equal to the numpy Newton-Euler reaction of
    internal_model.scaled_parameters (1e-9 relative: an independent recursion in another order, as the
    existing feedforward tests use) and to InternalModel.feedforward on the same C core (1e-13 relative:
    the same internal model, built from the same products; measured: identical)."""
    rng = np.random.default_rng(7)
    for trial in range(4):
        s = ControllerSettings.from_parameters(
            params, uncertainty=0.03 * trial, base_mass_error=rng.uniform(-0.3, 0.3),
            base_inertia_error=rng.uniform(-0.3, 0.3), target_mass_error=rng.uniform(-0.3, 0.3),
            target_inertia_error=rng.uniform(-0.3, 0.3), arm_a_mass_error=rng.uniform(-0.3, 0.3, 7),
            arm_a_inertia_error=rng.uniform(-0.3, 0.3, 7), arm_b_cross_mass_error=rng.uniform(-0.3, 0.3),
            arm_b_cross_inertia_error=rng.uniform(-0.3, 0.3), arm_b_link_mass_error=rng.uniform(-0.3, 0.3),
            arm_b_link_inertia_error=rng.uniform(-0.3, 0.3), arm_b_camera_mass_error=rng.uniform(-0.3, 0.3),
            arm_b_camera_inertia_error=rng.uniform(-0.3, 0.3))
        native = NativeController(s, params)
        p = scaled_parameters(params, 1.0 + s.uncertainty, s.model_error())
        internal = InternalModel(params, s.uncertainty, errors=s.model_error())
        for _ in range(5):
            r, R, v, w, q, qd, qdd = random_motion(rng, q0)
            ff = native.feedforward(r, R, v, w, q, qd, qdd)
            ref = ne.reaction_wrench(build_model(p), ne.BaseMotion(r, R, v, w), q, qd, qdd)
            scale = np.max(np.abs(ref))
            np.testing.assert_allclose(ff, ref, rtol=1e-9, atol=1e-12 * scale)
            np.testing.assert_allclose(ff, internal.feedforward(r, R, v, w, q, qd, qdd), rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("method", [FF_PD, PD, BACKSTEPPING])
def test_law_is_control_wrench(params, method):
    """u = -(G x + sat(ff)) with G of laws.Gains.matrix on the nominal m_b, J_b: 1e-14 relative to the
    sum of the magnitudes of the terms (numpy's G @ x goes through BLAS: another summation order)."""
    from satfmu.controller.laws import control_wrench
    s = ControllerSettings.from_parameters(params, method=method, uncertainty=0.1, base_mass_error=0.4)
    native = NativeController(s, params)
    G = BaseController(s, params).gains.matrix()
    rng = np.random.default_rng(8)
    for _ in range(50):
        x = rng.normal(0, 1.0, 12) * np.repeat([1e-3, 1e-2, 1e-3, 1e-2], 3)
        ff = rng.normal(0, 1.0, 6) if method == FF_PD else np.zeros(6)
        ref = control_wrench(G, x, ff, np.empty(6))
        scale = np.abs(G) @ np.abs(x) + np.abs(ff)
        assert np.all(np.abs(native.law(x, ff) - ref) <= 1e-14 * scale)


@pytest.mark.parametrize("failed", [0, 1, 2, 3])
def test_allocation_is_the_allocator_and_reproduces_the_wrench(params, failed):
    """Thrusters + wheels give back the body wrench (1e-12 relative: 12 + 4 products summed) and equal
    Allocator.allocate to 1e-14 relative (the inverse of the wheel axes by the adjugate in C, by LU in
    numpy: a few ulp apart)."""
    native = NativeController(ControllerSettings.from_parameters(params, wheel_failed=failed), params)
    alloc = Allocator(params, failed)
    directions = np.array([t.direction for t in params.thrusters])
    positions = np.array([t.position for t in params.thrusters])
    axes = np.array([w.axis for w in params.wheels])
    rng = np.random.default_rng(9)
    cases = [(np.array(sg) * rng.uniform(0.01, 5.0, 3), rng.normal(0, 2.0, 3))
             for sg in np.ndindex(2, 2, 2)] + [(rng.normal(0, 1, 3), rng.normal(0, 1, 3)) for _ in range(30)]
    cases = [(np.where(np.array(F) == 0, 1.0, F) * 1.0, T) for F, T in cases] + [(np.zeros(3), np.zeros(3))]
    for F0, T0 in cases:
        thrust, wheel, tau = native.allocate(F0, T0)
        ref_thrust, ref_wheel = np.empty(12), np.empty(4)
        ref_tau = alloc.allocate(F0, T0, ref_thrust, ref_wheel)
        scale = max(np.max(np.abs(F0)), np.max(np.abs(T0)), 1e-300)
        assert np.all(thrust >= 0.0)
        assert np.max(np.abs(thrust - ref_thrust)) <= 1e-14 * scale
        assert np.max(np.abs(wheel - ref_wheel)) <= 1e-14 * scale
        assert np.max(np.abs(tau - ref_tau)) <= 1e-14 * scale
        if failed:
            assert wheel[failed - 1] == 0.0
        else:
            assert wheel[3] == 0.0
        F = thrust @ directions
        T = np.cross(positions, thrust[:, None] * directions).sum(axis=0) - wheel @ axes
        assert np.max(np.abs(F - F0)) <= 1e-12 * scale and np.max(np.abs(T - T0)) <= 1e-12 * scale


# ------------------------------------------------------------------ random numbers and the sensor

@pytest.mark.parametrize("seed", [0, 1, 42, 12345, 2**31 - 1])
def test_rng_is_the_python_reference_bit_for_bit(seed):
    from satfmu.controller.sensor import Xoshiro256pp
    a, b = Xoshiro256pp(seed), cc.NativeRng(seed)
    assert a.get_state() == list(b.state.s)
    assert [a.next() for _ in range(1000)] == [b.next() for _ in range(1000)]
    np.testing.assert_array_equal(np.array(a.normals(2000)), b.normals(2000))
    np.testing.assert_array_equal(np.array(a.normals(7)), b.normals(7))     # odd: last pair's second dropped
    assert a.get_state() == list(b.state.s)


def test_rng_normals_are_standard():
    """10^5 draws: mean within 5 sigma of 0 (sigma = 1/sqrt(n)), standard deviation within 5 sigma of 1
    (sigma ~ 1/sqrt(2n)), and the two halves of each Box-Muller pair uncorrelated (5/sqrt(n/2))."""
    n = 100_000
    for seed in (3, 4):
        z = cc.NativeRng(seed).normals(n)
        assert abs(z.mean()) < 5 / math.sqrt(n)
        assert abs(z.std() - 1.0) < 5 / math.sqrt(2 * n)
        assert abs(np.mean(z[0::2] * z[1::2])) < 5 / math.sqrt(n / 2)
        assert abs(np.mean(z ** 4) - 3.0) < 5 * math.sqrt(96 / n)       # kurtosis of a normal (var of z^4: 96)


def sensor_settings(params, delay=3, seed=77, **extra):
    std = dict(sensor_r_std=np.array([1e-5, 2e-5, 3e-5]), sensor_euler_std=np.array([2e-5, 0.0, 1e-5]),
               sensor_v_std=np.array([1e-6, 1e-6, 2e-6]), sensor_w_std=np.array([3e-6, 1e-6, 0.0]))
    bias = dict(sensor_r_bias=np.array([1e-5, -1e-5, 0.0]), sensor_w_bias=np.array([0.0, 2e-6, 0.0]))
    return ControllerSettings.from_parameters(params, sensor_delay=delay, sensor_seed=seed, **std, **bias, **extra)


def test_sensor_sequence_is_the_python_sensor_bit_for_bit(params):
    """300 measurements with noise, bias and a delay of 3 (every 7th without commit), a state round trip
    in the middle: the C sensor returns the Python Sensor's values bit for bit, and their generator
    states stay equal."""
    s = sensor_settings(params)
    native = NativeController(s, params)
    assert native.sensor_active
    ref = s.sensor()
    rng = np.random.default_rng(10)
    x = rng.normal(0, 1, (300, 12)) * np.repeat([1e-4, 1e-4, 1e-5, 1e-5], 3)

    def words(state: bytes):
        return [int.from_bytes(state[8 * i:8 * i + 8], sys.byteorder) for i in range(4)]

    saved, recorded = None, []
    for j, xj in enumerate(x):
        commit = j % 7 != 3
        recorded.append(native.measure(xj, commit))
        np.testing.assert_array_equal(recorded[-1], ref.measure(xj, commit))
        if j == 150:
            saved = native.sensor_state(), ref.get_state()
            assert words(saved[0]) == saved[1]["rng"]
            assert saved[1]["samples"] == cc.SatctlSensor.from_buffer_copy(saved[0]).samples
    # restore the state after step 150 in both and replay the rest
    native.set_sensor_state(saved[0])
    ref.set_state(saved[1])
    for j in range(151, len(x)):
        commit = j % 7 != 3
        again = native.measure(x[j], commit)
        np.testing.assert_array_equal(again, recorded[j])
        np.testing.assert_array_equal(again, ref.measure(x[j], commit))
    native.reset_sensor()
    ref.reset()
    np.testing.assert_array_equal(native.measure(x[0]), ref.measure(x[0]))
    # a state of the wrong size or one that does not fit this sensor is refused
    with pytest.raises(ValueError, match="bytes, expected"):
        native.set_sensor_state(saved[0][:-8])
    other = NativeController(sensor_settings(params, delay=1), params)
    for _ in range(3):
        native.measure(x[0])
    with pytest.raises(ValueError, match="does not fit this sensor"):
        other.set_sensor_state(native.sensor_state())


def test_no_sensor_uses_the_plant_outputs_exactly(native):
    assert not native.sensor_active
    x = np.random.default_rng(11).normal(0, 1, 12)
    assert native.measure(x).tobytes() == x.tobytes()


# ------------------------------------------------------------------ full steps

OUTPUTS = ("thrust", "wheel_tau", "q", "qd", "qdd", "cmd", "ff", "target")
STEP_CASES = {
    "FF+PD": dict(method=FF_PD),
    "FF+PD limited, model error, wheel 2 failed": dict(method=FF_PD, ff_limit_force=0.05, ff_limit_torque=0.1,
                                                      uncertainty=0.1, target_mass_error=0.2,
                                                      arm_b_link_inertia_error=-0.3, wheel_failed=2),
    "PD": dict(method=PD, wheel_failed=1),
    "Backstepping": dict(method=BACKSTEPPING, wheel_failed=3),
    "FF+PD with sensor": dict(method=FF_PD, sensor_delay=2, sensor_seed=5,
                              sensor_r_std=np.full(3, 1e-5), sensor_euler_std=np.full(3, 2e-5),
                              sensor_v_std=np.full(3, 1e-6), sensor_w_std=np.full(3, 1e-6),
                              sensor_r_bias=np.array([1e-5, 0.0, -1e-5])),
    "FF+PD estimated acceleration": dict(method=FF_PD, ff_base_accel=1, ff_accel_tau=0.02),
    "Backstepping, wheel 3 reported failed": dict(method=BACKSTEPPING),
}
#: compensated tracking: both controllers solve the IK at every step (test_compensated_step_sequence)
COMPENSATED_CASES = {
    "FF+PD compensated": dict(method=FF_PD, arm_tracking=1),
    "PD compensated, lead 3": dict(method=PD, arm_tracking=1, arm_lead=3),
    "FF+PD compensated, estimated acceleration, sensor": dict(method=FF_PD, arm_tracking=1, ff_base_accel=1,
                                                              ff_accel_tau=0.0, sensor_delay=1,
                                                              sensor_w_std=np.full(3, 1e-6)),
}
#: cases whose plant reports wheel flags: (step from which the wheel is reported failed, wheel 1..4)
WHEEL_REPORTS = {"Backstepping, wheel 3 reported failed": (120, 3), "FF+PD compensated": (200, 4),
                 "PD compensated, lead 3": (50, 1)}


def run_steps(py, native, x, h=0.007):
    """Both controllers over len(x) steps from t = 0 (every 5th step without commit; the native one
    alternately through step and step_x); x: 12 measured numbers per step, or 16 with the wheel.ok
    flags; the outputs as arrays per output name."""
    ref = {k: [] for k in OUTPUTS}
    got = {k: [] for k in OUTPUTS}
    for j in range(len(x)):
        t, commit = h * j, j % 5 != 2
        ok = x[j, 12:] if x.shape[1] > 12 else None
        o = py.step(t, x[j, 0:3], x[j, 3:6], x[j, 6:9], x[j, 9:12], commit, ok)
        for k in OUTPUTS:
            ref[k].append(getattr(o, k).copy())
        o = native.step(t, x[j, 0:3], x[j, 3:6], x[j, 6:9], x[j, 9:12], commit, ok) if j % 2 \
            else native.step_x(t, x[j].copy(), commit)
        for k in OUTPUTS:
            got[k].append(getattr(o, k).copy())
    return {k: np.array(v) for k, v in got.items()}, {k: np.array(v) for k, v in ref.items()}


def relative_errors(got, ref):
    """Per output: max |a - b| / max(|b|, largest |b| of that output over the run)."""
    out = {}
    for k in OUTPUTS:
        a, b = got[k], ref[k]
        scale = max(np.max(np.abs(b)), 1e-300)
        out[k] = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), scale)))
    return out


@pytest.mark.parametrize("case", list(STEP_CASES))
def test_step_sequence_is_the_base_controller(params, case):
    """The first 2 s of the mission at h = 7 ms (samples and in-between instants; every 5th step without
    commit), random measured states.

    With the same plan (the Python controller given the C plan's samples): every output equals
    BaseController's to 1e-12 relative to max(|ref|, the output's largest |ref| over the run). The
    output's scale is the right yardstick: a component of a wrench or of a joint-rate vector is a sum of
    terms of the output's size (G x + ff, R^T u, Newton-Euler sums) and may cancel to far below it; the
    ~1e-15 errors of such sums are relative to the terms, not to the result.

    With each its own plan: q and the target still to 1e-12. The plans' q differ by ~1 ulp in this part
    of the mission, which the central differences divide by 2 dt and dt^2: qd and qdd to 2 ulp of the
    largest angle per difference (x 2; measured 1.75), i.e. ~7e-12 rad/s^2 against the small rates of
    the quintic's first 2 s (|qdd| < 2e-4 rad/s^2): 4e-8 relative; ff, cmd, thrust and wheels, linear in
    qdd here, to twice the relative qdd difference (measured 1e-10 .. 3e-9)."""
    s = ControllerSettings.from_parameters(params, **STEP_CASES[case])
    native = NativeController(s, params)
    native.initialize()
    x = measured_states(286, case)

    py = BaseController(s, params)
    py.initialize()
    got, ref = run_steps(py, native, x)
    own = relative_errors(got, ref)
    assert own["q"] <= 1e-12 and own["target"] <= 1e-12, own
    ulp_q = EPS * np.max(np.abs(ref["q"]))    # one ulp of the largest angle
    assert np.max(np.abs(got["qd"] - ref["qd"])) <= 2 * 2 * ulp_q / (2 * s.control_period)     # 2 ulp, x 2
    assert np.max(np.abs(got["qdd"] - ref["qdd"])) <= 2 * 4 * ulp_q / s.control_period ** 2
    downstream = max(own[k] for k in ("ff", "cmd", "thrust", "wheel_tau"))
    assert downstream <= 2 * own["qdd"] + 1e-12, own    # at most linear in the qdd difference

    native = NativeController(s, params)
    native.initialize()
    py = BaseController(s, params)
    py.plan = native.plan               # the same samples: the step alone
    py.initialize()
    got, ref = run_steps(py, native, x)
    same = relative_errors(got, ref)
    print(f"{case}: own plans {max(own.values()):.1e}, same plan {max(same.values()):.1e} "
          f"({max(same, key=same.get)})")
    assert max(same.values()) <= 1e-12, same
    if STEP_CASES[case]["method"] != FF_PD:
        assert not np.any(got["ff"])
    if "limited" in case:   # the limiter acted
        assert np.max(np.abs(got["ff"][:, :3])) == 0.05 or np.max(np.abs(got["ff"][:, 3:])) == 0.1


def measured_states(n, case=None):
    rng = np.random.default_rng(12)
    x = rng.normal(0, 1, (n, 12)) * np.repeat([1e-4, 2e-4, 1e-5, 3e-5], 3)
    if case in WHEEL_REPORTS:
        first, wheel = WHEEL_REPORTS[case]
        ok = np.ones((len(x), 4))
        ok[first:, wheel - 1] = 0.0
        x = np.hstack([x, ok])
    return x


@pytest.mark.parametrize("case", list(COMPENSATED_CASES))
def test_compensated_step_sequence_is_the_base_controller(params, case):
    """Compensated tracking, the same plan in both: each controller solves the IK at three instants
    per step by its own Newton iterations, which stop at the same fixed point to a few ulp (the task
    residual is evaluated to ~1 ulp of the 5 m tip positions): q and the target to 1e-12 relative; qd and
    qdd, central differences of those solutions over 10 ms, to 8 ulp of the largest angle per solution
    (x 2 per difference; / 2h and / h^2); the feedforward, linear in qdd (and in qd through small
    Coriolis terms), to twice the bound the qdd difference gives through the internal model's
    d ff / d qdd (its largest row sum, computed here), the law's wrench and the allocation in turn."""
    s = ControllerSettings.from_parameters(params, **COMPENSATED_CASES[case])
    native = NativeController(s, params)
    native.initialize()
    py = BaseController(s, params)
    py.plan = native.plan
    py.initialize()
    x = measured_states(286, case)
    got, ref = run_steps(py, native, x)
    err = relative_errors(got, ref)
    assert err["q"] <= 1e-12 and err["target"] <= 1e-12, err
    h = s.control_period
    ulp_q = 8 * EPS * np.max(np.abs(ref["q"]))
    dqd = np.max(np.abs(got["qd"] - ref["qd"]))
    dqdd = np.max(np.abs(got["qdd"] - ref["qdd"]))
    assert dqd <= 2 * 2 * ulp_q / (2 * h) and dqdd <= 2 * 4 * ulp_q / h ** 2, (dqd, dqdd, ulp_q)
    q0, _, _ = native.joints_at(0.0)
    zero = np.zeros(17)
    base = (np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3))
    A = np.array([native.feedforward(*base, q0, zero, e) - native.feedforward(*base, q0, zero, zero)
                  for e in np.eye(17)]).T                    # d ff / d qdd (6 x 17)
    bound = 2 * np.max(np.sum(np.abs(A), axis=1)) * 2 * 4 * ulp_q / h ** 2
    assert np.max(np.abs(got["ff"] - ref["ff"])) <= bound + 1e-15
    G = np.max(np.abs(got["cmd"] - ref["cmd"])), np.max(np.abs(got["thrust"] - ref["thrust"]))
    assert max(G) <= 4 * bound + 1e-14 * np.max(np.abs(ref["cmd"])), (G, bound)
    print(f"{case}: q {err['q']:.1e}, qd {dqd:.1e} rad/s, qdd {dqdd:.1e} rad/s2, ff {err['ff']:.1e} "
          f"(bound {bound:.1e} N / N m)")
    assert native.failed_arms == 0 and py.failed_arms == 0


def test_outputs_are_views_on_the_c_struct(native):
    o = native.outputs
    base = ctypes.addressof(o.struct)
    for name in OUTPUTS:
        assert getattr(o, name).ctypes.data == base + getattr(cc.SatctlOutputs, name).offset
    assert o.cmd_F.base is o.cmd or np.shares_memory(o.cmd_F, o.cmd)
    assert np.shares_memory(o.target_euler, o.target) and o.target_euler.ctypes.data == o.target.ctypes.data + 24
    x = np.zeros(12)
    before = o.thrust.copy()
    assert native.step_x(30.0, x) is o
    assert not np.array_equal(before, o.thrust) or np.any(o.cmd)
    with pytest.raises(TypeError):
        native.step_x(30.0, np.zeros(12, dtype=np.float32))


def test_step_before_initialize_is_an_error(settings, params):
    c = NativeController(settings, params)
    assert not c.initialized and c.plan is None
    with pytest.raises(RuntimeError, match="before initialize"):
        c.step_x(0.0, np.zeros(12))
    c.initialize()
    assert c.initialized


# ------------------------------------------------------------------ validation

BAD_SETTINGS = [
    dict(method=7), dict(method=0), dict(kp_bar_p=0.0), dict(c2_o=-1.5), dict(ff_limit_torque=float("nan")),
    dict(tf=float("inf")), dict(kd_bar_o=-1e16), dict(c1_p=-0.0001), dict(control_period=100.0),
    dict(tf=0.1, control_period=0.25), dict(uncertainty=-1.0), dict(uncertainty=1.0),
    dict(uncertainty=float("nan")), dict(wheel_failed=4), dict(wheel_failed=-1),
    dict(target_final_position=[0.0, float("nan"), 0.0]), dict(base_desired_euler_xyz=[float("inf"), 0.0, 0.0]),
    dict(arm_a_inertia_error=np.array([0, 0, -2.0, 0, 0, 0, 0])), dict(target_mass_error=-1.0),
    dict(arm_b_camera_inertia_error=float("-inf")), dict(base_mass_error=-1.25),
    dict(sensor_r_std=[1e-5, -1e-5, 0.0]), dict(sensor_w_bias=[float("inf"), 0.0, 0.0]),
    dict(sensor_delay=1001), dict(sensor_delay=-1), dict(sensor_seed=-5), dict(kp_bar_o=123456789.123),
    dict(c1_o=-5e-324), dict(kd_bar_p=-0.1), dict(c2_p=-2.5e-07), dict(kp_bar_o=-1e15), dict(kp_bar_o=-1.5e16),
    dict(control_period=1e-5, target_mass_error=-2.0),   # the C-only plan-size check comes after Python's
    dict(arm_tracking=2), dict(arm_tracking=-1), dict(arm_lead=101), dict(arm_lead=-1), dict(ff_base_accel=2),
    dict(ff_accel_tau=-0.01), dict(ff_accel_tau=float("nan")), dict(ff_accel_tau=float("inf")),
]


@pytest.mark.parametrize("bad", BAD_SETTINGS, ids=lambda d: ",".join(f"{k}={v!r}" for k, v in d.items()))
def test_validation_messages_are_the_python_ones(params, bad):
    """satctl_init refuses exactly what ControllerSettings.validate refuses, with the same message
    (numbers as Python's repr prints them; vectors given as lists, printed as Python prints lists)."""
    if bad.get("kp_bar_o") == 123456789.123:
        bad = dict(bad, kp_bar_p=-123456789.123)    # a long repr
    s = ControllerSettings.from_parameters(params, **bad)
    with pytest.raises(SettingsError) as py_err:
        BaseController(s, params)
    with pytest.raises(SettingsError) as c_err:
        NativeController(s, params)
    assert str(c_err.value) == str(py_err.value)


def test_settings_c_cannot_hold_get_the_python_message(params):
    """A float method or a seed beyond int32 never reaches C: the reference's message is raised."""
    for bad, message in ((dict(method=1.0), "method = 1.0: unknown control law"),
                         (dict(sensor_seed=2**31), "sensor.seed = 2147483648: must be an integer")):
        with pytest.raises(SettingsError, match=message):
            NativeController(ControllerSettings.from_parameters(params, **bad), params)


def test_plan_size_is_limited(params):
    """The C plan has at most SATCTL_MAX_SAMPLES rows (the caller owns the buffer): a 60 s mission at
    plan.dt = 10 us is refused at initialisation with a message naming both settings."""
    s = ControllerSettings.from_parameters(params, control_period=1e-5)
    with pytest.raises(SettingsError, match=r"^plan\.dt = 1e-05: mission\.tf = 60\.0 would need 6000001 plan "
                                            r"samples, more than 1000001"):
        NativeController(s, params)
    # the largest accepted: tf / plan.dt = 1e6
    NativeController(ControllerSettings.from_parameters(params, tf=1.0, control_period=1e-6), params)


def test_allocation_layout_errors_are_the_allocator_messages(params):
    import dataclasses
    bad = dataclasses.replace(params, thruster_pairs={**params.thruster_pairs, "y": (5, 6)})
    s = ControllerSettings.from_parameters(bad)
    with pytest.raises(SettingsError) as py_err:
        BaseController(s, bad)
    with pytest.raises(SettingsError, match=r"^thruster_pairs\.y = \(5, 6\): the pair must push") as c_err:
        NativeController(s, bad)
    assert str(c_err.value) == str(py_err.value)


# ------------------------------------------------------------------ the C file itself

def test_unity_build_and_no_mutable_static_state(tmp_path):
    """Every file of the C core (CORE_SOURCES: satdyn.c, satdyn_model.c, satctl.c) compiles warning-free
    (the project's strict flags) as its own translation unit, and all of them in one unity translation
    unit (SATDYN_STATIC + SATCTL_STATIC, as a native FMU does); no object has writable data (no global
    or static mutable state); the model is built in satdyn_model.c alone; the unity program's random
    numbers are the Python reference's."""
    from satfmu.fmu_src.cc import OPT_FLAGS, STRICT_FLAGS, compile_program, find_compiler
    from satfmu.plant.cdynamics import CORE_DIR, CORE_SOURCES
    from satfmu.controller.sensor import Xoshiro256pp

    for source in CORE_SOURCES:
        obj = tmp_path / (source.stem + ".o")
        subprocess.run([*find_compiler(), *STRICT_FLAGS, *OPT_FLAGS, f"-I{CORE_DIR}", "-c",
                        str(source), "-o", str(obj)], check=True, capture_output=True, text=True)
        symbols = subprocess.run(["nm", str(obj)], check=True, capture_output=True, text=True).stdout.splitlines()
        writable = [line for line in symbols if line.split()[-2] in "bBdDcC" and len(line.split()) >= 2]
        assert writable == [], (source.name, writable)
        defines_init = any(line.endswith(" T sat_model_init") for line in symbols)
        assert defines_init == (source.name == "satdyn_model.c")   # satctl and the recursion only reference it
    src = tmp_path / "unity.c"
    includes = "".join(f'#include "{f.name}"\n' for f in CORE_SOURCES)
    src.write_text('#define SATDYN_STATIC\n#define SATCTL_STATIC\n' + includes + '#include <inttypes.h>\n'
                   'int main(void)\n{\n    satctl_rng r;\n    double z[4];\n    satctl_rng_seed(&r, 2026);\n'
                   '    printf("%" PRIu64 "\\n", satctl_rng_next(&r));\n    satctl_rng_normals(&r, z, 4);\n'
                   '    for (int i = 0; i < 4; ++i)\n        printf("%.17g\\n", z[i]);\n    return 0;\n}\n')
    exe = compile_program([src], tmp_path / "unity", include_dirs=[CORE_DIR])
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    ref = Xoshiro256pp(2026)
    assert int(out[0]) == ref.next()
    assert [float(v) for v in out[1:]] == ref.normals(4)
