"""The BaseController without FMI: settings, planning at initialisation, one control step.

:class:`ControllerSettings` holds every parameter the FMU exposes (names in the
error messages are the FMU's variable names); :class:`BaseController` plans the
mission once (:meth:`BaseController.initialize`) and then maps the measured
base state at time t to the actuator commands and the planned joint motion
(:meth:`BaseController.step`). The FMU classes in ``fmu_src/controller_fmu``
are thin wrappers around it, and tests close the loop on it directly.

One step at time t (architecture.md, data flow step 2):
1. the planned joint motion q, qd, qdd at t (linear between plan samples);
   the measured base state: the plant's outputs, or, with sensor noise, bias or
   delay set, what :class:`~.sensor.Sensor` makes of them;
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
from .internal_model import InternalModel, ModelError, UncertaintyError, check_uncertainty
from .laws import BACKSTEPPING, FF_PD, METHODS, backstepping_gains, control_wrench, pd_gains, saturate
from .planning import Mission, Plan, PlanningError, plan_mission, quintic
from .sensor import QUANTITIES as SENSOR_QUANTITIES
from .sensor import Sensor, sensor_for


class SettingsError(ValueError):
    """A controller parameter is out of range; the message names the FMU variable and its value."""


def _vec(x) -> np.ndarray:
    return np.array(x, dtype=float)


def _zeros(n: int):
    return field(default_factory=lambda: np.zeros(n))


#: model-error settings: field -> (body name of internal_model.body_names, or "armA" for the 7 links; kind)
MODEL_ERROR_FIELDS = {
    "base_mass_error": ("base", "mass"), "base_inertia_error": ("base", "inertia"),
    "arm_a_mass_error": ("armA", "mass"), "arm_a_inertia_error": ("armA", "inertia"),
    "target_mass_error": ("target", "mass"), "target_inertia_error": ("target", "inertia"),
    "arm_b_cross_mass_error": ("armB.cross", "mass"), "arm_b_cross_inertia_error": ("armB.cross", "inertia"),
    "arm_b_link_mass_error": ("armB.link", "mass"), "arm_b_link_inertia_error": ("armB.link", "inertia"),
    "arm_b_camera_mass_error": ("armB.camera", "mass"), "arm_b_camera_inertia_error": ("armB.camera", "inertia"),
}
#: sensor settings: (std field, bias field) per measured quantity r, euler, v, w
SENSOR_FIELDS = tuple((f"sensor_{q}_std", f"sensor_{q}_bias") for q in SENSOR_QUANTITIES)
#: the largest sensor delay accepted, in control periods
MAX_SENSOR_DELAY = 1000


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
    # per-body model error of the internal model (internal_model.ModelError); 0 = none
    base_mass_error: float = 0.0
    base_inertia_error: float = 0.0
    arm_a_mass_error: np.ndarray = _zeros(7)
    arm_a_inertia_error: np.ndarray = _zeros(7)
    target_mass_error: float = 0.0
    target_inertia_error: float = 0.0
    arm_b_cross_mass_error: float = 0.0
    arm_b_cross_inertia_error: float = 0.0
    arm_b_link_mass_error: float = 0.0
    arm_b_link_inertia_error: float = 0.0
    arm_b_camera_mass_error: float = 0.0
    arm_b_camera_inertia_error: float = 0.0
    # measurement of the base state (sensor.Sensor): white-noise std and bias per component, delay
    # in control periods, seed of the noise stream; all zero = the plant's outputs used exactly
    sensor_r_std: np.ndarray = _zeros(3)
    sensor_euler_std: np.ndarray = _zeros(3)
    sensor_v_std: np.ndarray = _zeros(3)
    sensor_w_std: np.ndarray = _zeros(3)
    sensor_r_bias: np.ndarray = _zeros(3)
    sensor_euler_bias: np.ndarray = _zeros(3)
    sensor_v_bias: np.ndarray = _zeros(3)
    sensor_w_bias: np.ndarray = _zeros(3)
    sensor_delay: int = 0
    sensor_seed: int = 0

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
        **{f: f"model.{body}.{kind}_error" for f, (body, kind) in MODEL_ERROR_FIELDS.items()},
        **{f: f"sensor.{f[len('sensor_'):]}" for pair in SENSOR_FIELDS for f in pair},
        "sensor_delay": "sensor.delay", "sensor_seed": "sensor.seed",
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
            arm_a_mass_error=np.zeros(len(p.arm_a.links)), arm_a_inertia_error=np.zeros(len(p.arm_a.links)),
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
        for name in MODEL_ERROR_FIELDS:
            e = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if name.startswith("arm_a_") and e.shape != (7,):
                raise SettingsError(f"{n[name]} = {getattr(self, name)!r}: expected one error per Arm-a link (7)")
            bad = np.flatnonzero(~(np.isfinite(e) & (e > -1.0)))
            if bad.size:
                where = f"[{bad[0] + 1}]" if name.startswith("arm_a_") else ""
                raise SettingsError(f"{n[name]}{where} = {float(e[bad[0]])!r}: must be a finite relative error > -1 "
                                    f"(the internal model's value is (1 + {n['uncertainty']})(1 + error) times "
                                    f"the true one)")
        for std_name, bias_name in SENSOR_FIELDS:
            for name, lower in ((std_name, 0.0), (bias_name, -math.inf)):
                v = np.asarray(getattr(self, name), dtype=float)
                if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < lower):
                    need = "3 finite numbers >= 0 (standard deviations)" if lower == 0.0 else "3 finite numbers"
                    raise SettingsError(f"{n[name]} = {getattr(self, name)!r}: expected {need}")
        k = self.sensor_delay
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= int(k) <= MAX_SENSOR_DELAY:
            raise SettingsError(f"{n['sensor_delay']} = {k!r}: must be a whole number of control periods in "
                                f"0..{MAX_SENSOR_DELAY}")
        seed = self.sensor_seed
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= 2**31 - 1:
            raise SettingsError(f"{n['sensor_seed']} = {seed!r}: must be an integer in 0..2147483647")

    def model_error(self) -> ModelError:
        """The per-body errors of the internal model (names of internal_model.body_names)."""
        mass, inertia = {}, {}
        for name, (body, kind) in MODEL_ERROR_FIELDS.items():
            target = mass if kind == "mass" else inertia
            if body == "armA":
                for i, e in enumerate(np.asarray(getattr(self, name), dtype=float)):
                    target[f"armA.link[{i + 1}]"] = float(e)
            else:
                target[body] = float(getattr(self, name))
        return ModelError(mass, inertia)

    def sensor(self) -> Sensor | None:
        """The base-state sensor of these settings (None: measurement = the plant's outputs)."""
        std = np.concatenate([getattr(self, s) for s, _ in SENSOR_FIELDS])
        bias = np.concatenate([getattr(self, b) for _, b in SENSOR_FIELDS])
        return sensor_for(std, bias, int(self.sensor_delay), int(self.sensor_seed))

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
        #: the base-state measurement (None: the plant's outputs are used as they are)
        self.sensor: Sensor | None = s.sensor()
        self._measured = np.zeros(12)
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
        return self.plan

    def step(self, t: float, r, euler, v, w, commit: bool = True) -> ControllerOutputs:
        """Outputs for time t from the base position, X-Y-Z Euler angles, velocity and angular
        velocity (inertial) that the plant outputs. Held by the caller over the control step.

        With a sensor (noise, bias, delay) the law sees its measurement; each call is one control
        period of the sensor unless ``commit`` is False (same outputs, sensor not advanced)."""
        out = self.outputs
        if self.sensor is not None:
            m = self._measured
            np.concatenate((r, euler, v, w), out=m)
            m = self.sensor.measure(m, commit)
            r, euler, v, w = m[0:3], m[3:6], m[6:9], m[9:12]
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
