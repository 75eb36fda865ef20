"""The variable groups both plant FMUs share: the CombinedSystem plant (:mod:`.variables`) and the plant of
any tree robot (:mod:`.tree`). A :class:`Group` is one array of scalar variables (its name template has a
placeholder per dimension, ``"thruster.r[{0},{1}]"``; indices are 1-based in names and row-major in value
references, so that ``VR_<C>`` + flat index addresses an element from C); the functions below make the
groups of the base state, the actuators, the disturbance, the wheel failure and the solver for a number of
thrusters and wheels and a base point, with the descriptions :mod:`.variables` explains. Their start values
are read from the plant's source (a parameter set, or a tree plant's :class:`~.tree.TreeSource`).
"""
from __future__ import annotations
from dataclasses import dataclass
from itertools import product
from typing import Any, Callable

import numpy as np

from ...docstrings import parameters_from
from ..units import UNITS, Unit  # noqa: F401 (the units of the table: one definition for every FMU)

#: components of a symmetric inertia tensor: name -> (row, column) of the upper triangle
INERTIA_COMPONENTS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}

XYZ = (1, 2, 3)


@dataclass(frozen=True)
class Group:
    """An array of scalar variables of one kind.

    name: template with ``{0}``, ``{1}`` ... for the dimensions (1-based numbers or labels).
    c: C identifier suffix: the header defines ``VR_<c>`` (first element) and ``N_<c>``.
    dims: per dimension, a tuple of labels (ints are shown 1-based as given).
    causality, variability, initial: FMI attributes (``initial`` None: the FMI default).
    start: for parameters and inputs, ``start(params)`` -> array of the group's shape
        (or a scalar for a group without dimensions).
    core: for parameters of the dynamics core, a template of the ``sat_params`` field with
        0-based ``{0}``, ``{1}`` (an inertia group names the 3x3 field; its components
        fill both symmetric entries).
    derivative_of: for a state derivative, the ``c`` of the state group (same shape).
    state: the group is part of the continuous state vector (in table order).
    depends: for outputs without direct feedthrough, what they are a function of (declared in the
        ModelStructure, so a master knows base pose and twist need no fresh inputs).

    Parameters
    ----------
    name : str
        The name template, a placeholder per dimension.
    c : str
        The C identifier suffix.
    causality, variability : str
        The FMI causality and variability.
    description : str
        The variables' description.
    unit, display_unit : str or None
        Their unit and display unit.
    type : str
        ``Float64``, ``Int32`` or ``Boolean``.
    dims : tuple
        Per dimension, a tuple of labels.
    initial : str or None
        The FMI ``initial`` (None: the FMI default).
    start : callable or None
        ``start(params)`` -> the start values.
    core : str or None
        The ``sat_params`` field template of a core parameter.
    derivative_of : str or None
        For a state derivative, the ``c`` of the state group.
    state : bool
        Whether the group is part of the continuous state vector.
    nominal : float or None
        The nominal value of the group's variables.
    depends : str or None
        For an output, ``"self"``, the ``c`` of a state group, ``"none"`` or None (direct feedthrough).
    coord : tuple or None
        For a joint coordinate's variable, ``(role, first)``: role ``"q"`` or ``"qd"`` (a prescribed joint's
        input, or a torque joint's state) or ``"u"`` (a prescribed joint's acceleration, a torque joint's
        generalized force), and the index of the group's first element among the joint coordinates.
    """
    name: str
    c: str
    causality: str
    variability: str
    description: str
    unit: str | None = None
    display_unit: str | None = None
    type: str = "Float64"
    dims: tuple = ()
    initial: str | None = None
    start: Callable[[Any], Any] | None = None
    core: str | None = None
    derivative_of: str | None = None
    state: bool = False
    nominal: float | None = None
    depends: str | None = None   # outputs: "self" (a state output), the `c` of a state group it is computed
                                 # from, or "none" (a function of time and parameters only); None: may depend
                                 # on every input (direct feedthrough)
    coord: tuple[str, int] | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(d) for d in self.dims)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.dims else 1

    @property
    def is_inertia(self) -> bool:
        return bool(self.dims) and self.dims[-1] == tuple(INERTIA_COMPONENTS)

    def element_names(self) -> list[str]:
        if not self.dims:
            return [self.name]
        return [self.name.format(*labels) for labels in product(*self.dims)]

    def element_indices(self) -> list[tuple]:
        """0-based index tuples in value-reference order."""
        if not self.dims:
            return [()]
        return list(product(*(range(len(d)) for d in self.dims)))


