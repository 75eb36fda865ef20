"""The BaseController's settings: every parameter its FMUs expose, each declared once.

Every field of :class:`ControllerSettings` is declared by one :func:`_setting` call (or by the
helpers :func:`_model_error` and :func:`_measurement` built on it) that carries all there is to
know about it, in the manner of ``plant/parameters.py``'s ``_param(kind, key)``:

* its FMU variable: name, FMI type, SI unit and description. The FMUs' variable table
  (``fmu_src/controller_fmu/variables.py``, from which both controller FMUs' modelDescriptions are
  generated) lists :data:`SETTINGS` in field order, a vector as ``name[1..n]``;
* where its reference value comes from in the parameter set (:meth:`ControllerSettings.from_parameters`);
  without one the field's default is the reference;
* its range checks (:meth:`ControllerSettings.validate`; ``satctl_init`` in ``fmu_src/core/satctl.c``
  refuses the same values with the same messages, in the same order);
* its field of the C struct ``satctl_settings`` (``controller/ccontroller.py`` ``settings_struct``).

The values are in SI units and radians. This module imports no SciPy: the controller FMUs'
runtime uses it. It is one module because it is the one declaration of every setting: the
fields, the :func:`_setting` helpers that declare them and the checks those declarations carry.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import reduce
from typing import Any, Callable, Container

import numpy as np

from ..errors import ParameterError
from ..plant.parameters import Parameters, load_parameters
from .internal_model import ModelError, UncertaintyError, check_uncertainty
from .laws import BACKSTEPPING, FF_PD, METHODS, PD
from .planning import Mission
from .sensor import QUANTITIES as SENSOR_QUANTITIES
from .sensor import Sensor, sensor_for


class SettingsError(ParameterError):
    """A controller parameter is out of range; the message names the FMU variable and its value."""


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


def _vec(x) -> np.ndarray:
    """A float copy of a vector (base_controller.py uses it too)."""
    return np.array(x, dtype=float)


# --------------------------------------------------------------------------
# range checks: ``check(settings, setting)`` raises SettingsError naming the FMU variable. ``stage``
# orders them as satctl_init runs them: stage by stage, each stage in field order (the sensor's
# quantity by quantity, std then bias, as in the measured state x[12]).
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Choice:
    """An integer setting whose value must be in ``values``; ``need`` completes the message."""
    stage: int
    values: Container[int]
    need: str

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        x = getattr(settings, s.name)
        if not _is_int(x) or int(x) not in self.values:
            raise SettingsError(f"{s.fmu} = {x!r}: {self.need}")


@dataclass(frozen=True)
class Number:
    """A real setting that must be finite and > 0 (``strict``) or >= 0."""
    stage: int
    strict: bool = True

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        x = getattr(settings, s.name)
        if isinstance(x, bool) or not isinstance(x, (int, float, np.floating)) or not math.isfinite(x) \
                or x < 0 or (self.strict and x == 0):
            raise SettingsError(f"{s.fmu} = {x!r}: must be finite and {'>' if self.strict else '>='} 0")


@dataclass(frozen=True)
class Vector:
    """A vector setting: ``size`` finite numbers, none below ``lower``; ``need`` names what is expected."""
    stage: int
    need: str
    lower: float = -math.inf

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        value = getattr(settings, s.name)
        v = np.asarray(value, dtype=float)
        if v.shape != (s.size,) or not np.all(np.isfinite(v)) or np.any(v < self.lower):
            raise SettingsError(f"{s.fmu} = {value!r}: expected {self.need}")


@dataclass(frozen=True)
class Uncertainty:
    """model.uncertainty: internal_model.check_uncertainty's range and message."""
    stage: int

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        try:
            check_uncertainty(getattr(settings, s.name))
        except UncertaintyError as exc:
            raise SettingsError(str(exc)) from None


@dataclass(frozen=True)
class WithinMission:
    """The control period must not be longer than the mission (mission.tf)."""
    stage: int

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        if settings.control_period > settings.tf:
            raise SettingsError(f"{s.fmu} = {settings.control_period!r}: longer than "
                                f"{FMU_NAMES['tf']} = {settings.tf!r}")


