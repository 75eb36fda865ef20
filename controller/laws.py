"""Base pose control laws: FF+PD (paper Eq. 20-22), PD alone, and Backstepping (docs/reference-model.md §8).

Errors (docs/reference-model.md §8.1): e_p = r_b - r_b,d (inertial), e_o = X-Y-Z Euler
angles of the base minus the desired ones; their rates are taken as
de_p = v_b and de_o ~ w_b (small angles).

* FF+PD (Eq. 21-22):
      F_c = -sat(F_ff, F_lim) - Kp_p e_p - Kd_p de_p
      T_c = -sat(T_ff, T_lim) - Kp_o e_o - Kd_o de_o
  with (F_ff, T_ff) the wrench both arms exert on the base (Eq. 20) and sat the
  per-axis limiter of Eq. 30.
* PD: the same without feedforward.
* Backstepping (docs/reference-model.md §8.5), no feedforward. Position, per channel of m_b e'' = u + delta:
  z1 = e, alpha = -c1 z1, z2 = de - alpha, u = -m_b [(1 + c1 c2) e + (c1 + c2) de]
  (exact for the double integrator). Attitude on the nonlinear kinematics
  w = E(euler) d(euler)/dt of the X-Y-Z Euler angles (:func:`backstepping_torque`;
  controller/README.md derives it); at small angles it is the linear law with
  M = J_b, which :func:`backstepping_gains` gives (the linearisation analysis uses).

Gains (docs/reference-model.md §8.2, the paper's rule of Section 4.3.2): Kp_p = m_b kp_bar_p I3,
Kd_p = m_b kd_bar_p I3, Kp_o = kp_bar_o J_b, Kd_o = kd_bar_o J_b, with the
nominal base mass m_b and inertia J_b. The gains are a tuning of the nominal
design and do not change with ``model.uncertainty`` (that scales the
controller's internal model, i.e. the feedforward; see internal_model.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..docstrings import parameters_from

#: the control laws' ids: the values of the controller FMUs' ``method`` parameter (the enum of
#: fmu_src/core/satctl.h has the same numbers; tests/test_controller_settings.py holds them equal)
FF_PD = 1
PD = 2
BACKSTEPPING = 3
#: method id -> label in tables and messages
METHODS = {FF_PD: "FF+PD", PD: "PD", BACKSTEPPING: "Backstepping"}
#: method id -> its name on the command line and in the study's case names (ssp/cases.py)
METHOD_NAMES = {FF_PD: "ffpd", PD: "pd", BACKSTEPPING: "backstepping"}


#: the base's mass properties, the first arguments of the gain functions
_base_inertia = parameters_from({"m_b": ("float", "The base's mass (kg)."),
                                 "J_b": ("ndarray", "(3, 3) the base's inertia (kg m^2).")})


@dataclass(frozen=True)
class Gains:
    """The law as two linear maps per channel: u = -K_e e - K_de de (plus -sat(ff) for FF+PD)."""
    Kp_p: np.ndarray
    Kd_p: np.ndarray
    Kp_o: np.ndarray
    Kd_o: np.ndarray

    def matrix(self) -> np.ndarray:
        """G (6 x 12) with [F_c; T_c] = -sat(ff) - G [e_p; e_o; de_p; de_o]."""
        G = np.zeros((6, 12))
        G[:3, 0:3], G[3:, 3:6], G[:3, 6:9], G[3:, 9:12] = self.Kp_p, self.Kp_o, self.Kd_p, self.Kd_o
        return G


@_base_inertia
def pd_gains(m_b: float, J_b: np.ndarray, kp_bar_p: float, kd_bar_p: float,
             kp_bar_o: float, kd_bar_o: float) -> Gains:
    """Kp = m_b kp_bar (position) and kp_bar J_b (attitude); the same for Kd (docs/reference-model.md §8.2).

    Parameters
    ----------
    kp_bar_p, kd_bar_p : float
        The normalised position gains (1/s^2, 1/s).
    kp_bar_o, kd_bar_o : float
        The normalised attitude gains (1/s^2, 1/s).

    Returns
    -------
    Gains
        Kp and Kd of position and attitude.
    """
    E = np.eye(3)
    J_b = np.asarray(J_b, dtype=float)
    return Gains(m_b * kp_bar_p * E, m_b * kd_bar_p * E, kp_bar_o * J_b, kd_bar_o * J_b)


@_base_inertia
def backstepping_gains(m_b: float, J_b: np.ndarray, c1_p: float, c2_p: float,
                       c1_o: float, c2_o: float) -> Gains:
    """u = -M[(1 + c1 c2) e + (c1 + c2) de], M = m_b I3 or J_b (docs/reference-model.md §8.5).

    Parameters
    ----------
    c1_p, c2_p : float
        The position channels' backstepping gains.
    c1_o, c2_o : float
        The attitude channels' backstepping gains.

    Returns
    -------
    Gains
        The equivalent linear gains on e and de: :func:`pd_gains` with kp_bar = 1 + c1 c2 and
        kd_bar = c1 + c2 per channel.
    """
    return pd_gains(m_b, J_b, 1.0 + c1_p * c2_p, c1_p + c2_p, 1.0 + c1_o * c2_o, c1_o + c2_o)


def saturate(v: np.ndarray, lower: np.ndarray, upper: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The feedforward limiter of Eq. 30: each component clipped to [lower, upper] (into ``out``).

    Parameters
    ----------
    v : ndarray
        The values to limit.
    lower, upper : ndarray
        The bounds, per component.
    out : ndarray
        Where the result is written (may be ``v``).

    Returns
    -------
    ndarray
        ``out``.
    """
    return np.minimum(np.maximum(v, lower, out=out), upper, out=out)


