"""ctypes binding of the controller numerics in C (``fmu_src/core/satctl.c``, in ``libsatdyn.so``).

:class:`NativeController` is the :class:`~.base_controller.BaseController` with every number
computed in C: the same settings (:class:`~.settings.ControllerSettings`), the same messages, the
same plan (``initialize``) and the same step (``step``), agreeing with the Python reference to
round-off (``tests/test_controller_core.py``); planning takes tens of milliseconds instead of a
second, and a step a few microseconds. Its outputs are numpy views on the C output struct,
overwritten by every step (zero copy). The sensor (noise, bias, delay) is the C one; its state is
the raw ``satctl_sensor`` struct (:meth:`NativeController.sensor_state`), and its noise is the
stream of :mod:`.sensor` bit for bit.

Nothing here imports SciPy (the pythonfmu controller FMUs' runtime uses this module).

The ctypes mirrors (:class:`SatctlRobot`, :class:`SatctlSettings`, :class:`SatctlOutputs`,
:class:`SatctlSensor`) are checked against the library's ``satctl_*_size()`` when it is loaded.

It is one module because it is one binding: the struct mirrors, their size
check at loading, the conversions into them and the controller that owns them change together
whenever ``satctl.h`` does.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ..plant.cdynamics import NA, NQ, SatBase, SatParams, load_library, to_sat_params
from ..plant.parameters import Parameters, load_parameters
from .planning import Plan, PlanningError, central_differences
from .settings import SETTINGS, ControllerSettings, SettingsError

NTHR, NWHEEL, NMEAS = 12, 4, 12
#: the step's inputs: the measured base state x[12], then the plant's wheel.ok[1..4] flags
NINPUTS = NMEAS + NWHEEL
MAX_DELAY = 1000
MSG_LEN = 1024

_d = ctypes.c_double
_i32 = ctypes.c_int32


# --------------------------------------------------------------------------
# the C structs of satctl.h
# --------------------------------------------------------------------------

class SatctlRobot(ctypes.Structure):
    _fields_ = [
        ("model", SatParams),
        ("thruster_position", (_d * 3) * NTHR),
        ("thruster_direction", (_d * 3) * NTHR),
        ("thruster_pair", (_i32 * 2) * 3),
        ("wheel_axis", (_d * 3) * NWHEEL),
        ("q_initial", _d * NQ),
        ("joint_limit", _d * NQ),
        ("monitoring_frame_position", _d * 3),
        ("monitoring_frame_euler_zyx", _d * 3),
    ]


class SatctlSettings(ctypes.Structure):
    """The ctypes mirror of satctl.h's ``satctl_settings``: the controller's method, gains, feedforward
    limits, mission plan, model errors and sensor model (:func:`settings_struct` fills it); its size is
    checked against ``satctl_settings_size()`` when the library is loaded."""
    _fields_ = [
        ("method", _i32),
        ("kp_bar_p", _d), ("kd_bar_p", _d), ("kp_bar_o", _d), ("kd_bar_o", _d),
        ("c1_p", _d), ("c2_p", _d), ("c1_o", _d), ("c2_o", _d),
        ("uncertainty", _d),
        ("wheel_failed", _i32),
        ("ff_limit_F", _d), ("ff_limit_T", _d),
        ("plan_dt", _d), ("tf", _d),
        ("target0_r", _d * 3), ("target0_euler", _d * 3),
        ("targetf_r", _d * 3), ("targetf_euler", _d * 3),
        ("base_des_r", _d * 3), ("base_des_euler", _d * 3),
        ("base_mass_error", _d), ("base_inertia_error", _d),
        ("arm_a_mass_error", _d * NA), ("arm_a_inertia_error", _d * NA),
        ("target_mass_error", _d), ("target_inertia_error", _d),
        ("arm_b_cross_mass_error", _d), ("arm_b_cross_inertia_error", _d),
        ("arm_b_link_mass_error", _d), ("arm_b_link_inertia_error", _d),
        ("arm_b_camera_mass_error", _d), ("arm_b_camera_inertia_error", _d),
        ("sensor_std", _d * NMEAS), ("sensor_bias", _d * NMEAS),
        ("sensor_delay", _i32),
        ("sensor_seed", _i32),
        ("arm_tracking", _i32), ("arm_lead", _i32), ("ff_base_accel", _i32),
        ("ff_accel_tau", _d),
    ]


class SatctlOutputs(ctypes.Structure):
    """The C controller's ``satctl_outputs`` struct: thrusts, wheel torques, joint commands, wrench command, feedforward, target."""
    _fields_ = [
        ("thrust", _d * NTHR), ("wheel_tau", _d * NWHEEL),
        ("q", _d * NQ), ("qd", _d * NQ), ("qdd", _d * NQ),
        ("cmd", _d * 6), ("ff", _d * 6), ("target", _d * 6),
    ]


