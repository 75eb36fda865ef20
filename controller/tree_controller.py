"""ctypes binding of the tree-robot controller numerics (``fmu_src/core/treectl.c``, issue 16).

The shared library (treectl on the tree core sattree) is built on demand into ``lib/libtreectl.so`` of
the build folder, as :mod:`satfmu.plant.ctree` builds the tree core's. :class:`TreeController` holds
one C controller made from a :class:`~satfmu.plant.robot.Robot`, its
:class:`~satfmu.plant.actuators.Actuators`, a :class:`~.tree_trajectory.Trajectory` and
:class:`TreeControllerSettings`; the tree controller FMU (``fmu_src/tree_controller_fmu``) compiles the
same C with the same structs written as constants.

It is one module because it is one binding: the struct mirrors, the conversions into them, the library's
signatures and the controller that owns them change together whenever ``treectl.h`` does.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass, field, replace

import numpy as np

from ..docstrings import parameters_from
from ..fmu_src import CORE_DIR
from ..plant.cdynamics import CoreLibrary, SatBase
from ..plant.ctree import MAX_JOINTS, TREE_HEADERS, TREE_SOURCES, StParams, TreeDynamics, to_st_params
from ..plant.parameters import ParameterError
from .tree_trajectory import KINDS, Trajectory

#: the controller numerics and the core they run on; the tree controller FMU compiles these
TREECTL_SOURCES = (CORE_DIR / "treectl.c", *TREE_SOURCES)
TREECTL_HEADERS = (CORE_DIR / "treectl.h", CORE_DIR / "ctl_law.h", *TREE_HEADERS)
LIBRARY_NAME = "libtreectl.so"
#: the library's capacities (treectl.h's defaults)
MAX_KNOTS, MAX_THR, MAX_WHEEL, MAX_Q = 512, 24, 8, MAX_JOINTS
#: the control laws (controller/laws.py's ids)
METHODS = {"FF+PD": 1, "PD": 2}
MSG_LEN = 1024
#: the arguments the controller's functions share, name -> (type, description): their Parameters sections
ARGUMENTS = {
    "robot": ("Robot", "The robot (its joint modes say which joints are torque-driven)."),
    "actuators": ("Actuators", "Its thrusters and reaction wheels."),
    "trajectory": ("Trajectory", "The joint command (:mod:`satfmu.controller.tree_trajectory`)."),
    "settings": ("TreeControllerSettings", "The parameters (the FMU's start values)."),
}
_doc = parameters_from(ARGUMENTS)

_d, _i32 = ctypes.c_double, ctypes.c_int32


def struct_types(max_knots: int, max_thr: int, max_wheel: int, max_q: int) -> dict[str, type]:
    """The ctypes mirrors of treectl.h's structs at given capacities.

    Parameters
    ----------
    max_knots, max_thr, max_wheel, max_q : int
        ``TC_MAX_KNOTS``, ``TC_MAX_THR``, ``TC_MAX_WHEEL``, ``TC_MAX_Q``.

    Returns
    -------
    dict
        ``{"trajectory", "actuators", "settings", "outputs": ctypes.Structure subclass}``.
    """
    class Trajectory_(ctypes.Structure):
        _fields_ = [("kind", _i32), ("n_knots", _i32), ("t", _d * max_knots), ("q", (_d * max_q) * max_knots),
                    ("t0", _d), ("T", _d), ("q0", _d * max_q), ("qf", _d * max_q)]

    class Actuators_(ctypes.Structure):
        _fields_ = [("n_thr", _i32), ("n_wheel", _i32), ("thr_r", (_d * 3) * max_thr), ("thr_u", (_d * 3) * max_thr),
                    ("wheel_axis", (_d * 3) * max_wheel)]

    class Settings_(ctypes.Structure):
        _fields_ = [("method", _i32), ("kp_bar_p", _d), ("kd_bar_p", _d), ("kp_bar_o", _d), ("kd_bar_o", _d),
                    ("ff_limit_F", _d), ("ff_limit_T", _d), ("base_des_r", _d * 3), ("base_des_euler", _d * 3),
                    ("kp_joint", _d * max_q), ("kd_joint", _d * max_q)]

    class Outputs_(ctypes.Structure):
        _fields_ = [("q", _d * max_q), ("qd", _d * max_q), ("qdd", _d * max_q), ("tau", _d * max_q),
                    ("thrust", _d * max_thr), ("wheel_tau", _d * max_wheel), ("cmd", _d * 6), ("ff", _d * 6)]

    return {"trajectory": Trajectory_, "actuators": Actuators_, "settings": Settings_, "outputs": Outputs_}


_STRUCTS = struct_types(MAX_KNOTS, MAX_THR, MAX_WHEEL, MAX_Q)


@dataclass(frozen=True)
class TreeControllerSettings:
    """The controller's parameters (the FMU's; defaults: the reference controller's gains, docs/reference-model.md §8.2).

    Parameters
    ----------
    method : int
        1 FF+PD, 2 PD (``method``).
    kp_bar_p, kd_bar_p, kp_bar_o, kd_bar_o : float
        Normalised gains: Kp_p = m_b kp_bar_p, Kp_o = kp_bar_o J_b, ... (``gain.pos.kp_bar`` ...).
    ff_limit_F, ff_limit_T : float
        The feedforward limiter per component (N, N m; ``ff.limit_F``, ``ff.limit_T``).
    base_des_r, base_des_euler : tuple
        The desired base pose (``base_des.r``, ``base_des.euler``; X-Y-Z Euler angles).
    kp_joint, kd_joint : tuple
        Per coordinate, the servo gains of a torque-driven joint (``<joint>.kp``, ``<joint>.kd``).
    """
    method: int = 1
    kp_bar_p: float = 1.69
    kd_bar_p: float = 2.6
    kp_bar_o: float = 0.64
    kd_bar_o: float = 4.8
    ff_limit_F: float = 1.0e6
    ff_limit_T: float = 1.0e6
    base_des_r: tuple = (0.0, 0.0, 0.0)
    base_des_euler: tuple = (0.0, 0.0, 0.0)
    kp_joint: tuple = field(default=())
    kd_joint: tuple = field(default=())


def servo_gains(robot, q, wn: float = 10.0, zeta: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Default servo gains: per coordinate kp = I wn^2, kd = 2 zeta wn I with I the joint's effective inertia
    in the free-floating robot at rest at configuration q (the others locked), 1 / qdd for a unit torque.

    Parameters
    ----------
    robot : Robot
        The robot.
    q : array_like
        The configuration (e.g. the trajectory's start).
    wn, zeta : float
        Natural frequency (rad/s) and damping ratio of each servo on its joint alone.

    Returns
    -------
    tuple of numpy.ndarray
        (kp, kd), ``robot.n_q`` each.
    """
    kp, kd = np.zeros(robot.n_q), np.zeros(robot.n_q)
    for c, k in enumerate(robot.independent):
        joints = tuple(replace(j, mode="torque") if i == k or (j.mimic is not None and j.mimic.source == k)
                       else replace(j, mode="prescribed") for i, j in enumerate(robot.joints))
        dyn = TreeDynamics(replace(robot, joints=joints))
        u = np.zeros(robot.n_q)
        u[c] = 1.0
        _, qdd = dyn.forward_dynamics(np.zeros(3), np.eye(3), None, None, q, None, u)
        inertia = 1.0 / qdd[c]
        kp[c], kd[c] = inertia * wn * wn, 2.0 * zeta * wn * inertia
    return kp, kd


