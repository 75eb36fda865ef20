"""The plant FMU of any free-floating tree robot (a :class:`~satfmu.plant.robot.Robot`, e.g. read from a
URDF file by :func:`satfmu.plant.urdf.load_urdf`): its variable table and the robot compiled into it.

The FMU is the reference plant's (:mod:`.variables`, ``model.c``, the generic FMI layer) with the general
tree core ``fmu_src/core/sattree.h`` in place of the reference robot's: the same base state and outputs
(``base.r``, ``base.euler``, ``base.v``, ``base.w``, the momentum, the centre of mass, the applied and
reaction wrenches), the same thruster, wheel, disturbance and solver groups, the thrusters and wheels
(their number and start values) from an actuators file (:mod:`satfmu.plant.actuators`), and per
robot element (names derived from the URDF's, see :func:`fmi_name`):

==================================  ====================================================================
``<joint>.q/.qd/.qdd``              a prescribed joint: inputs (second-order extrapolation over a step,
                                    as the reference arms' joints)
``<joint>.tau``                     a torque joint: input, the commanded generalized force (N m, or N prismatic)
``<joint>.tau_max``                 a torque joint: parameter, the limit the plant clamps ``<joint>.tau`` to
                                    (+-), start value the URDF ``<limit effort>`` (:data:`UNLIMITED_EFFORT`
                                    where none is given; a mimic joint's own effort is not used: the
                                    coordinate's is its source joint's); > 0
``<joint>.tau_applied``             a torque joint: output, the generalized force applied (the clamped command)
``<joint>.q/.qd``                   a torque joint: outputs, states of the forward dynamics, with the
                                    parameters ``<joint>.q0``, ``<joint>.qd0`` as their start values
``<frame>.r``, ``<frame>.euler``    each named frame's pose: origin and X-Y-Z Euler angles, inertial
==================================  ====================================================================

Only the independent joints (the joint coordinates) have variables; a mimic joint follows its source.
The base state refers to the root link's frame (its origin need not be the base's CoM), and so do the
moments of the wrenches on the base. The robot's inertial description is no parameter: it is compiled
into the FMU as constant data (``ROBOT_PARAMS``, an ``st_params`` sized exactly by ``ST_MAX_JOINTS``
and ``ST_MAX_FRAMES``).
"""
from __future__ import annotations

import ctypes
import re
from dataclasses import dataclass

import numpy as np

from ...docstrings import parameters_from
from ...errors import BuildError
from .. import fmu_generate as fg
from . import groups as gp
from .groups import Group

#: the base point of a tree plant, in the descriptions
AT_ORIGIN = "base frame origin"
#: the prefixes the plant's own variables use: no joint or frame may take one
RESERVED = ("time", "der", "base", "thruster", "wheel", "dist", "solver", "momentum", "system", "control",
            "reaction")
#: the DefaultExperiment of a tree plant (no mission: a step of the reference's control period)
STOP_TIME, STEP_SIZE = 10.0, 0.01
#: ``<joint>.tau_max`` of a joint without an effort limit: a finite "never" (as ``wheel.fail_time``'s 1e300), so
#: that the parameter keeps a number every FMI tool reads and writes
UNLIMITED_EFFORT = 1e300
_NOT_IDENTIFIER = re.compile(r"[^A-Za-z0-9_]")
#: the arguments of the functions below (their Parameters sections)
_robot_doc = parameters_from({
    "robot": ("Robot", "The robot (:class:`satfmu.plant.robot.Robot`)."),
    "n_thrusters": ("int", "The number of thrusters."),
    "n_wheels": ("int", "The number of reaction wheels."),
    "actuators": ("Actuators", "Its thrusters and reaction wheels (the start values of their parameters)."),
    "frame_vrs": ("list of tuple", "Per named frame, the first value references of ``<frame>.r`` and ``<frame>.euler``."),
})
#: per joint type: units of q, qd, qdd, the generalized force, and the display units
_UNITS = {"revolute": ("rad", "rad/s", "rad/s2", "N.m", "deg", "deg/s", "deg/s2"),
          "prismatic": ("m", "m/s", "m/s2", "N", "mm", "mm/s", None)}


class TreeBuildError(BuildError):
    """A robot whose element names cannot become the FMU's variable names (names the elements)."""


def fmi_name(name: str) -> str:
    """A URDF name as an identifier of FMI's structured naming convention.

    Parameters
    ----------
    name : str
        A joint's, link's, frame's or robot's name.

    Returns
    -------
    str
        Every character but ASCII letters, digits and ``_`` replaced by ``_``, a leading digit prefixed with ``_``.
    """
    out = _NOT_IDENTIFIER.sub("_", name)
    return "_" + out if not out or out[0].isdigit() else out


