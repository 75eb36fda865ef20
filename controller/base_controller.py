"""The BaseController without FMI: settings, planning at initialisation, one control step.

:class:`ControllerSettings` holds every parameter the FMU exposes (names in the
error messages are the FMU's variable names); :class:`BaseController` plans the
mission once (:meth:`BaseController.initialize`) and then maps the measured
base state at time t to the actuator commands and the planned joint motion
(:meth:`BaseController.step`). The FMU classes in ``fmu_src/controller_fmu``
are thin wrappers around it, and tests close the loop on it directly.

One step at time t (architecture.md, data flow step 2):
1. the planned joint motion q, qd, qdd at t (linear between plan samples);
2. the errors e_p = r - r_d, e_o = euler - euler_d and their rates v, w;
3. method 1 (FF+PD): feedforward = the arms' wrench on the base from the
   internal model's Newton-Euler recursion (Eq. 20), limited (Eq. 30);
   methods 2 (PD) and 3 (Backstepping): no feedforward;
4. the commanded inertial wrench (Eq. 21-22, or §8.5 for Backstepping);
5. rotated into the base frame and allocated to thrusters and wheels (Eq. 23-29).
"""
from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..plant.model import CombinedSystem, build_model
from ..plant.parameters import Parameters, load_parameters
from ..plant.rotations import euler_xyz_to_matrix
from .allocation import AllocationError, Allocator
from .ik import CoreKinematics, DualArmIK
from .internal_model import InternalModel, UncertaintyError, check_uncertainty
from .laws import BACKSTEPPING, FF_PD, METHODS, backstepping_gains, control_wrench, pd_gains, saturate
from .planning import Mission, Plan, PlanningError, plan_mission, quintic


class SettingsError(ValueError):
    """A controller parameter is out of range; the message names the FMU variable and its value."""


def _vec(x) -> np.ndarray:
    return np.array(x, dtype=float)