@_doc
def default_settings(robot, actuators, trajectory: Trajectory, **overrides) -> TreeControllerSettings:
    """The settings a robot's controller FMU starts from.

    The gains are the reference controller's (the parameter set's ``controller.position`` and
    ``controller.attitude``); the limiter is the reference's rule on the robot's actuators: 80 % of the
    largest thrust per force component, 75 % of the largest wheel torque per torque component (1e6, no limit,
    without thrusters or wheels); the servo gains those of :func:`servo_gains` at the trajectory's start.

    Parameters
    ----------
    **overrides
        Fields to set instead.

    Returns
    -------
    TreeControllerSettings
        The settings.
    """
    from .settings import ControllerSettings

    ref = ControllerSettings.from_parameters()
    kp, kd = servo_gains(robot, trajectory.initial)
    thr = [t.max_thrust for t in actuators.thrusters]
    whl = [w.max_torque for w in actuators.wheels]
    s = TreeControllerSettings(1, ref.kp_bar_p, ref.kd_bar_p, ref.kp_bar_o, ref.kd_bar_o,
                               0.8 * max(thr) if thr else 1.0e6, 0.75 * max(whl) if whl else 1.0e6,
                               kp_joint=tuple(kp), kd_joint=tuple(kd))
    return replace(s, **overrides)


