"""Mission planning: the target centroid's quintic transposition and the desired arm tips.

The target centroid moves from its initial to its final pose, both given in the
inertial frame as [x, y, z, psi, theta, phi] (Z-Y-X Euler angles), along the
point-to-point quintic of the paper (Eq. 16-17), applied component-wise:

    X(t) = X0 + (Xf - X0) s(tau),   tau = t / tf,   s = 10 tau^3 - 15 tau^4 + 6 tau^5,

with zero velocity and acceleration at both ends. Before t = 0 the target rests
at X0, after tf at Xf. The desired Arm-a tip (frame {7}, the grasp point) and
Arm-b monitoring frame follow from their fixed relative poses to the target
(reference model, docs/reference-model.md §6.1): T_I7,d = T_It T_t7 and T_Im,d = T_It T_tm.

The joint trajectories are planned by :func:`plan_mission`: inverse kinematics
(``ik.py``) at every sample of the control period, then rates and accelerations
by central differences (the paper's difference method, docs/reference-model.md §6.3).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..plant.model import CombinedSystem
from ..plant.rotations import euler_zyx_to_matrix


class PlanningError(ParameterError):
    """The mission cannot be planned (bad mission data or an unreachable pose)."""


@dataclass(frozen=True)
class Mission:
    """Transposition of the target centroid: inertial position and Z-Y-X Euler angles (rad).

    Parameters
    ----------
    tf : float
        The transposition time (s), finite and > 0.
    target_initial_position, target_final_position : array_like
        The target centroid's inertial position at 0 and tf (m, 3 numbers).
    target_initial_euler_zyx, target_final_euler_zyx : array_like
        The target's Z-Y-X Euler angles at 0 and tf (rad, 3 numbers).

    Raises
    ------
    PlanningError
        When `tf` is not finite and positive or a vector is not 3 finite numbers.
    """
    tf: float
    target_initial_position: np.ndarray
    target_initial_euler_zyx: np.ndarray
    target_final_position: np.ndarray
    target_final_euler_zyx: np.ndarray

    def __post_init__(self):
        if not (isinstance(self.tf, (int, float)) and math.isfinite(self.tf) and self.tf > 0.0):
            raise PlanningError(f"mission.tf = {self.tf!r}: the transposition time must be finite and > 0 s")
        for name in ("target_initial_position", "target_initial_euler_zyx",
                     "target_final_position", "target_final_euler_zyx"):
            v = np.array(getattr(self, name), dtype=float)  # a copy: freezing it must not freeze the caller's array
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise PlanningError(f"mission.{name} = {getattr(self, name)!r}: expected 3 finite numbers")
            v.setflags(write=False)
            object.__setattr__(self, name, v)

    @classmethod
    def from_parameters(cls, model: CombinedSystem) -> "Mission":
        m = model.params.mission
        return cls(m.tf, m.target_initial_position, m.target_initial_euler_zyx,
                   m.target_final_position, m.target_final_euler_zyx)

    @property
    def initial(self) -> np.ndarray:
        """X0 = [x, y, z, psi, theta, phi] at t = 0."""
        return np.concatenate([self.target_initial_position, self.target_initial_euler_zyx])

    @property
    def final(self) -> np.ndarray:
        """Xf = [x, y, z, psi, theta, phi] at t = tf."""
        return np.concatenate([self.target_final_position, self.target_final_euler_zyx])


def quintic(tau: float) -> tuple[float, float, float]:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first two derivatives in tau (Eq. 16-17).

    Clamped outside [0, 1]: s = 0 before, s = 1 after, derivatives zero.

    Parameters
    ----------
    tau : float
        Normalised time t / tf.

    Returns
    -------
    tuple of float
        s, ds/dtau and d2s/dtau2.
    """
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    s = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * t2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return s, ds, dds