@dataclass(frozen=True)
class _Base:
    """The initial base state a tree plant starts from (at rest at the origin; parameters of the FMU)."""
    initial_position: tuple = (0.0, 0.0, 0.0)
    initial_euler_xyz: tuple = (0.0, 0.0, 0.0)
    initial_velocity: tuple = (0.0, 0.0, 0.0)
    initial_angular_velocity: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TreeSource:
    """What the start values of a tree plant's variables are read from.

    Parameters
    ----------
    robot : Robot
        The robot.
    thrusters : tuple of Thruster
        The thrusters.
    wheels : tuple of Wheel
        The reaction wheels.
    disturbance : Disturbance
        The built-in disturbance profile's start values (zero: ``dist.builtin`` is off by default).
    base : object
        The initial base state (``initial_position`` ...).
    """
    robot: object
    thrusters: tuple
    wheels: tuple
    disturbance: object
    base: object = _Base()


@_robot_doc
def element_names(robot) -> tuple[list[str], list[str]]:
    """The FMI prefixes of the robot's independent joints and of its named frames.

    Returns
    -------
    tuple of list of str
        (joint prefixes in coordinate order, frame prefixes in frame order).

    Raises
    ------
    TreeBuildError
        When two elements get the same prefix, or one a prefix of the plant's own variables.
    """
    owners: dict[str, str] = {}
    out = []
    for kind, names in (("joint", [robot.joints[k].name for k in robot.independent]),
                        ("frame", [f.name for f in robot.frames])):
        prefixes = []
        for name in names:
            prefix = fmi_name(name)
            what = f"{kind} {name!r}"
            if prefix in RESERVED:
                raise TreeBuildError(f"robot {robot.name!r}: {what} would name variables {prefix}.*, which the "
                                     f"plant's own variables use (rename it; reserved: {', '.join(RESERVED)})")
            if prefix in owners:
                raise TreeBuildError(f"robot {robot.name!r}: {what} and {owners[prefix]} both become the FMI "
                                     f"name {prefix!r} (names keep only letters, digits and _; rename one)")
            owners[prefix] = what
            prefixes.append(prefix)
        out.append(prefixes)
    return out[0], out[1]


def _joint_groups(robot, prefixes: list[str]) -> dict[str, list[Group]]:
    """Per table section (inputs, states, derivatives, parameters) the joint coordinates' groups."""
    out: dict[str, list[Group]] = {"prescribed": [], "torque": [], "states": [], "derivatives": [], "parameters": [],
                                   "applied": [], "limits": []}
    for c, (k, prefix) in enumerate(zip(robot.independent, prefixes)):
        joint = robot.joints[k]
        uq, uqd, uqdd, uf, dq, dqd, dqdd = _UNITS["prismatic" if joint.type == "prismatic" else "revolute"]
        moved = f"joint {joint.name} (moves link {robot.links[k + 1].name})"
        zero = lambda p: 0.0  # noqa: E731
        if joint.mode == "prescribed":
            out["prescribed"] += [
                Group(f"{prefix}.q", f"J{c}_Q", "input", "continuous", f"position of {moved} at the step's start",
                      uq, dq, start=zero, coord=("q", c)),
                Group(f"{prefix}.qd", f"J{c}_QD", "input", "continuous", f"rate of {moved} at the step's start",
                      uqd, dqd, start=zero, coord=("qd", c)),
                Group(f"{prefix}.qdd", f"J{c}_QDD", "input", "continuous",
                      f"acceleration of {moved}, held constant over the communication step", uqdd, dqdd, start=zero,
                      coord=("u", c))]
            continue
        out["torque"].append(Group(f"{prefix}.tau", f"J{c}_TAU", "input", "continuous",
                                   f"generalized force on {moved}, held over the communication step", uf,
                                   start=zero, coord=("u", c)))
        effort = joint.effort if np.isfinite(joint.effort) else UNLIMITED_EFFORT
        out["applied"].append(Group(f"{prefix}.tau_applied", f"J{c}_TAU_APPLIED", "output", "continuous",
                                    f"generalized force applied to {moved} ({prefix}.tau clamped to +-{prefix}.tau_max)",
                                    uf, initial="calculated"))
        out["limits"].append(Group(f"{prefix}.tau_max", f"J{c}_TAU_MAX", "parameter", "fixed",
                                   f"limit of the generalized force on {moved} (URDF effort; 1e300: none)", uf,
                                   start=lambda p, e=effort: e))
        out["states"] += [
            Group(f"{prefix}.q", f"J{c}_Q", "output", "continuous", f"position of {moved} (state)", uq, dq,
                  initial="calculated", state=True, nominal=1.0, depends="self", coord=("q", c)),
            Group(f"{prefix}.qd", f"J{c}_QD", "output", "continuous", f"rate of {moved} (state)", uqd, dqd,
                  initial="calculated", state=True, nominal=1.0, depends="self", coord=("qd", c))]
        out["derivatives"] += [
            Group(f"der({prefix}.q)", f"DER_J{c}_Q", "local", "continuous", f"rate of {moved}", uqd,
                  initial="calculated", derivative_of=f"J{c}_Q"),
            Group(f"der({prefix}.qd)", f"DER_J{c}_QD", "local", "continuous", f"acceleration of {moved}", uqdd,
                  initial="calculated", derivative_of=f"J{c}_QD")]
        out["parameters"] += [
            Group(f"{prefix}.q0", f"J{c}_Q0", "parameter", "fixed", f"initial position of {moved}", uq, dq,
                  start=zero, coord=("q0", c)),
            Group(f"{prefix}.qd0", f"J{c}_QD0", "parameter", "fixed", f"initial rate of {moved}", uqd, dqd,
                  start=zero, coord=("qd0", c))]
    return out


