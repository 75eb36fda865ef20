"""Independent numpy reference of the paper's Section 3 Newton-Euler recursion.

Plain and slow on purpose: every quantity is an inertial-frame 3-vector, and
each line can be checked against the textbook recursion the paper uses
(outward: velocities and accelerations from the base; inward: forces and
moments back to the base). The fast implementation is the C core in
``fmu_src/``; tests hold the two against each other.

Notation (all inertial axes):
* base: CoM position r_b, rotation R_b, CoM velocity v_b, angular velocity w_b,
  CoM acceleration a_b, angular acceleration alpha_b;
* joint i of a chain rotates about k_i = z_{i-1} through O_{i-1};
* f_i, n_i: force and moment (about O_{i-1}) that body i-1 exerts on body i.

Wheel model (docs/reference-model.md §7.2): the base mass properties contain the
wheels locked; h_w = sum_k J_w Omega_k a_k is the wheels' spin momentum
relative to the base (base frame), J_w dOmega_k/dt = tau_k is the motor torque,
and the base receives -tau_k a_k plus the gyroscopic torque -w_b x h_w.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kinematics import dh_transform, pose_parameters
from .model import Chain, CombinedSystem, spatial_inertia_about
from .rotations import cross


@dataclass
class BaseMotion:
    """Pose, twist and acceleration of the base (inertial frame, at the base CoM).

    Parameters
    ----------
    r, R : numpy.ndarray, optional
        The base position and rotation (default origin, identity).
    v, w : numpy.ndarray, optional
        The velocity and angular velocity (default zero).
    a, alpha : numpy.ndarray, optional
        The acceleration and angular acceleration (default zero).
    """
    r: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))
    w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    alpha: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class ChainState:
    """Per-row results of the recursion for one chain (row i = body i)."""
    origin: np.ndarray       # O_{i-1}: point on the axis of joint i
    axis: np.ndarray         # k_i
    com: np.ndarray          # CoM position of body i
    R: np.ndarray            # rotation of frame {i}
    w: np.ndarray            # angular velocity of body i
    wd: np.ndarray           # angular acceleration of body i
    v_com: np.ndarray        # CoM velocity
    a_com: np.ndarray        # CoM acceleration
    f: np.ndarray            # force from body i-1 on body i
    n: np.ndarray            # moment from body i-1 on body i, about O_{i-1}
    torque: np.ndarray       # joint torque k_i . n_i of every row


def chain_recursion(chain: Chain, base: BaseMotion, q, qd, qdd) -> ChainState:
    """Outward kinematic recursion and inward force recursion of one chain (paper §3)."""
    n = len(chain.rows)
    st = ChainState(*(np.zeros((n, 3)) for _ in range(3)), np.zeros((n, 3, 3)),
                    *(np.zeros((n, 3)) for _ in range(6)), np.zeros(n))

    # chain frame {0} on the base
    R_prev = base.R @ chain.mount_rotation
    rho = base.R @ chain.mount_position
    o_prev = base.r + rho
    v_prev = base.v + cross(base.w, rho)
    a_prev = base.a + cross(base.alpha, rho) + cross(base.w, cross(base.w, rho))
    w_prev, wd_prev = base.w, base.alpha

    # outward recursion: angular velocity/acceleration, origin and CoM velocity/acceleration
    for i, row in enumerate(chain.rows):
        j = row.active
        k = R_prev[:, 2]
        R_rel, p_rel = dh_transform(q[j], row.dh.a, row.dh.alpha, row.dh.d, row.dh.theta_offset)
        R_i = R_prev @ R_rel
        d = R_prev @ p_rel                     # O_{i-1} -> O_i, fixed in body i
        w_i = w_prev + k * qd[j]
        wd_i = wd_prev + k * qdd[j] + cross(w_prev, k * qd[j])
        # points on the axis move with body i-1 and body i alike
        v_o = v_prev + cross(w_i, d)
        a_o = a_prev + cross(wd_i, d) + cross(w_i, cross(w_i, d))
        c = R_i @ row.body.com                 # O_i -> CoM
        st.origin[i], st.axis[i], st.R[i] = o_prev, k, R_i
        st.com[i] = o_prev + d + c
        st.w[i], st.wd[i] = w_i, wd_i
        st.v_com[i] = v_o + cross(w_i, c)
        st.a_com[i] = a_o + cross(wd_i, c) + cross(w_i, cross(w_i, c))
        R_prev, o_prev, v_prev, a_prev, w_prev, wd_prev = R_i, o_prev + d, v_o, a_o, w_i, wd_i

    # inward recursion: f_i = F_i + f_{i+1};  n_i = N_i + (c_i - O_{i-1}) x F_i + n_{i+1} + (O_i - O_{i-1}) x f_{i+1}
    f_next = np.zeros(3)
    n_next = np.zeros(3)
    o_next = o_prev  # origin of the last frame: where a tip wrench would act (none here)
    for i in range(n - 1, -1, -1):
        body = chain.rows[i].body
        I = st.R[i] @ body.inertia @ st.R[i].T
        F = body.mass * st.a_com[i]                                   # Newton
        N = I @ st.wd[i] + cross(st.w[i], I @ st.w[i])             # Euler
        st.f[i] = F + f_next
        st.n[i] = N + cross(st.com[i] - st.origin[i], F) + n_next + cross(o_next - st.origin[i], f_next)
        st.torque[i] = st.axis[i] @ st.n[i]
        f_next, n_next, o_next = st.f[i], st.n[i], st.origin[i]
    return st


def _reaction_from(base: BaseMotion, states: list[ChainState]) -> np.ndarray:
    F = np.zeros(3)
    T = np.zeros(3)
    for st in states:
        # the base exerts (f_1, n_1 about O_0) on link 1; link 1 exerts the opposite on the base
        F -= st.f[0]
        T -= st.n[0] + cross(st.origin[0] - base.r, st.f[0])
    return np.concatenate([F, T])


def reaction_wrench(model: CombinedSystem, base: BaseMotion, q, qd, qdd) -> np.ndarray:
    """[F; T]: wrench both arms exert on the base, moment about the base CoM (paper Eq. 20)."""
    return _reaction_from(base, [chain_recursion(chain, base, q, qd, qdd) for chain in model.chains])


def joint_torques(model: CombinedSystem, base: BaseMotion, q, qd, qdd) -> np.ndarray:
    """Active-joint torques (17): Arm-a directly, Arm-b as C^T tau_rows."""
    tau = np.zeros(model.n_q)
    for chain in model.chains:
        st = chain_recursion(chain, base, q, qd, qdd)
        for i, row in enumerate(chain.rows):
            tau[row.active] += st.torque[i]
    return tau


def _locked_inertia(model: CombinedSystem, R_base, states: list[ChainState]) -> np.ndarray:
    H = spatial_inertia_about(model.base.mass, np.zeros(3), R_base @ model.base.inertia @ R_base.T)
    r_b = states[0].origin[0] - R_base @ model.chains[0].mount_position
    for chain, st in zip(model.chains, states):
        for i, row in enumerate(chain.rows):
            I = st.R[i] @ row.body.inertia @ st.R[i].T
            H += spatial_inertia_about(row.body.mass, st.com[i] - r_b, I)
    return H


@pose_parameters
def composite_inertia(model: CombinedSystem, R_base, q) -> np.ndarray:
    """6x6 inertia of the whole system, joints locked, about the base CoM (inertial axes).

    Parallel-axis sum of every body's spatial inertia: maps [a_b; alpha_b] to [F; T].
    Computed from body positions only, independently of the force recursion.

    Returns
    -------
    ndarray, shape (6, 6)
        The locked inertia.
    """
    zero = BaseMotion(R=np.asarray(R_base, float))
    states = [chain_recursion(chain, zero, q, np.zeros_like(q), np.zeros_like(q)) for chain in model.chains]
    return _locked_inertia(model, zero.R, states)


def _base_balance(model: CombinedSystem, base: BaseMotion, states, wrench_ext, h_wheels) -> np.ndarray:
    h_i = base.R @ (np.zeros(3) if h_wheels is None else np.asarray(h_wheels))
    J = base.R @ model.base.inertia @ base.R.T
    own = np.concatenate([model.base.mass * base.a, J @ base.alpha + cross(base.w, J @ base.w)])
    gyro = np.concatenate([np.zeros(3), -cross(base.w, h_i)])
    return own - (np.asarray(wrench_ext) + _reaction_from(base, states) + gyro)


def base_wrench_residual(model: CombinedSystem, base: BaseMotion, q, qd, qdd,
                         wrench_ext, h_wheels=None) -> np.ndarray:
    """Base Newton-Euler balance: (inertial wrench of the base) - (external + arm reaction + wheel gyro).

    Zero when `base.a`, `base.alpha` are the true base accelerations.
    """
    states = [chain_recursion(chain, base, q, qd, qdd) for chain in model.chains]
    return _base_balance(model, base, states, wrench_ext, h_wheels)


def base_forward_dynamics(model: CombinedSystem, r_base, R_base, v_base, w_base, q, qd, qdd,
                          wrench_ext, h_wheels=None) -> np.ndarray:
    """Base acceleration [a_b; alpha_b] (inertial) with prescribed joint motion.

    H acc = W_ext - b, with H the composite inertia about the base CoM and b the
    bias wrench: the base balance residual at zero base acceleration. One
    recursion per chain serves both (H needs only the body poses).
    """
    base = BaseMotion(np.asarray(r_base, float), np.asarray(R_base, float),
                      np.asarray(v_base, float), np.asarray(w_base, float))
    states = [chain_recursion(chain, base, q, qd, qdd) for chain in model.chains]
    bias = _base_balance(model, base, states, np.zeros(6), h_wheels)
    H = _locked_inertia(model, base.R, states)
    return np.linalg.solve(H, np.asarray(wrench_ext, float) - bias)


def _all_bodies(model: CombinedSystem, base: BaseMotion, q, qd):
    """(mass, CoM, CoM velocity, inertia about CoM (inertial), angular velocity) of every body."""
    J = base.R @ model.base.inertia @ base.R.T
    yield model.base.mass, base.r, base.v, J, base.w
    zero = np.zeros_like(q)
    for chain in model.chains:
        st = chain_recursion(chain, base, q, qd, zero)
        for i, row in enumerate(chain.rows):
            yield row.body.mass, st.com[i], st.v_com[i], st.R[i] @ row.body.inertia @ st.R[i].T, st.w[i]


def momentum(model: CombinedSystem, r_base, R_base, v_base, w_base, q, qd, h_wheels=None):
    """Total linear momentum P and angular momentum L about the inertial origin."""
    base = BaseMotion(np.asarray(r_base, float), np.asarray(R_base, float),
                      np.asarray(v_base, float), np.asarray(w_base, float))
    P = np.zeros(3)
    L = np.zeros(3) if h_wheels is None else base.R @ np.asarray(h_wheels, float)
    for m, c, v, I, w in _all_bodies(model, base, q, qd):
        P += m * v
        L += cross(c, m * v) + I @ w
    return P, L


@pose_parameters
def center_of_mass(model: CombinedSystem, r_base, R_base, q) -> np.ndarray:
    """The centre of mass of the whole system.

    Returns
    -------
    ndarray, shape (3,)
        Its inertial position (m).
    """
    base = BaseMotion(np.asarray(r_base, float), np.asarray(R_base, float))
    total = np.zeros(3)
    mass = 0.0
    for m, c, _, _, _ in _all_bodies(model, base, q, np.zeros_like(q)):
        total += m * c
        mass += m
    return total / mass
