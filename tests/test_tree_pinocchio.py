"""The general tree core (plant/ctree.py on fmu_src/core/sattree.c) held against Pinocchio.

Robots: the three test URDFs of tests/robots/ (read by plant/urdf.py's load_urdf; Pinocchio reads
them with its own URDF parser) and the reference combined system (plant/robot.py's from_parameters;
its Pinocchio model is built from the parameter set's D-H rows by tests/pin_reference.py, not from
from_parameters' output nor through a URDF, so the conversion of the D-H rows is checked too), each
on a free-floating base, all joints prescribed, all torque-driven, and a seeded mix. Compared at
seeded random states: base acceleration, joint accelerations, momentum, link and named frame
poses, the centre of mass. And plant/urdf.py's writer, its output read back by Pinocchio's
parser, against the original's Pinocchio model.

The Pinocchio side is first checked on its own (the ``test_pin_*`` tests): a wrong conversion of
its local-frame free flyer to the core's conventions must fail here, not pass silently.

Tolerance: 1e-10 relative, norm-wise, per quantity (base linear acceleration, base angular
acceleration, joint accelerations, P, L). Both sides are exact algorithms in double precision
(eps = 2.2e-16) with residuals of a few eps; the accelerations inherit them amplified by the
condition number kappa of the system solved (diagonally scaled: the choice of units is not
ill-conditioning): the reduced mass matrix in torque mode, its 6x6 base block in prescribed mode.
kappa stays below 1e5 for these robots (worst the reference in torque mode, about 4e4, from Arm-b's
60 light rows; ``test_pin_conditioning`` holds it), so eps kappa < 2.2e-11, under the tolerance,
while a modelling error (a wrong frame, a missing term, a coupling off) shows at 1e-3 or more.
Momentum needs no solve (the same tolerance, with margin); frame poses are compared to 1e-12 m.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import pin_reference as pr  # noqa: E402  (needs pinocchio)

ROBOTS_DIR = Path(__file__).parent / "robots"
URDFS = ("serial7", "branched", "prismatic_mimic")
ROBOTS = URDFS + ("reference",)
MODES = ("prescribed", "torque")
#: norm-wise relative tolerance of the comparisons (module docstring)
RTOL = 1e-10
#: random states per robot and mode
N_STATES = 4


def with_mode(robot, mode):
    """The robot with every joint in ``mode`` (a mimic joint takes its source's, the same)."""
    joints = tuple(dataclasses.replace(joint, mode=mode) for joint in robot.joints)
    return dataclasses.replace(robot, joints=joints)


@pytest.fixture(scope="module")
def references():
    """name -> PinReference (with the virtual wheels), built once."""
    from satfmu.plant import load_parameters

    refs = {name: pr.from_urdf(ROBOTS_DIR / f"{name}.urdf") for name in URDFS}
    refs["reference"] = pr.from_reference_parameters(load_parameters())
    return refs


@pytest.fixture(scope="module")
def robots():
    """(name, mode) -> Robot: the URDFs through load_urdf, the reference through from_parameters."""
    from satfmu.plant.robot import from_parameters
    from satfmu.plant.urdf import load_urdf

    out = {}
    for name in URDFS:
        for mode in MODES:
            out[name, mode] = load_urdf(ROBOTS_DIR / f"{name}.urdf", default_mode=mode)
    reference = from_parameters()
    for mode in MODES:
        out["reference", mode] = with_mode(reference, mode)
    return out


def random_state(rng, lower, upper):
    """A base state, and joint coordinates between lower and upper and rates."""
    return dict(r=rng.normal(size=3), R=pin.exp3(rng.normal(size=3)), v=0.2 * rng.normal(size=3),
                w=0.1 * rng.normal(size=3), q=rng.uniform(lower, upper), qd=0.3 * rng.normal(size=len(lower)))


def limits(robot):
    """The independent joints' limits, clipped to +-1.5 (rad or m); +-4 rad for a continuous joint
    (past pi, where its (cos, sin) configuration in Pinocchio wraps)."""
    clip = [4.0 if robot.joints[k].type == "continuous" else 1.5 for k in robot.independent]
    lower = np.array([max(robot.joints[k].lower, -c) for k, c in zip(robot.independent, clip)])
    upper = np.array([min(robot.joints[k].upper, c) for k, c in zip(robot.independent, clip)])
    return lower, upper


def unit_box(ref):
    """+-1 for every joint coordinate of a Pinocchio reference (its own checks need no limits)."""
    return -np.ones(ref.n_q), np.ones(ref.n_q)


def inputs(rng, ref, state, torque):
    """u (accelerations around 1 rad/s^2, forces scaled by the joint's inertia), a wrench, wheel momentum."""
    M = pin.crba(ref.model, ref.data, ref.configuration(state["r"], state["R"], state["q"]))
    scale = np.diag(ref.T.T @ (np.triu(M) + np.triu(M, 1).T) @ ref.T)[6:6 + ref.n_q]
    u = rng.normal(size=ref.n_q) * np.where(torque, scale, 1.0)
    wrench = np.concatenate([30.0 * rng.normal(size=3), 10.0 * rng.normal(size=3)])
    return u, wrench, 5.0 * rng.normal(size=3)


def relative(x, ref):
    """Norm-wise relative difference."""
    return float(np.linalg.norm(np.asarray(x) - ref) / np.linalg.norm(ref))


# ---- the Pinocchio side on its own ---------------------------------------------------------------

@pytest.mark.parametrize("name", ROBOTS)
def test_pin_momentum_rate_is_the_external_wrench(references, name):
    """dP/dt = F and dL/dt = r x F + T for Pinocchio's accelerations (internal forces cancel), in
    both modes and with spinning wheels: checks the wrench's frame and point and the base state's
    conversion (a local-frame wrench or a torque about the wrong point fails by O(1))."""
    ref = references[name]
    rng = np.random.default_rng(11)
    for torque in (np.zeros(ref.n_q, bool), np.ones(ref.n_q, bool)):
        s = random_state(rng, *unit_box(ref))
        u, wrench, h = inputs(rng, ref, s, torque)
        acc, qdd, nu_dot = ref.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], u, torque, wrench, h)
        config, nu = ref.configuration(s["r"], s["R"], s["q"]), ref.velocity(s["R"], s["v"], s["w"], s["qd"], h)
        dP, dL = ref.momentum_rate(config, nu, nu_dot)
        # the cancelling terms are at most m_total |a| (|r| + reach) ~ 1e4; rounding is 1e-16 of them
        scale = np.linalg.norm(wrench) + pin.computeTotalMass(ref.model) * np.linalg.norm(acc) * (1 + np.linalg.norm(s["r"]))
        assert np.linalg.norm(dP - wrench[:3]) < 1e-12 * scale
        assert np.linalg.norm(dL - (np.cross(s["r"], wrench[:3]) + wrench[3:])) < 1e-12 * scale


