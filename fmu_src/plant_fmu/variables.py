"""The variable table of the CombinedSystem plant FMU: the one list from which
both modelDescription.xml files (FMI 2.0 and 3.0) and the C header of value
references, start values and the parameter-to-core mapping are generated
(:mod:`satfmu.fmu_src.plant_fmu.generate`).

Each :class:`Group` is one array of scalar variables. Its name template has a
placeholder per dimension (``"thruster.r[{0},{1}]"``); indices are 1-based in
names and row-major in value references, so that ``VR_<C>`` + flat index
addresses an element from C. Parameter start values are read from the
parameter set (:func:`satfmu.plant.load_parameters`), never written here.

Name scheme (SI units; angles in rad, shown in deg; vectors in the frame
stated in the description):

============================  ============================================================
``base.*``                    base body: ``mass``, ``inertia.xx`` .. ``inertia.yz`` (about
                              its CoM, base frame), initial state ``r0``, ``euler0`` (X-Y-Z),
                              ``v0``, ``w0``; outputs ``r``, ``euler``, ``v``, ``w``
``armA.mount.r/euler``        Arm-a frame {0} in the base frame (position, X-Y-Z Euler)
``armA.dh[i].a/alpha/d/offset``  standard D-H row of joint i
``armA.link[i].*``            link i: ``mass``, ``com[1..3]`` (frame {i}), ``inertia.*``
``armB.mount.*``              Arm-b frame {0} in the base frame
``armB.pitch.*``, ``armB.yaw.*``  the D-H rows of every universal joint (pitch, yaw)
``armB.cross.*``, ``armB.link.*``, ``armB.camera.*``  bodies on the pitch rows, yaw rows
                              and the last frame; ``armB.monitoring_point[1..3]``
``target.*``                  ``mass``, ``inertia.*`` (about its centroid, target frame),
                              ``grasp.r``/``grasp.euler``: centroid frame in Arm-a frame {7};
                              outputs ``target.r``, ``target.euler`` (Z-Y-X)
``thruster.*``                ``r[i,1..3]`` position, ``u[i,1..3]`` force direction (base
                              frame), ``Fmax[i]``; input ``F[i]``, output ``F_applied[i]``
``wheel.*``                   ``axis[k,1..3]``, ``J[k]``, ``tau_max[k]``, ``speed_max[k]``,
                              ``speed0[k]``, ``fail_time[k]``; input ``tau[k]``; outputs
                              ``tau_applied[k]``, ``speed[k]``, ``ok[k]``
``dist.*``                    built-in profile d0 + d1 sin(2 pi t / period): ``builtin``,
                              ``period``, ``F0``, ``F1``, ``T0``, ``T1``; inputs ``F``, ``T``;
                              outputs ``F_applied``, ``T_applied`` (total applied)
``solver.*``                  Co-Simulation integration: ``method`` (Int32; 0 fixed-step RK4 with
                              substeps ``h``; error-controlled by ``rtol`` and ``atol``: 1
                              Bogacki-Shampine 3(2), 2 RK4(3), the default, 3 Dormand-Prince 5(4)),
                              ``h``, ``rtol``, ``atol``; counters ``steps``, ``rejected``,
                              ``evaluations`` (local)
============================  ============================================================

Co-Simulation integration: the default, RK4(3), is classic RK4 whose step is accepted when the
difference to a third-order solution (h (k4 - k5) / 6, k5 the derivative at the new point) is within
``atol`` x nominal + ``rtol`` |x| for every state (the nominals: base.r 1 m, base.quat 1, base.v and
base.w 0.01, wheel.speed 100 rad/s); rtol = atol = 1e-10. No step crosses a communication point: the
inputs are sampled there (thrust, wheel torque and the extra disturbance held, the joint motion the
second-order extrapolation of q, qd, qdd from the time they were given, so the right-hand side is smooth
inside a communication step and jumps at its ends), so every communication step starts from a derivative
with its own inputs and its last step ends on it; the step size the error control proposes carries over
to the next communication step (it is part of the FMU state; reset forgets it). On the 60 s mission that
is one step of five derivative evaluations per 10 ms step, within 1e-15 m / 1e-15 rad of a 0.1 ms RK4
run; where the motion is faster the steps shrink by themselves (bench/bench_work_precision.py). A step
also ends at a wheel fail time inside it. Model Exchange ignores these parameters: the importer
integrates.

Reaction-wheel failure: from t >= ``wheel.fail_time[k]`` on, wheel k's motor gives no torque
whatever is commanded (``wheel.tau_applied[k]`` = 0); the wheel spins on freely at the speed it
had, its spin momentum still part of the system's. ``wheel.ok[k]`` (Real, discrete) is 1.0 while
the wheel works and 0.0 from its fail time on, so at a communication point t it is 0 exactly when
t >= fail_time. The fail time's default is :data:`WHEEL_NEVER` = 1e300 s ("never": a finite
sentinel, because the SSP author and the modelDescription writer accept finite numbers only); a
fail time at or before the start time means failed from the start; NaN and +-inf are refused like
every non-finite value (``fmi2SetReal: parameter "wheel.fail_time[2]" = nan is not a finite
number``). Co-Simulation splits the integration step at a fail time that falls inside it, so the result
does not depend on where the failure falls among the substeps; Model Exchange reports the next
fail time as a time event. The two groups are last in the table, so that the value references of
every other variable are those of the plant without them.

Not variables of the plant: the box sizes (drawing only), joint limits and
the mission and controller sections (the controller's business), the
monitoring frame fixed in the target (Arm-b's IK task), and the Arm-b
segment counts (5 x 6, fixed in the C core: a parameter file with other
counts is rejected by the generator).

It is one module because it is the one variable table: the groups, the name
scheme above and the check of a parameter set against the table change together.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Any, Callable

import numpy as np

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


IDX = lambda n: tuple(range(1, n + 1))  # noqa: E731  1-based labels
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


def _body(prefix: str, c: str, what: str, core: str, get, n: int | None = None, com: bool = True) -> list[Group]:
    """mass, com[1..3] and inertia.* of one body (or of n bodies: ``prefix`` then holds ``[{0}]``)."""
    lead = (IDX(n),) if n else ()
    idx0 = "[{0}]" if n else ""
    shift = 1 if n else 0

    def each(fn):
        if n:
            return lambda p: [fn(b) for b in get(p)]
        return lambda p: fn(get(p))

    def ph(k):  # placeholder of the k-th component dimension
        return "{" + str(k + shift) + "}"

    groups = [Group(f"{prefix}.mass", f"{c}_MASS", "parameter", "fixed", f"mass of {what}", "kg", dims=lead,
                    start=each(lambda b: b.mass), core=f"{core}{idx0}.mass")]
    if com:
        groups.append(Group(f"{prefix}.com[{ph(0)}]", f"{c}_COM", "parameter", "fixed",
                            f"centre of mass of {what} in its frame", "m", dims=lead + (XYZ,),
                            start=each(lambda b: list(b.com)), core=f"{core}{idx0}.com[{ph(0)}]"))
    groups.append(Group(f"{prefix}.inertia.{ph(0)}", f"{c}_INERTIA", "parameter", "fixed",
                        f"inertia tensor of {what} about its centre of mass, in its frame", "kg.m2",
                        dims=lead + (INERTIA,), start=each(lambda b: _inertia6(b.inertia)),
                        core=f"{core}{idx0}.inertia"))
    return groups


def _dh(prefix: str, c: str, what: str, core: str, get, n: int | None = None) -> list[Group]:
    lead = (IDX(n),) if n else ()
    idx0 = "[{0}]" if n else ""

    def each(fn):
        if n:
            return lambda p: [fn(r) for r in get(p)]
        return lambda p: fn(get(p))

    return [
        Group(f"{prefix}.a", f"{c}_A", "parameter", "fixed", f"D-H link length a of {what}", "m", dims=lead,
              start=each(lambda r: r.a), core=f"{core}{idx0}.a"),
        Group(f"{prefix}.alpha", f"{c}_ALPHA", "parameter", "fixed", f"D-H twist alpha of {what}", "rad", "deg",
              dims=lead, start=each(lambda r: r.alpha), core=f"{core}{idx0}.alpha"),
        Group(f"{prefix}.d", f"{c}_D", "parameter", "fixed", f"D-H offset d of {what}", "m", dims=lead,
              start=each(lambda r: r.d), core=f"{core}{idx0}.d"),
        Group(f"{prefix}.offset", f"{c}_OFFSET", "parameter", "fixed",
              f"D-H joint angle offset of {what} (theta = q + offset)", "rad", "deg", dims=lead,
              start=each(lambda r: r.theta_offset), core=f"{core}{idx0}.theta_offset"),
    ]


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
#: base frame is at the base CoM; a plant built for a URDF robot (:mod:`.tree_variables`) uses its root link frame
AT_COM = "base CoM"


def actuator_inputs(n_thrusters: int, n_wheels: int) -> list[Group]:
    """The actuator inputs: ``thruster.F[i]``, ``wheel.tau[k]``.

    Parameters
    ----------
    n_thrusters, n_wheels : int
        The numbers of thrusters and reaction wheels (0 allowed).

    Returns
    -------
    list of Group
        The two groups.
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


