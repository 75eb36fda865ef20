"""The general tree core (fmu_src/core/sattree.c through plant/ctree.py) against the reference core
(satdyn), against itself (ABA vs CRBA), against closed forms and conservation laws, and its error messages.

Tolerances: the two cores compute the same sums in different orders and frames (sattree about the base
origin in inertial axes, satdyn chain by chain in link frames), so they agree to round-off: relative
1e-12 of each quantity's scale (the observed differences are ~1e-14). Conservation along RK4 is held to
a bound from the step size (see test_conservation_rk4).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from satfmu.plant.cdynamics import CoreModel
from satfmu.plant.ctree import TreeDynamics
from satfmu.plant.parameters import ParameterError, load_parameters
from satfmu.plant.robot import Frame, Joint, Link, Mimic, Robot, frame_pose, from_parameters
from satfmu.plant.rotations import euler_xyz_to_matrix, skew

RTOL = 1e-12


def close(a, b, rtol=RTOL):
    """|a - b| <= rtol * max(|a|, |b|, 1) elementwise-max (one scale per quantity)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1.0)
    return float(np.max(np.abs(a - b))) <= rtol * scale


@pytest.fixture(scope="module")
def reference():
    robot = from_parameters()
    return robot, TreeDynamics(robot), CoreModel()


def random_state(rng, n_q, scale=1.0):
    return dict(r=rng.uniform(-1, 1, 3), R=euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3)),
                v=scale * rng.uniform(-0.2, 0.2, 3), w=scale * rng.uniform(-0.2, 0.2, 3),
                q=rng.uniform(-1, 1, n_q), qd=scale * rng.uniform(-0.3, 0.3, n_q), u=rng.uniform(-0.5, 0.5, n_q),
                wext=rng.uniform(-2, 2, 6), hw=rng.uniform(-20, 20, 3))


# ---------------------------------------------------------------- the reference robot vs satdyn

def test_reference_robot_equals_satdyn(reference):
    robot, tree, core = reference
    assert tree.n_q == 17 and len(robot.joints) == 67      # q = [qa1..qa7, p1, y1, ..., p5, y5]
    rng = np.random.default_rng(7)
    for _ in range(8):
        s = random_state(rng, 17)
        acc_ref = core.base_forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], s["wext"],
                                             s["hw"])
        for method in ("auto", "rnea", "aba", "crba"):
            acc, qdd = tree.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], s["wext"],
                                             s["hw"], method=method)
            assert close(acc, acc_ref), method
            assert np.array_equal(qdd, s["u"])                # every joint prescribed: copied
            assert close(tree.last_reaction, core.last_reaction), method
            assert close(tree.last_H, core.last_H), method
        P, L = tree.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        P_ref, L_ref = core.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        assert close(P, P_ref) and close(L, L_ref)
        assert close(tree.center_of_mass(s["r"], s["R"], s["q"]), core.center_of_mass(s["r"], s["R"], s["q"]))
        target = core.target_pose(s["r"], s["R"], s["q"])
        R, p = tree.frame_pose(s["r"], s["R"], s["q"], "target")
        assert close(p, target.p) and close(R, target.R)


# ---------------------------------------------------------------- a hand-built tree

def _inertia(rng):
    """A physical inertia: principal moments obeying the triangle inequality, randomly rotated."""
    a, b = rng.uniform(0.2, 1.0, 2)
    c = rng.uniform(abs(a - b) + 0.05, a + b - 0.05) if a + b - 0.05 > abs(a - b) + 0.05 else a
    Q = euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3))
    return Q @ np.diag([a, b, c]) @ Q.T


def _axis(rng):
    x = rng.normal(size=3)
    return x / np.linalg.norm(x)


