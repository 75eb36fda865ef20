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
from satfmu.controller.sensor import Sensor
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