@_doc
def fill_structs(robot, actuators, trajectory: Trajectory, settings: TreeControllerSettings, structs=None):
    """The C structs of a controller: the robot's ``st_params``, ``tc_actuators``, ``tc_trajectory``, ``tc_settings``.

    Parameters
    ----------
    structs : dict, optional
        :func:`struct_types` of the capacities (default: the library's).

    Returns
    -------
    tuple
        (params, actuators, trajectory, settings) ctypes structures.

    Raises
    ------
    ParameterError
        When the robot, the actuators or the trajectory exceed the capacities.
    """
    S = _STRUCTS if structs is None else structs
    tr, act, st = S["trajectory"](), S["actuators"](), S["settings"]()
    n_q = robot.n_q
    cap_knots, cap_q = len(tr.t), len(tr.q0)
    cap_thr, cap_wheel = len(act.thr_u), len(act.wheel_axis)
    if n_q > cap_q or len(actuators.thrusters) > cap_thr or len(actuators.wheels) > cap_wheel:
        raise ParameterError(f"robot {robot.name!r}: {n_q} joints, {len(actuators.thrusters)} thrusters, "
                             f"{len(actuators.wheels)} wheels; the controller holds at most {cap_q}, {cap_thr}, "
                             f"{cap_wheel}")
    tr.kind = KINDS[trajectory.kind]
    if trajectory.kind == "table":
        if len(trajectory.t) > cap_knots:
            raise ParameterError(f"trajectory table: {len(trajectory.t)} samples; at most {cap_knots}")
        tr.n_knots = len(trajectory.t)
        for k, (t, row) in enumerate(zip(trajectory.t, trajectory.q)):
            tr.t[k] = float(t)
            tr.q[k][:n_q] = [float(x) for x in row]
    else:
        tr.t0, tr.T = float(trajectory.t0), float(trajectory.T)
        tr.q0[:n_q] = [float(x) for x in trajectory.q0]
        tr.qf[:n_q] = [float(x) for x in trajectory.qf]
    act.n_thr, act.n_wheel = len(actuators.thrusters), len(actuators.wheels)
    for i, t in enumerate(actuators.thrusters):
        act.thr_r[i][:] = [float(x) for x in t.position]
        act.thr_u[i][:] = [float(x) for x in t.direction]
    for k, w in enumerate(actuators.wheels):
        act.wheel_axis[k][:] = [float(x) for x in w.axis]
    st.method = int(settings.method)
    for name in ("kp_bar_p", "kd_bar_p", "kp_bar_o", "kd_bar_o", "ff_limit_F", "ff_limit_T"):
        setattr(st, name, float(getattr(settings, name)))
    st.base_des_r[:] = [float(x) for x in settings.base_des_r]
    st.base_des_euler[:] = [float(x) for x in settings.base_des_euler]
    kp = list(settings.kp_joint) or [0.0] * n_q
    kd = list(settings.kd_joint) or [0.0] * n_q
    st.kp_joint[:n_q] = [float(x) for x in kp]
    st.kd_joint[:n_q] = [float(x) for x in kd]
    return to_st_params(robot), act, tr, st


# --------------------------------------------------------------------------
# the library
# --------------------------------------------------------------------------

_vp = ctypes.c_void_p
_SIGNATURES = {
    **{f"tc_{n}_size": (ctypes.c_size_t, []) for n in ("model", "data", "trajectory", "actuators", "settings",
                                                       "outputs")},
    "st_params_size": (ctypes.c_size_t, []),
    "tc_init": (ctypes.c_int, [_vp] * 5 + [ctypes.c_char_p, ctypes.c_size_t]),
    "tc_n_q": (ctypes.c_int, [_vp]),
    "tc_trajectory_at": (None, [_vp, ctypes.c_double, _vp, _vp, _vp]),
    "tc_feedforward": (None, [_vp] * 7),
    "tc_nnls": (ctypes.c_int, [_vp, ctypes.c_int, ctypes.c_int, _vp, _vp]),
    "tc_allocate": (None, [_vp] * 7),
    "tc_step": (None, [_vp, _vp, ctypes.c_double, _vp, _vp, _vp, _vp, _vp]),
}