def target_trajectory(mission: Mission, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired target centroid [x, y, z, psi, theta, phi] at time t, with its first two time derivatives."""
    s, ds, dds = quintic(t / mission.tf)
    delta = mission.final - mission.initial
    return (mission.initial + delta * s, delta * (ds / mission.tf), delta * (dds / mission.tf ** 2))


def target_frame(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R_It, p_It) of the target centroid frame from [x, y, z, psi, theta, phi]."""
    return euler_zyx_to_matrix(X[3:]), np.asarray(X[:3], dtype=float)


@dataclass(frozen=True)
class TipOffsets:
    """The fixed poses of Arm-a frame {7} and of Arm-b's monitoring frame in the target frame.

    Parameters
    ----------
    R_t7, p_t7 : numpy.ndarray
        Rotation (3x3) and position (3) of Arm-a frame {7} in the target frame.
    R_tm, p_tm : numpy.ndarray
        Rotation (3x3) and position (3) of Arm-b's monitoring frame in the target frame.
    """
    R_t7: np.ndarray
    p_t7: np.ndarray
    R_tm: np.ndarray
    p_tm: np.ndarray

    @classmethod
    def from_model(cls, model: CombinedSystem) -> "TipOffsets":
        R_7t, p_7t = model.target_in_frame7       # target centroid frame in {7}
        t = model.params.target
        return cls(R_7t.T, -R_7t.T @ p_7t, euler_zyx_to_matrix(t.monitoring_frame_euler_zyx),
                   np.asarray(t.monitoring_frame_position, dtype=float))


def desired_tips(offsets: TipOffsets, X: np.ndarray):
    """((R, p) of Arm-a frame {7}, (R, p) of Arm-b's monitoring frame) for target pose X (docs/reference-model.md §6.1).

    Parameters
    ----------
    offsets : TipOffsets
        The tips' fixed poses in the target frame.
    X : numpy.ndarray
        The target pose [x, y, z, psi, theta, phi].

    Returns
    -------
    tuple
        ((R, p) of Arm-a frame {7}, (R, p) of Arm-b's monitoring frame), inertial.
    """
    R_It, p_It = target_frame(X)
    return ((R_It @ offsets.R_t7, p_It + R_It @ offsets.p_t7),
            (R_It @ offsets.R_tm, p_It + R_It @ offsets.p_tm))


def sample_times(tf: float, dt: float) -> np.ndarray:
    """Sample instants k dt, k = 0..K, with K dt the first sample at or after tf."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise PlanningError(f"control period = {dt!r}: must be finite and > 0 s")
    k_end = math.ceil(tf / dt - 1e-9)
    return dt * np.arange(k_end + 1)


def central_differences(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Rates and accelerations of sampled joint angles by central differences (docs/reference-model.md §6.3).

    The arms rest before the first and after the last sample (the mission holds
    its end poses), so the samples are extended by one copy at each end.

    Parameters
    ----------
    q : numpy.ndarray
        (K + 1, n) joint angles sampled every `dt`.
    dt : float
        The sample period (s).

    Returns
    -------
    tuple of numpy.ndarray
        The rates and the accelerations, each of `q`'s shape.
    """
    ext = np.concatenate([q[:1], q, q[-1:]])
    qd = (ext[2:] - ext[:-2]) / (2.0 * dt)
    qdd = (ext[2:] - 2.0 * ext[1:-1] + ext[:-2]) / (dt * dt)
    return qd, qdd


@dataclass(frozen=True)
class Plan:
    """Joint trajectories of both arms sampled at the control period.

    q, qd, qdd: (K + 1, 17) = Arm-a q1..q7 then Arm-b p1, y1, ..., p5, y5 at t = k dt;
    target: (K + 1, 6) desired target centroid [x, y, z, psi, theta, phi].

    Parameters
    ----------
    dt : float
        The sample period (s).
    mission : Mission
        The mission planned.
    t : numpy.ndarray
        The sample instants (K + 1,).
    q, qd, qdd : numpy.ndarray
        (K + 1, 17) joint angles, rates and accelerations.
    target : numpy.ndarray
        (K + 1, 6) desired target centroid pose.
    ik_iterations : int
        The IK solver's iterations over the plan.
    """
    dt: float
    mission: Mission
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    target: np.ndarray
    ik_iterations: int

    def joints_at(self, t: float, out_q: np.ndarray, out_qd: np.ndarray, out_qdd: np.ndarray) -> None:
        """Planned joint motion at time t, linear between samples, held outside the plan."""
        x = t / self.dt
        k = math.floor(x)
        frac = x - k
        last = len(self.t) - 1
        if frac > 1.0 - 1e-9:       # a time a rounding error below a sample instant is that instant
            k, frac = k + 1, 0.0
        elif frac < 1e-9:
            frac = 0.0
        if k < 0:
            out_q[:] = self.q[0]
            out_qd[:] = 0.0
            out_qdd[:] = 0.0
        elif k >= last:
            out_q[:] = self.q[last]
            out_qd[:] = 0.0
            out_qdd[:] = 0.0
        elif frac == 0.0:
            out_q[:] = self.q[k]
            out_qd[:] = self.qd[k]
            out_qdd[:] = self.qdd[k]
        else:
            a = 1.0 - frac
            np.add(a * self.q[k], frac * self.q[k + 1], out=out_q)
            np.add(a * self.qd[k], frac * self.qd[k + 1], out=out_qd)
            np.add(a * self.qdd[k], frac * self.qdd[k + 1], out=out_qdd)


def plan_mission(solver, mission: Mission, dt: float, q_initial: np.ndarray) -> Plan:
    """Plan both arms' joint trajectories for the mission (docs/reference-model.md §6.3).

    solver: an :class:`~satfmu.controller.ik.DualArmIK` (IK of both arms relative to
    the base's desired pose); q_initial: the 17 initial joint angles, the rest
    posture towards which redundancy is resolved and the first warm start.

    Parameters
    ----------
    solver : DualArmIK
        The IK of both arms.
    mission : Mission
        The transposition.
    dt : float
        The sample period (s), the control period.
    q_initial : numpy.ndarray
        The 17 initial joint angles.

    Returns
    -------
    Plan
        The joint trajectories sampled at `dt` over [0, tf].
    """
    t = sample_times(mission.tf, dt)
    n = len(t)
    X = np.empty((n, 6))
    for k, tk in enumerate(t):
        X[k] = target_trajectory(mission, tk)[0]
    q = solver.solve_path(X, q_initial)
    qd, qdd = central_differences(q, dt)
    return Plan(dt, mission, t, q, qd, qdd, X, solver.iterations)
