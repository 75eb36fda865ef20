"""Rotation matrices, Euler angles and quaternions used by the model.

Conventions of the reference model (docs/reference-model.md §1):
* base and mounting attitude: X-Y-Z Euler (a, b, c), R = Rx(a) Ry(b) Rz(c);
* target attitude: Z-Y-X Euler (psi, theta, phi), R = Rz(psi) Ry(theta) Rx(phi);
* quaternions are scalar-first [w, x, y, z] and rotate body vectors into the inertial frame.
"""
from __future__ import annotations

import math

import numpy as np

from ..docstrings import parameters_from

#: the arguments the functions of this module share, described once
ARGUMENTS = {"a": ("float", "The angle (rad)."), "R": ("ndarray", "(3, 3) rotation matrix.")}
#: a rotation about a coordinate axis: its Parameters and Returns sections
_about_axis = parameters_from(ARGUMENTS, returns=("ndarray", "(3, 3) rotation matrix."))
#: a function of a rotation matrix: its Parameters section
_of_matrix = parameters_from(ARGUMENTS)


@_about_axis
def rot_x(a: float) -> np.ndarray:
    """The rotation by ``a`` about the x axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@_about_axis
def rot_y(a: float) -> np.ndarray:
    """The rotation by ``a`` about the y axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@_about_axis
def rot_z(a: float) -> np.ndarray:
    """The rotation by ``a`` about the z axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def cross(a, b) -> np.ndarray:
    """a x b for 3-vectors (np.cross is general and ~10x slower on single vectors).

    Parameters
    ----------
    a, b : array_like
        3-vectors.

    Returns
    -------
    ndarray
        (3,) their cross product.
    """
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix: skew(v) @ u == cross(v, u).

    Parameters
    ----------
    v : ndarray
        A 3-vector.

    Returns
    -------
    ndarray
        (3, 3) skew-symmetric matrix.
    """
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def euler_xyz_to_matrix(angles) -> np.ndarray:
    """R = Rx(a) Ry(b) Rz(c) (intrinsic x, then y', then z''), in closed form (evaluated every control step).

    Parameters
    ----------
    angles : array_like
        (a, b, c) in rad.

    Returns
    -------
    ndarray
        (3, 3) rotation matrix.
    """
    a, b, c = angles
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    return np.array([[cb * cc, -cb * sc, sb],
                     [ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb],
                     [sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb]])


@_of_matrix
def matrix_to_euler_xyz(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_xyz_to_matrix`, with b in [-pi/2, pi/2].

    Returns
    -------
    ndarray
        (a, b, c) in rad.
    """
    b = math.asin(max(-1.0, min(1.0, R[0, 2])))
    a = math.atan2(-R[1, 2], R[2, 2])
    c = math.atan2(-R[0, 1], R[0, 0])
    return np.array([a, b, c])


def euler_zyx_to_matrix(angles) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi); angles are given as (psi, theta, phi).

    Parameters
    ----------
    angles : array_like
        (psi, theta, phi) in rad.

    Returns
    -------
    ndarray
        (3, 3) rotation matrix.
    """
    psi, theta, phi = angles
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi)


@_of_matrix
def matrix_to_euler_zyx(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_zyx_to_matrix`: (psi, theta, phi), theta in [-pi/2, pi/2].

    Returns
    -------
    ndarray
        (psi, theta, phi) in rad.
    """
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return np.array([psi, theta, phi])


@_of_matrix
def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """URDF's roll-pitch-yaw of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll), accurate at gimbal lock.

    The same angles as :func:`matrix_to_euler_zyx` reversed, but roll is taken from Rz(-yaw) R, a
    rotation about y then x only, so that at and near pitch = +-90 deg (where yaw and roll are
    ill-determined apart) the three angles still rebuild R to rounding.

    Returns
    -------
    ndarray
        (roll, pitch, yaw) in rad, pitch in [-pi/2, pi/2].
    """
    yaw = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    pitch = math.atan2(-R[2, 0], c * R[0, 0] + s * R[1, 0])
    roll = math.atan2(s * R[0, 2] - c * R[1, 2], c * R[1, 1] - s * R[0, 1])
    return np.array([roll, pitch, yaw])


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) scalar-first quaternion.

    Parameters
    ----------
    q : array_like
        (w, x, y, z), normalised here.

    Returns
    -------
    ndarray
        (3, 3) rotation matrix.
    """
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


@_of_matrix
def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit scalar-first quaternion (w >= 0) of a rotation matrix (Shepperd's method).

    Returns
    -------
    ndarray
        (w, x, y, z) with w >= 0.
    """
    tr = np.trace(R)
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q if q[0] >= 0.0 else -q


def quat_derivative(q, w_inertial) -> np.ndarray:
    """dq/dt for an angular velocity given in the inertial frame: 0.5 [0, w] (x) q.

    Parameters
    ----------
    q : array_like
        Scalar-first quaternion (w, x, y, z).
    w_inertial : array_like
        Angular velocity in the inertial frame (rad/s).

    Returns
    -------
    ndarray
        (4,) dq/dt.
    """
    w0, x, y, z = q
    wx, wy, wz = w_inertial
    return 0.5 * np.array([
        -wx * x - wy * y - wz * z,
        wx * w0 + wy * z - wz * y,
        -wx * z + wy * w0 + wz * x,
        wx * y - wy * x + wz * w0,
    ])


def rotation_error(R_actual: np.ndarray, R_desired: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, inertial frame, angle in [0, pi]) taking R_desired to R_actual.

    Through the quaternion of E = R_actual R_desired^T (Shepperd's method, w >= 0): angle =
    2 atan2(|q_v|, w), axis q_v / |q_v|. Unlike acos of the trace it is accurate at every angle: near
    0 (where the result is 2 q_v) and near pi, where the skew part of E vanishes but q_v does not (at
    exactly pi either direction of the axis is the answer; this one has the sign Shepperd's
    method gives).

    Parameters
    ----------
    R_actual, R_desired : ndarray
        (3, 3) rotation matrices.

    Returns
    -------
    ndarray
        (3,) rotation vector (rad).
    """
    q = matrix_to_quat(R_actual @ R_desired.T)
    n = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < 1e-300:
        return 2.0 * q[1:]
    return q[1:] * (2.0 * math.atan2(n, q[0]) / n)