def disturbance_inputs(at: str = AT_COM) -> list[Group]:
    """The extra disturbance inputs ``dist.F``, ``dist.T`` (inertial, at the point `at`).

    Parameters
    ----------
    at : str
        The point the wrench acts at, as the descriptions name it.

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


def base_states(n_wheels: int, at: str = AT_COM) -> list[Group]:
    """The base's states ``base.r``, ``base.quat``, ``base.v``, ``base.w`` and ``wheel.speed[k]``.

    Parameters
    ----------
    n_wheels : int
        The number of reaction wheels.
    at : str
        The base point whose position and velocity are states, as the descriptions name it.

    Returns
    -------
    list of Group
        The five state groups.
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


def base_derivatives(n_wheels: int, at: str = AT_COM) -> list[Group]:
    """The derivatives of :func:`base_states` (locals), in its order.

    Parameters
    ----------
    n_wheels : int
        The number of reaction wheels.
    at : str
        The base point, as the descriptions name it.

    Returns
    -------
    list of Group
        The five derivative groups.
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


def system_outputs(n_thrusters: int, n_wheels: int, about: str = "its CoM") -> list[Group]:
    """The applied wrenches, the momentum and the centre of mass of the whole system (outputs).

    Parameters
    ----------
    n_thrusters, n_wheels : int
        The numbers of thrusters and reaction wheels.
    about : str
        The point the control torque is taken about, as the descriptions name it.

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


