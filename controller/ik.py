"""Inverse kinematics of both arms, as the reference model (docs/reference-model.md) §6.3 defines it.

For each arm, relative to the base's desired pose (the pose at grasp),

    q(t) = argmin ||q - q(0)||^2   subject to   task(q) = task_d(t),

with the task:
* Arm-a: the 6-DoF pose of D-H frame {7} (the grasp point; 7 joints, 1 redundant);
* Arm-b: the monitoring point's position and the direction of its optical axis
  (+x of the monitoring frame), a 5-DoF task (10 active joints, 5 redundant);
  the camera's roll about its optical axis is free.

The optimum is found by the minimum-norm Gauss-Newton iteration of the
constrained problem: linearise the task at q, f(q + dq) ~ f(q) + J dq = f_d, and
take the point of that linearised constraint closest to q(0),

    q+ = q(0) + J^+ (e + J (q - q(0))),       e = f_d - f(q),

i.e. dq = J^+ e + (I - J^+ J)(q(0) - q): the Newton step on the task plus the
null-space attraction towards q(0) (docs/reference-model.md §6.3's gamma taken as 1). Its fixed points
are exactly the first-order optimality conditions (task met, q - q(0) normal to
the constraint manifold), so the result does not depend on the iteration's
gains. Each sample is warm-started by extrapolating the previous solutions and
iterated until the task residual is below 1e-12 (Euclidean norm; m and rad) and
the step below 1e-11 rad.

The kinematics (frame poses and geometric Jacobians) come from a kinematics
provider: the C core's binding (fast) or ``plant/kinematics.py`` (numpy); this
module only solves.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dposv as _posv

from ..plant.model import N_ARM_A, CombinedSystem
from ..plant.rotations import cross, rotation_error, skew
from .planning import PlanningError, TipOffsets, desired_tips

#: convergence: Euclidean norms of the task residual (m and rad) and of the last step (rad)
TASK_TOL = 1e-12
STEP_TOL = 1e-11
MAX_ITERATIONS = 100
#: largest joint step of one iteration (rad); longer Newton steps are shortened
MAX_STEP = 0.2


class IKError(PlanningError):
    """A desired tip pose is out of reach (no convergence) or needs joints beyond their limits."""


class NumpyKinematics:
    """Kinematics provider on ``plant/kinematics.py`` (the reference; slow but independent of C).

    Same call shape as the C binding's: for the 17 active joints and the base at
    (r_base, R_base), ``arm_a(q)`` gives (R, p, J 6x7) of Arm-a frame {7} and
    ``arm_b(q)`` gives (R, p, J 6x10) of Arm-b's monitoring frame (J: linear
    velocity of the point, then angular velocity; base held fixed).
    """

    def __init__(self, model: CombinedSystem, r_base, R_base):
        from ..plant import kinematics as kin
        self._kin = kin
        self.model = model
        self.r = np.asarray(r_base, dtype=float)
        self.R = np.asarray(R_base, dtype=float)

    def arm_a(self, q):
        f = self._kin.chain_frames(self.model.arm_a, self.r, self.R, q)
        J = self._kin.point_jacobian(self.model.arm_a, f, f.p[-1], self.model.n_q)[:, :N_ARM_A]
        return f.R[-1], f.p[-1], J

    def arm_b(self, q):
        f = self._kin.chain_frames(self.model.arm_b, self.r, self.R, q)
        point = f.p[-1] + f.R[-1] @ self.model.monitoring_point
        J = self._kin.point_jacobian(self.model.arm_b, f, point, self.model.n_q)[:, N_ARM_A:]
        return f.R[-1], point, J


class CoreKinematics:
    """Kinematics provider on the C core's binding (:class:`satfmu.plant.cdynamics.CoreModel`).

    Parameters
    ----------
    core : CoreModel
        The C core's model.
    r_base : array_like
        The base position (m, 3) the kinematics are taken at.
    R_base : array_like
        The base rotation (3x3).
    """

    def __init__(self, core, r_base, R_base):
        self.core = core
        self.r = np.asarray(r_base, dtype=float)
        self.R = np.asarray(R_base, dtype=float)

    def arm_a(self, q):
        pose, J = self.core.arm_a_tip_and_jacobian(self.r, self.R, q)
        return pose.R, pose.p, J

    def arm_b(self, q):
        pose, J = self.core.monitoring_pose_and_jacobian(self.r, self.R, q)
        return pose.R, pose.p, J


def _min_norm_step(J: np.ndarray, e: np.ndarray, q: np.ndarray, q_rest: np.ndarray) -> np.ndarray:
    """q+ - q with q+ = q_rest + J^T (J J^T)^-1 (e + J (q - q_rest))."""
    d = q - q_rest
    _, y, info = _posv(J @ J.T, e + J @ d)     # Cholesky solve (J J^T is s.p.d. away from singularities)
    if info != 0:
        raise IKError("the task Jacobian lost rank: the arm is at a singular configuration")
    return J.T @ y - d


def axis_task_rows(U: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(2, 3): the rates of Arm-b's axis task u_i . x per angular velocity of the optical axis x:
    d(u . x)/dt = u . (w x x) = (x cross u) . w, and x cross u = -u skew(x) as a row."""
    return -(U @ skew(x))


def perpendicular_basis(x: np.ndarray) -> np.ndarray:
    """(2, 3): two orthonormal vectors perpendicular to the unit vector x."""
    helper = (1.0, 0.0, 0.0) if abs(x[0]) < 0.9 else (0.0, 1.0, 0.0)
    u1 = cross(x, helper)
    u1 /= math.sqrt(u1 @ u1)
    return np.array([u1, cross(x, u1)])


