"""The numpy Newton-Euler reference: closed forms, the reference numbers, and physics invariants."""
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from satfmu.plant import newton_euler as ne
from satfmu.plant.model import Chain, Row, merge_bodies, spatial_inertia_about
from satfmu.plant.parameters import REFERENCE_FILE, Body, DHRow
from satfmu.plant.rotations import euler_xyz_to_matrix, quat_derivative, quat_to_matrix

#: the reference parameter file as JSON, read past the loader and the model builder (the independent route)
RAW = json.loads(REFERENCE_FILE.read_text())


def _raw_dh(q_deg, row):
    """^{i-1}T_i of one standard D-H row of the raw file, the textbook homogeneous matrix (Spong, Ch. 3)."""
    th, al = np.radians(q_deg + row["theta_offset_deg"]), np.radians(row["alpha_deg"])
    ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
    return np.array([[ct, -st * ca, st * sa, row["a"] * ct], [st, ct * ca, -ct * sa, row["a"] * st],
                     [0.0, sa, ca, row["d"]], [0.0, 0.0, 0.0, 1.0]])


def _raw_frame(euler_xyz_deg, position):
    """The homogeneous frame at ``position`` turned by X-Y-Z Euler angles (intrinsic, scipy's "XYZ")."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("XYZ", euler_xyz_deg, degrees=True).as_matrix()
    T[:3, 3] = position
    return T


def _raw_bodies_at_t0():
    """Every body of the combined system at t = 0 as (mass, CoM, inertia about the CoM), base frame = inertial.

    Straight from the raw file: the base; Arm-a's seven links and the target as a body of its own (not lumped);
    Arm-b's 5 x 6 universal joints, a cross on each pitch row and a link on each yaw row, every row of
    segment i at p_i or y_i (docs/reference-model.md §4.1), and the camera on the last frame.
    """
    a, b, t, mission = RAW["arm_a"], RAW["arm_b"], RAW["target"], RAW["mission"]
    placed = [(RAW["base"], np.eye(4))]
    T = _raw_frame(a["mount_euler_xyz_deg"], a["mount_position"])
    for joint, link, q in zip(a["joints"], a["links"], mission["arm_a_initial_deg"]):
        T = T @ _raw_dh(q, joint)
        placed.append((link, T))
    placed.append((dict(t, com=[0.0, 0.0, 0.0]), T @ _raw_frame(t["euler_xyz_in_frame7_deg"], t["centroid_in_frame7"])))
    T = _raw_frame(b["mount_euler_xyz_deg"], b["mount_position"])
    q_b = mission["arm_b_initial_deg"]
    for seg in range(b["segments"]):
        pitch, yaw = (b["pitch_row"], b["cross"], q_b[2 * seg]), (b["yaw_row"], b["link"], q_b[2 * seg + 1])
        for _ in range(b["joints_per_segment"]):
            for row, body, q in (pitch, yaw):
                T = T @ _raw_dh(q, row)
                placed.append((body, T))
    placed.append((b["camera"], T))
    out = []
    for body, T in placed:
        R = T[:3, :3]
        out.append((body["mass"], T[:3, 3] + R @ np.asarray(body.get("com", [0.0, 0.0, 0.0])),
                    R @ np.asarray(body["inertia"]) @ R.T))
    return out


def _raw_composite_inertia_at_t0():
    """The locked 6x6 inertia about the base CoM at t = 0 as the Hessian of the kinetic energy.

    A body at c (from the base CoM) moving with the base twist [v; w] has v_c = v + w x c = J [v; w] with
    J = [E, -[c]x; 0, E], so it adds J^T diag(m E, I) J = [m E, -m [c]x; m [c]x, I + m [c]x^T [c]x].
    """
    H = np.zeros((6, 6))
    for mass, c, inertia in _raw_bodies_at_t0():
        J = np.eye(6)
        J[:3, 3:] = np.cross(np.eye(3), c).T        # column j: e_j x c, so the block is -[c]x
        D = np.zeros((6, 6))
        D[:3, :3], D[3:, 3:] = mass * np.eye(3), inertia
        H += J.T @ D @ J
    return H


def _raw_lumped_link7():
    """Arm-a's link 7 with the target (paper Eq. 18-19) from the raw entries, by the parallel-axis theorem twice.

    Each part's inertia is moved to frame {7}'s origin, I_O = I_c + m (|c|^2 E - c c^T), the two summed, and
    the sum moved back to the joint CoM; ``merge_bodies`` shifts each part to the joint CoM directly.
    """
    link, t = RAW["arm_a"]["links"][-1], RAW["target"]
    R_7t = _raw_frame(t["euler_xyz_in_frame7_deg"], [0.0, 0.0, 0.0])[:3, :3]
    parts = [(link["mass"], np.asarray(link["com"]), np.asarray(link["inertia"])),
             (t["mass"], np.asarray(t["centroid_in_frame7"]), R_7t @ np.asarray(t["inertia"]) @ R_7t.T)]

    def steiner(m, c):
        return m * (c @ c * np.eye(3) - np.outer(c, c))

    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    about_origin = sum(inertia + steiner(m, c) for m, c, inertia in parts)
    return mass, com, about_origin - steiner(mass, com)


def _random_state(rng, q0):
    return dict(r_base=rng.uniform(-1, 1, 3), R_base=euler_xyz_to_matrix(rng.uniform(-0.6, 0.6, 3)),
                v_base=rng.uniform(-0.05, 0.05, 3), w_base=rng.uniform(-0.02, 0.02, 3),
                q=q0 + rng.uniform(-0.2, 0.2, 17), qd=rng.uniform(-0.05, 0.05, 17), qdd=rng.uniform(-0.02, 0.02, 17))


# ---------------------------------------------------------------- closed forms

def _chain(rows):
    return Chain("test", np.zeros(3), np.eye(3), tuple(rows))


def test_single_body_on_a_revolute_joint():
    """One link, CoM at distance l from a z axis: tau = (Izz + m l^2) qdd, f = m a_com."""
    m, l, Izz = 3.0, 0.7, 0.2
    body = Body(m, np.array([l, 0.0, 0.0]), np.diag([0.05, 0.3, Izz]))
    chain = _chain([Row(DHRow(0.0, 0.0, 0.0, 0.0), 0, body)])
    q, qd, qdd = np.array([0.4]), np.array([1.3]), np.array([-0.8])
    st = ne.chain_recursion(chain, ne.BaseMotion(), q, qd, qdd)
    c, s = math.cos(q[0]), math.sin(q[0])
    assert st.torque[0] == pytest.approx((Izz + m * l * l) * qdd[0], rel=1e-14)
    a_com = l * np.array([-qd[0] ** 2 * c - qdd[0] * s, -qd[0] ** 2 * s + qdd[0] * c, 0.0])
    assert np.allclose(st.f[0], m * a_com, rtol=0, atol=1e-14)


def test_two_link_planar_chain_matches_the_textbook_torques():
    """Planar two-link arm without gravity (Spong, Hutchinson & Vidyasagar, Ch. 7)."""
    m1, m2, l1, l2, lc1, lc2, I1, I2 = 2.0, 1.5, 1.0, 0.8, 0.45, 0.35, 0.17, 0.08
    rows = [Row(DHRow(l1, 0.0, 0.0, 0.0), 0, Body(m1, np.array([lc1 - l1, 0, 0]), np.diag([0.01, 0.2, I1]))),
            Row(DHRow(l2, 0.0, 0.0, 0.0), 1, Body(m2, np.array([lc2 - l2, 0, 0]), np.diag([0.01, 0.1, I2])))]
    q, qd, qdd = np.array([0.3, -1.1]), np.array([0.7, 1.9]), np.array([-0.4, 0.6])
    tau = np.zeros(2)
    st = ne.chain_recursion(_chain(rows), ne.BaseMotion(), q, qd, qdd)
    tau[:] = st.torque
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    d11 = m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2 ** 2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2 ** 2 + I2
    h = -m2 * l1 * lc2 * s2
    tau1 = d11 * qdd[0] + d12 * qdd[1] + h * (2 * qd[0] * qd[1] + qd[1] ** 2)
    tau2 = d12 * qdd[0] + d22 * qdd[1] - h * qd[0] ** 2
    assert tau == pytest.approx([tau1, tau2], rel=1e-13)


def test_merge_bodies_is_the_parallel_axis_sum(model):
    """Eq. 18-19 on the reference model: link 7 + target (docs/reference-model.md §5: 420 kg, CoM [0, 0, 0.849524]
    m in {7}), against the raw file's two entries lumped by the parallel-axis theorem about {7}'s origin."""
    merged = model.arm_a.rows[6].body
    mass, com, inertia = _raw_lumped_link7()
    assert merged.mass == mass
    # measured: CoM equal, inertia 1.5 ulp of its largest entry (131.7 kg m^2) apart, the routes rounding
    # differently; 10 ulp (2.8e-13 kg m^2) is 5e11 times below link 7's own smallest moment, 0.144 kg m^2
    assert np.max(np.abs(merged.com - com)) <= 10 * np.spacing(np.max(np.abs(com)))
    assert np.max(np.abs(merged.inertia - inertia)) <= 10 * np.spacing(np.max(np.abs(inertia)))
    # merging is associative: (a + b) + c == a + (b + c) for a rigid arrangement
    rng = np.random.default_rng(3)
    bodies = [Body(rng.uniform(1, 5), rng.uniform(-1, 1, 3), np.diag(rng.uniform(1, 2, 3))) for _ in range(3)]
    R = [euler_xyz_to_matrix(rng.uniform(-1, 1, 3)) for _ in range(2)]
    p = [rng.uniform(-1, 1, 3) for _ in range(2)]
    left = merge_bodies(merge_bodies(bodies[0], bodies[1], R[0], p[0]), bodies[2], R[1], p[1])
    bc = merge_bodies(bodies[1], bodies[2], R[0].T @ R[1], R[0].T @ (p[1] - p[0]))
    right = merge_bodies(bodies[0], bc, R[0], p[0])
    assert np.allclose(left.com, right.com, atol=1e-14) and np.allclose(left.inertia, right.inertia, atol=1e-13)


def test_composite_inertia_equals_the_recursion_column_by_column(model, q0):
    """H e_i = (base wrench at unit base acceleration) - (at zero), all rates zero (as Pinocchio's tests)."""
    rng = np.random.default_rng(11)
    R_b = euler_xyz_to_matrix(rng.uniform(-0.6, 0.6, 3))
    q = q0 + rng.uniform(-0.2, 0.2, 17)
    H = ne.composite_inertia(model, R_b, q)
    zero = np.zeros(17)
    cols = []
    for i in range(6):
        acc = np.zeros(6)
        acc[i] = 1.0
        base = ne.BaseMotion(R=R_b, a=acc[:3], alpha=acc[3:])
        cols.append(ne.base_wrench_residual(model, base, q, zero, zero, np.zeros(6)))
    assert np.allclose(np.array(cols).T, H, rtol=0, atol=1e-10 * np.max(np.abs(H)))
    assert np.allclose(H, H.T, atol=1e-9)
    assert np.linalg.eigvalsh(H)[0] > 0


def test_composite_inertia_of_the_reference_model(model, q0):
    """docs/reference-model.md §9.1: total mass and the 6x6 locked inertia at t = 0, against the body-by-body
    kinetic-energy sum over the raw file's bodies (own D-H chain, the target and camera not lumped)."""
    H_raw = _raw_composite_inertia_at_t0()
    # the 70 bodies' masses summed in another order: measured 6.4e-12 kg apart; 1e-10 is 15 times that
    assert model.total_mass == pytest.approx(H_raw[0, 0], abs=1e-10)
    H = ne.composite_inertia(model, np.eye(3), q0)
    # measured 1.8e-12, one ulp of the largest entry (10070.67 kg m^2): other formulas, other summation order;
    # 10 ulp (1.8e-11) is 1e5 times below the smallest term of the sum, a cross's own 2e-6 kg m^2
    assert np.max(np.abs(H - H_raw)) <= 10 * np.spacing(np.max(np.abs(H_raw)))
    # and a rotated base carries it along: H(R) = diag(R, R) H(I) diag(R, R)^T
    R = euler_xyz_to_matrix([0.3, -0.2, 0.5])
    T = np.kron(np.eye(2), R)
    assert np.allclose(ne.composite_inertia(model, R, q0), T @ H @ T.T, atol=1e-9)
    # a body's spatial inertia about a point: [F; tau] for a pure translation is [m a; m c x a]
    M = spatial_inertia_about(2.0, np.array([0.0, 1.0, 0.0]), np.eye(3))
    assert np.allclose(M @ [1, 0, 0, 0, 0, 0], [2, 0, 0, 0, 0, -2])


# ---------------------------------------------------------------- dynamics balance

def test_base_acceleration_balances_the_base_wrench(model, q0):
    rng = np.random.default_rng(5)
    for _ in range(3):
        s = _random_state(rng, q0)
        wrench = rng.uniform(-2, 2, 6)
        h_w = rng.uniform(-30, 30, 3)
        acc = ne.base_forward_dynamics(model, **s, wrench_ext=wrench, h_wheels=h_w)
        base = ne.BaseMotion(s["r_base"], s["R_base"], s["v_base"], s["w_base"], acc[:3], acc[3:])
        residual = ne.base_wrench_residual(model, base, s["q"], s["qd"], s["qdd"], wrench, h_w)
        scale = np.max(np.abs(ne.reaction_wrench(model, base, s["q"], s["qd"], s["qdd"])))
        assert np.max(np.abs(residual)) < 1e-12 * scale


def _advance(s, acc, h):
    """The state a time h later to second order (exact up to O(h^3))."""
    a, alpha = acc[:3], acc[3:]
    theta = h * s["w_base"] + 0.5 * h * h * alpha
    angle = np.linalg.norm(theta)
    K = np.array([[0, -theta[2], theta[1]], [theta[2], 0, -theta[0]], [-theta[1], theta[0], 0]]) / max(angle, 1e-300)
    dR = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
    return dict(r_base=s["r_base"] + h * s["v_base"] + 0.5 * h * h * a, R_base=dR @ s["R_base"],
                v_base=s["v_base"] + h * a, w_base=s["w_base"] + h * alpha,
                q=s["q"] + h * s["qd"] + 0.5 * h * h * s["qdd"], qd=s["qd"] + h * s["qdd"])


def test_rate_of_total_momentum_equals_the_external_wrench(model, q0):
    """dP/dt = F_ext and dL_O/dt = T_ext + r_b x F_ext, with the wheels' spin momentum included."""
    rng = np.random.default_rng(9)
    s = _random_state(rng, q0)
    wrench = np.array([0.4, -0.3, 0.2, 0.5, 0.1, -0.7])
    h_w = np.array([10.0, -5.0, 20.0])   # constant spin momentum: only the gyroscopic term acts
    acc = ne.base_forward_dynamics(model, **s, wrench_ext=wrench, h_wheels=h_w)
    h = 1e-4
    P1, L1 = ne.momentum(model, **_advance(s, acc, +h), h_wheels=h_w)
    P0, L0 = ne.momentum(model, **_advance(s, acc, -h), h_wheels=h_w)
    F, T = wrench[:3], wrench[3:] + np.cross(s["r_base"], wrench[:3])
    # central difference error O(h^2) ~ 1e-8 of the momentum's third derivative
    assert np.allclose((P1 - P0) / (2 * h), F, rtol=0, atol=1e-6)
    assert np.allclose((L1 - L0) / (2 * h), T, rtol=0, atol=1e-6)


# ---------------------------------------------------------------- free floating: conservation

def _joint_motion(q0, t):
    """Smooth motion of all 17 joints: a few degrees, periods of 3 to 7 s."""
    k = np.arange(17)
    amp = np.radians(3.0 + (k % 3))
    omega = 2 * math.pi / (3.0 + 4.0 * (k % 5) / 4)
    phase = 0.3 * k
    q = q0 + amp * (np.sin(omega * t + phase) - np.sin(phase))
    qd = amp * omega * np.cos(omega * t + phase)
    qdd = -amp * omega ** 2 * np.sin(omega * t + phase)
    return q, qd, qdd


def _simulate(model, q0, v0, w0, t_end=10.0):
    def rhs(t, y):
        q, qd, qdd = _joint_motion(q0, t)
        R = quat_to_matrix(y[3:7])
        acc = ne.base_forward_dynamics(model, y[:3], R, y[7:10], y[10:13], q, qd, qdd, np.zeros(6))
        return np.concatenate([y[7:10], quat_derivative(y[3:7], y[10:13]), acc])

    y0 = np.concatenate([np.zeros(3), [1.0, 0, 0, 0], v0, w0])
    t_eval = np.linspace(0.0, t_end, 11)
    return solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t_eval)


