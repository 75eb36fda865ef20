"""Actuator allocation: thrusters for the force, reaction wheels for the torque (paper Eq. 23-29).

All vectors here are in the base frame {0}; the caller rotates the commanded
inertial wrench into it (F0 = R_I0^T F_c, T0 = R_I0^T T_c).

* Thrusters (Eq. 23-25): one firing pair per base axis (1&4 on x0, 5&8 on y0,
  9&12 on z0 in the reference layout). If F0_k >= 0 the pair's thruster
  pushing along +k fires with F0_k, else the one pushing along -k with -F0_k.
  Thrusts are never negative, all other thrusters are idle.
* Thruster torque (Eq. 26): tau_thr = sum_i r_i x (f_i u_i) about the base CoM.
* Wheel torque demand (Eq. 27): tau_RW = T0 - tau_thr, the torque the wheels
  must exert on the base.
* Wheels (Eq. 28-29, docs/reference-model.md §7.2): wheel k exerts -J_w dOmega_k/dt a_k
  on the base. The controller outputs the motor torque on each wheel,
  wheel.tau[k] = J_w dOmega_k/dt, so the wheels' torque on the base is
  -sum_k wheel.tau[k] a_k and the torques solve A wheel.tau = -tau_RW with
  A = [a_k] of the three working wheels. Nominally wheels 1, 2, 3 (x0, y0, z0)
  work and the oblique wheel 4 is off: wheel.tau[k] = -tau_RW,k. If wheel
  j in {1, 2, 3} fails, wheel 4 takes over: A = [a_k, k != j, and a_4].

The controller does not clamp: thrust and wheel-torque limits are the plant's
(it clamps and reports what it applied).
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..plant.parameters import Parameters

AXES = ("x", "y", "z")


class AllocationError(ParameterError):
    """The actuator layout or the failed-wheel setting cannot realise a body wrench."""


class Allocator:
    """Maps a body-frame wrench [F0; T0] to 12 thrusts and 4 wheel motor torques.

    Parameters
    ----------
    params : Parameters
        The parameter set: thrusters, thruster pairs, wheels.
    failed_wheel : int, optional
        0 (none, default) or the failed wheel 1, 2 or 3, replaced by the backup.

    Raises
    ------
    AllocationError
        When a thruster pair does not push along its axis both ways, there are not 4 wheels,
        `failed_wheel` is not 0-3, or the working wheels do not span 3-D.
    """

    def __init__(self, params: Parameters, failed_wheel: int = 0):
        thrusters = params.thrusters
        self.n_thrusters = len(thrusters)
        self.positions = np.array([t.position for t in thrusters])
        self.directions = np.array([t.direction for t in thrusters])
        # torque of unit thrust of each thruster about the base CoM (Eq. 26)
        self.lever = np.cross(self.positions, self.directions)
        self.pair_plus = np.empty(3, dtype=int)
        self.pair_minus = np.empty(3, dtype=int)
        for k, axis in enumerate(AXES):
            a, b = (i - 1 for i in params.thruster_pairs[axis])
            da, db = self.directions[a][k], self.directions[b][k]
            e_k = np.eye(3)[k]
            ok = (np.allclose(self.directions[a], e_k * np.sign(da), atol=1e-12)
                  and np.allclose(self.directions[b], e_k * np.sign(db), atol=1e-12) and da * db < 0)
            if not ok:
                raise AllocationError(
                    f"thruster_pairs.{axis} = ({a + 1}, {b + 1}): the pair must push along +{axis}0 and -{axis}0, "
                    f"got directions {self.directions[a].tolist()} and {self.directions[b].tolist()}")
            self.pair_plus[k], self.pair_minus[k] = (a, b) if da > 0 else (b, a)

        self.wheel_axes = np.array([w.axis for w in params.wheels])
        n_wheels = len(self.wheel_axes)
        if n_wheels != 4:
            raise AllocationError(f"wheels: expected 4 reaction wheels (3 on the axes + 1 backup), got {n_wheels}")
        if isinstance(failed_wheel, bool) or not isinstance(failed_wheel, (int, np.integer)) \
                or not 0 <= failed_wheel <= 3:
            raise AllocationError(f"wheel.failed = {failed_wheel!r}: must be 0 (none) or the failed wheel 1, 2 or 3")
        self.failed_wheel = int(failed_wheel)
        if self.failed_wheel == 0:
            self.working = np.array([0, 1, 2])
        else:
            self.working = np.array([k for k in (0, 1, 2) if k != self.failed_wheel - 1] + [3])
        A = self.wheel_axes[self.working].T          # columns: axes of the working wheels
        if abs(np.linalg.det(A)) < 1e-6:
            raise AllocationError(f"wheel.failed = {self.failed_wheel}: the working wheels' axes do not span 3-D")
        # wheel.tau (working) = -A^-1 tau_RW   (Eq. 28-29)
        self.wheel_map = -np.linalg.inv(A)

    def allocate(self, F0: np.ndarray, T0: np.ndarray, thrust: np.ndarray, wheel_tau: np.ndarray) -> np.ndarray:
        """Fill thrust (12) and wheel_tau (4) for the body wrench (F0, T0); return tau_thr (Eq. 26)."""
        thrust.fill(0.0)
        thrust[self.pair_plus] = np.maximum(F0, 0.0)          # Eq. 23-25: F0_k >= 0 fires the +k thruster
        thrust[self.pair_minus] = np.maximum(-F0, 0.0)        # ... else the -k thruster with -F0_k
        tau_thr = thrust @ self.lever                         # Eq. 26
        wheel_tau.fill(0.0)
        wheel_tau[self.working] = self.wheel_map @ (T0 - tau_thr)   # Eq. 27 (tau_RW), Eq. 28-29
        return tau_thr