def _inertia6(matrix) -> list[float]:
    m = np.asarray(matrix, dtype=float)
    return [float(m[i, j]) for i, j in INERTIA_COMPONENTS.values()]


def IDX(n: int) -> tuple[int, ...]:  # noqa: N802 (a constant-like helper of the tables)
    """The 1-based labels of a dimension of n elements.

    Parameters
    ----------
    n : int
        The number of elements (0 allowed).

    Returns
    -------
    tuple of int
        ``(1, ..., n)``.
    """
    return tuple(range(1, n + 1))


INERTIA = tuple(INERTIA_COMPONENTS)

#: the default of ``wheel.fail_time[k]``: the wheel never fails (s)
WHEEL_NEVER = 1e300

#: ``solver.method`` values
SOLVER_RK4, SOLVER_BS32, SOLVER_RK43, SOLVER_DP54 = 0, 1, 2, 3
#: the defaults of the Co-Simulation integration (bench/bench_work_precision.py)
SOLVER_METHOD_DEFAULT = SOLVER_RK43
SOLVER_H_DEFAULT = 1e-3
SOLVER_RTOL_DEFAULT = 1e-10
SOLVER_ATOL_DEFAULT = 1e-10



def _vec(name, c, description, unit, start, core=None, display=None, causality="parameter",
         variability="fixed", dims=(XYZ,)) -> Group:
    return Group(name, c, causality, variability, description, unit, display, dims=dims, start=start, core=core)


def _state3(name, c, description, unit, display=None, nominal=None, causality="output") -> Group:
    return Group(name + "[{0}]", c, causality, "continuous", description, unit, display, dims=(XYZ,),
                 initial="calculated", state=True, nominal=nominal, depends="self")


def _der(name, c, of, description, unit, n=3) -> Group:
    return Group(f"der({name}[{{0}}])", c, "local", "continuous", description, unit, dims=(IDX(n),),
                 initial="calculated", derivative_of=of)


def _out3(name, c, description, unit, display=None) -> Group:
    return Group(name + "[{0}]", c, "output", "continuous", description, unit, display, dims=(XYZ,),
                 initial="calculated")


#: the point the base's motion and the applied wrenches refer to, in the descriptions: the reference plant's
#: base frame is at the base CoM; a plant built for a URDF robot (:mod:`.tree`) uses its root link frame
AT_COM = "base CoM"

#: the arguments of the group functions below (their Parameters sections)
_groups = parameters_from({
    "n_thrusters": ("int", "The number of thrusters (0 allowed)."),
    "n_wheels": ("int", "The number of reaction wheels (0 allowed)."),
    "at": ("str", "The base point the base's motion and the wrenches refer to, as the descriptions name it."),
    "about": ("str", "The point the control torque is taken about, as its description names it."),
    "builtin": ("bool", "The start value of ``dist.builtin``."),
})


@_groups
def actuator_inputs(n_thrusters: int, n_wheels: int) -> list[Group]:
    """The actuator inputs: ``thruster.F[i]``, ``wheel.tau[k]``.

    Returns
    -------
    list of Group
        ``thruster.F``, then ``wheel.tau``.
    """
    return [
        Group("thruster.F[{0}]", "THRUSTER_F", "input", "continuous",
              "commanded thrust of thruster i (pushes only: clamped to [0, thruster.Fmax[i]], see F_applied)",
              "N", dims=(IDX(n_thrusters),), start=lambda p: [0.0] * len(p.thrusters)),
        Group("wheel.tau[{0}]", "WHEEL_TAU", "input", "continuous",
              "commanded motor torque on reaction wheel k about its axis (J dOmega/dt = tau; the base receives "
              "-tau axis); clamped to +-wheel.tau_max[k], and cut to 0 while the wheel is at wheel.speed_max[k] "
              "and tau would speed it up further",
              "N.m", dims=(IDX(n_wheels),), start=lambda p: [0.0] * len(p.wheels)),
    ]


@_groups
def disturbance_inputs(at: str = AT_COM) -> list[Group]:
    """The extra disturbance inputs ``dist.F``, ``dist.T`` (inertial, at the point `at`).

    Returns
    -------
    list of Group
        The two groups.
    """
    return [
        _vec("dist.F[{0}]", "DIST_F", f"extra disturbance force at the {at}, inertial frame (added to the "
             "built-in profile)", "N", lambda p: [0.0] * 3, causality="input", variability="continuous"),
        _vec("dist.T[{0}]", "DIST_T", f"extra disturbance torque about the {at}, inertial frame", "N.m",
             lambda p: [0.0] * 3, causality="input", variability="continuous"),
    ]