def make_tree(seed=3, torque_mimic=False) -> Robot:
    """A branched tree: revolute and prismatic joints, torque and prescribed ones, a mimic of a prescribed joint
    (multiplier 0.7, offset 0.2); with torque_mimic, also a mimic of a torque joint (-1.3, 0.1). The base CoM is
    off its frame origin."""
    rng = np.random.default_rng(seed)
    spec = [  # (type, parent, mode, mimic)
        ("revolute", 0, "torque", None),
        ("revolute", 1, "torque", None),
        ("prismatic", 2, "torque", None),
        ("revolute", 0, "prescribed", None),
        ("continuous", 4, "prescribed", Mimic(3, 0.7, 0.2)),
        ("revolute", 2, "torque", None),
        ("prismatic", 0, "prescribed", None),
    ]
    if torque_mimic:
        spec.append(("revolute", 5, "torque", Mimic(1, -1.3, 0.1)))
    links = [Link("base", 50.0, np.array([0.1, -0.05, 0.2]), 10 * _inertia(rng))]
    joints = []
    for k, (typ, parent, mode, mimic) in enumerate(spec):
        joints.append(Joint(f"j{k}", typ, parent, euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3)),
                            rng.uniform(-0.5, 0.5, 3), _axis(rng), mimic, mode))
        links.append(Link(f"l{k + 1}", float(rng.uniform(1, 5)), rng.uniform(-0.2, 0.2, 3), _inertia(rng)))
    frames = (Frame("tool", 3, euler_xyz_to_matrix([0.3, -0.2, 1.0]), np.array([0.1, 0.0, 0.3])),)
    return Robot("tree", tuple(links), tuple(joints), frames)


@pytest.fixture(scope="module")
def tree():
    robot = make_tree()
    return robot, TreeDynamics(robot)


def test_aba_equals_crba_on_a_tree(tree):
    robot, dyn = tree
    rng = np.random.default_rng(11)
    for _ in range(10):
        s = random_state(rng, dyn.n_q)
        args = (s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], s["wext"], s["hw"])
        acc_a, qdd_a = dyn.forward_dynamics(*args, method="aba")
        reaction_a = dyn.last_reaction
        acc_c, qdd_c = dyn.forward_dynamics(*args, method="crba")
        assert close(acc_a, acc_c) and close(qdd_a, qdd_c)
        assert close(reaction_a, dyn.last_reaction)
        acc, qdd = dyn.forward_dynamics(*args)                  # auto: ABA here
        assert np.array_equal(acc, acc_a) and np.array_equal(qdd, qdd_a)
        with pytest.raises(ValueError, match="rnea"):
            dyn.forward_dynamics(*args, method="rnea")


def _all_prescribed(robot: Robot) -> Robot:
    return dataclasses.replace(robot, joints=tuple(dataclasses.replace(j, mode="prescribed") for j in robot.joints))


@pytest.mark.parametrize("torque_mimic", [False, True])
def test_torque_solution_is_consistent_with_prescribed_motion(torque_mimic):
    """Prescribing the joint accelerations a torque route computed gives the same base motion (RNEA sweep)."""
    robot = make_tree(torque_mimic=torque_mimic)
    dyn, rnea = TreeDynamics(robot), TreeDynamics(_all_prescribed(robot))
    rng = np.random.default_rng(5)
    s = random_state(rng, dyn.n_q)
    acc, qdd = dyn.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], s["wext"], s["hw"])
    acc2, _ = rnea.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], qdd, s["wext"], s["hw"])
    assert close(acc, acc2)
    if torque_mimic:
        with pytest.raises(ValueError, match="aba"):
            dyn.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], method="aba")


def test_frame_poses_equal_python_reference(tree):
    robot, dyn = tree
    rng = np.random.default_rng(2)
    s = random_state(rng, dyn.n_q)
    for name in [link.name for link in robot.links] + ["tool"]:
        R_ref, p_ref = frame_pose(robot, s["r"], s["R"], s["q"], name)
        R, p = dyn.frame_pose(s["r"], s["R"], s["q"], name)
        assert close(p, p_ref) and close(R, R_ref), name
    with pytest.raises(KeyError):
        dyn.frame_pose(s["r"], s["R"], s["q"], "nowhere")


