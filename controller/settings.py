"""The BaseController's settings: every parameter its FMUs expose, with their FMU names and checks.

:class:`ControllerSettings` holds the values in SI units and radians, with the
reference values of the parameter set as defaults; ``FMU_NAMES`` maps each field
to the FMU variable name used in messages and in the FMUs' variable table
(``fmu_src/controller_fmu/variables.py``). This module imports no SciPy: the
controller FMUs' runtime uses it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..errors import ParameterError
from ..plant.parameters import Parameters, load_parameters
from .internal_model import ModelError, UncertaintyError, check_uncertainty
from .laws import FF_PD, METHODS
from .planning import Mission
from .sensor import QUANTITIES as SENSOR_QUANTITIES
from .sensor import Sensor, sensor_for


class SettingsError(ParameterError):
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
#: the largest arm.lead accepted, in control periods
MAX_ARM_LEAD = 100
#: arm.tracking: follow the plan, or solve the joints again for the measured base pose
TRACK_PLANNED, TRACK_COMPENSATED = 0, 1
#: ff.base_accel: zero base acceleration in the feedforward, or the estimated one
ACCEL_ZERO, ACCEL_ESTIMATED = 0, 1


def _is_int(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, np.integer))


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
    # arm tracking: 0 = the joints follow the plan made for the desired base pose (the paper's), 1 = solved
    # again every step for the measured base pose carried forward by arm_lead control periods (tracking.py)
    arm_tracking: int = TRACK_PLANNED
    arm_lead: int = 1
    # base acceleration in the feedforward: 0 = zero, 1 = estimated from the measured velocities
    # (differences filtered with the time constant ff_accel_tau; sensor.AccelerationEstimate)
    ff_base_accel: int = ACCEL_ZERO
    ff_accel_tau: float = 0.05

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
        "arm_tracking": "arm.tracking", "arm_lead": "arm.lead",
        "ff_base_accel": "ff.base_accel", "ff_accel_tau": "ff.accel_tau",
    }

    @classmethod
    def from_parameters(cls, params: Parameters | None = None, **overrides) -> "ControllerSettings":
        """The reference values of the parameter set (docs/reference-model.md §6, §8), then ``overrides``."""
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
        if not _is_int(self.method) or int(self.method) not in METHODS:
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
        if not _is_int(w) or not 0 <= int(w) <= 3:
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
        if not _is_int(k) or not 0 <= int(k) <= MAX_SENSOR_DELAY:
            raise SettingsError(f"{n['sensor_delay']} = {k!r}: must be a whole number of control periods in "
                                f"0..{MAX_SENSOR_DELAY}")
        seed = self.sensor_seed
        if not _is_int(seed) or not 0 <= int(seed) <= 2**31 - 1:
            raise SettingsError(f"{n['sensor_seed']} = {seed!r}: must be an integer in 0..2147483647")
        if not _is_int(self.arm_tracking) or int(self.arm_tracking) not in (TRACK_PLANNED, TRACK_COMPENSATED):
            raise SettingsError(f"{n['arm_tracking']} = {self.arm_tracking!r}: must be 0 (the joints follow the plan) "
                                f"or 1 (solved again for the measured base pose every step)")
        if not _is_int(self.arm_lead) or not 0 <= int(self.arm_lead) <= MAX_ARM_LEAD:
            raise SettingsError(f"{n['arm_lead']} = {self.arm_lead!r}: must be a whole number of control periods "
                                f"in 0..{MAX_ARM_LEAD}")
        if not _is_int(self.ff_base_accel) or int(self.ff_base_accel) not in (ACCEL_ZERO, ACCEL_ESTIMATED):
            raise SettingsError(f"{n['ff_base_accel']} = {self.ff_base_accel!r}: must be 0 (zero base acceleration) "
                                f"or 1 (estimated from the measured velocities)")
        tau = self.ff_accel_tau
        if isinstance(tau, bool) or not isinstance(tau, (int, float, np.floating)) or not math.isfinite(tau) \
                or tau < 0:
            raise SettingsError(f"{n['ff_accel_tau']} = {tau!r}: must be finite and >= 0")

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