class DualArmIK:
    """Solves both arms' IK along a path of target poses (docs/reference-model.md §6.3).

    Parameters
    ----------
    model : CombinedSystem
        The kinematic model.
    kinematics : CoreKinematics
        The provider of both arms' tip poses and Jacobians.
    q_rest : numpy.ndarray
        The rest posture, one angle per joint (``model.n_q``).

    Raises
    ------
    IKError
        When `q_rest` has not one angle per joint.
    """

    def __init__(self, model: CombinedSystem, kinematics, q_rest: np.ndarray):
        self.model = model
        self.kin = kinematics
        self.offsets = TipOffsets.from_model(model)
        self.q_rest = np.asarray(q_rest, dtype=float).copy()
        if self.q_rest.shape != (model.n_q,):
            raise IKError(f"rest posture: expected {model.n_q} joint angles, got {self.q_rest.shape}")
        p = model.params
        self.limits = np.concatenate([[j.limit for j in p.arm_a.joints],
                                      np.full(p.arm_b.n_active, p.arm_b.joint_limit)])
        self.iterations = 0

    # -- one arm, one pose ----------------------------------------------------------
    def _iterate(self, residual, q: np.ndarray, q_rest: np.ndarray, what: str) -> np.ndarray:
        for _ in range(MAX_ITERATIONS):
            e, J = residual(q)
            dq = _min_norm_step(J, e, q, q_rest)
            step2 = dq @ dq
            if step2 > MAX_STEP ** 2:
                dq *= MAX_STEP / math.sqrt(step2)
            q = q + dq
            self.iterations += 1
            # converged: the task was met before this step and the step itself is negligible
            # (the residual after it is of second order in both)
            if step2 < STEP_TOL ** 2 and e @ e < TASK_TOL ** 2:
                return q
        raise IKError(f"{what}: the inverse kinematics did not converge in {MAX_ITERATIONS} iterations "
                      f"(task residual {math.sqrt(e @ e):.3g}): the desired pose is out of reach")

    def solve_arm_a(self, q_guess: np.ndarray, R_d: np.ndarray, p_d: np.ndarray, what: str = "Arm-a") -> np.ndarray:
        """Arm-a's 7 joints putting frame {7} at (R_d, p_d), closest to the rest posture."""
        q17 = self.q_rest.copy()
        e = np.empty(6)

        def residual(qa):
            q17[:N_ARM_A] = qa
            R, p, J = self.kin.arm_a(q17)
            e[:3] = p_d - p
            e[3:] = rotation_error(R_d, R)
            return e, J

        return self._iterate(residual, np.array(q_guess, dtype=float), self.q_rest[:N_ARM_A], what)

    def solve_arm_b(self, q_guess: np.ndarray, R_d: np.ndarray, p_d: np.ndarray, what: str = "Arm-b") -> np.ndarray:
        """Arm-b's 10 active joints putting the monitoring point at p_d with its optical
        axis along x_d = R_d[:, 0] (5-DoF task), closest to the rest posture."""
        q17 = self.q_rest.copy()
        U = perpendicular_basis(R_d[:, 0])   # the axis task: u_i . x = 0 (i = 1, 2) with x . x_d > 0
        e = np.empty(5)
        J5 = np.empty((5, self.model.n_q - N_ARM_A))

        def residual(qb):
            q17[N_ARM_A:] = qb
            R, p, J = self.kin.arm_b(q17)
            x = R[:, 0]
            if x @ R_d[:, 0] <= 0.0:
                raise IKError(f"{what}: the optical axis turned away from the desired direction")
            e[:3] = p_d - p
            e[3:] = -(U @ x)
            J5[:3] = J[:3]
            J5[3:] = axis_task_rows(U, x) @ J[3:]
            return e, J5

        return self._iterate(residual, np.array(q_guess, dtype=float), self.q_rest[N_ARM_A:], what)

    # -- the whole path ---------------------------------------------------------------
    def solve_pose(self, X: np.ndarray, q_guess: np.ndarray, what: str = "") -> np.ndarray:
        """The 17 joint angles for the target centroid pose X = [x, y, z, psi, theta, phi]."""
        (R7, p7), (Rm, pm) = desired_tips(self.offsets, X)
        q = np.empty(self.model.n_q)
        q[:N_ARM_A] = self.solve_arm_a(q_guess[:N_ARM_A], R7, p7, f"Arm-a{what}")
        q[N_ARM_A:] = self.solve_arm_b(q_guess[N_ARM_A:], Rm, pm, f"Arm-b{what}")
        return q

    def solve_path(self, X: np.ndarray, q_initial: np.ndarray) -> np.ndarray:
        """Joint angles (n, 17) along target poses X (n, 6), each warm-started from the previous ones."""
        n = len(X)
        q = np.empty((n, self.model.n_q))
        guess = np.asarray(q_initial, dtype=float)
        for k in range(n):
            if k >= 3:   # quadratic extrapolation of the last three solutions
                guess = 3.0 * (q[k - 1] - q[k - 2]) + q[k - 3]
            elif k >= 1:
                guess = q[k - 1]
            q[k] = self.solve_pose(X[k], guess, f" (sample {k} of the path)")
        worst = np.max(np.abs(q) / self.limits, axis=0)
        if np.any(worst > 1.0):
            j = int(np.argmax(worst))
            raise IKError(f"joint {self.joint_name(j)} reaches {math.degrees(np.max(np.abs(q[:, j]))):.2f} deg, "
                          f"beyond its limit of {math.degrees(self.limits[j]):.1f} deg: the mission is not feasible")
        return q

    @staticmethod
    def joint_name(j: int) -> str:
        if j < N_ARM_A:
            return f"armA.q[{j + 1}]"
        return f"armB.q[{j - N_ARM_A + 1}]"