def test_frame_jacobian_is_the_derivative_of_the_pose(tree):
    """Central differences of the frame poses in each coordinate (the mimic with multiplier 0.7 and the prismatic
    joints included): dp/dq_c and the angular velocity of dR/dq_c R^T. With h = 1e-6 the truncation (h^2 times
    the third derivative, ~ 1e-12) and the rounding (1e-16 |p| / h ~ 1e-10) stay below 1e-8; a wrong axis, lever
    or a dropped mimic column is order 1."""
    robot, dyn = tree
    s = random_state(np.random.default_rng(4), dyn.n_q)
    h = 1e-6
    for name in [link.name for link in robot.links] + ["tool"]:
        pose, J = dyn.frame_jacobian(s["r"], s["R"], s["q"], name)
        R0, p0 = dyn.frame_pose(s["r"], s["R"], s["q"], name)
        assert np.array_equal(pose.p, p0) and np.array_equal(pose.R, R0)
        for c in range(dyn.n_q):
            dq = np.zeros(dyn.n_q)
            dq[c] = h
            Rp, pp = dyn.frame_pose(s["r"], s["R"], s["q"] + dq, name)
            Rm, pm = dyn.frame_pose(s["r"], s["R"], s["q"] - dq, name)
            W = (Rp - Rm) / (2 * h) @ R0.T   # skew(omega)
            fd = np.r_[(pp - pm) / (2 * h), W[2, 1], W[0, 2], W[1, 0]]
            assert np.max(np.abs(J[:, c] - fd)) <= 1e-8, (name, c)
    with pytest.raises(KeyError):
        dyn.frame_jacobian(s["r"], s["R"], s["q"], "nowhere")


def mission_states(rng, n):
    """n random base states of the reference robot with its joints near the mission's initial posture."""
    m = load_parameters().mission
    for _ in range(n):
        yield random_state(rng, 17), np.r_[m.arm_a_initial, m.arm_b_initial] + rng.uniform(-0.3, 0.3, 17)


def test_frame_jacobians_equal_satdyn(reference):
    """The reference robot's Arm-a tip and Arm-b monitoring frames: pose and Jacobian equal satdyn's specialised
    ones (its 6x7, and its 6x10 with Arm-b's passive columns summed) to round-off (RTOL); the other arm's
    columns are zero."""
    robot, dyn, core = reference
    for s, q in mission_states(np.random.default_rng(5), 3):
        for name, call, cols in (("armA_tip", core.arm_a_tip_and_jacobian, slice(0, 7)),
                                 ("armB_monitoring", core.monitoring_pose_and_jacobian, slice(7, 17))):
            (R, p), J = dyn.frame_jacobian(s["r"], s["R"], q, name)
            (R_ref, p_ref), J_ref = call(s["r"], s["R"], q)
            assert close(p, p_ref) and close(R, R_ref) and close(J[:, cols], J_ref), name
            others = np.ones(17, dtype=bool)
            others[cols] = False
            assert not J[:, others].any(), name


def test_reaction_wrench_equals_satdyn(reference):
    """The reference robot's joints' wrench on the base for a given base motion (the controller's feedforward,
    paper Eq. 20) equals satdyn's sat_reaction_wrench to round-off (RTOL), at zero and at a non-zero base
    acceleration."""
    robot, dyn, core = reference
    rng = np.random.default_rng(7)
    for k, (s, q) in enumerate(mission_states(rng, 4)):
        qd, qdd = rng.uniform(-0.3, 0.3, 17), rng.uniform(-0.3, 0.3, 17)
        acc = None if k % 2 else rng.uniform(-0.1, 0.1, 6)
        W = dyn.reaction_wrench(s["r"], s["R"], s["v"], s["w"], q, qd, qdd, acc)
        W_ref = core.reaction_wrench_at(s["r"], s["R"], s["v"], s["w"], q, qd, qdd, acc)
        assert close(W, W_ref), k


@pytest.mark.parametrize("torque_mimic", [False, True])
def test_reaction_wrench_at_the_forward_dynamics_motion(torque_mimic):
    """On a tree with torque joints: the wrench for the motion the forward dynamics computed (base acceleration
    and every coordinate's) is the reaction that forward dynamics reports (the same physics, another sweep)."""
    robot = make_tree(torque_mimic=torque_mimic)
    dyn = TreeDynamics(robot)
    s = random_state(np.random.default_rng(11), dyn.n_q)
    acc, qdd = dyn.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], None, None,
                                    method="crba")
    reaction = dyn.last_reaction
    W = dyn.reaction_wrench(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], qdd, acc)
    assert close(W, reaction)


# ---------------------------------------------------------------- conservation, closed forms