def control_wrench(G: np.ndarray, errors: np.ndarray, ff_limited: np.ndarray, out: np.ndarray) -> np.ndarray:
    """[F_c; T_c] (inertial) = -sat(ff) - G [e_p; e_o; de_p; de_o] (Eq. 21-22; Backstepping: docs/reference-model.md §8.5).

    Parameters
    ----------
    G : ndarray
        (6, 12) the gain matrix, :meth:`Gains.matrix`.
    errors : ndarray
        (12,) [e_p; e_o; de_p; de_o].
    ff_limited : ndarray
        (6,) the feedforward after the limiter (zero for PD and Backstepping).
    out : ndarray
        (6,) where the wrench is written.

    Returns
    -------
    ndarray
        ``out``: [F_c; T_c] in the inertial frame.
    """
    np.matmul(G, errors, out=out)
    np.add(out, ff_limited, out=out)
    return np.negative(out, out=out)


def euler_rate_matrix(euler) -> np.ndarray:
    """E with w = E d(euler)/dt: the inertial angular velocity of R = Rx(a) Ry(b) Rz(c)."""
    ca, sa, cb, sb = math.cos(euler[0]), math.sin(euler[0]), math.cos(euler[1]), math.sin(euler[1])
    return np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])


def backstepping_torque(euler, w, euler_des, J_b, c1: float, c2: float) -> np.ndarray:
    """Backstepping attitude torque (inertial, about the base CoM) on the nonlinear kinematics.

    z1 = euler - euler_des, de = E^-1 w, virtual angular velocity alpha = -c1 E z1, z2 = w - alpha;
    the wanted dw/dt = dalpha/dt - c2 z2 - E^-T z1 with dalpha/dt = -c1 (dE/dt z1 + E de) makes
    V = (|z1|^2 + |z2|^2)/2 decrease as -c1 |z1|^2 - c2 |z2|^2 for the base alone, whose torque is
    T = M dw/dt + w x (M w), M = R J_b R^T. Undefined at theta = +-90 deg (E singular).

    Parameters
    ----------
    euler : array_like
        The base's X-Y-Z Euler angles (rad).
    w : array_like
        Its inertial angular velocity (rad/s).
    euler_des : array_like
        The desired Euler angles (rad).
    J_b : ndarray
        (3, 3) the base's inertia in its own frame (kg m^2).
    c1, c2 : float
        The backstepping gains.

    Returns
    -------
    ndarray
        (3,) the torque T (N m).
    """
    from ..plant.rotations import euler_xyz_to_matrix

    euler = np.asarray(euler, dtype=float)
    w = np.asarray(w, dtype=float)
    ca, sa, cb, sb = math.cos(euler[0]), math.sin(euler[0]), math.cos(euler[1]), math.sin(euler[1])
    E = euler_rate_matrix(euler)
    z1 = euler - np.asarray(euler_des, dtype=float)
    de = np.linalg.solve(E, w)
    z2 = w + c1 * (E @ z1)
    da, db = de[0], de[1]
    Ed = np.array([[0.0, 0.0, cb * db],
                   [0.0, -sa * da, -ca * cb * da + sa * sb * db],
                   [0.0, ca * da, -sa * cb * da - ca * sb * db]])
    wd = -c1 * (Ed @ z1 + E @ de) - c2 * z2 - np.linalg.solve(E.T, z1)
    R = euler_xyz_to_matrix(euler)
    M = R @ np.asarray(J_b, dtype=float) @ R.T
    return M @ wd + np.cross(w, M @ w)