def initial_parameters(at: str = AT_COM) -> list[Group]:
    """``solver.h`` and the base's initial state ``base.r0``, ``base.euler0``, ``base.v0``, ``base.w0``.

    Parameters
    ----------
    at : str
        The base point whose initial position and velocity they are, as the descriptions name it.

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


def actuator_parameters(n_thrusters: int, n_wheels: int) -> list[Group]:
    """The thrusters' and reaction wheels' parameters (start values from ``source.thrusters``, ``.wheels``).

    Parameters
    ----------
    n_thrusters, n_wheels : int
        The numbers of thrusters and reaction wheels.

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


def disturbance_parameters(builtin: bool = True, at: str = AT_COM) -> list[Group]:
    """The built-in disturbance profile's parameters (start values from ``source.disturbance``).

    Parameters
    ----------
    builtin : bool
        The start value of ``dist.builtin``.
    at : str
        The point the profile acts at, as the descriptions name it.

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


def failure_groups(n_wheels: int) -> list[Group]:
    """The reaction-wheel failure: ``wheel.fail_time[k]`` (parameter) and ``wheel.ok[k]`` (output).

    Parameters
    ----------
    n_wheels : int
        The number of reaction wheels.

    Returns
    -------
    list of Group
        The two groups.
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


def _arm_inputs(prefix: str, c: str, n: int, first: int, q_description: str, what: str, q0) -> list[Group]:
    """The prescribed joint inputs q, qd, qdd of one reference arm (coordinates first .. first + n - 1)."""
    return [
        Group(f"{prefix}.q[{{0}}]", f"{c}_Q", "input", "continuous", q_description, "rad", "deg", dims=(IDX(n),),
              start=q0, coord=("q", first)),
        Group(f"{prefix}.qd[{{0}}]", f"{c}_QD", "input", "continuous", f"{what} rate at the step's start", "rad/s",
              "deg/s", dims=(IDX(n),), start=lambda p: [0.0] * n, coord=("qd", first)),
        Group(f"{prefix}.qdd[{{0}}]", f"{c}_QDD", "input", "continuous",
              f"{what} acceleration, held constant over the communication step", "rad/s2", "deg/s2",
              dims=(IDX(n),), start=lambda p: [0.0] * n, coord=("u", first)),
    ]