def kinetic_energy(robot: Robot, s, h=1e-5) -> float:
    """Kinetic energy from the Python forward kinematics alone: link velocities by central differences of
    the poses along the motion (r + v t, exp([w] t) R, q + qd t); error O(h^2) ~ 1e-10 relative."""
    from satfmu.plant.robot import link_poses

    def poses(t):
        th = np.linalg.norm(s["w"]) * t
        k = skew(s["w"] / np.linalg.norm(s["w"]))
        Rt = (np.eye(3) + np.sin(th) * k + (1 - np.cos(th)) * k @ k) @ s["R"]
        return link_poses(robot, s["r"] + s["v"] * t, Rt, s["q"] + s["qd"] * t)

    (Rp, pp), (Rm, pm) = poses(h), poses(-h)
    R0, p0 = link_poses(robot, s["r"], s["R"], s["q"])
    T = 0.0
    for i, link in enumerate(robot.links):
        cdot = ((pp[i] + Rp[i] @ link.com) - (pm[i] + Rm[i] @ link.com)) / (2 * h)
        W = (Rp[i] - Rm[i]) / (2 * h) @ R0[i].T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        Iw = R0[i] @ link.inertia @ R0[i].T
        T += 0.5 * link.mass * cdot @ cdot + 0.5 * w @ Iw @ w
    return T


