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

from .groups import (AT_COM, IDX, INERTIA, INERTIA_COMPONENTS, SOLVER_ATOL_DEFAULT, SOLVER_BS32,  # noqa: F401
                     SOLVER_DP54, SOLVER_H_DEFAULT, SOLVER_METHOD_DEFAULT, SOLVER_RK4, SOLVER_RK43,
                     SOLVER_RTOL_DEFAULT, UNITS, WHEEL_NEVER, XYZ, Group, Unit, _inertia6, _out3, _vec,
                     actuator_inputs, actuator_parameters, base_derivatives, base_euler, base_states,
                     disturbance_inputs, disturbance_parameters, failure_groups, initial_parameters,
                     solver_groups, system_outputs)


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
        The parameter set (its arms' shape and its thrusters are checked).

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