def _invariants(model, q0, sol):
    out = []
    for t, y in zip(sol.t, sol.y.T):
        q, qd, _ = _joint_motion(q0, t)
        R = quat_to_matrix(y[3:7])
        P, L = ne.momentum(model, y[:3], R, y[7:10], y[10:13], q, qd)
        out.append((P, L, ne.center_of_mass(model, y[:3], R, q)))
    return out


@pytest.mark.slow
def test_free_floating_with_zero_momentum_keeps_it_zero_and_the_com_still(model, q0):
    # the joints move at t = 0: give the base the twist that makes the total momentum zero
    _, qd, _ = _joint_motion(q0, 0.0)
    P_arm, L_arm = ne.momentum(model, np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), q0, qd)
    twist = -np.linalg.solve(ne.composite_inertia(model, np.eye(3), q0), np.concatenate([P_arm, L_arm]))
    sol = _simulate(model, q0, twist[:3], twist[3:])
    assert sol.success
    inv = _invariants(model, q0, sol)
    c0 = inv[0][2]
    # scale: the momentum the joint motion gives the arms and target relative to the base
    for P, L, c in inv:
        assert np.linalg.norm(P) < 1e-8 * np.linalg.norm(P_arm)
        assert np.linalg.norm(L) < 1e-8 * np.linalg.norm(L_arm)
        assert np.linalg.norm(c - c0) < 1e-8 * 1.0   # metres, against joint-driven motions of ~0.3 m
    # and the base really moved: the test is not trivially satisfied
    assert np.linalg.norm(sol.y[:3, -1]) > 1e-3


@pytest.mark.slow
def test_free_floating_with_initial_twist_conserves_momentum(model, q0):
    v0, w0 = np.array([0.02, -0.01, 0.015]), np.array([0.004, -0.003, 0.006])
    sol = _simulate(model, q0, v0, w0)
    assert sol.success
    inv = _invariants(model, q0, sol)
    P0, L0, c0 = inv[0]
    M = model.total_mass
    for t, (P, L, c) in zip(sol.t, inv):
        assert np.linalg.norm(P - P0) < 1e-8 * np.linalg.norm(P0)
        assert np.linalg.norm(L - L0) < 1e-8 * np.linalg.norm(L0)
        # the CoM moves uniformly with P / M
        assert np.linalg.norm(c - c0 - P0 / M * t) < 1e-8 * max(1.0, np.linalg.norm(P0 / M * t))