@pytest.mark.parametrize("torque_mimic", [False, True])
def test_conservation_rk4(torque_mimic):
    """Torque joints at zero torque, prescribed ones locked (zero rate and acceleration: their drives do no work),
    no external wrench: P, L (the wheels' included) and the kinetic energy stay constant along an RK4 integration.
    RK4's global error is O(dt^4): at dt = 2e-3 s over 0.4 s with rates ~0.3 rad/s, (dt w)^4 ~ 1e-11 per unit
    time (observed: P, L to 1e-14, the energy to 4e-11, its finite-difference error included); the bounds are
    1e-10 (P, L) and 1e-8 (energy), while a 1 % error in the joint accelerations moves L by ~5e-5 relative.
    The wheels' momentum is constant in the base, so their gyroscopic torque does no work either."""
    robot = make_tree(torque_mimic=torque_mimic)
    dyn = TreeDynamics(robot)
    rng = np.random.default_rng(9)
    s = random_state(rng, dyn.n_q)
    prescribed = [robot.joints[k].mode == "prescribed" for k in robot.independent]
    s["qd"][prescribed] = 0.0
    zero = np.zeros(dyn.n_q)
    hw = np.array([3.0, -2.0, 5.0])

    def deriv(x):
        r, R, v, w, q, qd = x
        acc, qdd = dyn.forward_dynamics(r, R, v, w, q, qd, zero, None, hw)
        return (v, skew(w) @ R, acc[:3], acc[3:], qd, qdd)

    def add(x, dx, h):
        return tuple(a + h * b for a, b in zip(x, dx))

    x = (s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"])
    P0, L0 = dyn.momentum(*x, hw)
    T0 = kinetic_energy(robot, dict(zip(("r", "R", "v", "w", "q", "qd"), x)))
    dt = 2e-3
    for _ in range(200):
        k1 = deriv(x)
        k2 = deriv(add(x, k1, dt / 2))
        k3 = deriv(add(x, k2, dt / 2))
        k4 = deriv(add(x, k3, dt))
        x = tuple(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
    P1, L1 = dyn.momentum(*x, hw)
    T1 = kinetic_energy(robot, dict(zip(("r", "R", "v", "w", "q", "qd"), x)))
    assert close(P1, P0, 1e-10) and close(L1, L0, 1e-10)
    assert abs(T1 - T0) <= 1e-8 * T0


def test_prismatic_slider_closed_form():
    """A slider of mass m on an axis through the base CoM (mass M), at rest: a prescribed acceleration s'' moves
    the base by -m s'' / (M + m); a force F gives the base -F / M and the slider s'' = F (1/m + 1/M)."""
    M, m = 40.0, 3.0
    axis = _axis(np.random.default_rng(1))
    base = Link("base", M, np.zeros(3), np.diag([4.0, 5.0, 6.0]))
    slider = Link("slider", m, np.zeros(3), np.diag([0.1, 0.1, 0.1]))
    for mode in ("prescribed", "torque"):
        joint = Joint("s", "prismatic", 0, np.eye(3), np.zeros(3), axis, None, mode)
        dyn = TreeDynamics(Robot("slider", (base, slider), (joint,)))
        acc, qdd = dyn.forward_dynamics(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), [0.4], [0.0], [2.0])
        if mode == "prescribed":
            assert close(acc, np.concatenate([-m * 2.0 / (M + m) * axis, np.zeros(3)]))
        else:
            assert close(acc, np.concatenate([-2.0 / M * axis, np.zeros(3)]))
            assert close(qdd, [2.0 * (1 / m + 1 / M)])


_TURN = euler_xyz_to_matrix([0.4, -1.1, 2.0])


@pytest.mark.parametrize("J_b", [np.array([[5.0, 0.3, -0.2], [0.3, 6.0, 0.1], [-0.2, 0.1, 7.0]]),
                                 _TURN @ np.diag([2.0, 2.0, 3.0]) @ _TURN.T,     # two equal principal moments
                                 4.0 * np.eye(3)], ids=["general", "symmetric-top", "isotropic"])
def test_single_body_closed_form(J_b):
    """The base alone (CoM at its frame origin): a = F / m, J alpha = T - w x (J w + R h_wheels) (Euler's equation
    with the wheels' momentum), J = R J_b R^T; P = m v, L = r x P + J w + R h_wheels. The inertias include
    repeated principal moments (the core works in principal axes)."""
    dyn = TreeDynamics(Robot("body", (Link("base", 12.0, np.zeros(3), J_b),), ()))
    assert dyn.n_q == 0
    rng = np.random.default_rng(4)
    s = random_state(rng, 0)
    acc, qdd = dyn.forward_dynamics(s["r"], s["R"], s["v"], s["w"], [], [], [], s["wext"], s["hw"])
    J = s["R"] @ J_b @ s["R"].T
    Rh = s["R"] @ s["hw"]
    alpha = np.linalg.solve(J, s["wext"][3:] - np.cross(s["w"], J @ s["w"] + Rh))
    assert close(acc, np.concatenate([s["wext"][:3] / 12.0, alpha])) and qdd.shape == (0,)
    P, L = dyn.momentum(s["r"], s["R"], s["v"], s["w"], [], [], s["hw"])
    assert close(P, 12.0 * s["v"]) and close(L, np.cross(s["r"], P) + J @ s["w"] + Rh)


# ---------------------------------------------------------------- errors

def _with_joint(robot, k, **changes):
    joints = list(robot.joints)
    joints[k] = dataclasses.replace(joints[k], **changes)
    return dataclasses.replace(robot, joints=tuple(joints))


def _with_link(robot, i, **changes):
    links = list(robot.links)
    links[i] = dataclasses.replace(links[i], **changes)
    return dataclasses.replace(robot, links=tuple(links))


@pytest.mark.parametrize("change, match", [
    (lambda r: _with_link(r, 2, mass=-1.0), r"link 'l2'\.mass = -1: must be > 0"),
    (lambda r: _with_link(r, 3, inertia=np.diag([1.0, 1.0, 3.0])), r"link 'l3'\.inertia: .*triangle"),
    (lambda r: _with_link(r, 0, com=np.array([np.nan, 0, 0])), r"link 'base'\.com\[0\] = nan: must be finite"),
    (lambda r: _with_joint(r, 1, axis=np.zeros(3)), r"joint 'j1'\.axis = \[0 0 0\]: must be non-zero"),
    (lambda r: _with_joint(r, 2, origin_R=np.diag([1.0, 1.0, -1.0])), r"joint 'j2'\.origin_R: a reflection"),
    (lambda r: _with_joint(r, 2, origin_R=2 * np.eye(3)), r"joint 'j2'\.origin_R: not orthonormal"),
    (lambda r: _with_joint(r, 3, parent=5), r"joint 'j3'\.parent = 5: must be a link before"),
    (lambda r: _with_joint(r, 5, mimic=Mimic(4)), r"joint 'j5'\.mimic_source = 4: joint 'j4' is itself a mimic"),
    (lambda r: _with_joint(r, 0, mimic=Mimic(0)), r"joint 'j0'\.mimic_source = 0: must be another joint"),
    (lambda r: _with_joint(r, 0, type="ball"), r"joint 'j0': type 'ball'"),
    (lambda r: dataclasses.replace(r, frames=(Frame("f", 9, np.eye(3), np.zeros(3)),)),
     r"frame 'f'\.link = 9: must be a link"),
])
def test_bad_descriptions_are_named(change, match):
    with pytest.raises(ParameterError, match=match):
        TreeDynamics(change(make_tree()))


def test_capacity_and_method_errors(tree):
    robot, dyn = tree
    chain = robot.joints[0]
    joints = tuple(dataclasses.replace(chain, name=f"c{k}", parent=k, mode="prescribed") for k in range(129))
    links = (robot.links[0],) + tuple(dataclasses.replace(robot.links[1], name=f"b{k}") for k in range(129))
    with pytest.raises(ParameterError, match="at most 128 joints"):
        TreeDynamics(Robot("long", links, joints))
    s = random_state(np.random.default_rng(0), dyn.n_q)
    with pytest.raises(ValueError, match="'bogus': not one of"):
        dyn.forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], method="bogus")