@pytest.mark.parametrize("name", ROBOTS)
def test_pin_classical_acceleration_by_finite_differences(references, name):
    """The base origin's classical acceleration and the angular acceleration (inertial axes) are the
    second and first derivatives of its position and angular velocity along the motion: central
    differences over +-1e-4 s (truncation ~1e-8, rounding ~1e-16/1e-8), tolerance 1e-6 relative."""
    ref = references[name]
    rng = np.random.default_rng(12)
    s = random_state(rng, *unit_box(ref))
    torque = np.ones(ref.n_q, bool)
    u, wrench, h = inputs(rng, ref, s, torque)
    acc, _, nu_dot = ref.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], u, torque, wrench, h)
    config, nu = ref.configuration(s["r"], s["R"], s["q"]), ref.velocity(s["R"], s["v"], s["w"], s["qd"], h)
    dt = 1e-4

    def base(t):  # the base pose and world angular velocity at t on the motion with constant nu_dot
        c = pin.integrate(ref.model, config, nu * t + 0.5 * nu_dot * t * t)
        R = pin.Quaternion(c[6], *c[3:6]).matrix()
        return c[:3], R @ (nu[3:6] + nu_dot[3:6] * t)

    (p_m, w_m), (p_0, _), (p_p, w_p) = base(-dt), base(0.0), base(dt)
    assert relative((p_p - 2 * p_0 + p_m) / dt**2, acc[:3]) < 1e-6
    assert relative((w_p - w_m) / (2 * dt), acc[3:]) < 1e-6
    assert relative((p_p - p_m) / (2 * dt), s["v"]) < 1e-6


@pytest.mark.parametrize("name", ["serial7", "branched"])
def test_pin_torque_mode_is_pinocchio_aba(name):
    """Without mimic joints, the projected-system solve (from crba and rnea) equals
    Pinocchio's articulated-body algorithm, a different recursion: 1e-12 relative."""
    ref = pr.from_urdf(ROBOTS_DIR / f"{name}.urdf", wheels=False)
    rng = np.random.default_rng(13)
    s = random_state(rng, *unit_box(ref))
    torque = np.ones(ref.n_q, bool)
    u, wrench, _ = inputs(rng, ref, s, torque)
    acc, qdd, _ = ref.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], u, torque, wrench)
    acc_aba, qdd_aba = ref.aba(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], u, wrench)
    assert relative(acc, acc_aba) < 1e-12 and relative(qdd, qdd_aba) < 1e-12


