"""The numpy Newton-Euler reference: closed forms, the reference numbers, and physics invariants."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from satfmu.plant import newton_euler as ne
from satfmu.plant.model import Chain, Row, merge_bodies, spatial_inertia_about
from satfmu.plant.parameters import Body, DHRow
from satfmu.plant.rotations import euler_xyz_to_matrix, quat_derivative, quat_to_matrix

# docs/reference-model.md §9.1: locked 6x6 inertia about the base CoM at t = 0 (printed to 0.01)
H_REFERENCE = np.array([
    [2560.2, 0.0, 0.0, 0.0, 226.29, 170.52],
    [0.0, 2560.2, 0.0, -226.29, 0.0, 2111.58],
    [0.0, 0.0, 2560.2, -170.52, -2111.58, 0.0],
    [0.0, -226.29, -170.52, 1548.76, 626.77, -975.79],
    [226.29, 0.0, -2111.58, 626.77, 10070.67, 52.71],
    [170.52, 2111.58, 0.0, -975.79, 52.71, 9856.29],
])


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
    """Eq. 18-19 on the reference model: link 7 + target (docs/reference-model.md §5)."""
    merged = model.arm_a.rows[6].body
    assert merged.mass == pytest.approx(420.0, abs=1e-12)
    assert np.allclose(merged.com, [0, 0, 0.849524], atol=5e-7)
    I_ref = np.array([[117.740571, 0.9, -1.2], [0.9, 131.740571, -1.8], [-1.2, -1.8, 115.144]])
    assert np.allclose(merged.inertia, I_ref, atol=5e-6)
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
    """docs/reference-model.md §9.1: total mass and the 6x6 locked inertia at t = 0, to the printed precision."""
    assert model.total_mass == pytest.approx(2560.2, abs=1e-9)
    H = ne.composite_inertia(model, np.eye(3), q0)
    assert np.max(np.abs(H - H_REFERENCE)) < 0.005 + 1e-9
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