@_groups
def base_states(n_wheels: int, at: str = AT_COM) -> list[Group]:
    """The base's states ``base.r``, ``base.quat``, ``base.v``, ``base.w`` and ``wheel.speed[k]``.

    Returns
    -------
    list of Group
        The state groups, each with the ``nominal`` that scales the integrator's error on it.
    """
    return [
        _state3("base.r", "BASE_R", f"{at} position, inertial frame (state)", "m", "mm", nominal=1.0),
        Group("base.quat[{0}]", "BASE_QUAT", "local", "continuous",
              "base attitude quaternion, scalar first [w, x, y, z], base -> inertial (state; used normalised)",
              "1", dims=(IDX(4),), initial="calculated", state=True, nominal=1.0),
        _state3("base.v", "BASE_V", f"{at} velocity, inertial frame (state)", "m/s", "mm/s", nominal=0.01),
        _state3("base.w", "BASE_W", "base angular velocity, inertial frame (state)", "rad/s", "deg/s", nominal=0.01),
        Group("wheel.speed[{0}]", "WHEEL_SPEED", "output", "continuous",
              "spin rate of reaction wheel k relative to the base (state)", "rad/s", "rpm", dims=(IDX(n_wheels),),
              initial="calculated", state=True, nominal=100.0, depends="self"),
    ]


@_groups
def base_derivatives(n_wheels: int, at: str = AT_COM) -> list[Group]:
    """The derivatives of :func:`base_states` (locals), in its order.

    Returns
    -------
    list of Group
        One local per state, its ``derivative_of`` naming that state.
    """
    return [
        _der("base.r", "DER_BASE_R", "BASE_R", f"{at} velocity", "m/s"),
        _der("base.quat", "DER_BASE_QUAT", "BASE_QUAT", "quaternion rate 0.5 [0, w] (x) quat", "1/s", n=4),
        _der("base.v", "DER_BASE_V", "BASE_V", f"{at} acceleration, inertial frame", "m/s2"),
        _der("base.w", "DER_BASE_W", "BASE_W", "base angular acceleration, inertial frame", "rad/s2"),
        _der("wheel.speed", "DER_WHEEL_SPEED", "WHEEL_SPEED", "wheel spin acceleration tau_applied / J", "rad/s2",
             n=n_wheels),
    ]


def base_euler() -> Group:
    """The output ``base.euler``: the base attitude as X-Y-Z Euler angles.

    Returns
    -------
    Group
        The group.
    """
    return Group("base.euler[{0}]", "BASE_EULER", "output", "continuous", "base attitude, X-Y-Z Euler angles "
                 "(R = Rx Ry Rz)", "rad", "deg", dims=(XYZ,), initial="calculated", depends="BASE_QUAT")


@_groups
def system_outputs(n_thrusters: int, n_wheels: int, about: str = "its CoM") -> list[Group]:
    """The applied wrenches, the momentum and the centre of mass of the whole system (outputs).

    Returns
    -------
    list of Group
        ``control.F/T``, ``momentum.P/L``, ``system.com``, ``thruster.F_applied``, ``wheel.tau_applied``,
        ``dist.F_applied/T_applied``.
    """
    return [
        _out3("control.F", "CONTROL_F", "force the thrusters apply to the base, inertial frame", "N"),
        _out3("control.T", "CONTROL_T",
              f"torque the thrusters and reaction wheels apply to the base about {about}, inertial frame "
              "(without the wheels' gyroscopic term)", "N.m"),
        _out3("momentum.P", "MOMENTUM_P", "total linear momentum of the system, inertial frame", "N.s"),
        _out3("momentum.L", "MOMENTUM_L",
              "total angular momentum about the inertial origin, wheels' spin included, inertial frame", "N.m.s"),
        _out3("system.com", "SYSTEM_COM", "centre of mass of the whole system, inertial frame", "m", "mm"),
        Group("thruster.F_applied[{0}]", "THRUSTER_F_APPLIED", "output", "continuous",
              "thrust applied by thruster i (thruster.F clamped to [0, Fmax])", "N", dims=(IDX(n_thrusters),),
              initial="calculated"),
        Group("wheel.tau_applied[{0}]", "WHEEL_TAU_APPLIED", "output", "continuous",
              "motor torque applied to reaction wheel k (wheel.tau after its limits)", "N.m", dims=(IDX(n_wheels),),
              initial="calculated"),
        _out3("dist.F_applied", "DIST_F_APPLIED", "total disturbance force applied (built-in + dist.F), inertial",
              "N"),
        _out3("dist.T_applied", "DIST_T_APPLIED", "total disturbance torque applied (built-in + dist.T), inertial",
              "N.m"),
    ]