def _check_structs(lib: ctypes.CDLL) -> None:
    for name, struct in _STRUCTS.items():
        if getattr(lib, f"tc_{name}_size")() != ctypes.sizeof(struct):
            raise RuntimeError(f"tc_{name}: the binding's struct does not match the library's")  # internal


#: treectl and the tree core in one library (:func:`load_library` also checks treectl's struct sizes)
LIBRARY = CoreLibrary(LIBRARY_NAME, TREECTL_SOURCES, TREECTL_HEADERS,
                      {"TREECTL_BUILD_SHARED": None, "SATTREE_BUILD_SHARED": None, "ST_MAX_JOINTS": MAX_JOINTS},
                      _SIGNATURES, "st_params_size", StParams, _check_structs)
library_path, build_library, load_library = LIBRARY.path, LIBRARY.build, LIBRARY.load


def nnls(B, b) -> np.ndarray:
    """The C non-negative least squares min |B x - b|, x >= 0 (Lawson-Hanson).

    Parameters
    ----------
    B : array_like
        (m, n), m <= 6.
    b : array_like
        (m,).

    Returns
    -------
    numpy.ndarray
        x (n,).
    """
    B = np.ascontiguousarray(B, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    x = np.zeros(max(B.shape[1], 1))
    if load_library().tc_nnls(B.ctypes.data, B.shape[0], B.shape[1], b.ctypes.data, x.ctypes.data) < 0:
        raise ValueError(f"nnls: B of shape {B.shape}; at most 6 rows and {max(MAX_THR, 6)} columns")
    return x[:B.shape[1]]


class TreeController:
    """One C tree controller and its workspace. Not thread-safe.

    Parameters
    ----------
    robot : Robot
        The robot (its joint modes say which joints are torque-driven).
    actuators : Actuators
        Its thrusters and wheels.
    trajectory : Trajectory
        The joint command.
    settings : TreeControllerSettings
        The parameters.

    Raises
    ------
    ParameterError
        When the C controller refuses them (the message names the item).
    """

    def __init__(self, robot, actuators, trajectory: Trajectory, settings: TreeControllerSettings):
        self.robot, self.actuators = robot, actuators
        self._lib = lib = load_library()
        self._structs = fill_structs(robot, actuators, trajectory, settings)
        self._model = ctypes.create_string_buffer(lib.tc_model_size())
        self._data = ctypes.create_string_buffer(lib.tc_data_size())
        self._out = _STRUCTS["outputs"]()
        msg = ctypes.create_string_buffer(MSG_LEN)
        if lib.tc_init(self._model, *(ctypes.byref(s) for s in self._structs), msg, MSG_LEN) != 0:
            raise ParameterError(f"tree controller of robot {robot.name!r}: {msg.value.decode()}")
        self.n_q = int(lib.tc_n_q(self._model))

    def trajectory_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The joint command at t.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            (q, qd, qdd), ``n_q`` each.
        """
        q, qd, qdd = (np.zeros(max(self.n_q, 1)) for _ in range(3))
        self._lib.tc_trajectory_at(self._model, float(t), q.ctypes.data, qd.ctypes.data, qdd.ctypes.data)
        return q[:self.n_q], qd[:self.n_q], qdd[:self.n_q]

    def feedforward(self, r, R, v, w, q, qd, qdd) -> np.ndarray:
        """The joints' wrench on the base (about its frame origin, inertial) at zero base acceleration.

        Parameters
        ----------
        r, R, v, w : array_like
            The base state (origin, attitude, velocity of the origin, angular velocity).
        q, qd, qdd : array_like
            The joint motion.

        Returns
        -------
        numpy.ndarray
            [F; T] (6), before the limiter.
        """
        base = SatBase()
        base.r[:], base.v[:], base.w[:] = list(map(float, r)), list(map(float, v)), list(map(float, w))
        base.R[:] = np.asarray(R, dtype=float).ravel().tolist()
        args = [np.ascontiguousarray(np.r_[np.asarray(a, dtype=float), 0.0]) for a in (q, qd, qdd)]
        ff = np.zeros(6)
        self._lib.tc_feedforward(self._model, self._data, ctypes.byref(base), *(a.ctypes.data for a in args),
                                 ff.ctypes.data)
        return ff

    def _wheel_flags(self, wheel_ok):
        """The wheel flags as the C reads them: None (all work) or a contiguous array of one per wheel."""
        if wheel_ok is None:
            return None
        ok = np.ascontiguousarray(wheel_ok, dtype=float).ravel()
        if ok.size != len(self.actuators.wheels):
            raise ParameterError(f"wheel_ok: {ok.size} flags for {len(self.actuators.wheels)} wheels")
        return np.r_[ok, 1.0]   # never empty: a valid pointer without wheels

    def allocate(self, F0, T0, wheel_ok=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Thrusts and wheel torques for a base-frame wrench (treectl.h's rule).

        Parameters
        ----------
        F0, T0 : array_like
            Force and torque about the base frame origin, base frame.
        wheel_ok : array_like, optional
            One flag per wheel, the plant's ``wheel.ok[k]`` (>= 0.5: working; a failed wheel gets 0 and the
            torque goes to the others by minimum norm). Default: all work.

        Returns
        -------
        tuple of numpy.ndarray
            (thrust, wheel_tau, tau_thr).
        """
        F0, T0 = np.ascontiguousarray(F0, dtype=float), np.ascontiguousarray(T0, dtype=float)
        thrust, wheel, tau = np.zeros(MAX_THR), np.zeros(MAX_WHEEL), np.zeros(3)
        ok = self._wheel_flags(wheel_ok)
        self._lib.tc_allocate(self._model, F0.ctypes.data, T0.ctypes.data, None if ok is None else ok.ctypes.data,
                              thrust.ctypes.data, wheel.ctypes.data, tau.ctypes.data)
        return thrust[:len(self.actuators.thrusters)], wheel[:len(self.actuators.wheels)], tau

    def step(self, t: float, x, q_meas=None, qd_meas=None, wheel_ok=None) -> dict[str, np.ndarray]:
        """One control step.

        Parameters
        ----------
        t : float
            Time (s).
        x : array_like
            [r, euler (X-Y-Z), v, w] of the base frame origin (12).
        q_meas, qd_meas : array_like, optional
            The measured coordinates (read for torque joints only; default zero).
        wheel_ok : array_like, optional
            The wheel flags (:meth:`allocate`'s; default: all work).

        Returns
        -------
        dict
            ``q``, ``qd``, ``qdd``, ``tau`` (n_q), ``thrust``, ``wheel_tau``, ``cmd``, ``ff`` (6).
        """
        x = np.ascontiguousarray(x, dtype=float)
        n = max(self.n_q, 1)
        qm = np.zeros(n) if q_meas is None else np.r_[np.asarray(q_meas, dtype=float), np.zeros(n - self.n_q)]
        qdm = np.zeros(n) if qd_meas is None else np.r_[np.asarray(qd_meas, dtype=float), np.zeros(n - self.n_q)]
        ok = self._wheel_flags(wheel_ok)
        self._lib.tc_step(self._model, self._data, float(t), x.ctypes.data, qm.ctypes.data, qdm.ctypes.data,
                          None if ok is None else ok.ctypes.data, ctypes.byref(self._out))
        o = self._out
        nq, nt, nw = self.n_q, len(self.actuators.thrusters), len(self.actuators.wheels)
        return {"q": np.array(o.q[:nq]), "qd": np.array(o.qd[:nq]), "qdd": np.array(o.qdd[:nq]),
                "tau": np.array(o.tau[:nq]), "thrust": np.array(o.thrust[:nt]), "wheel_tau": np.array(o.wheel_tau[:nw]),
                "cmd": np.array(o.cmd[:]), "ff": np.array(o.ff[:])}


__all__ = ["TreeController", "TreeControllerSettings", "default_settings", "fill_structs", "load_library", "nnls",
           "servo_gains", "struct_types"]