TABLE: list[Group] = [
    # ---------------------------------------------------------------- inputs
    *actuator_inputs(12, 4),
    *_arm_inputs("armA", "ARMA", 7, 0, "Arm-a joint angle q_i at the step's start", "Arm-a joint",
                 lambda p: list(p.mission.arm_a_initial)),
    *_arm_inputs("armB", "ARMB", 10, 7, "Arm-b active joint angle (segment s: pitch 2s-1, yaw 2s; the segment's 6 "
                 "universal joints all take it) at the step's start", "Arm-b active joint",
                 lambda p: list(p.mission.arm_b_initial)),
    *disturbance_inputs(),
    # ---------------------------------------------------------------- states and outputs
    *base_states(4),
    *base_derivatives(4),
    base_euler(),
    _out3("target.r", "TARGET_R", "target centroid position, inertial frame", "m", "mm"),
    _out3("target.euler", "TARGET_EULER",
          "target attitude, Z-Y-X Euler angles (psi, theta, phi), R = Rz(psi) Ry(theta) Rx(phi)", "rad", "deg"),
    _out3("reaction.F", "REACTION_F", "force both arms exert on the base (paper Eq. 20), inertial frame", "N"),
    _out3("reaction.T", "REACTION_T", "torque both arms exert on the base about its CoM, inertial frame", "N.m"),
    *system_outputs(12, 4),
    # ---------------------------------------------------------------- parameters: solver and initial state
    *initial_parameters(),
    # ---------------------------------------------------------------- parameters: the dynamics core
    *_body("base", "BASE", "the base (thrusters, wheels and propellant included)", "base",
           lambda p: p.base, com=False),
    _vec("armA.mount.r[{0}]", "ARMA_MOUNT_R", "origin of Arm-a frame {0} in the base frame", "m",
         lambda p: list(p.arm_a.mount_position), core="arm_a_mount_position[{0}]"),
    _vec("armA.mount.euler[{0}]", "ARMA_MOUNT_EULER", "attitude of Arm-a frame {0} in the base frame, X-Y-Z Euler",
         "rad", lambda p: list(p.arm_a.mount_euler_xyz), core="arm_a_mount_euler_xyz[{0}]", display="deg"),
    *_dh("armA.dh[{0}]", "ARMA_DH", "Arm-a joint i", "arm_a_dh", lambda p: p.arm_a.joints, n=7),
    *_body("armA.link[{0}]", "ARMA_LINK", "Arm-a link i (link 7 without the target)", "arm_a_link",
           lambda p: p.arm_a.links, n=7),
    _vec("armB.mount.r[{0}]", "ARMB_MOUNT_R", "origin of Arm-b frame {0} in the base frame", "m",
         lambda p: list(p.arm_b.mount_position), core="arm_b_mount_position[{0}]"),
    _vec("armB.mount.euler[{0}]", "ARMB_MOUNT_EULER", "attitude of Arm-b frame {0} in the base frame, X-Y-Z Euler",
         "rad", lambda p: list(p.arm_b.mount_euler_xyz), core="arm_b_mount_euler_xyz[{0}]", display="deg"),
    *_dh("armB.pitch", "ARMB_PITCH", "the pitch row of every Arm-b universal joint", "arm_b_pitch_row",
         lambda p: p.arm_b.pitch_row),
    *_dh("armB.yaw", "ARMB_YAW", "the yaw row of every Arm-b universal joint", "arm_b_yaw_row",
         lambda p: p.arm_b.yaw_row),
    *_body("armB.cross", "ARMB_CROSS", "each universal-joint cross (pitch-row frame)", "arm_b_cross",
           lambda p: p.arm_b.cross),
    *_body("armB.link", "ARMB_LINK", "each Arm-b link disk (yaw-row frame)", "arm_b_link",
           lambda p: p.arm_b.link),
    *_body("armB.camera", "ARMB_CAMERA", "the camera on Arm-b's last link (last frame)", "arm_b_camera",
           lambda p: p.arm_b.camera),
    _vec("armB.monitoring_point[{0}]", "ARMB_MONITORING_POINT", "camera optical centre in Arm-b's last frame",
         "m", lambda p: list(p.arm_b.monitoring_point), core="monitoring_point[{0}]"),
    *_body("target", "TARGET", "the captured target satellite", "target", lambda p: p.target, com=False),
    _vec("target.grasp.r[{0}]", "TARGET_GRASP_R", "target centroid in Arm-a frame {7} (grasped)", "m",
         lambda p: list(p.target.centroid_in_frame7), core="target_centroid_in_frame7[{0}]"),
    _vec("target.grasp.euler[{0}]", "TARGET_GRASP_EULER",
         "attitude of the target frame in Arm-a frame {7}, X-Y-Z Euler", "rad",
         lambda p: list(p.target.euler_xyz_in_frame7), core="target_euler_xyz_in_frame7[{0}]", display="deg"),
    # ---------------------------------------------------------------- parameters: actuators
    *actuator_parameters(12, 4),
    # ---------------------------------------------------------------- parameters: disturbance
    *disturbance_parameters(),
    # ---------------------------------------------------------------- reaction-wheel failure (last: the value
    # references above are those of the plant without it)
    *failure_groups(4),
    # ---------------------------------------------------------------- Co-Simulation integration (last as well)
    *solver_groups(),
]