@_groups
def initial_parameters(at: str = AT_COM) -> list[Group]:
    """``solver.h`` and the base's initial state ``base.r0``, ``base.euler0``, ``base.v0``, ``base.w0``.

    Returns
    -------
    list of Group
        The five parameter groups; the start values read ``source.base.initial_*``.
    """
    return [
        Group("solver.h", "SOLVER_H", "parameter", "fixed",
              "RK4 substep of Co-Simulation, solver.method 0 (a communication step that is not a multiple ends "
              "with a shorter substep)", "s", start=lambda p: SOLVER_H_DEFAULT),
        _vec("base.r0[{0}]", "BASE_R0", f"initial {at} position, inertial frame", "m",
             lambda p: list(p.base.initial_position)),
        _vec("base.euler0[{0}]", "BASE_EULER0", "initial base attitude, X-Y-Z Euler angles", "rad",
             lambda p: list(p.base.initial_euler_xyz), display="deg"),
        _vec("base.v0[{0}]", "BASE_V0", f"initial {at} velocity, inertial frame", "m/s",
             lambda p: list(p.base.initial_velocity)),
        _vec("base.w0[{0}]", "BASE_W0", "initial base angular velocity, inertial frame", "rad/s",
             lambda p: list(p.base.initial_angular_velocity), display="deg/s"),
    ]


@_groups
def actuator_parameters(n_thrusters: int, n_wheels: int) -> list[Group]:
    """The thrusters' and reaction wheels' parameters (start values from ``source.thrusters``, ``.wheels``).

    Returns
    -------
    list of Group
        ``thruster.r/u/Fmax``, ``wheel.axis/J/tau_max/speed_max/speed0``.
    """
    T, W = IDX(n_thrusters), IDX(n_wheels)
    return [
        Group("thruster.r[{0},{1}]", "THRUSTER_R", "parameter", "fixed", "position of thruster i in the base frame",
              "m", dims=(T, XYZ), start=lambda p: [list(t.position) for t in p.thrusters]),
        Group("thruster.u[{0},{1}]", "THRUSTER_U", "parameter", "fixed",
              "direction of the force thruster i exerts on the base, base frame (normalised on use)", "1",
              dims=(T, XYZ), start=lambda p: [list(t.direction) for t in p.thrusters]),
        Group("thruster.Fmax[{0}]", "THRUSTER_FMAX", "parameter", "fixed", "maximum thrust of thruster i", "N",
              dims=(T,), start=lambda p: [t.max_thrust for t in p.thrusters]),
        Group("wheel.axis[{0},{1}]", "WHEEL_AXIS", "parameter", "fixed",
              "spin axis of reaction wheel k in the base frame (normalised on use)", "1", dims=(W, XYZ),
              start=lambda p: [list(w.axis) for w in p.wheels]),
        Group("wheel.J[{0}]", "WHEEL_J", "parameter", "fixed", "spin inertia of reaction wheel k", "kg.m2",
              dims=(W,), start=lambda p: [w.inertia for w in p.wheels]),
        Group("wheel.tau_max[{0}]", "WHEEL_TAU_MAX", "parameter", "fixed", "motor torque limit of reaction wheel k",
              "N.m", dims=(W,), start=lambda p: [w.max_torque for w in p.wheels]),
        Group("wheel.speed_max[{0}]", "WHEEL_SPEED_MAX", "parameter", "fixed",
              "speed limit of reaction wheel k: the motor torque is cut while it would exceed it", "rad/s", "rpm",
              dims=(W,), start=lambda p: [w.max_speed for w in p.wheels]),
        Group("wheel.speed0[{0}]", "WHEEL_SPEED0", "parameter", "fixed", "initial spin rate of reaction wheel k",
              "rad/s", "rpm", dims=(W,), start=lambda p: [w.initial_speed for w in p.wheels]),
    ]


