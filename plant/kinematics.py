"""Forward kinematics and geometric Jacobians of the combined system.

Standard D-H (reference model, docs/reference-model.md §1): ^{i-1}T_i = Rz(q_i + off_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
joint i rotates about z_{i-1}; link i carries frame {i}. Chain pose:
T_I,k = T_I0 (base pose) . T_0,mount . ^0T_1 ... ^{k-1}T_k.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..docstrings import parameters_from

from .model import Chain, CombinedSystem, N_ARM_A
from .rotations import cross, matrix_to_euler_zyx, rot_x, rot_z

#: the numpydoc entries of the configuration arguments the pose functions share, written once
POSE_PARAMETERS = {
    "model": ("CombinedSystem", "The kinematic tree."),
    "r_base": ("array_like, shape (3,)", "Base frame origin (m, inertial)."),
    "R_base": ("array_like, shape (3, 3)", "Base attitude (base to inertial)."),
    "q": ("array_like, shape (n_q,)", "Joint angles (rad), Arm-a first."),
}


#: the decorator that gives a pose function the Parameters section of its arguments
pose_parameters = parameters_from(POSE_PARAMETERS)
#: the same for a function returning the Pose of a frame
frame_function = parameters_from(POSE_PARAMETERS, returns=("Pose", "That frame (inertial axes and position)."))


def dh_transform(q: float, a: float, alpha: float, d: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of ^{i-1}T_i for one standard D-H row.

    Parameters
    ----------
    q : float
        The joint angle (rad).
    a, alpha, d, offset : float
        The row's link length (m), twist (rad), offset (m) and joint angle offset (rad).

    Returns
    -------
    tuple of numpy.ndarray
        (R, p).
    """
    theta = q + offset
    R = rot_z(theta) @ rot_x(alpha)
    p = np.array([a * math.cos(theta), a * math.sin(theta), d])
    return R, p


@dataclass
class ChainFrames:
    """Inertial frames of a chain: index 0 is the mount frame, index i is D-H frame {i}."""
    R: np.ndarray   # (n + 1, 3, 3)
    p: np.ndarray   # (n + 1, 3)

    def axis(self, i: int) -> np.ndarray:
        """Axis of row i (0-based), z of the frame before it."""
        return self.R[i, :, 2]


def chain_frames(chain: Chain, r_base: np.ndarray, R_base: np.ndarray, q: np.ndarray) -> ChainFrames:
    n = len(chain.rows)
    R = np.empty((n + 1, 3, 3))
    p = np.empty((n + 1, 3))
    R[0] = R_base @ chain.mount_rotation
    p[0] = r_base + R_base @ chain.mount_position
    for i, row in enumerate(chain.rows):
        Ri, pi = dh_transform(q[row.active], row.dh.a, row.dh.alpha, row.dh.d, row.dh.theta_offset)
        p[i + 1] = p[i] + R[i] @ pi
        R[i + 1] = R[i] @ Ri
    return ChainFrames(R, p)


@dataclass
class Pose:
    """A rigid transform: rotation R (3x3) and position p (3), of a frame in its parent's.

    Parameters
    ----------
    R : numpy.ndarray
        The rotation (3x3).
    p : numpy.ndarray
        The position (3).
    """
    R: np.ndarray
    p: np.ndarray

    def __iter__(self):
        """Unpacks as ``R, p = pose`` (the order of the fields, and of every pose function here)."""
        return iter((self.R, self.p))


def arm_a_tip(model: CombinedSystem, r_base, R_base, q) -> Pose:
    """Frame {7} of Arm-a: the capture point, z7 = approach axis."""
    f = chain_frames(model.arm_a, r_base, R_base, q)
    return Pose(f.R[-1], f.p[-1])


@frame_function
def target_pose(model: CombinedSystem, r_base, R_base, q) -> Pose:
    """Target centroid frame: fixed in Arm-a frame {7} (docs/reference-model.md §5)."""
    tip = arm_a_tip(model, r_base, R_base, q)
    R_7t, p_7t = model.target_in_frame7
    return Pose(tip.R @ R_7t, tip.p + tip.R @ p_7t)


@frame_function
def monitoring_pose(model: CombinedSystem, r_base, R_base, q) -> Pose:
    """Arm-b monitoring point (camera optical centre); optical axis = x of the returned frame."""
    f = chain_frames(model.arm_b, r_base, R_base, q)
    return Pose(f.R[-1], f.p[-1] + f.R[-1] @ model.monitoring_point)


@pose_parameters
def target_pose_vector(model: CombinedSystem, r_base, R_base, q) -> np.ndarray:
    """[x, y, z, psi, theta, phi] of the target centroid (Z-Y-X Euler), as the mission is planned.

    Returns
    -------
    ndarray, shape (6,)
        Position (m) and Z-Y-X Euler angles (rad).
    """
    pose = target_pose(model, r_base, R_base, q)
    return np.concatenate([pose.p, matrix_to_euler_zyx(pose.R)])


def point_jacobian(chain: Chain, frames: ChainFrames, point: np.ndarray, n_q: int) -> np.ndarray:
    """6 x n_q geometric Jacobian [linear velocity of `point`; angular velocity of the last body]
    with respect to the active joints (base held fixed). Passive rows add to their active column."""
    J = np.zeros((6, n_q))
    for i, row in enumerate(chain.rows):
        k = frames.axis(i)
        J[:3, row.active] += cross(k, point - frames.p[i])
        J[3:, row.active] += k
    return J


@pose_parameters
def arm_a_tip_jacobian(model: CombinedSystem, r_base, R_base, q) -> np.ndarray:
    """6 x 7 Jacobian of frame {7} (capture point) w.r.t. Arm-a's joints.

    Returns
    -------
    ndarray, shape (6, 7)
        The linear and angular velocity rows of the capture point.
    """
    f = chain_frames(model.arm_a, r_base, R_base, q)
    return point_jacobian(model.arm_a, f, f.p[-1], model.n_q)[:, :N_ARM_A]


def target_jacobian(model: CombinedSystem, r_base, R_base, q) -> np.ndarray:
    """6 x 7 Jacobian of the target centroid w.r.t. Arm-a's joints."""
    f = chain_frames(model.arm_a, r_base, R_base, q)
    R_7t, p_7t = model.target_in_frame7
    return point_jacobian(model.arm_a, f, f.p[-1] + f.R[-1] @ p_7t, model.n_q)[:, :N_ARM_A]


def arm_b_tip_jacobian(model: CombinedSystem, r_base, R_base, q) -> np.ndarray:
    """6 x 10 Jacobian of the monitoring point w.r.t. Arm-b's active joints (coupling applied)."""
    f = chain_frames(model.arm_b, r_base, R_base, q)
    point = f.p[-1] + f.R[-1] @ model.monitoring_point
    return point_jacobian(model.arm_b, f, point, model.n_q)[:, N_ARM_A:]


@pose_parameters
def body_poses(model: CombinedSystem, r_base, R_base, q) -> dict[str, ChainFrames]:
    """Frames of both chains (for CoM positions, drawing, clearances).

    Returns
    -------
    dict of str to ChainFrames
        Chain name -> its frames.
    """
    return {chain.name: chain_frames(chain, r_base, R_base, q) for chain in model.chains}