MODEL_NAME = "CombinedSystem"

DESCRIPTION = (
    "Free-floating combined system of Hu et al. (Sensors 2026): 2000 kg base, 7-DoF Arm-a holding the "
    "400 kg captured target, 5-segment serpentine Arm-b; exact Newton-Euler base dynamics with prescribed "
    "joint motion. Within a communication step [t, t+h] the joint motion is the second-order extrapolation "
    "of the joint inputs from the step's start (q + qd s + qdd s^2/2, qd + qdd s, constant qdd); a joint "
    "input left unset continues that extrapolation. Thrust, wheel torque and the extra disturbance are held "
    "over the step; the base pose, twist and wheel speeds are integrated by solver.method: error-controlled "
    "RK4(3) by default (solver.rtol, solver.atol; no step crosses a communication point), Bogacki-Shampine "
    "3(2), Dormand-Prince 5(4), or fixed RK4 substeps of solver.h. "
    "Reaction wheel k gets no motor torque from wheel.fail_time[k] on (a step is split there; in Model "
    "Exchange it is a time event) and spins on freely; wheel.ok[k] says whether it works. "
    "Model Exchange: states base.r, base.quat, base.v, base.w, wheel.speed.")


def check_parameters(params) -> None:
    """Reject a parameter set whose structure the C core or this FMU's variable table cannot represent.

    Parameters
    ----------
    params : Parameters
        The parameter set.

    Raises
    ------
    ParameterError
        When its arms have another structure than the C core's or it has not 12 thrusters.
    """
    from satfmu.plant import ParameterError
    from satfmu.plant.cdynamics import check_core_shape

    check_core_shape(params)
    if len(params.thrusters) != 12:
        raise ParameterError(f"thrusters: the plant FMU is built for 12 thrusters, got {len(params.thrusters)}")