@_groups
def disturbance_parameters(builtin: bool = True, at: str = AT_COM) -> list[Group]:
    """The built-in disturbance profile's parameters (start values from ``source.disturbance``).

    Returns
    -------
    list of Group
        ``dist.builtin``, ``dist.period``, ``dist.F0/F1/T0/T1``.
    """
    return [
        Group("dist.builtin", "DIST_BUILTIN", "parameter", "fixed",
              f"apply the reference model's disturbance d0 + d1 sin(2 pi t / period) (inertial, at the {at})",
              type="Boolean", start=lambda p: builtin),
        Group("dist.period", "DIST_PERIOD", "parameter", "fixed", "period of the built-in disturbance", "s",
              start=lambda p: p.disturbance.period),
        _vec("dist.F0[{0}]", "DIST_F0", "built-in disturbance force, constant part, inertial", "N",
             lambda p: list(p.disturbance.force_d0)),
        _vec("dist.F1[{0}]", "DIST_F1", "built-in disturbance force, sine amplitude, inertial", "N",
             lambda p: list(p.disturbance.force_d1)),
        _vec("dist.T0[{0}]", "DIST_T0", "built-in disturbance torque, constant part, inertial", "N.m",
             lambda p: list(p.disturbance.torque_d0)),
        _vec("dist.T1[{0}]", "DIST_T1", "built-in disturbance torque, sine amplitude, inertial", "N.m",
             lambda p: list(p.disturbance.torque_d1)),
    ]


@_groups
def failure_groups(n_wheels: int) -> list[Group]:
    """The reaction-wheel failure: ``wheel.fail_time[k]`` (parameter) and ``wheel.ok[k]`` (output).

    Returns
    -------
    list of Group
        The parameter, then the output.
    """
    return [
        Group("wheel.fail_time[{0}]", "WHEEL_FAIL_TIME", "parameter", "fixed",
              "time from which reaction wheel k has failed: its motor torque is 0 whatever wheel.tau[k] commands "
              "and the wheel spins on freely (1e300: never; at or before the start time: failed from the start)",
              "s", dims=(IDX(n_wheels),), start=lambda p: [WHEEL_NEVER] * len(p.wheels)),
        Group("wheel.ok[{0}]", "WHEEL_OK", "output", "discrete",
              "1 while reaction wheel k works, 0 from wheel.fail_time[k] on: a 0/1 flag, Real so that every "
              "importer can connect it to the controller's Real input of the same name", "1",
              dims=(IDX(n_wheels),), initial="calculated", depends="none"),
    ]


def solver_groups() -> list[Group]:
    """The Co-Simulation integration's settings and counters (``solver.*`` but ``solver.h``).

    Returns
    -------
    list of Group
        ``solver.method``, ``rtol``, ``atol`` (parameters) and ``steps``, ``rejected``, ``evaluations``.
    """
    return [
        Group("solver.method", "SOLVER_METHOD", "parameter", "fixed",
              "Co-Simulation integration: 0 classic RK4 with fixed substeps of solver.h; error-controlled by "
              "solver.rtol and solver.atol: 1 Bogacki-Shampine 3(2), 2 RK4(3) (classic RK4, third-order estimate), "
              "3 Dormand-Prince 5(4)",
              type="Int32", start=lambda p: SOLVER_METHOD_DEFAULT),
        Group("solver.rtol", "SOLVER_RTOL", "parameter", "fixed",
              "relative tolerance of the error-controlled methods (every state; >= 1e-14)",
              start=lambda p: SOLVER_RTOL_DEFAULT),
        Group("solver.atol", "SOLVER_ATOL", "parameter", "fixed",
              "absolute tolerance of the error-controlled methods, in units of each state's nominal (base.r 1 m, "
              "base.quat 1, base.v 0.01 m/s, base.w 0.01 rad/s, wheel.speed 100 rad/s)",
              start=lambda p: SOLVER_ATOL_DEFAULT),
        Group("solver.steps", "SOLVER_STEPS", "local", "discrete",
              "accepted Co-Simulation integration steps since the start (RK4: substeps and their pieces)",
              initial="calculated"),
        Group("solver.rejected", "SOLVER_REJECTED", "local", "discrete",
              "steps the error control rejected since the start", initial="calculated"),
        Group("solver.evaluations", "SOLVER_EVALUATIONS", "local", "discrete",
              "derivative evaluations of the Co-Simulation integrator since the start", initial="calculated"),
    ]
