"""The BaseController without FMI: settings, planning at initialisation, one control step.

:class:`ControllerSettings` holds every parameter the FMU exposes (names in the
error messages are the FMU's variable names); :class:`BaseController` plans the
mission once (:meth:`BaseController.initialize`) and then maps the measured
base state at time t to the actuator commands and the planned joint motion
(:meth:`BaseController.step`). The FMU classes in ``fmu_src/controller_fmu``
are thin wrappers around it, and tests close the loop on it directly.

One step at time t (architecture.md, data flow step 2):
1. the measured base state: the plant's outputs, or, with sensor noise, bias or
   delay set, what :class:`~.sensor.Sensor` makes of them; with ff.base_accel = 1
   its acceleration estimated from the measured rates
   (:class:`~.sensor.AccelerationEstimate`);
2. the joint command: the planned joint motion q, qd, qdd at t (linear between
   plan samples), or with arm.tracking = 1 at t_c = t + arm.lead periods, solved
   again for the measured base carried forward to t_c (:mod:`.tracking`); the
   planned target pose at that instant;
3. the errors e_p = r - r_d, e_o = euler - euler_d and their rates v, w;
4. method 1 (FF+PD): feedforward = the arms' wrench on the base from the
   internal model's Newton-Euler recursion (Eq. 20) for the joint command and
   the base's motion, limited (Eq. 30); methods 2 (PD) and 3 (Backstepping): none;
5. the commanded inertial wrench (Eq. 21-22; Backstepping: docs/reference-model.md §8.5 for position,
   the nonlinear attitude law :func:`~.laws.backstepping_torque`);
6. rotated into the base frame and allocated to thrusters and wheels around the
   failed wheel, set (wheel.failed) or reported by the plant (wheel.ok) (Eq. 23-29).
"""
from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from ..plant.model import CombinedSystem, build_model
from ..plant.parameters import Parameters, load_parameters
from ..plant.rotations import euler_xyz_to_matrix
from .allocation import AllocationError, Allocator
from .ik import CoreKinematics, DualArmIK
from .internal_model import InternalModel
from .laws import (BACKSTEPPING, FF_PD, backstepping_gains, backstepping_torque, control_wrench, pd_gains,
                   saturate)
from .planning import Plan, plan_mission, quintic
from .sensor import AccelerationEstimate, Sensor
# the settings live in settings.py (no SciPy there); re-exported for the callers of this module
from .settings import (ACCEL_ESTIMATED, MAX_SENSOR_DELAY, MODEL_ERROR_FIELDS, SENSOR_FIELDS,  # noqa: F401
                       TRACK_COMPENSATED, ControllerSettings, SettingsError, _vec)
from .tracking import CompensatedTracking, predict_base


# ------------------------------------------------------------------------------------------
# plans are expensive (~1 s) and depend only on the mission: keep the last few per process
# ------------------------------------------------------------------------------------------
_PLAN_CACHE: "OrderedDict[tuple, Plan]" = OrderedDict()
_PLAN_CACHE_SIZE = 4
_PLAN_LOCK = threading.Lock()


def planned_mission(settings: ControllerSettings, model: CombinedSystem, kinematics_core) -> Plan:
    """The plan for these settings (joint trajectories of both arms), computed once per process."""
    key = (settings.plan_key(), _geometry_key(model.params))
    with _PLAN_LOCK:
        plan = _PLAN_CACHE.get(key)
        if plan is not None:
            _PLAN_CACHE.move_to_end(key)
            return plan
    r_d, R_d = _vec(settings.base_desired_position), euler_xyz_to_matrix(settings.base_desired_euler_xyz)
    q_rest = np.concatenate([model.params.mission.arm_a_initial, model.params.mission.arm_b_initial])
    solver = DualArmIK(model, CoreKinematics(kinematics_core, r_d, R_d), q_rest)
    plan = plan_mission(solver, settings.mission(), float(settings.control_period), q_rest)
    for a in (plan.t, plan.q, plan.qd, plan.qdd, plan.target):
        a.setflags(write=False)
    with _PLAN_LOCK:
        _PLAN_CACHE[key] = plan
        while len(_PLAN_CACHE) > _PLAN_CACHE_SIZE:
            _PLAN_CACHE.popitem(last=False)
    return plan


