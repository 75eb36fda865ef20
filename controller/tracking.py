"""Compensated arm tracking (``arm.tracking = 1``): the joints solved again for the measured base.

The plan (``planning.py``) gives the joint motion that puts the target on its quintic when the base
is at its desired pose. The base is never exactly there: a rotation of 0.06 degree moves the target
by ~5 mm through the 4.6 m from the base CoM to the target. In compensated mode the controller
solves both arms' inverse kinematics (``ik.py``, the same least-norm problem as the plan) again at
every control step, for the target pose the plan wants and the base where it will be then:

* the command is for t_c = t + lead h (``arm.lead`` control periods of h = ``plan.dt``): computed
  from the measurement at t, it is applied by the plant from t + h under a Jacobi master (lead 1),
  from t under Gauss-Seidel with the controller first (lead 0);
* the base at an instant t + s is predicted from its measured state at t,
  r + v s + a s^2/2 and R turned by the rotation vector w s + alpha s^2/2 (a, alpha: the estimated
  base acceleration with ``ff.base_accel = 1``, else zero);
* the joint angles are solved at t_c - h, t_c and t_c + h (the target's plan there, the base
  predicted there), each by Newton iterations warm-started from the plan (shifted by the correction
  found at t_c for the outer two): one or two iterations for millimetre corrections;
* q is the solution at t_c; qd and qdd are the central differences of the three, as the plan's
  (``planning.central_differences``): the plant, which extrapolates q + qd s + qdd s^2/2 over a step,
  reaches the next solution at t_c + h, and the feedforward gets a joint motion consistent in q, qd
  and qdd.

An arm whose IK fails at one of the three instants (out of reach, singular) follows the plan at that
step; the step reports how many did. The feedforward (Eq. 20) then uses this joint command with the
base predicted to t_c. The C controller does the same (``ctl_compensate`` in
fmu_src/core/satctl.c); this is its numpy reference.
"""
from __future__ import annotations

import math

import numpy as np

from ..plant.model import N_ARM_A
from .ik import CoreKinematics, DualArmIK, IKError
from .planning import desired_tips, quintic


def rotate(R: np.ndarray, phi_rate: np.ndarray, s: float) -> np.ndarray:
    """exp(skew(phi_rate) s) R (Rodrigues): the attitude R turned at the inertial rate phi_rate for s."""
    n = math.sqrt(float(phi_rate @ phi_rate))
    angle = n * s
    if not n > 0.0 or s == 0.0:
        return R.copy()
    k = phi_rate / n
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    Q = np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)
    return Q @ R


def predict_base(r, R, v, w, accel, s: float):
    """(r, R) of the base at t + s from its state at t and acceleration accel = [a; alpha] (None: zero).

    Parameters
    ----------
    r : numpy.ndarray
        The base position (m).
    R : numpy.ndarray
        The base rotation (3x3).
    v, w : numpy.ndarray
        The base velocity and angular velocity (inertial).
    accel : numpy.ndarray or None
        The base acceleration [a; alpha].
    s : float
        The look-ahead (s).

    Returns
    -------
    tuple of numpy.ndarray
        (r, R) at t + s.
    """
    a = np.zeros(6) if accel is None else np.asarray(accel, dtype=float)
    return r + s * (v + 0.5 * s * a[:3]), rotate(R, w + 0.5 * s * a[3:], s)


class CompensatedTracking:
    """The joint command of compensated mode for one controller (see the module docstring).

    Parameters
    ----------
    model : CombinedSystem
        The controller's kinematic model.
    core : CoreModel
        The C core whose kinematics the IK uses.
    q_rest : numpy.ndarray
        The rest posture.
    plan : Plan
        The planned mission.
    mission : Mission
        The transposition.
    dt : float
        The control period (s).
    """

    def __init__(self, model, core, q_rest: np.ndarray, plan, mission, dt: float):
        self.model = model
        self.core = core
        self.q_rest = np.asarray(q_rest, dtype=float)
        self.plan = plan
        self.mission = mission
        self.dt = float(dt)
        self._offsets = DualArmIK(model, CoreKinematics(core, np.zeros(3), np.eye(3)), self.q_rest).offsets
        X0, Xf = mission.initial, mission.final
        self._X0, self._dX = X0, Xf - X0

    def joints(self, t: float, t_c: float, r, R, v, w, accel, q, qd, qdd) -> int:
        """Overwrite (q, qd, qdd), the plan at t_c on entry, with the compensated command for the base
        measured at t as (r, R, v, w) with acceleration accel (None: zero). Returns the arms that
        could not be solved (they keep the plan)."""
        h = self.dt
        qk = [q.copy(), q.copy(), q.copy()]
        q_p, qd_p, qdd_p = np.empty_like(q), np.empty_like(q), np.empty_like(q)
        failed = 0
        for arm, sl in ((0, slice(0, N_ARM_A)), (1, slice(N_ARM_A, None))):
            try:
                for slot in (1, 0, 2):                        # t_c first, then t_c - h and t_c + h
                    tk = t_c + (slot - 1) * h
                    X = self._X0 + self._dX * quintic(tk / self.mission.tf)[0]
                    if slot == 1:
                        guess = q
                    else:
                        self.plan.joints_at(tk, q_p, qd_p, qdd_p)
                        guess = q_p + (qk[1] - q)
                    r_k, R_k = predict_base(r, R, v, w, accel, tk - t)
                    solver = DualArmIK(self.model, CoreKinematics(self.core, r_k, R_k), self.q_rest)
                    (R7, p7), (Rm, pm) = desired_tips(self._offsets, X)
                    if arm == 0:
                        qk[slot][sl] = solver.solve_arm_a(guess[sl], R7, p7)
                    else:
                        qk[slot][sl] = solver.solve_arm_b(guess[sl], Rm, pm)
            except IKError:
                failed += 1
                continue
            qd[sl] = (qk[2][sl] - qk[0][sl]) / (2.0 * h)
            qdd[sl] = (qk[2][sl] - 2.0 * qk[1][sl] + qk[0][sl]) / (h * h)
            q[sl] = qk[1][sl]
        return failed
