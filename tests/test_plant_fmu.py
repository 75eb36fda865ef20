"""The CombinedSystem plant FMU against the numpy reference and the standards:
schema validation, hidden symbols, Model Exchange derivatives and outputs
equal to plant.newton_euler / plant.kinematics, actuator limits, the
RK4 substepping of Co-Simulation."""
from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from plant_fmu_harness import Plant, names
from satfmu.plant import build_model, load_parameters
from satfmu.plant.kinematics import target_pose
from satfmu.plant.newton_euler import BaseMotion, base_forward_dynamics, center_of_mass, momentum, reaction_wrench
from satfmu.plant.rotations import (cross, matrix_to_euler_xyz, matrix_to_euler_zyx, quat_derivative,
                                    quat_to_matrix)

PARAMS = load_parameters()
MODEL = build_model(PARAMS)

Q = names("armA.q", 7) + names("armB.q", 10)
QD = names("armA.qd", 7) + names("armB.qd", 10)
QDD = names("armA.qdd", 7) + names("armB.qdd", 10)
THRUST = names("thruster.F", 12)
TAU = names("wheel.tau", 4)
DIST = names("dist.F", 3) + names("dist.T", 3)
STATE_NAMES = (names("base.r", 3) + names("base.quat", 4) + names("base.v", 3) + names("base.w", 3)
               + names("wheel.speed", 4))