@pytest.mark.parametrize("name", ROBOTS)
def test_pin_momentum_two_ways(references, name):
    """The sum of the bodies' momenta equals Pinocchio's centroidal momentum shifted to the origin."""
    ref = references[name]
    rng = np.random.default_rng(14)
    s = random_state(rng, *unit_box(ref))
    h = rng.normal(size=3)
    P, L = ref.momentum(**s, h_wheels=h)
    P2, L2 = ref.centroidal_momentum(**s, h_wheels=h)
    assert relative(P2, P) < 1e-13 and relative(L2, L) < 1e-13


def test_pin_reference_model_is_the_numpy_newton_euler(references, model):
    """The Pinocchio model built from the D-H rows agrees with the project's numpy Newton-Euler
    reference (plant/newton_euler.py, itself held against the specialised C core): base
    acceleration with prescribed joints and momentum, with wheel momentum, 1e-10 relative."""
    from satfmu.plant import newton_euler as ne

    ref = references["reference"]
    expected = [f"armA_joint{i}" for i in range(1, 8)] + [
        f"armB_s{s}_uj1_{axis}" for s in range(1, 6) for axis in ("pitch", "yaw")]
    assert ref.independent == expected      # the reference's q order (docs/reference-model.md §4.1)
    rng = np.random.default_rng(15)
    for _ in range(3):
        s = dict(r=rng.normal(size=3), R=pin.exp3(rng.normal(size=3)), v=0.2 * rng.normal(size=3),
                 w=0.1 * rng.normal(size=3), q=rng.uniform(-1, 1, 17), qd=0.3 * rng.normal(size=17))
        qdd, wrench, h = rng.normal(size=17), np.concatenate([30 * rng.normal(size=3), 10 * rng.normal(size=3)]), 5 * rng.normal(size=3)
        acc, _, _ = ref.forward_dynamics(**s, u=qdd, torque=np.zeros(17, bool), wrench=wrench, h_wheels=h)
        acc_ne = ne.base_forward_dynamics(model, s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], qdd, wrench, h)
        assert relative(acc[:3], acc_ne[:3]) < RTOL and relative(acc[3:], acc_ne[3:]) < RTOL
        P, L = ref.momentum(**s, h_wheels=h)
        P_ne, L_ne = ne.momentum(model, s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], h)
        assert relative(P, P_ne) < RTOL and relative(L, L_ne) < RTOL


@pytest.mark.parametrize("name", ROBOTS)
def test_pin_conditioning(references, name):
    """The condition number behind the tolerance: the reduced mass matrix T^T M T of every robot,
    and its base block (the prescribed mode's system), diagonally scaled, stay below 1e5 at random
    states, so that eps kappa < 2.2e-11 (module docstring)."""
    ref = references[name]
    rng = np.random.default_rng(16)
    for _ in range(3):
        s = random_state(rng, *unit_box(ref))
        M = pin.crba(ref.model, ref.data, ref.configuration(s["r"], s["R"], s["q"]))
        A = ref.T.T @ (np.triu(M) + np.triu(M, 1).T) @ ref.T
        A = A[:6 + ref.n_q, :6 + ref.n_q]
        d = 1.0 / np.sqrt(np.diag(A))          # the units' scaling (m, rad, kg, kg m^2) is not ill-conditioning
        assert np.linalg.cond(d[:, None] * A * d[None, :]) < 1e5
        assert np.linalg.cond((d[:, None] * A * d[None, :])[:6, :6]) < 1e5


# ---- the robot descriptions and the core against Pinocchio ------------------------------------------

def order(robot, ref):
    """o with q_ref = q[o]: the robot's joint coordinates in the reference's order (matched by name)."""
    names = [robot.joints[k].name for k in robot.independent]
    assert sorted(names) == sorted(ref.independent)
    return np.array([names.index(name) for name in ref.independent])


def scatter(o, x_ref):
    """The inverse of x[o]: a reference-ordered vector in the robot's order."""
    x = np.empty_like(x_ref)
    x[o] = x_ref
    return x