@_robot_doc
def tree_table(robot, n_thrusters: int, n_wheels: int) -> list[Group]:
    """The variable table of the plant FMU of a robot.

    Returns
    -------
    list of Group
        The groups in value-reference order.

    Raises
    ------
    TreeBuildError
        When the robot's names clash (:func:`element_names`).
    """
    joints, frames = element_names(robot)
    j = _joint_groups(robot, joints)
    poses = []
    for f, (frame, prefix) in enumerate(zip(robot.frames, frames)):
        on = f"frame {frame.name} (fixed in link {robot.links[frame.link].name})"
        poses += [gp._out3(f"{prefix}.r", f"FRAME{f}_R", f"origin of {on}, inertial frame", "m", "mm"),
                  gp._out3(f"{prefix}.euler", f"FRAME{f}_EULER",
                           f"attitude of {on}, X-Y-Z Euler angles (R = Rx Ry Rz), inertial", "rad", "deg")]
    return [
        *gp.actuator_inputs(n_thrusters, n_wheels), *j["prescribed"], *j["torque"], *gp.disturbance_inputs(AT_ORIGIN),
        *gp.base_states(n_wheels, AT_ORIGIN), *j["states"], *gp.base_derivatives(n_wheels, AT_ORIGIN),
        *j["derivatives"], gp.base_euler(), *poses,
        gp._out3("reaction.F", "REACTION_F", "force the joints exert on the base, inertial frame", "N"),
        gp._out3("reaction.T", "REACTION_T", f"torque the joints exert on the base about the {AT_ORIGIN}, inertial "
                 "frame", "N.m"),
        *gp.system_outputs(n_thrusters, n_wheels, about=f"the {AT_ORIGIN}"), *j["applied"],
        *gp.initial_parameters(AT_ORIGIN), *j["parameters"], *j["limits"], *gp.actuator_parameters(n_thrusters, n_wheels),
        *gp.disturbance_parameters(builtin=False, at=AT_ORIGIN), *gp.failure_groups(n_wheels), *gp.solver_groups()]


@_robot_doc
def description(robot) -> str:
    """The modelDescription's description of a robot's plant FMU.

    Returns
    -------
    str
        One paragraph: the robot and what the FMU integrates.
    """
    torque = sum(robot.joints[k].mode == "torque" for k in robot.independent)
    return (f"Free-floating tree robot {robot.name}: {len(robot.links)} links, {len(robot.joints)} moving joints, "
            f"{robot.n_q} joint coordinates ({robot.n_q - torque} prescribed, {torque} torque-driven), "
            f"{robot.total_mass:.6g} kg; general tree dynamics (fmu_src/core/sattree.h). Prescribed joints follow "
            "the second-order extrapolation of their inputs over a communication step; torque joints and the base "
            "are integrated with the wheel speeds by solver.method (as the CombinedSystem plant). The base state "
            "is that of the root link frame.")


@_robot_doc
def tree_spec(robot, actuators):
    """The plant of a robot with its actuators, as the generator takes it.

    Returns
    -------
    PlantSpec
        Named after the robot (:func:`fmi_name`), the table of :func:`tree_table`, the built-in disturbance off
        and zero, the base at rest at the origin.

    Raises
    ------
    TreeBuildError
        When the robot has no moving joint or its names clash (:func:`element_names`).
    """
    from satfmu.plant.parameters import Disturbance

    from .generate import PlantSpec

    if not robot.joints:
        raise TreeBuildError(f"robot {robot.name!r}: no moving joint; the tree plant is for robots with joints "
                             "(a lone rigid body has no joint to drive)")

    zero = np.zeros(3)
    source = TreeSource(robot, tuple(actuators.thrusters), tuple(actuators.wheels), Disturbance(1.0, zero, zero, zero, zero))
    table = tree_table(robot, len(source.thrusters), len(source.wheels))
    return PlantSpec(fmi_name(robot.name), description(robot), tuple(table), source, STOP_TIME, STEP_SIZE, robot)