@dataclass(frozen=True)
class RelativeError:
    """A model error of the internal model: finite and > -1, element by element (a vector: one per
    Arm-a link, its elements named [1..n] in the message)."""
    stage: int

    def __call__(self, settings: "ControllerSettings", s: "Setting") -> None:
        value = getattr(settings, s.name)
        e = np.atleast_1d(np.asarray(value, dtype=float))
        if s.size is not None and e.shape != (s.size,):
            raise SettingsError(f"{s.fmu} = {value!r}: expected one error per Arm-a link ({s.size})")
        bad = np.flatnonzero(~(np.isfinite(e) & (e > -1.0)))
        if bad.size:
            where = f"[{bad[0] + 1}]" if s.size is not None else ""
            raise SettingsError(f"{s.fmu}{where} = {float(e[bad[0]])!r}: must be a finite relative error > -1 "
                                f"(the internal model's value is (1 + {FMU_NAMES['uncertainty']})(1 + error) times "
                                f"the true one)")


_METHOD = Choice(0, METHODS, "unknown control law; choose " + ", ".join(f"{k} ({v})" for k, v in METHODS.items()))
_POSITIVE = Number(1)
_UNCERTAINTY = Uncertainty(2)
_WHEEL = Choice(3, range(0, 4), "must be 0 (no failure) or the failed wheel 1, 2 or 3 "
                                "(wheel 4 then takes over its axis)")
_FINITE3 = Vector(4, "3 finite numbers")
_WITHIN_MISSION = WithinMission(5)
_RELATIVE = RelativeError(6)
_STD = Vector(7, "3 finite numbers >= 0 (standard deviations)", lower=0.0)
_BIAS = Vector(7, "3 finite numbers")
_DELAY = Choice(8, range(0, MAX_SENSOR_DELAY + 1),
                f"must be a whole number of control periods in 0..{MAX_SENSOR_DELAY}")
_SEED = Choice(8, range(0, 2**31), "must be an integer in 0..2147483647")
_TRACKING = Choice(8, (TRACK_PLANNED, TRACK_COMPENSATED),
                   "must be 0 (the joints follow the plan) or 1 (solved again for the measured base pose every step)")
_LEAD = Choice(8, range(0, MAX_ARM_LEAD + 1), f"must be a whole number of control periods in 0..{MAX_ARM_LEAD}")
_ACCEL = Choice(8, (ACCEL_ZERO, ACCEL_ESTIMATED),
                "must be 0 (zero base acceleration) or 1 (estimated from the measured velocities)")
_NONNEGATIVE = Number(8, strict=False)


# --------------------------------------------------------------------------
# the declarations
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Setting:
    """One controller setting as its :func:`_setting` declaration states it.

    Attributes
    ----------
    name : str
        The :class:`ControllerSettings` field.
    fmu : str
        The FMU variable name (a vector's elements are ``fmu[1]`` .. ``fmu[n]``), used in every message.
    type : str
        ``"Real"`` or ``"Integer"`` (the variable table's types).
    unit : str
        SI unit of the FMU variable (``""``: none, an integer code).
    description : str
        The FMU variable's description.
    checks : tuple
        The range checks (:class:`Choice`, :class:`Number`, ...), run by :meth:`ControllerSettings.validate`.
    c : str
        The ``satctl_settings`` field (a :class:`~.ccontroller.SatctlSettings` member) that holds the value.
    c_offset : int
        A vector's first element in that C array (the sensor's std and bias share ``sensor_std[12]``,
        ``sensor_bias[12]``).
    size : int or None
        The number of elements of a vector setting, None for a scalar.
    source : str, callable or None
        Where :meth:`ControllerSettings.from_parameters` reads the reference value: an attribute path in
        :class:`~satfmu.plant.parameters.Parameters` (``"controller.position.kp_bar"``), a function of
        the parameter set, or None (the field's default).
    model_error : tuple or None
        ``(body, kind)`` of an error of the internal model (body of ``internal_model.body_names`` or
        ``"armA"`` for the Arm-a links; kind ``"mass"`` or ``"inertia"``).
    position : int
        The field's position in :data:`SETTINGS` (the FMU's parameter order).
    """
    name: str
    fmu: str
    type: str
    unit: str
    description: str
    checks: tuple
    c: str
    c_offset: int
    size: int | None
    source: str | Callable[[Parameters], Any] | None
    model_error: tuple[str, str] | None
    position: int

    def reference(self, params: Parameters) -> Any:
        """The reference value in ``params`` (only for a setting with a ``source``)."""
        if callable(self.source):
            return self.source(params)
        value = reduce(getattr, self.source.split("."), params)
        return _vec(value) if self.size is not None else value