@pytest.mark.parametrize("name", ROBOTS)
def test_couplings_match(references, robots, name):
    """Every moving joint's value, q_all = G q + g, is the same function of the joint coordinates
    (load_urdf's and from_parameters' mimic chains against the URDF's tags resolved here)."""
    robot, ref = robots[name, "prescribed"], references[name]
    G, g = robot.coupling_matrix()
    o = order(robot, ref)
    row = {ref.model.names[i]: ref.model.joints[i].idx_v - 6 for i in range(2, ref.model.njoints)}
    for k, joint in enumerate(robot.joints):
        np.testing.assert_array_equal(G[k][o], ref.G[row[joint.name], :ref.n_q], err_msg=joint.name)
        assert g[k] == pytest.approx(ref.g[row[joint.name]], abs=1e-15), joint.name
    assert len(robot.joints) == ref.model.njoints - 2 - len(ref.wheels)


@pytest.fixture(scope="module")
def trees(robots):
    """(name, mode) -> TreeDynamics, built on first use."""
    from satfmu.plant.ctree import TreeDynamics

    cache = {}

    def get(key, robot=None):
        if key not in cache:
            cache[key] = TreeDynamics(robots[key] if robot is None else robot)
        return cache[key]
    return get


def pin_pose(ref, state, o, robot, name):
    """Pinocchio's (R, p) of a link (its moving joint's frame, = the URDF link frame) or a named frame."""
    links = [link.name for link in robot.links]
    config = ref.configuration(state["r"], state["R"], state["q"][o])
    if name in links[1:]:
        pin.forwardKinematics(ref.model, ref.data, config)
        placement = ref.data.oMi[ref.model.getJointId(robot.joints[links.index(name) - 1].name)]
        return placement.rotation, placement.translation
    if name == links[0]:
        return state["R"], state["r"]
    return ref.frame_pose(state["r"], state["R"], state["q"][o], name)


@pytest.mark.parametrize("name", ROBOTS)
def test_frame_poses(references, robots, trees, name):
    """Every link's and named frame's pose, from the core (TreeDynamics.frame_pose) and from the
    Python reference (plant/robot.py frame_pose), against Pinocchio's forward kinematics: 1e-12
    (rad, m; rounding over <= 67 composed transforms of unit-size numbers is ~1e-14)."""
    from satfmu.plant.robot import frame_pose

    robot, ref = robots[name, "prescribed"], references[name]
    tree = trees((name, "prescribed"))
    o = order(robot, ref)
    names = [link.name for link in robot.links] + [frame.name for frame in robot.frames]
    assert names and all(ref.has_frame(f.name) for f in robot.frames)
    rng = np.random.default_rng(21)
    for _ in range(2):
        s = random_state(rng, *limits(robot))
        for frame in names:
            R_pin, p_pin = pin_pose(ref, s, o, robot, frame)
            R_py, p_py = frame_pose(robot, s["r"], s["R"], s["q"], frame)
            R_c, p_c = tree.frame_pose(s["r"], s["R"], s["q"], frame)
            for R, p in ((R_py, p_py), (R_c, p_c)):
                np.testing.assert_allclose(R, R_pin, rtol=0, atol=1e-12, err_msg=frame)
                np.testing.assert_allclose(p, p_pin, rtol=0, atol=1e-12, err_msg=frame)
        np.testing.assert_allclose(tree.center_of_mass(s["r"], s["R"], s["q"]),
                                   pin.centerOfMass(ref.model, ref.data, ref.configuration(s["r"], s["R"], s["q"][o])),
                                   rtol=0, atol=1e-12)


def modes_robot(robots, name, modes):
    """The robot with the given mode per independent joint (load_urdf's modes, or the reference's)."""
    if name == "reference":
        robot = robots[name, "prescribed"]
        source = {k: (k if j.mimic is None else j.mimic.source) for k, j in enumerate(robot.joints)}
        joints = tuple(dataclasses.replace(j, mode=modes[robot.joints[source[k]].name])
                       for k, j in enumerate(robot.joints))
        return dataclasses.replace(robot, joints=joints)
    from satfmu.plant.urdf import load_urdf

    return load_urdf(ROBOTS_DIR / f"{name}.urdf", modes=modes)


def methods(robot):
    """The core's forward-dynamics methods that apply to the robot (plant/ctree.py): rnea for all
    prescribed joints, aba unless a torque joint has mimic followers, crba and auto always."""
    torque = {k for k, j in enumerate(robot.joints) if j.mimic is None and j.mode == "torque"}
    followed = {j.mimic.source for j in robot.joints if j.mimic is not None}
    return ["auto", "crba"] + ([] if torque else ["rnea"]) + ([] if torque & followed else ["aba"])