@dataclass
class ControllerSettings:
    """Every controller parameter, SI units and radians; defaults from the parameter set."""
    method: int = FF_PD
    kp_bar_p: float = 0.0
    kd_bar_p: float = 0.0
    kp_bar_o: float = 0.0
    kd_bar_o: float = 0.0
    c1_p: float = 0.0
    c2_p: float = 0.0
    c1_o: float = 0.0
    c2_o: float = 0.0
    uncertainty: float = 0.0
    wheel_failed: int = 0
    ff_limit_force: float = 0.0
    ff_limit_torque: float = 0.0
    control_period: float = 0.0
    tf: float = 0.0
    target_initial_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_initial_euler_zyx: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_final_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_final_euler_zyx: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_desired_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_desired_euler_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))

    #: FMU variable name of each setting (for messages and for the FMU's variable table)
    FMU_NAMES = {
        "method": "method",
        "kp_bar_p": "gain.pos.kp_bar", "kd_bar_p": "gain.pos.kd_bar",
        "kp_bar_o": "gain.att.kp_bar", "kd_bar_o": "gain.att.kd_bar",
        "c1_p": "backstepping.c1_p", "c2_p": "backstepping.c2_p",
        "c1_o": "backstepping.c1_o", "c2_o": "backstepping.c2_o",
        "uncertainty": "model.uncertainty", "wheel_failed": "wheel.failed",
        "ff_limit_force": "ff.limit_F", "ff_limit_torque": "ff.limit_T",
        "control_period": "plan.dt", "tf": "mission.tf",
        "target_initial_position": "mission.target0.r", "target_initial_euler_zyx": "mission.target0.euler",
        "target_final_position": "mission.targetf.r", "target_final_euler_zyx": "mission.targetf.euler",
        "base_desired_position": "base_des.r", "base_desired_euler_xyz": "base_des.euler",
    }

    @classmethod
    def from_parameters(cls, params: Parameters | None = None, **overrides) -> "ControllerSettings":
        """The reference values of the parameter set (reference model §6, §8), then ``overrides``."""
        p = load_parameters() if params is None else params
        c, m, base = p.controller, p.mission, p.base
        s = cls(
            method=FF_PD,
            kp_bar_p=c.position.kp_bar, kd_bar_p=c.position.kd_bar,
            kp_bar_o=c.attitude.kp_bar, kd_bar_o=c.attitude.kd_bar,
            c1_p=c.backstepping.c1_p, c2_p=c.backstepping.c2_p,
            c1_o=c.backstepping.c1_o, c2_o=c.backstepping.c2_o,
            uncertainty=0.0, wheel_failed=0,
            ff_limit_force=c.ff_limit_force, ff_limit_torque=c.ff_limit_torque,
            control_period=c.control_period, tf=m.tf,
            target_initial_position=_vec(m.target_initial_position),
            target_initial_euler_zyx=_vec(m.target_initial_euler_zyx),
            target_final_position=_vec(m.target_final_position),
            target_final_euler_zyx=_vec(m.target_final_euler_zyx),
            base_desired_position=_vec(base.initial_position),
            base_desired_euler_xyz=_vec(base.initial_euler_xyz),
        )
        return replace(s, **overrides)

    def validate(self) -> None:
        """Raise :class:`SettingsError` naming the first bad FMU variable."""
        n = self.FMU_NAMES
        if isinstance(self.method, bool) or not isinstance(self.method, (int, np.integer)) \
                or int(self.method) not in METHODS:
            choices = ", ".join(f"{k} ({v})" for k, v in METHODS.items())
            raise SettingsError(f"{n['method']} = {self.method!r}: unknown control law; choose {choices}")
        for name in ("kp_bar_p", "kd_bar_p", "kp_bar_o", "kd_bar_o", "c1_p", "c2_p", "c1_o", "c2_o",
                     "ff_limit_force", "ff_limit_torque", "control_period", "tf"):
            x = getattr(self, name)
            if isinstance(x, bool) or not isinstance(x, (int, float, np.floating)) or not math.isfinite(x) or x <= 0:
                raise SettingsError(f"{n[name]} = {x!r}: must be finite and > 0")
        try:
            check_uncertainty(self.uncertainty)
        except UncertaintyError as exc:
            raise SettingsError(str(exc)) from None
        w = self.wheel_failed
        if isinstance(w, bool) or not isinstance(w, (int, np.integer)) or not 0 <= int(w) <= 3:
            raise SettingsError(f"{n['wheel_failed']} = {w!r}: must be 0 (no failure) or the failed wheel 1, 2 or 3 "
                                f"(wheel 4 then takes over its axis)")
        for name in ("target_initial_position", "target_initial_euler_zyx", "target_final_position",
                     "target_final_euler_zyx", "base_desired_position", "base_desired_euler_xyz"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise SettingsError(f"{n[name]} = {getattr(self, name)!r}: expected 3 finite numbers")
        if self.control_period > self.tf:
            raise SettingsError(f"{n['control_period']} = {self.control_period!r}: longer than "
                                f"{n['tf']} = {self.tf!r}")

    def mission(self) -> Mission:
        return Mission(float(self.tf), self.target_initial_position, self.target_initial_euler_zyx,
                       self.target_final_position, self.target_final_euler_zyx)

    def plan_key(self) -> tuple:
        """What the plan depends on (besides the model's geometry)."""
        arrays = (self.target_initial_position, self.target_initial_euler_zyx, self.target_final_position,
                  self.target_final_euler_zyx, self.base_desired_position, self.base_desired_euler_xyz)
        return (float(self.tf), float(self.control_period)) + tuple(tuple(float(x) for x in a) for a in arrays)

    def as_dict(self) -> dict:
        return {f.name: (getattr(self, f.name).tolist() if isinstance(getattr(self, f.name), np.ndarray)
                         else getattr(self, f.name)) for f in fields(self)}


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
        n_a = len(self.params.arm_a.joints)
        self.outputs = ControllerOutputs(len(self.params.thrusters), len(self.params.wheels),
                                         n_a, self.params.arm_b.n_active)

    @property
    def initialized(self) -> bool:
        return self.plan is not None

    def initialize(self) -> Plan:
        """Build the internal model (C core) and plan the mission; raises PlanningError if infeasible."""
        if self.internal is None:
            self.internal = InternalModel(self.params, self.settings.uncertainty, self.library)
        if self.plan is None:
            self.plan = planned_mission(self.settings, self.model, self.internal.core)
        return self.plan

    def step(self, t: float, r, euler, v, w) -> ControllerOutputs:
        """Outputs for time t from the measured base position, X-Y-Z Euler angles, velocity and
        angular velocity (inertial). Held by the caller over the control step."""
        out = self.outputs
        self.plan.joints_at(t, out.q, out.qd, out.qdd)
        R = euler_xyz_to_matrix(euler)
        x = self._errors                                   # [e_p; e_o; de_p = v; de_o ~ w]
        np.concatenate((r, euler, v, w), out=x)
        np.subtract(x[:6], self._pose_des, out=x[:6])
        if self.method == FF_PD:
            ff = self.internal.feedforward(r, R, v, w, out.q, out.qd, out.qdd)
            saturate(ff, self._ff_lower, self._ff_upper, out.ff)               # Eq. 30
        u = control_wrench(self._G, x, out.ff, out.cmd)                        # Eq. 21-22
        body = u.reshape(2, 3) @ R                         # rows: R^T F_c, R^T T_c (base frame {0})
        self.allocator.allocate(body[0], body[1], out.thrust, out.wheel_tau)
        s = quintic(t / self.mission.tf)[0]                # the planned target (Eq. 16-17)
        np.add(self._X0, self._dX * s, out=out.target)
        return out