def _setting(fmu: str, type: str, unit: str, description: str, *checks, c: str | None = None, c_offset: int = 0,
             size: int | None = None, default: Any = None, source: str | Callable | None = None,
             model_error: tuple[str, str] | None = None) -> Any:
    """A :class:`ControllerSettings` field declared with everything :class:`Setting` lists (``c``:
    default the field's name; ``default``: 0 of the type, a vector zeros)."""
    meta = {"setting": dict(fmu=fmu, type=type, unit=unit, description=description, checks=checks, c=c,
                            c_offset=c_offset, size=size, source=source, model_error=model_error)}
    if size is not None:
        return field(default_factory=lambda: np.zeros(size), metadata=meta)
    return field(default=(0 if type == "Integer" else 0.0) if default is None else default, metadata=meta)


_REAL, _INT = "Real", "Integer"


def _model_error(body: str, kind: str, size: int | None = None, source: Callable | None = None) -> Any:
    """The relative error of the internal model's mass or inertia of one body (0 = none)."""
    what = "Arm-a link i" if body == "armA" else body
    return _setting(f"model.{body}.{kind}_error", _REAL, "1",
                    f"relative error of the internal model's {kind} of {what}: (1 + model.uncertainty)(1 + error) "
                    f"times the true {kind} (0 = none)", _RELATIVE, size=size, source=source,
                    model_error=(body, kind))


#: the measured quantities of the base state x[12], in its order: unit and what they are
_MEASURED = dict(zip(SENSOR_QUANTITIES, (("m", "base position"), ("rad", "base attitude (X-Y-Z Euler angles)"),
                                         ("m/s", "base velocity"), ("rad/s", "base angular velocity"))))


def _measurement(quantity: str, what: str) -> Any:
    """The sensor's white-noise std (``what = "std"``) or bias of one measured quantity, per component."""
    unit, text = _MEASURED[quantity]
    offset = 3 * SENSOR_QUANTITIES.index(quantity)
    if what == "std":
        return _setting(f"sensor.{quantity}_std", _REAL, unit, f"white-noise standard deviation of the measured "
                        f"{text}, per component, drawn every control period (0 = none)", _STD, c="sensor_std",
                        c_offset=offset, size=3)
    return _setting(f"sensor.{quantity}_bias", _REAL, unit, f"bias of the measured {text}, per component", _BIAS,
                    c="sensor_bias", c_offset=offset, size=3)