def _geometry_key(params: Parameters) -> str:
    """The parameter set's kinematics (everything but masses and inertias) as a string key."""
    from ..plant.cdynamics import param_fields
    f = param_fields(params)
    return repr(sorted((k, v) for k, v in f.items() if ".mass" not in k and ".inertia" not in k)
                + [("q0", tuple(np.concatenate([params.mission.arm_a_initial, params.mission.arm_b_initial])))])


class ControllerOutputs:
    """The controller's outputs, preallocated and overwritten by every step."""

    def __init__(self, n_thrusters: int, n_wheels: int, n_a: int, n_b: int):
        self.thrust = np.zeros(n_thrusters)
        self.wheel_tau = np.zeros(n_wheels)
        self.q = np.zeros(n_a + n_b)
        self.qd = np.zeros(n_a + n_b)
        self.qdd = np.zeros(n_a + n_b)
        self.cmd = np.zeros(6)        # [F_c; T_c], commanded, inertial
        self.ff = np.zeros(6)         # [F_ff; T_ff] after the limiter
        self.target = np.zeros(6)     # planned target [x, y, z, psi, theta, phi]
        self.cmd_F, self.cmd_T = self.cmd[:3], self.cmd[3:]
        self.ff_F, self.ff_T = self.ff[:3], self.ff[3:]
        self.target_r, self.target_euler = self.target[:3], self.target[3:]