#: C core and numpy reference agree to 1e-9 relative (issue 3); the FMU adds only the wrench sums
RTOL = 1e-9


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_passes_fmpy_validation(plant_fmus, version):
    assert validate_fmu(str(plant_fmus[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_binary_exports_only_fmi_functions(plant_fmus, version, tmp_path):
    if shutil.which("nm") is None:
        pytest.skip("nm (binutils) is not installed")
    shutil.unpack_archive(plant_fmus[version], tmp_path, "zip")
    (binary,) = (tmp_path / "binaries").rglob("*.so")
    out = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
    symbols = [line.split()[-1] for line in out.stdout.splitlines() if line.strip()]
    prefix = f"fmi{version}"
    assert len([s for s in symbols if s.startswith(prefix)]) >= 40
    assert [s for s in symbols if not s.startswith(prefix)] == []


def test_state_order_in_model_description(plant_fmus):
    """The derivative list of the ModelStructure is the state vector the tests use."""
    p = Plant(plant_fmus[2], "ME")
    derivatives = [u.variable for u in p.md.derivatives]
    assert [d.derivative.name for d in derivatives] == STATE_NAMES
    p.free()


def random_point(rng):
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    x = np.concatenate([rng.normal(scale=0.5, size=3), quat, rng.normal(scale=0.02, size=3),
                        rng.normal(scale=0.02, size=3), rng.uniform(-300, 300, size=4)])
    q = np.concatenate([PARAMS.mission.arm_a_initial, PARAMS.mission.arm_b_initial]) + rng.normal(scale=0.2, size=17)
    qd = rng.normal(scale=0.05, size=17)
    qdd = rng.normal(scale=0.05, size=17)
    thrust = rng.uniform(0.0, 4.9, size=12)
    thrust[2], thrust[7] = 7.5, -1.0          # beyond the limits: the plant clamps to [0, Fmax]
    tau = rng.uniform(-3.5, 3.5, size=4)
    tau[1] = -6.0                             # beyond +-tau_max
    dist = rng.normal(scale=0.5, size=6)
    return x, q, qd, qdd, thrust, tau, dist


def expected(x, q, qd, qdd, thrust, tau, dist):
    """Base acceleration, external wrench and wheel momentum, from the parameter set and the numpy reference."""
    r, quat, v, w, speed = x[:3], x[3:7], x[7:10], x[10:13], x[13:]
    R = quat_to_matrix(quat)
    f = np.clip(thrust, 0.0, [t.max_thrust for t in PARAMS.thrusters])
    tau_applied = np.clip(tau, [-wh.max_torque for wh in PARAMS.wheels], [wh.max_torque for wh in PARAMS.wheels])
    F0, T0 = np.zeros(3), np.zeros(3)
    for fi, t in zip(f, PARAMS.thrusters):
        F0 += fi * t.direction
        T0 += cross(t.position, fi * t.direction)            # Eq. 26
    h = np.zeros(3)
    for k, wh in enumerate(PARAMS.wheels):
        T0 -= tau_applied[k] * wh.axis
        h += wh.inertia * speed[k] * wh.axis
    control = np.concatenate([R @ F0, R @ T0])
    wrench = control + dist
    acc = base_forward_dynamics(MODEL, r, R, v, w, q, qd, qdd, wrench, h)
    return dict(R=R, acc=acc, h=h, f=f, tau=tau_applied, control=control,
                speed_rate=tau_applied / np.array([wh.inertia for wh in PARAMS.wheels]))


def set_point(p, x, q, qd, qdd, thrust, tau, dist):
    p.set_states(x)
    p.set(dict(zip(Q + QD + QDD + THRUST + TAU + DIST, np.concatenate([q, qd, qdd, thrust, tau, dist]))))


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_derivatives_equal_numpy_forward_dynamics(plant_fmus, version):
    rng = np.random.default_rng(7 + version)
    p = Plant(plant_fmus[version], "ME", start={"dist.builtin": False})
    for _ in range(4):
        point = random_point(rng)
        set_point(p, *point)
        dx = p.derivatives()
        ref = expected(*point)
        x = point[0]
        np.testing.assert_array_equal(dx[:3], x[7:10])                       # dr/dt = v
        np.testing.assert_allclose(dx[3:7], quat_derivative(x[3:7], x[10:13]), rtol=0, atol=1e-15)
        a, alpha = ref["acc"][:3], ref["acc"][3:]
        assert np.max(np.abs(dx[7:10] - a)) <= RTOL * np.max(np.abs(a))
        assert np.max(np.abs(dx[10:13] - alpha)) <= RTOL * np.max(np.abs(alpha))
        np.testing.assert_allclose(dx[13:], ref["speed_rate"], rtol=1e-15)
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_outputs_equal_numpy(plant_fmus, version):
    """Reaction wrench, momenta, centre of mass, target pose, Euler angles, applied actuators."""
    rng = np.random.default_rng(11)
    p = Plant(plant_fmus[version], "ME", start={"dist.builtin": False})
    point = random_point(rng)
    set_point(p, *point)
    x, q, qd, qdd, *_ = point
    ref = expected(*point)
    R, acc, h = ref["R"], ref["acc"], ref["h"]
    base = BaseMotion(x[:3], R, x[7:10], x[10:13], acc[:3], acc[3:])

    def close(name, n, want, scale=None):
        got = p.get(names(name, n))
        scale = np.max(np.abs(want)) if scale is None else scale
        assert np.max(np.abs(got - want)) <= RTOL * scale, (name, got, want)

    close("reaction.F", 3, reaction_wrench(MODEL, base, q, qd, qdd)[:3])
    close("reaction.T", 3, reaction_wrench(MODEL, base, q, qd, qdd)[3:])
    P, L = momentum(MODEL, x[:3], R, x[7:10], x[10:13], q, qd, h)
    close("momentum.P", 3, P)
    close("momentum.L", 3, L)
    close("system.com", 3, center_of_mass(MODEL, x[:3], R, q))
    pose = target_pose(MODEL, x[:3], R, q)
    close("target.r", 3, pose.p)
    close("target.euler", 3, matrix_to_euler_zyx(pose.R), scale=1.0)
    close("base.euler", 3, matrix_to_euler_xyz(R), scale=1.0)
    close("control.F", 3, ref["control"][:3])
    close("control.T", 3, ref["control"][3:])
    np.testing.assert_array_equal(p.get(names("thruster.F_applied", 12)), ref["f"])
    np.testing.assert_array_equal(p.get(names("wheel.tau_applied", 4)), ref["tau"])
    np.testing.assert_array_equal(p.get(names("dist.F_applied", 3) + names("dist.T_applied", 3)), point[6])
    p.free()


def test_initial_state_from_parameters(plant_fmus):
    """The states start where the parameters say (euler0 -> quaternion, speed0 -> wheels)."""
    euler0 = [0.1, -0.2, 0.3]
    start = {"base.r0[1]": 1.5, "base.euler0[1]": euler0[0], "base.euler0[2]": euler0[1],
             "base.euler0[3]": euler0[2], "base.v0[3]": -0.01, "base.w0[2]": 0.002, "wheel.speed0[4]": 42.0}
    for version in (2, 3):
        p = Plant(plant_fmus[version], "ME", start=start)
        x = p.states()
        assert x[0] == 1.5 and x[9] == -0.01 and x[11] == 0.002 and x[16] == 42.0
        from satfmu.plant.rotations import euler_xyz_to_matrix
        np.testing.assert_allclose(quat_to_matrix(x[3:7]), euler_xyz_to_matrix(euler0), atol=1e-15)
        np.testing.assert_allclose(p.get(names("base.euler", 3)), euler0, atol=1e-15)
        p.free()


def test_builtin_disturbance_profile(plant_fmus):
    """dist.builtin adds d0 + d1 sin(2 pi t / T) of the parameter set to the extra disturbance inputs."""
    d = PARAMS.disturbance
    p = Plant(plant_fmus[2], "ME")
    p.set({"dist.F[2]": 0.5})
    p.set_time(13.0)
    want = d.wrench(13.0) + np.array([0, 0.5, 0, 0, 0, 0])
    np.testing.assert_allclose(p.get(names("dist.F_applied", 3) + names("dist.T_applied", 3)), want, rtol=1e-15)
    p.free()


def test_wheel_torque_cut_at_speed_limit(plant_fmus):
    """A wheel at its speed limit gets no torque that would speed it up further; braking torque still acts."""
    smax = PARAMS.wheels[0].max_speed
    p = Plant(plant_fmus[2], "ME", start={"wheel.speed0[1]": smax, "wheel.speed0[2]": -smax})
    p.set({"wheel.tau[1]": 1.0, "wheel.tau[2]": 1.0, "wheel.tau[3]": 1.0})
    np.testing.assert_array_equal(p.get(names("wheel.tau_applied", 4)), [0.0, 1.0, 1.0, 0.0])
    p.set({"wheel.tau[1]": -1.0})
    assert p.get(["wheel.tau_applied[1]"])[0] == -1.0
    p.free()


def test_step_not_a_multiple_of_solver_step_ends_with_a_shorter_substep(plant_fmus):
    """One step of 2.5 ms = substeps 1, 1, 0.5 ms: the same as three steps of 1, 1 and 0.5 ms."""
    start = {"base.v0[1]": 0.01, "base.w0[3]": 0.02, "armA.qd[2]": 0.01, "armA.qdd[4]": 0.02,
             "thruster.F[5]": 1.0, "wheel.tau[3]": 0.5}
    out = names("base.r", 3) + names("base.quat", 4) + names("base.v", 3) + names("base.w", 3)
    a = Plant(plant_fmus[2], start=start)
    a.step(0.0025)
    b = Plant(plant_fmus[2], start=start)
    for h in (0.001, 0.001, 0.0005):
        b.step(h)
    assert a.time == pytest.approx(b.time, abs=1e-18)
    np.testing.assert_allclose(a.get(out), b.get(out), rtol=1e-13, atol=1e-18)
    a.free()
    b.free()