def check_dynamics(ref, robot, tree, rng, n_states):
    """TreeDynamics (every applicable method) against Pinocchio at n_states random states; every
    other one without a wrench and wheel momentum (the defaults)."""
    o = order(robot, ref)
    torque = np.array([robot.joints[k].mode == "torque" for k in robot.independent])[o]
    applicable = methods(robot)
    for i in range(n_states):
        s = random_state(rng, *limits(robot))
        s_ref = dict(s, q=s["q"][o], qd=s["qd"][o])
        u_ref, wrench, h = inputs(rng, ref, s_ref, torque)
        extra = dict(wrench_ext=wrench, h_wheels=h) if i % 2 == 0 else {}
        acc_ref, qdd_ref, _ = ref.forward_dynamics(**s_ref, u=u_ref, torque=torque,
                                                   wrench=extra.get("wrench_ext"), h_wheels=extra.get("h_wheels"))
        for method in ("auto", "rnea", "aba", "crba"):
            if method not in applicable:
                with pytest.raises(ValueError, match="does not apply"):
                    tree.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], scatter(o, u_ref),
                                          method=method, **extra)
                continue
            acc, qdd = tree.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], scatter(o, u_ref),
                                             method=method, **extra)
            assert relative(acc[:3], acc_ref[:3]) < RTOL, method
            assert relative(acc[3:], acc_ref[3:]) < RTOL, method
            assert relative(qdd[o], qdd_ref) < RTOL, method
        P_ref, L_ref = ref.momentum(**s_ref, h_wheels=extra.get("h_wheels"))
        P, L = tree.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], **({"h_wheels": h} if extra else {}))
        assert relative(P, P_ref) < RTOL and relative(L, L_ref) < RTOL


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ROBOTS)
def test_dynamics_against_pinocchio(references, robots, trees, name, mode):
    """All prescribed (the base acceleration; qdd returned as given) and all torque-driven (base and
    joint accelerations), with an external wrench and wheel momentum or without: 1e-10 relative."""
    check_dynamics(references[name], robots[name, mode], trees((name, mode)),
                   np.random.default_rng([ROBOTS.index(name), MODES.index(mode)]), N_STATES)


@pytest.mark.parametrize("name", ROBOTS)
def test_mixed_modes_against_pinocchio(references, robots, trees, name):
    """A seeded mix of prescribed and torque-driven joints (at least one of each)."""
    rng = np.random.default_rng([7, ROBOTS.index(name)])
    robot = robots[name, "prescribed"]
    names = [robot.joints[k].name for k in robot.independent]
    torque = rng.permutation(np.arange(len(names)) % 2 == 0)
    mixed = modes_robot(robots, name, {n: ("torque" if t else "prescribed") for n, t in zip(names, torque)})
    check_dynamics(references[name], mixed, trees((name, "mixed"), mixed), rng, 2)


@pytest.mark.parametrize("name", ROBOTS)
def test_written_urdf_read_by_pinocchio(references, robots, tmp_path, name):
    """plant/urdf.py's writer, read back by Pinocchio's parser: the written robot (the reference's
    from_parameters; the test URDFs after load_urdf merged their fixed links and resolved their
    mimic chains) has the dynamics of the original's Pinocchio model, in torque mode (every mass,
    inertia, origin and coupling enters), and the named frames' poses: 1e-10 relative, 1e-12 m."""
    from satfmu.plant.urdf import write_urdf

    robot, ref = robots[name, "torque"], references[name]
    written = pr.from_urdf(write_urdf(robot, tmp_path / f"{name}.urdf"))
    assert sorted(written.independent) == sorted(ref.independent)
    w = np.array([ref.independent.index(n) for n in written.independent])   # q_written = q_ref[w]
    rng = np.random.default_rng([31, ROBOTS.index(name)])
    torque = np.ones(ref.n_q, bool)
    for _ in range(2):
        s = random_state(rng, *unit_box(ref))
        u, wrench, h = inputs(rng, ref, s, torque)
        s_w = dict(s, q=s["q"][w], qd=s["qd"][w])
        acc, qdd, _ = written.forward_dynamics(**s_w, u=u[w], torque=torque, wrench=wrench, h_wheels=h)
        acc_ref, qdd_ref, _ = ref.forward_dynamics(**s, u=u, torque=torque, wrench=wrench, h_wheels=h)
        assert relative(acc[:3], acc_ref[:3]) < RTOL and relative(acc[3:], acc_ref[3:]) < RTOL
        assert relative(qdd, qdd_ref[w]) < RTOL
        for frame in robot.frames:
            for x, x_ref in zip(written.frame_pose(s["r"], s["R"], s_w["q"], frame.name),
                                ref.frame_pose(s["r"], s["R"], s["q"], frame.name)):
                np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12, err_msg=frame.name)
