"""Base pose control laws: FF+PD (paper Eq. 20-22), PD alone, and Backstepping (reference model §8).

Errors (reference model §8.1): e_p = r_b - r_b,d (inertial), e_o = X-Y-Z Euler
angles of the base minus the desired ones; their rates are taken as
de_p = v_b and de_o ~ w_b (small angles).

* FF+PD (Eq. 21-22):
      F_c = -sat(F_ff, F_lim) - Kp_p e_p - Kd_p de_p
      T_c = -sat(T_ff, T_lim) - Kp_o e_o - Kd_o de_o
  with (F_ff, T_ff) the wrench both arms exert on the base (Eq. 20) and sat the
  per-axis limiter of Eq. 30.
* PD: the same without feedforward.
* Backstepping (§8.5), per channel of M e'' = u + delta: z1 = e,
  alpha = -c1 z1, z2 = de - alpha, u = -M [(1 + c1 c2) e + (c1 + c2) de], no
  feedforward, M = m_b I3 (position) or J_b (attitude).

Gains (§8.2, the paper's rule of Section 4.3.2): Kp_p = m_b kp_bar_p I3,
Kd_p = m_b kd_bar_p I3, Kp_o = kp_bar_o J_b, Kd_o = kd_bar_o J_b, with the
nominal base mass m_b and inertia J_b. The gains are a tuning of the nominal
design and do not change with ``model.uncertainty`` (that scales the
controller's internal model, i.e. the feedforward; see internal_model.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FF_PD = 1
PD = 2
BACKSTEPPING = 3
METHODS = {FF_PD: "FF+PD", PD: "PD", BACKSTEPPING: "Backstepping"}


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


def pd_gains(m_b: float, J_b: np.ndarray, kp_bar_p: float, kd_bar_p: float,
             kp_bar_o: float, kd_bar_o: float) -> Gains:
    """Kp = m_b kp_bar (position) and kp_bar J_b (attitude); the same for Kd (§8.2)."""
    E = np.eye(3)
    J_b = np.asarray(J_b, dtype=float)
    return Gains(m_b * kp_bar_p * E, m_b * kd_bar_p * E, kp_bar_o * J_b, kd_bar_o * J_b)


def backstepping_gains(m_b: float, J_b: np.ndarray, c1_p: float, c2_p: float,
                       c1_o: float, c2_o: float) -> Gains:
    """u = -M[(1 + c1 c2) e + (c1 + c2) de], M = m_b I3 or J_b (§8.5)."""
    E = np.eye(3)
    J_b = np.asarray(J_b, dtype=float)
    return Gains(m_b * (1.0 + c1_p * c2_p) * E, m_b * (c1_p + c2_p) * E,
                 (1.0 + c1_o * c2_o) * J_b, (c1_o + c2_o) * J_b)


def saturate(v: np.ndarray, lower: np.ndarray, upper: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The feedforward limiter of Eq. 30: each component clipped to [lower, upper] (into ``out``)."""
    return np.minimum(np.maximum(v, lower, out=out), upper, out=out)


def control_wrench(G: np.ndarray, errors: np.ndarray, ff_limited: np.ndarray, out: np.ndarray) -> np.ndarray:
    """[F_c; T_c] (inertial) = -sat(ff) - G [e_p; e_o; de_p; de_o] (Eq. 21-22; §8.5 for Backstepping).

    G: :meth:`Gains.matrix`; errors (12); ff_limited (6): the feedforward after the limiter
    (zero for PD and Backstepping). Written into ``out`` (6).
    """
    np.matmul(G, errors, out=out)
    np.add(out, ff_limited, out=out)
    return np.negative(out, out=out)