# ----------------------------------------------------------------------------
# the robot as C data (st_params)
# ----------------------------------------------------------------------------

def _c_value(value) -> str:
    """A ctypes value (structure, array, number) as a C initializer."""
    if isinstance(value, ctypes.Structure):
        return "{" + ", ".join(_c_value(getattr(value, name)) for name, _ in value._fields_) + "}"
    if isinstance(value, ctypes.Array):
        return "{" + ", ".join(_c_value(x) for x in value) + "}"
    return str(value) if isinstance(value, int) else fg.format_real(value)


@_robot_doc
def core_defines(robot) -> list[str]:
    """The tree core's capacity sized exactly for a robot: the first lines of its FMU's unity file.

    Returns
    -------
    list of str
        ``#define SATTREE_STATIC`` (the core's functions static in the one translation unit),
        ``ST_MAX_JOINTS`` and ``ST_MAX_FRAMES`` (at least 1: C has no empty arrays).
    """
    return ["#define SATTREE_STATIC", f"#define ST_MAX_JOINTS {max(len(robot.joints), 1)}",
            f"#define ST_MAX_FRAMES {max(len(robot.frames), 1)}"]


@_robot_doc
def st_params_lines(robot) -> list[str]:
    """The robot's ``st_params`` (the binding's, :func:`satfmu.plant.ctree.to_st_params`) written as C: the
    constant ``ROBOT_PARAMS`` its plant and controller FMUs compile in.

    Returns
    -------
    list of str
        The lines, a comment first.
    """
    from satfmu.plant.ctree import to_st_params

    p = to_st_params(robot)
    n_j, n_f = len(robot.joints), len(robot.frames)
    lines = [f"/* robot {fg.c_string(robot.name)[1:-1]} (plant/robot.py; joint: parent, type, mode, mimic source,",
             " * multiplier, offset, origin R, p, axis, child body) */", "static const st_params ROBOT_PARAMS = {",
             f"    .n_joints = {n_j}, .n_frames = {n_f}, .base = {_c_value(p.base)},"]
    if n_j:
        lines += ["    .joint = {", *(f"        {_c_value(p.joint[k])}, /* {fg.c_string(j.name)[1:-1]} */"
                                     for k, j in enumerate(robot.joints)), "    },"]
    if n_f:
        lines += ["    .frame = {", *(f"        {_c_value(p.frame[f])}, /* {fg.c_string(fr.name)[1:-1]} */"
                                     for f, fr in enumerate(robot.frames)), "    },"]
    return lines + ["};"]


@_robot_doc
def robot_c_lines(robot, frame_vrs: list[tuple[int, int]]) -> list[str]:
    """The C lines of the robot compiled into its plant FMU: its ``st_params`` (:func:`st_params_lines`), the
    named frames' outputs and the torque joints' limits.

    Returns
    -------
    list of str
        The lines (for ``variables.h``), the torque joints' limits (``TORQUE_LIMITS_INIT``) last.
    """
    n_j, n_f = len(robot.joints), len(robot.frames)
    lines = ['#include "sattree.h" /* sized by the unity file\'s preamble (core_defines) */', "#define PLANT_CORE_SATTREE 1",
             "", *st_params_lines(robot)]
    rows = ", ".join(f"{{{n_j + 1 + f}, {r}, {e}}}" for f, (r, e) in enumerate(frame_vrs)) or "{0}"
    torque = [c for c, k in enumerate(robot.independent) if robot.joints[k].mode == "torque"]
    limits = ", ".join(f"{{{c}, VR_J{c}_TAU_MAX, VR_J{c}_TAU_APPLIED}}" for c in torque) or "{0}"
    return lines + ["", "/* the named frames' outputs: core frame index, vr of <frame>.r, of <frame>.euler */",
                    f"#define N_FRAME_OUTPUTS {n_f}", f"static const int FRAME_OUTPUTS[{max(n_f, 1)}][3] = {{{rows}}};",
                    "", "/* the torque joints' limits: coordinate, vr of <joint>.tau_max, of <joint>.tau_applied (a",
                    " * macro: the VR_ defines follow; core_sattree.h makes the table) */",
                    f"#define N_TORQUE_LIMITS {len(torque)}", f"#define TORQUE_LIMITS_INIT {{{limits}}}"]