class SatctlRng(ctypes.Structure):
    _fields_ = [("s", ctypes.c_uint64 * 4)]


class SatctlSensor(ctypes.Structure):
    _fields_ = [
        ("rng", SatctlRng),
        ("noise", _d * NMEAS),
        ("history", (_d * NMEAS) * MAX_DELAY),
        ("head", _i32),
        ("count", _i32),
        ("samples", ctypes.c_int64),
        ("rate_prev", _d * 6),
        ("time_prev", _d),
        ("accel", _d * 6),
        ("rates_held", _i32),
    ]


_vp = ctypes.c_void_p
_SIGNATURES = {
    "satctl_model_size": (ctypes.c_size_t, []),
    "satctl_data_size": (ctypes.c_size_t, []),
    "satctl_sensor_size": (ctypes.c_size_t, []),
    "satctl_robot_size": (ctypes.c_size_t, []),
    "satctl_settings_size": (ctypes.c_size_t, []),
    "satctl_init": (ctypes.c_int, [_vp, _vp, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "satctl_plan_samples": (ctypes.c_size_t, [_vp]),
    "satctl_plan": (ctypes.c_int, [_vp, _vp, _vp, ctypes.c_size_t, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "satctl_solve_pose": (ctypes.c_int, [_vp, _vp, _vp, _vp, _vp, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "satctl_joints_at": (None, [_vp, _vp, ctypes.c_double, _vp, _vp, _vp]),
    "satctl_quintic": (None, [ctypes.c_double, _vp]),
    "satctl_feedforward": (None, [_vp] * 8),
    "satctl_law": (None, [_vp] * 4),
    "satctl_allocate": (None, [_vp, ctypes.c_int] + [_vp] * 5),
    "satctl_failed_wheel": (ctypes.c_int, [_vp, _vp]),
    "satctl_backstepping_torque": (None, [_vp] * 4),
    "satctl_sensor_reset": (None, [_vp, _vp]),
    "satctl_sensor_measure": (None, [_vp, _vp, _vp, ctypes.c_int, _vp]),
    "satctl_sensor_active": (ctypes.c_int, [_vp]),
    "satctl_sensor_check": (ctypes.c_int, [_vp, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "satctl_step": (ctypes.c_int, [_vp, _vp, _vp, _vp, ctypes.c_double, _vp, _vp, ctypes.c_int, _vp]),
    "satctl_rotation_error": (None, [_vp, _vp, _vp]),
    "satctl_rng_seed": (None, [_vp, ctypes.c_uint64]),
    "satctl_rng_next": (ctypes.c_uint64, [_vp]),
    "satctl_rng_normals": (None, [_vp, _vp, ctypes.c_size_t]),
}
_STRUCTS = {"satctl_robot_size": SatctlRobot, "satctl_settings_size": SatctlSettings,
            "satctl_sensor_size": SatctlSensor}
_READY: set[int] = set()


def load_controller_library(path: str | Path | None = None) -> ctypes.CDLL:
    """The core library (:func:`satfmu.plant.cdynamics.load_library`) with satctl's signatures set
    and its struct sizes checked against this module's mirrors."""
    lib = load_library(path)
    if id(lib) not in _READY:
        try:
            for name, (res, args) in _SIGNATURES.items():
                fn = getattr(lib, name)
                fn.restype = res
                fn.argtypes = args
        except AttributeError as exc:
            raise RuntimeError(f"{lib._name}: no controller numerics in this core library ({exc}); "
                               f"rebuild it (satfmu.plant.cdynamics.build_library(force=True))") from None
        for fn, cls in _STRUCTS.items():
            if getattr(lib, fn)() != ctypes.sizeof(cls):
                raise RuntimeError(f"{lib._name}: {fn[:-5]} is {getattr(lib, fn)()} bytes in C but "  # internal
                                   f"{ctypes.sizeof(cls)} in {__name__}: the binding is out of date")
        _READY.add(id(lib))
    return lib


# --------------------------------------------------------------------------
# Parameters / ControllerSettings -> C
# --------------------------------------------------------------------------

def robot_struct(params: Parameters) -> SatctlRobot:
    """The ``satctl_robot`` of a parameter set: the C core's sat_params, thrusters and their firing pairs,
    wheels, initial joint angles (rest posture), joint limits (as ik.DualArmIK.limits), monitoring frame.

    Parameters
    ----------
    params : Parameters
        The parameter set, its thrusters and wheels as many as the C controller has.

    Returns
    -------
    SatctlRobot
        The filled struct.

    Raises
    ------
    SettingsError
        When the parameter set has another number of thrusters or wheels than the C controller is
        built for.
    """
    r = SatctlRobot()
    r.model = to_sat_params(params)
    if len(params.thrusters) != NTHR:
        raise SettingsError(f"thrusters: the C controller is built for {NTHR} thrusters, got {len(params.thrusters)}")
    if len(params.wheels) != NWHEEL:
        raise SettingsError(f"wheels: expected {NWHEEL} reaction wheels (3 on the axes + 1 backup), "
                            f"got {len(params.wheels)}")
    for i, t in enumerate(params.thrusters):
        r.thruster_position[i][:] = [float(x) for x in t.position]
        r.thruster_direction[i][:] = [float(x) for x in t.direction]
    for k, axis in enumerate("xyz"):
        r.thruster_pair[k][:] = [int(i) for i in params.thruster_pairs[axis]]
    for i, w in enumerate(params.wheels):
        r.wheel_axis[i][:] = [float(x) for x in w.axis]
    m = params.mission
    r.q_initial[:] = [float(x) for x in np.concatenate([m.arm_a_initial, m.arm_b_initial])]
    limits = [j.limit for j in params.arm_a.joints] + [params.arm_b.joint_limit] * params.arm_b.n_active
    r.joint_limit[:] = [float(x) for x in limits]
    t = params.target
    r.monitoring_frame_position[:] = [float(x) for x in t.monitoring_frame_position]
    r.monitoring_frame_euler_zyx[:] = [float(x) for x in t.monitoring_frame_euler_zyx]
    return r


class _Unrepresentable(Exception):
    """A setting that has no C value (a float where an integer belongs, a wrong shape, ...)."""


def _c_int(x) -> int:
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or not -2**31 <= int(x) < 2**31:
        raise _Unrepresentable
    return int(x)


def _c_float(x) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise _Unrepresentable
    return float(x)


def _c_array(x, n: int) -> list[float]:
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise _Unrepresentable from None
    if v.shape != (n,):
        raise _Unrepresentable
    return [float(e) for e in v]


def settings_struct(settings: ControllerSettings) -> SatctlSettings:
    """The ``satctl_settings`` of these settings: every setting into the field its declaration
    (:data:`~.settings.SETTINGS`) names.

    Parameters
    ----------
    settings : ControllerSettings
        The values.

    Returns
    -------
    SatctlSettings
        The C struct.

    Raises
    ------
    SettingsError
        For a value C cannot hold (a float method, an array of the wrong shape, an integer beyond
        int32, ...): the message of ControllerSettings.validate.
    """
    s = SatctlSettings()
    try:
        for d in SETTINGS:   # each into the C field its declaration names (settings.py)
            value = getattr(settings, d.name)
            if d.size is not None:
                getattr(s, d.c)[d.c_offset:d.c_offset + d.size] = _c_array(value, d.size)
            else:
                setattr(s, d.c, _c_int(value) if d.type == "Integer" else _c_float(value))
    except _Unrepresentable:
        settings.validate()   # raises the reference's message
        raise SettingsError("the settings hold a value the C controller cannot represent") from None  # internal
    return s


# --------------------------------------------------------------------------
# the controller
# --------------------------------------------------------------------------

class NativeOutputs:
    """The controller's outputs (as base_controller.ControllerOutputs): numpy views on the C
    ``satctl_outputs`` struct, overwritten by every step."""
    __slots__ = ("struct", "thrust", "wheel_tau", "q", "qd", "qdd", "cmd", "ff", "target",
                 "cmd_F", "cmd_T", "ff_F", "ff_T", "target_r", "target_euler")

    def __init__(self):
        self.struct = o = SatctlOutputs()
        for name in ("thrust", "wheel_tau", "q", "qd", "qdd", "cmd", "ff", "target"):
            setattr(self, name, np.ctypeslib.as_array(getattr(o, name)))
        self.cmd_F, self.cmd_T = self.cmd[:3], self.cmd[3:]
        self.ff_F, self.ff_T = self.ff[:3], self.ff[3:]
        self.target_r, self.target_euler = self.target[:3], self.target[3:]


def _message(buf) -> str:
    return buf.value.decode("utf-8", errors="replace")


class NativeController:
    """Planning, control law and allocation of the base controller, in C (see the module docstring).

    Parameters
    ----------
    settings : ControllerSettings
        The controller's settings.
    params : Parameters, optional
        The parameter set (default the reference one).
    library : str or Path, optional
        The controller's C library (built when None).

    Raises
    ------
    SettingsError
        When the C controller rejects the settings.
    """

    def __init__(self, settings: ControllerSettings, params: Parameters | None = None,
                 library: str | Path | None = None):
        self.settings = settings
        self.params = load_parameters() if params is None else params
        self._lib = lib = load_controller_library(library)
        self._robot = robot_struct(self.params)
        self._csettings = settings_struct(settings)
        self._model = ctypes.create_string_buffer(lib.satctl_model_size())
        self._data = ctypes.create_string_buffer(lib.satctl_data_size())
        msg = ctypes.create_string_buffer(MSG_LEN)
        if lib.satctl_init(self._model, ctypes.byref(self._robot), ctypes.byref(self._csettings), msg, MSG_LEN) != 0:
            raise SettingsError(_message(msg))
        self.mission = settings.mission()
        self.dt = float(settings.control_period)
        self.n_samples = lib.satctl_plan_samples(self._model)
        self._sensor = SatctlSensor()
        self.sensor_active = bool(lib.satctl_sensor_active(self._model))
        self.outputs = NativeOutputs()
        self.plan: Plan | None = None
        self._q_plan: np.ndarray | None = None
        # addresses of the step's arguments
        self._m, self._d = ctypes.addressof(self._model), ctypes.addressof(self._data)
        self._s, self._o = ctypes.addressof(self._sensor), ctypes.addressof(self.outputs.struct)
        self._qp = None
        self._x = np.zeros(NINPUTS)
        self._x[NMEAS:] = 1.0
        self._xa, self._xp, self._okp = self._x, self._x.ctypes.data, self._x.ctypes.data + 8 * NMEAS
        self._c_step = lib.satctl_step
        #: arms whose joints the last step could not solve for the measured base pose (arm.tracking = 1)
        self.failed_arms = 0
        self.reset_sensor()

    @property
    def initialized(self) -> bool:
        return self.plan is not None

    # ------------------------------------------------------------------ planning
    def initialize(self) -> Plan:
        """Plan the mission in C (once); raises PlanningError with the C message if infeasible."""
        if self.plan is not None:
            return self.plan
        n = self.n_samples
        q = np.empty((n, NQ))
        iterations = ctypes.c_long(0)
        msg = ctypes.create_string_buffer(MSG_LEN)
        if self._lib.satctl_plan(self._m, self._d, q.ctypes.data, n, ctypes.byref(iterations), msg, MSG_LEN) != 0:
            raise PlanningError(_message(msg))
        qd, qdd = central_differences(q, self.dt)
        t = self.dt * np.arange(n)
        target = self._targets(t)
        for a in (t, q, qd, qdd, target):
            a.setflags(write=False)
        self._q_plan = q
        self._qp = q.ctypes.data
        self.plan = Plan(self.dt, self.mission, t, q, qd, qdd, target, int(iterations.value))
        return self.plan

    def _targets(self, t: np.ndarray) -> np.ndarray:
        """planning.target_trajectory at every sample (planning.quintic, element-wise, same arithmetic)."""
        tau = t / self.mission.tf
        t2 = tau * tau
        s = np.where(tau <= 0.0, 0.0, np.where(tau >= 1.0, 1.0, t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))))
        X0, Xf = self.mission.initial, self.mission.final
        return X0 + (Xf - X0) * s[:, None]

    # ------------------------------------------------------------------ one step
    def step(self, t: float, r, euler, v, w, commit: bool = True, wheel_ok=None) -> NativeOutputs:
        """As BaseController.step: the outputs for time t from the plant's base position, X-Y-Z Euler
        angles, velocity and angular velocity, and its wheel.ok flags (None: all wheels working)."""
        x = self._x
        x[0:3], x[3:6], x[6:9], x[9:12] = r, euler, v, w
        x[NMEAS:] = 1.0 if wheel_ok is None else wheel_ok
        return self.step_x(t, x, commit)

    def step_x(self, t: float, x: np.ndarray, commit: bool = True) -> NativeOutputs:
        """step with the inputs in one float64 C-contiguous array: the 12 numbers [r, euler, v, w], or
        16 with the wheel.ok[1..4] flags after them (its address is cached while the same array is
        passed)."""
        if x is not self._xa:
            self._bind_input(x)
        qp = self._qp
        if qp is None:
            raise RuntimeError("NativeController.step before initialize(): there is no plan yet")  # internal
        self.failed_arms = self._c_step(self._m, self._d, qp, self._s, t, self._xp, self._okp, commit, self._o)
        return self.outputs

    def _bind_input(self, x: np.ndarray) -> None:
        if not (isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape in ((NMEAS,), (NINPUTS,))
                and x.flags.c_contiguous):
            raise TypeError(f"step_x: x must be a C-contiguous float64 array of {NMEAS} or {NINPUTS} numbers, got "  # internal
                            f"{type(x).__name__} {getattr(x, 'dtype', '')} {getattr(x, 'shape', '')}")
        self._xa, self._xp = x, x.ctypes.data
        self._okp = x.ctypes.data + 8 * NMEAS if x.shape == (NINPUTS,) else None

    # ------------------------------------------------------------------ sensor
    def reset_sensor(self) -> None:
        """The sensor back at the start of the run (fresh noise stream from sensor.seed, empty delay line)."""
        self._lib.satctl_sensor_reset(self._m, self._s)

    def sensor_state(self) -> bytes:
        """The raw ``satctl_sensor`` struct (generator, next noise, delay line, sample count)."""
        return ctypes.string_at(self._s, ctypes.sizeof(SatctlSensor))

    def set_sensor_state(self, state: bytes) -> None:
        """Restore a :meth:`sensor_state`; ValueError if it has the wrong size or does not fit this sensor."""
        data = bytes(state)
        if len(data) != ctypes.sizeof(SatctlSensor):
            raise ValueError(f"sensor state: {len(data)} bytes, expected {ctypes.sizeof(SatctlSensor)} "
                             f"(a satctl_sensor)")
        candidate = SatctlSensor.from_buffer_copy(data)
        msg = ctypes.create_string_buffer(MSG_LEN)
        if self._lib.satctl_sensor_check(self._m, ctypes.byref(candidate), msg, MSG_LEN) != 0:
            raise ValueError(_message(msg))
        ctypes.memmove(self._s, ctypes.addressof(candidate), ctypes.sizeof(SatctlSensor))

    # ------------------------------------------------------------------ pieces (tests, tools)
    def solve_pose(self, X, guess) -> tuple[np.ndarray, int]:
        """Both arms' joint angles for the target pose X (ik.DualArmIK.solve_pose), and the iterations."""
        X = np.ascontiguousarray(X, dtype=float)
        guess = np.ascontiguousarray(guess, dtype=float)
        q = np.empty(NQ)
        it = ctypes.c_long(0)
        msg = ctypes.create_string_buffer(MSG_LEN)
        if self._lib.satctl_solve_pose(self._m, self._d, X.ctypes.data, guess.ctypes.data, q.ctypes.data,
                                       ctypes.byref(it), msg, MSG_LEN) != 0:
            raise PlanningError(_message(msg))
        return q, int(it.value)

    def joints_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._qp is None:
            raise RuntimeError("NativeController.joints_at before initialize(): there is no plan yet")  # internal
        q, qd, qdd = np.empty(NQ), np.empty(NQ), np.empty(NQ)
        self._lib.satctl_joints_at(self._m, self._qp, t, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data)
        return q, qd, qdd

    def feedforward(self, r, R, v, w, q, qd, qdd, accel=None) -> np.ndarray:
        """The feedforward before the limiter (Eq. 20), as InternalModel.feedforward."""
        b = SatBase()
        b.r[:], b.v[:], b.w[:] = [float(x) for x in r], [float(x) for x in v], [float(x) for x in w]
        b.R[:] = [float(x) for x in np.asarray(R, dtype=float).ravel()]
        args = [np.ascontiguousarray(a, dtype=float) for a in (q, qd, qdd)]
        acc = None if accel is None else np.ascontiguousarray(accel, dtype=float)
        ff = np.empty(6)
        self._lib.satctl_feedforward(self._m, self._d, ctypes.byref(b), None if acc is None else acc.ctypes.data,
                                     *(a.ctypes.data for a in args), ff.ctypes.data)
        return ff

    def _vectors_to_vector(self, function, n_out: int, *inputs) -> np.ndarray:
        """``function(model, inputs..., out)`` of satctl on the inputs as contiguous float arrays; ``out`` (n_out)."""
        arrays = [np.ascontiguousarray(x, dtype=float) for x in inputs]
        out = np.empty(n_out)
        function(self._m, *(a.ctypes.data for a in arrays), out.ctypes.data)
        return out

    def law(self, errors, ff_limited) -> np.ndarray:
        return self._vectors_to_vector(self._lib.satctl_law, 6, errors, ff_limited)

    def allocate(self, F0, T0, failed: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(thrust, wheel_tau, tau_thr) for the body wrench, as Allocator.allocate, with wheel ``failed``
        out of use (None: wheel.failed)."""
        F0 = np.ascontiguousarray(F0, dtype=float)
        T0 = np.ascontiguousarray(T0, dtype=float)
        thrust, wheel, tau = np.empty(NTHR), np.empty(NWHEEL), np.empty(3)
        which = int(self.settings.wheel_failed) if failed is None else int(failed)
        self._lib.satctl_allocate(self._m, which, F0.ctypes.data, T0.ctypes.data, thrust.ctypes.data,
                                  wheel.ctypes.data, tau.ctypes.data)
        return thrust, wheel, tau

    def failed_wheel(self, wheel_ok) -> int:
        """The wheel the step allocates around for the plant's wheel.ok flags (satctl_failed_wheel)."""
        ok = np.ascontiguousarray(wheel_ok, dtype=float)
        if ok.shape != (NWHEEL,):
            raise ValueError(f"wheel_ok: expected {NWHEEL} flags, got shape {ok.shape}")  # internal
        return int(self._lib.satctl_failed_wheel(self._m, ok.ctypes.data))

    def backstepping_torque(self, euler, w) -> np.ndarray:
        """The Backstepping attitude torque (satctl_backstepping_torque), as laws.backstepping_torque."""
        return self._vectors_to_vector(self._lib.satctl_backstepping_torque, 3, euler, w)

    def measure(self, x, commit: bool = True) -> np.ndarray:
        """The measurement the law uses (satctl_sensor_measure), as sensor.Sensor.measure."""
        x = np.ascontiguousarray(x, dtype=float)
        used = np.empty(NMEAS)
        self._lib.satctl_sensor_measure(self._m, self._s, x.ctypes.data, int(bool(commit)), used.ctypes.data)
        return used


def quintic(tau: float, library: str | Path | None = None) -> tuple[float, float, float]:
    """satctl_quintic: s, ds/dtau, d2s/dtau2 (planning.quintic in C)."""
    out = (ctypes.c_double * 3)()
    load_controller_library(library).satctl_quintic(tau, out)
    return out[0], out[1], out[2]


def rotation_error(R_actual, R_desired, library: str | Path | None = None) -> np.ndarray:
    """satctl_rotation_error (plant.rotations.rotation_error in C)."""
    a = np.ascontiguousarray(R_actual, dtype=float)
    d = np.ascontiguousarray(R_desired, dtype=float)
    out = np.empty(3)
    load_controller_library(library).satctl_rotation_error(a.ctypes.data, d.ctypes.data, out.ctypes.data)
    return out


class NativeRng:
    """The C generator on its own (xoshiro256++ seeded by splitmix64; Box-Muller normals)."""

    def __init__(self, seed: int, library: str | Path | None = None):
        self._lib = load_controller_library(library)
        self.state = SatctlRng()
        self._lib.satctl_rng_seed(ctypes.byref(self.state), seed)

    def next(self) -> int:
        return self._lib.satctl_rng_next(ctypes.byref(self.state))

    def normals(self, n: int) -> np.ndarray:
        z = np.empty(n)
        self._lib.satctl_rng_normals(ctypes.byref(self.state), z.ctypes.data, n)
        return z


__all__ = ["NINPUTS", "NativeController", "NativeOutputs", "NativeRng", "SatctlRobot", "SatctlSettings", "SatctlOutputs",
           "SatctlSensor", "load_controller_library", "robot_struct", "settings_struct", "quintic", "rotation_error"]