class BaseController:
    """Planning, control law and allocation of the base controller (no FMI here)."""

    def __init__(self, settings: ControllerSettings, params: Parameters | None = None, library=None):
        settings.validate()
        self.settings = settings
        self.params = load_parameters() if params is None else params
        self.model = build_model(self.params)
        self.library = library
        try:
            self.allocator = Allocator(self.params, int(settings.wheel_failed))
        except AllocationError as exc:
            raise SettingsError(str(exc)) from None
        self._allocators = {self.allocator.failed_wheel: self.allocator}   # per failed wheel, made on use
        s = settings
        m_b, J_b = self.params.base.mass, self.params.base.inertia
        if int(s.method) == BACKSTEPPING:
            self.gains = backstepping_gains(m_b, J_b, s.c1_p, s.c2_p, s.c1_o, s.c2_o)
        else:
            self.gains = pd_gains(m_b, J_b, s.kp_bar_p, s.kd_bar_p, s.kp_bar_o, s.kd_bar_o)
        self.method = int(s.method)
        self.mission = s.mission()
        # preallocated work arrays of the step
        self._G = self.gains.matrix()
        self._pose_des = np.concatenate([_vec(s.base_desired_position), _vec(s.base_desired_euler_xyz)])
        self._errors = np.zeros(12)
        limits = np.r_[[float(s.ff_limit_force)] * 3, [float(s.ff_limit_torque)] * 3]
        self._ff_lower, self._ff_upper = -limits, limits
        self._X0 = self.mission.initial
        self._dX = self.mission.final - self.mission.initial
        self.internal: InternalModel | None = None
        self.plan: Plan | None = None
        #: the base-state measurement (None: the plant's outputs are used as they are)
        self.sensor: Sensor | None = s.sensor()
        self._measured = np.zeros(12)
        #: the base acceleration the feedforward uses (None: zero)
        self.accel: AccelerationEstimate | None = (AccelerationEstimate(s.ff_accel_tau)
                                                   if int(s.ff_base_accel) == ACCEL_ESTIMATED else None)
        self._zero_accel = np.zeros(6)
        self.tracking: CompensatedTracking | None = None
        #: arms whose joints the last step could not solve for the measured base pose (arm.tracking = 1)
        self.failed_arms = 0
        n_a = len(self.params.arm_a.joints)
        self.outputs = ControllerOutputs(len(self.params.thrusters), len(self.params.wheels),
                                         n_a, self.params.arm_b.n_active)

    @property
    def initialized(self) -> bool:
        return self.plan is not None

    def initialize(self) -> Plan:
        """Build the internal model (C core) and plan the mission; raises PlanningError if infeasible."""
        if self.internal is None:
            self.internal = InternalModel(self.params, self.settings.uncertainty, self.library,
                                          self.settings.model_error())
        if self.plan is None:
            self.plan = planned_mission(self.settings, self.model, self.internal.core)
        if int(self.settings.arm_tracking) == TRACK_COMPENSATED and self.tracking is None:
            p = self.params.mission
            self.tracking = CompensatedTracking(self.model, self.internal.core,
                                                np.concatenate([p.arm_a_initial, p.arm_b_initial]), self.plan,
                                                self.mission, float(self.settings.control_period))
        return self.plan

    def failed_wheel(self, wheel_ok) -> int:
        """The wheel to allocate around: wheel.failed if set, else the first of wheels 1..3 whose flag
        is below 0.5 (if its backup allocation exists), else 0 (satctl_failed_wheel)."""
        set_ = int(self.settings.wheel_failed)
        if set_ or wheel_ok is None:
            return set_
        for k in range(3):
            if not wheel_ok[k] >= 0.5:
                return k + 1 if self._allocator(k + 1) is not None else 0
        return 0

    def _allocator(self, failed: int) -> Allocator | None:
        if failed not in self._allocators:
            try:
                self._allocators[failed] = Allocator(self.params, failed)
            except AllocationError:
                self._allocators[failed] = None
        return self._allocators[failed]

    def step(self, t: float, r, euler, v, w, commit: bool = True, wheel_ok=None) -> ControllerOutputs:
        """Outputs for time t from the base position, X-Y-Z Euler angles, velocity and angular
        velocity (inertial) that the plant outputs, and its wheel.ok flags (None: all working).
        Held by the caller over the control step.

        With a sensor (noise, bias, delay) or an acceleration estimate, each call is one control
        period of them unless ``commit`` is False (same outputs, nothing advanced)."""
        out, s = self.outputs, self.settings
        if self.sensor is not None:
            m = self._measured
            np.concatenate((r, euler, v, w), out=m)
            m = self.sensor.measure(m, commit)
            r, euler, v, w = m[0:3], m[3:6], m[6:9], m[9:12]
        r, euler, v, w = (np.asarray(a, dtype=float) for a in (r, euler, v, w))
        accel = (self.accel.estimate(t, np.concatenate((v, w)), commit) if self.accel is not None
                 else self._zero_accel)
        R = euler_xyz_to_matrix(euler)
        r_c, R_c, t_c = r, R, t                            # the base and instant the joint command is for
        if self.tracking is not None:
            t_c = t + int(s.arm_lead) * float(s.control_period)
            r_c, R_c = predict_base(r, R, v, w, accel, t_c - t)
        self.plan.joints_at(t_c, out.q, out.qd, out.qdd)
        tau = quintic(t_c / self.mission.tf)[0]            # the planned target (Eq. 16-17)
        np.add(self._X0, self._dX * tau, out=out.target)
        self.failed_arms = 0
        if self.tracking is not None:
            self.failed_arms = self.tracking.joints(t, t_c, r, R, v, w, accel, out.q, out.qd, out.qdd)
        x = self._errors                                   # [e_p; e_o; de_p = v; de_o ~ w]
        np.concatenate((r, euler, v, w), out=x)
        np.subtract(x[:6], self._pose_des, out=x[:6])
        if self.method == FF_PD:
            ff = self.internal.feedforward(r_c, R_c, v, w, out.q, out.qd, out.qdd, accel)
            saturate(ff, self._ff_lower, self._ff_upper, out.ff)               # Eq. 30
        u = control_wrench(self._G, x, out.ff, out.cmd)                        # Eq. 21-22
        if self.method == BACKSTEPPING:                    # attitude on the nonlinear kinematics
            u[3:] = backstepping_torque(euler, w, self._pose_des[3:], self.params.base.inertia, s.c1_o, s.c2_o)
        body = u.reshape(2, 3) @ R                         # rows: R^T F_c, R^T T_c (base frame {0})
        self._allocator(self.failed_wheel(wheel_ok)).allocate(body[0], body[1], out.thrust, out.wheel_tau)
        return out