@dataclass
class ControllerSettings:
    """Every controller parameter, SI units and radians (the module docstring: one declaration each).

    The defaults are the FMU's values where the parameter set has none; :meth:`from_parameters` gives
    the reference values. Each field's unit, range and FMU variable are in its declaration below;
    :meth:`validate` checks the ranges.

    Parameters
    ----------
    method, wheel_failed : int
        The control law; the failed reaction wheel (0 = none).
    kp_bar_p, kd_bar_p, kp_bar_o, kd_bar_o : float
        The PD law's normalised position and attitude gains.
    c1_p, c2_p, c1_o, c2_o : float
        The Backstepping gains.
    uncertainty : float
        The internal model's relative error of every mass and inertia.
    ff_limit_force, ff_limit_torque : float
        The feedforward limiter per axis (N, N.m).
    control_period, tf : float
        The planned trajectories' sample period and the transposition's duration (s).
    target_initial_position, target_initial_euler_zyx, target_final_position, target_final_euler_zyx : numpy.ndarray
        The mission's target centroid poses (m, rad).
    base_desired_position, base_desired_euler_xyz : numpy.ndarray
        The desired base pose (m, rad).
    base_mass_error, base_inertia_error, target_mass_error, target_inertia_error : float
        Per-body relative errors of the internal model.
    arm_a_mass_error, arm_a_inertia_error : numpy.ndarray
        The same per Arm-a link.
    arm_b_cross_mass_error, arm_b_cross_inertia_error, arm_b_link_mass_error, arm_b_link_inertia_error : float
        The same per Arm-b body kind.
    arm_b_camera_mass_error, arm_b_camera_inertia_error : float
        The same for Arm-b's camera.
    sensor_r_std, sensor_euler_std, sensor_v_std, sensor_w_std : numpy.ndarray
        The measurement noise's standard deviations.
    sensor_r_bias, sensor_euler_bias, sensor_v_bias, sensor_w_bias : numpy.ndarray
        The measurement biases.
    sensor_delay, sensor_seed : int
        The measurement delay (control periods) and the noise stream's seed.
    arm_tracking, arm_lead : int
        Planned (0) or compensated (1) arm tracking, and its lead (control periods).
    ff_base_accel : int
        The base acceleration in the feedforward: 0 = zero, 1 = estimated.
    ff_accel_tau : float
        The estimate's filter time constant (s).
    """
    method: int = _setting("method", _INT, "", f"control law: {FF_PD} = FF+PD (Newton-Euler feedforward + PD, "
                           f"Eq. 20-22), {PD} = PD, {BACKSTEPPING} = Backstepping", _METHOD, default=FF_PD)
    kp_bar_p: float = _setting("gain.pos.kp_bar", _REAL, "1/s2", "normalised position stiffness: Kp = m_b * kp_bar",
                               _POSITIVE, source="controller.position.kp_bar")
    kd_bar_p: float = _setting("gain.pos.kd_bar", _REAL, "1/s", "normalised position damping: Kd = m_b * kd_bar",
                               _POSITIVE, source="controller.position.kd_bar")
    kp_bar_o: float = _setting("gain.att.kp_bar", _REAL, "1/s2", "normalised attitude stiffness: Kp = kp_bar * J_b",
                               _POSITIVE, source="controller.attitude.kp_bar")
    kd_bar_o: float = _setting("gain.att.kd_bar", _REAL, "1/s", "normalised attitude damping: Kd = kd_bar * J_b",
                               _POSITIVE, source="controller.attitude.kd_bar")
    c1_p: float = _setting("backstepping.c1_p", _REAL, "1/s", "Backstepping virtual-control gain, position",
                           _POSITIVE, source="controller.backstepping.c1_p")
    c2_p: float = _setting("backstepping.c2_p", _REAL, "1/s", "Backstepping error gain, position", _POSITIVE,
                           source="controller.backstepping.c2_p")
    c1_o: float = _setting("backstepping.c1_o", _REAL, "1/s", "Backstepping virtual-control gain, attitude",
                           _POSITIVE, source="controller.backstepping.c1_o")
    c2_o: float = _setting("backstepping.c2_o", _REAL, "1/s", "Backstepping error gain, attitude", _POSITIVE,
                           source="controller.backstepping.c2_o")
    uncertainty: float = _setting("model.uncertainty", _REAL, "1", "the controller's internal model over- (> 0) or "
                                  "underestimates (< 0) every mass and inertia by this fraction, in (-1, 1) "
                                  "(0.05 = 5 %)", _UNCERTAINTY)
    wheel_failed: int = _setting("wheel.failed", _INT, "", "failed reaction wheel: 0 = none, 1..3 = that wheel "
                                 "(the oblique wheel 4 takes over its axis)", _WHEEL)
    ff_limit_force: float = _setting("ff.limit_F", _REAL, "N", "feedforward limiter, force per axis (Eq. 30)",
                                     _POSITIVE, c="ff_limit_F", source="controller.ff_limit_force")
    ff_limit_torque: float = _setting("ff.limit_T", _REAL, "N.m", "feedforward limiter, torque per axis (Eq. 30)",
                                      _POSITIVE, c="ff_limit_T", source="controller.ff_limit_torque")
    control_period: float = _setting("plan.dt", _REAL, "s", "sample period of the planned joint trajectories "
                                     "(the control period)", _POSITIVE, _WITHIN_MISSION, c="plan_dt",
                                     source="controller.control_period")
    tf: float = _setting("mission.tf", _REAL, "s", "duration of the target transposition", _POSITIVE,
                         source="mission.tf")
    target_initial_position: np.ndarray = _setting(
        "mission.target0.r", _REAL, "m", "initial target centroid position (inertial)", _FINITE3, c="target0_r",
        size=3, source="mission.target_initial_position")
    target_initial_euler_zyx: np.ndarray = _setting(
        "mission.target0.euler", _REAL, "rad", "initial target attitude, Z-Y-X Euler angles (psi, theta, phi)",
        _FINITE3, c="target0_euler", size=3, source="mission.target_initial_euler_zyx")
    target_final_position: np.ndarray = _setting(
        "mission.targetf.r", _REAL, "m", "final target centroid position (inertial)", _FINITE3, c="targetf_r",
        size=3, source="mission.target_final_position")
    target_final_euler_zyx: np.ndarray = _setting(
        "mission.targetf.euler", _REAL, "rad", "final target attitude, Z-Y-X Euler angles (psi, theta, phi)",
        _FINITE3, c="targetf_euler", size=3, source="mission.target_final_euler_zyx")
    base_desired_position: np.ndarray = _setting(
        "base_des.r", _REAL, "m", "desired base CoM position (the pose at grasp)", _FINITE3, c="base_des_r", size=3,
        source="base.initial_position")
    base_desired_euler_xyz: np.ndarray = _setting(
        "base_des.euler", _REAL, "rad", "desired base attitude, X-Y-Z Euler angles", _FINITE3, c="base_des_euler",
        size=3, source="base.initial_euler_xyz")
    # per-body model error of the internal model (internal_model.ModelError); 0 = none
    base_mass_error: float = _model_error("base", "mass")
    base_inertia_error: float = _model_error("base", "inertia")
    arm_a_mass_error: np.ndarray = _model_error("armA", "mass", 7, lambda p: np.zeros(len(p.arm_a.links)))
    arm_a_inertia_error: np.ndarray = _model_error("armA", "inertia", 7, lambda p: np.zeros(len(p.arm_a.links)))
    target_mass_error: float = _model_error("target", "mass")
    target_inertia_error: float = _model_error("target", "inertia")
    arm_b_cross_mass_error: float = _model_error("armB.cross", "mass")
    arm_b_cross_inertia_error: float = _model_error("armB.cross", "inertia")
    arm_b_link_mass_error: float = _model_error("armB.link", "mass")
    arm_b_link_inertia_error: float = _model_error("armB.link", "inertia")
    arm_b_camera_mass_error: float = _model_error("armB.camera", "mass")
    arm_b_camera_inertia_error: float = _model_error("armB.camera", "inertia")
    # measurement of the base state (sensor.Sensor): white-noise std and bias per component, delay
    # in control periods, seed of the noise stream; all zero = the plant's outputs used exactly
    sensor_r_std: np.ndarray = _measurement("r", "std")
    sensor_euler_std: np.ndarray = _measurement("euler", "std")
    sensor_v_std: np.ndarray = _measurement("v", "std")
    sensor_w_std: np.ndarray = _measurement("w", "std")
    sensor_r_bias: np.ndarray = _measurement("r", "bias")
    sensor_euler_bias: np.ndarray = _measurement("euler", "bias")
    sensor_v_bias: np.ndarray = _measurement("v", "bias")
    sensor_w_bias: np.ndarray = _measurement("w", "bias")
    sensor_delay: int = _setting("sensor.delay", _INT, "", "measurement delay in control periods: the controller "
                                 "uses the measurement of k periods ago (0 = none)", _DELAY)
    sensor_seed: int = _setting("sensor.seed", _INT, "", "seed of the measurement noise stream (the same seed gives "
                                "the same noise)", _SEED)
    # arm tracking: 0 = the joints follow the plan made for the desired base pose (the paper's), 1 = solved
    # again every step for the measured base pose carried forward by arm_lead control periods (tracking.py)
    arm_tracking: int = _setting("arm.tracking", _INT, "", "arm tracking: 0 = the joints follow the plan made for "
                                 "the desired base pose, 1 = compensated: solved again every step for the measured "
                                 "base pose, so that the target follows its planned inertial trajectory", _TRACKING,
                                 default=TRACK_PLANNED)
    arm_lead: int = _setting("arm.lead", _INT, "", "compensated tracking: the joint command computed at t is for "
                             "t + arm.lead control periods, the base carried forward to then (1 for a Jacobi master, "
                             "0 for Gauss-Seidel with the controller first)", _LEAD, default=1)
    # base acceleration in the feedforward: 0 = zero, 1 = estimated from the measured velocities
    # (differences filtered with the time constant ff_accel_tau; sensor.AccelerationEstimate)
    ff_base_accel: int = _setting("ff.base_accel", _INT, "", "base acceleration in the feedforward: 0 = zero, "
                                  "1 = estimated from the measured velocities (filtered differences, one period "
                                  "late)", _ACCEL, default=ACCEL_ZERO)
    ff_accel_tau: float = _setting("ff.accel_tau", _REAL, "s", "time constant of the low-pass filter of the "
                                   "estimated base acceleration (ff.base_accel = 1; 0 = unfiltered differences)",
                                   _NONNEGATIVE, default=0.05)

    @classmethod
    def from_parameters(cls, params: Parameters | None = None, **overrides) -> "ControllerSettings":
        """The reference values of a parameter set (docs/reference-model.md §6, §8), then ``overrides``.

        Parameters
        ----------
        params : Parameters, optional
            The parameter set (default: the reference set, :func:`~satfmu.plant.parameters.load_parameters`).
        **overrides
            Field values that replace the reference ones.

        Returns
        -------
        ControllerSettings
            The settings, not validated (:meth:`validate`).
        """
        p = load_parameters() if params is None else params
        s = cls(**{d.name: d.reference(p) for d in SETTINGS if d.source is not None})
        return replace(s, **overrides)

    def validate(self) -> None:
        """Check every setting, in the order satctl_init checks them.

        Raises
        ------
        SettingsError
            For the first bad setting, naming its FMU variable and value.
        """
        for check, setting in _VALIDATION:
            check(self, setting)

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


#: every setting's declaration, in field order (the FMU's parameter order)
SETTINGS: tuple[Setting, ...] = tuple(
    Setting(name=f.name, position=i, **{**f.metadata["setting"], "c": f.metadata["setting"]["c"] or f.name})
    for i, f in enumerate(fields(ControllerSettings)))
#: FMU variable name of each setting (for messages and the FMU's variable table)
FMU_NAMES = {s.name: s.fmu for s in SETTINGS}
#: model-error settings: field -> (body name of internal_model.body_names, or "armA" for the 7 links; kind)
MODEL_ERROR_FIELDS = {s.name: s.model_error for s in SETTINGS if s.model_error is not None}
#: sensor settings: (std field, bias field) per measured quantity r, euler, v, w
SENSOR_FIELDS = tuple((f"sensor_{q}_std", f"sensor_{q}_bias") for q in SENSOR_QUANTITIES)
#: (check, setting) in the order validate runs them: by stage, the sensor's quantity by quantity, field order
_VALIDATION = tuple(sorted(((c, s) for s in SETTINGS for c in s.checks),
                           key=lambda cs: (cs[0].stage, cs[1].c_offset, cs[1].position)))