def test_torque_capacity(tmp_path):
    """A library built with a smaller ST_MAX_TORQUE (as an FMU sizes its workspace) refuses a robot with more
    torque coordinates, and runs one within it."""
    from satfmu.plant.cdynamics import compile_core_library
    from satfmu.plant.ctree import MAX_FRAMES, MAX_JOINTS, TREE_HEADERS, TREE_SOURCES

    lib = compile_core_library(tmp_path / "libsattree_t1.so", TREE_SOURCES, TREE_HEADERS,
                               {"SATTREE_BUILD_SHARED": None, "ST_MAX_JOINTS": MAX_JOINTS,
                                "ST_MAX_FRAMES": MAX_FRAMES, "ST_MAX_TORQUE": 1})
    robot = make_tree()
    with pytest.raises(ParameterError, match=r"4 torque-driven joints: more than 1 \(ST_MAX_TORQUE\)"):
        TreeDynamics(robot, library=lib)
    joints = tuple(dataclasses.replace(j, mode="torque" if k == 0 else "prescribed")
                   for k, j in enumerate(robot.joints))
    one = dataclasses.replace(robot, joints=joints)
    s = random_state(np.random.default_rng(8), TreeDynamics(one).n_q)
    args = (s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["u"], s["wext"], s["hw"])
    acc, qdd = TreeDynamics(one, library=lib).forward_dynamics(*args, method="crba")
    acc_ref, qdd_ref = TreeDynamics(one).forward_dynamics(*args, method="crba")
    assert np.array_equal(acc, acc_ref) and np.array_equal(qdd, qdd_ref)



def test_one_joint_capacity_compiles(tmp_path):
    """The core sized to one joint and one frame (the FMU of a robot with one moving joint) compiles with the
    strict flags (-Werror; its joint loop once tripped -Wmaybe-uninitialized there). Its numbers are the
    default build's (the same operations; the binding's st_params is sized for the default, so the sized
    library is exercised by the one-joint plant FMUs)."""
    from satfmu.plant.cdynamics import compile_core_library
    from satfmu.plant.ctree import TREE_HEADERS, TREE_SOURCES

    lib = compile_core_library(tmp_path / "libsattree_1.so", TREE_SOURCES, TREE_HEADERS,
                               {"SATTREE_BUILD_SHARED": None, "ST_MAX_JOINTS": 1, "ST_MAX_FRAMES": 1})
    assert lib.is_file()


def test_outputs_in_one_pass_equal_the_separate_calls(tree):
    """st_outputs (the plant FMUs' outputs) gives the momentum, the CoM and the frames' poses of the separate calls
    bit for bit: the same operations on the same link poses."""
    robot, dyn = tree
    s = random_state(np.random.default_rng(6), dyn.n_q)
    names = ["tool", robot.links[3].name, "base"]
    P, L, com, poses = dyn.outputs(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"], names)
    P_ref, L_ref = dyn.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
    assert np.array_equal(P, P_ref) and np.array_equal(L, L_ref)
    assert np.array_equal(com, dyn.center_of_mass(s["r"], s["R"], s["q"]))
    for name, (R, p) in zip(names, poses):
        R_ref, p_ref = dyn.frame_pose(s["r"], s["R"], s["q"], name)
        assert np.array_equal(R, R_ref) and np.array_equal(p, p_ref), name
