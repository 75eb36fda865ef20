"""The variable table, modelDescription.xml and C header ``variables.h`` of the tree controller FMU of a robot.

The FMU is the FF+PD base controller of ``fmu_src/core/treectl.h`` with the robot (its ``st_params``,
written as the plant FMU writes it, :func:`satfmu.fmu_src.plant_fmu.tree.st_params_lines`), its actuators
and the joint trajectory compiled in as constants; the gains, the limiter and the desired base pose are
parameters. Its names are the plant FMU's (:func:`satfmu.fmu_src.plant_fmu.tree.element_names`), so the pair
connects name to name:

==================================  ===================================================================
``base.r``, ``base.euler``,         inputs: the plant's base state (origin of the root link frame)
``base.v``, ``base.w``
``wheel.ok[k]``                     inputs: the plant's wheel flags (start 1: working); the wheel torque goes
                                    to the working wheels only
``<joint>.q``, ``<joint>.qd``       inputs for a torque joint (the plant's states); outputs (the command,
                                    with ``<joint>.qdd``) for a prescribed joint
``<joint>.tau``                     output for a torque joint: the servo torque
``thruster.F[i]``, ``wheel.tau[k]`` outputs: the allocation
``cmd.F``, ``cmd.T``, ``ff.F``,     outputs: the commanded wrench and the limited feedforward (inertial,
``ff.T``                            moments about the base frame origin)
==================================  ===================================================================

Deterministic: the same robot, actuators, trajectory and settings give the same bytes.
"""
from __future__ import annotations

from ...controller.tree_controller import ARGUMENTS, fill_structs, struct_types
from ...docstrings import parameters_from
from ...errors import BuildError
from .. import fmu_generate as fg
from ..controller_c_fmu.generate import struct_fields
from ..plant_fmu.tree import element_names, fmi_name, st_params_lines
from ..units import unit_exponents

GENERATOR = "satfmu.fmu_src.tree_controller_fmu.generate"
HEADER_NAME = "variables.h"
#: the controller's own prefixes: no joint may take one
RESERVED = ("time", "base", "thruster", "wheel", "cmd", "ff", "gain", "method", "base_des", "sample")
_AXES = (1, 2, 3)
_doc = parameters_from(ARGUMENTS)


class TreeControllerBuildError(BuildError):
    """A robot, actuators or trajectory the tree controller FMU cannot be built for (names the item)."""


def model_name(robot) -> str:
    """The controller FMU's model name and identifier: ``<robot>_controller``.

    Parameters
    ----------
    robot : Robot
        The robot.

    Returns
    -------
    str
        The name.
    """
    return f"{fmi_name(robot.name)}_controller"


def _vec(out: list, name: str, causality: str, description: str, unit: str, start=None) -> None:
    for i in _AXES:
        out.append((f"{name}[{i}]", "Float64", causality, description, unit,
                    None if start is None else float(start[i - 1])))


@_doc
def table(robot, actuators, settings) -> list[fg.Variable]:
    """Every variable in value-reference order (time first) and what each is in C.

    Returns
    -------
    list of fmu_generate.Variable
        The rows.

    Raises
    ------
    TreeControllerBuildError
        When a joint's name is one of the controller's prefixes.
    """
    prefixes, _ = element_names(robot)
    for prefix in prefixes:
        if prefix in RESERVED:
            raise TreeControllerBuildError(f"robot {robot.name!r}: joint {prefix!r} would name variables {prefix}.*, "
                                           f"which the controller's own variables use (reserved: {', '.join(RESERVED)})")
    modes = [robot.joints[k].mode for k in robot.independent]
    rows: list[tuple] = []
    for name, what, unit in (("base.r", "base frame origin position", "m"),
                             ("base.euler", "base attitude, X-Y-Z Euler angles", "rad"),
                             ("base.v", "base frame origin velocity", "m/s"), ("base.w", "base angular velocity", "rad/s")):
        _vec(rows, name, "input", f"measured {what}, inertial frame (the plant's output)", unit, (0.0, 0.0, 0.0))
    rows += [(f"wheel.ok[{k + 1}]", "Float64", "input", "reaction wheel k works (>= 0.5) or has failed, from the "
              "plant: a failed wheel gets no torque, the others take it by minimum norm", None, 1.0)
             for k in range(len(actuators.wheels))]
    lin = lambda c: robot.joints[robot.independent[c]].type == "prismatic"  # noqa: E731
    for c, (p, mode) in enumerate(zip(prefixes, modes)):
        if mode == "torque":
            rows += [(f"{p}.q", "Float64", "input", "measured position of a torque joint", "m" if lin(c) else "rad", 0.0),
                     (f"{p}.qd", "Float64", "input", "measured rate of a torque joint", "m/s" if lin(c) else "rad/s",
                      0.0)]
    for c, (p, mode) in enumerate(zip(prefixes, modes)):
        if mode == "prescribed":
            rows += [(f"{p}.q", "Float64", "output", "commanded position", "m" if lin(c) else "rad", None),
                     (f"{p}.qd", "Float64", "output", "commanded rate", "m/s" if lin(c) else "rad/s", None),
                     (f"{p}.qdd", "Float64", "output", "commanded acceleration", "m/s2" if lin(c) else "rad/s2", None)]
        else:
            rows.append((f"{p}.tau", "Float64", "output", "servo force of a torque joint, kp (q_cmd - q) + kd "
                         "(qd_cmd - qd)", "N" if lin(c) else "N.m", None))
    rows += [(f"thruster.F[{i + 1}]", "Float64", "output", "commanded thrust (non-negative least squares)", "N", None)
             for i in range(len(actuators.thrusters))]
    rows += [(f"wheel.tau[{k + 1}]", "Float64", "output", "commanded wheel motor torque (minimum norm)", "N.m", None)
             for k in range(len(actuators.wheels))]
    _vec(rows, "cmd.F", "output", "commanded force, inertial frame", "N")
    _vec(rows, "cmd.T", "output", "commanded torque about the base frame origin, inertial frame", "N.m")
    _vec(rows, "ff.F", "output", "feedforward force after the limiter, inertial frame", "N")
    _vec(rows, "ff.T", "output", "feedforward torque after the limiter, inertial frame", "N.m")
    s = settings
    rows += [("method", "Int32", "parameter", "control law: 1 FF+PD, 2 PD", None, int(s.method)),
             ("gain.pos.kp_bar", "Float64", "parameter", "Kp_p = m_b kp_bar (m_b: link 0's mass)", "1/s2", s.kp_bar_p),
             ("gain.pos.kd_bar", "Float64", "parameter", "Kd_p = m_b kd_bar", "1/s", s.kd_bar_p),
             ("gain.att.kp_bar", "Float64", "parameter", "Kp_o = kp_bar J_b (J_b: link 0's inertia)", "1/s2", s.kp_bar_o),
             ("gain.att.kd_bar", "Float64", "parameter", "Kd_o = kd_bar J_b", "1/s", s.kd_bar_o),
             ("ff.limit_F", "Float64", "parameter", "feedforward force limit per component", "N", s.ff_limit_F),
             ("ff.limit_T", "Float64", "parameter", "feedforward torque limit per component", "N.m", s.ff_limit_T),
             ("sample.period", "Float64", "parameter", "control period: the law is sampled at start + k period and "
              "its outputs held in between (0: at every step)", "s", 0.0)]
    _vec(rows, "base_des.r", "parameter", "desired base frame origin, inertial frame", "m", s.base_des_r)
    _vec(rows, "base_des.euler", "parameter", "desired base attitude, X-Y-Z Euler angles", "rad", s.base_des_euler)
    for c, (p, mode) in enumerate(zip(prefixes, modes)):
        if mode == "torque":
            force = "N" if lin(c) else "N.m"
            rows += [(f"{p}.kp", "Float64", "parameter", "servo stiffness", f"{force}/{'m' if lin(c) else 'rad'}",
                      float(s.kp_joint[c])),
                     (f"{p}.kd", "Float64", "parameter", "servo damping", None, float(s.kd_joint[c]))]
    out = [fg.time_variable()]
    for name, type_, causality, description, unit, start in rows:
        unit = unit if unit in ("m", "rad", "m/s", "rad/s", "m/s2", "rad/s2", "N", "N.m", "1/s", "1/s2", "s") else None
        variability = {"parameter": "fixed", "input": "continuous", "output": "discrete"}[causality]
        out.append(fg.Variable(len(out), name, type_, causality, variability, description, start=start, unit=unit))
    fg.check_variables(out)
    return out


def _index(rows, name: str) -> int:
    return next(v.vr for v in rows if v.name == name)


def _constants(robot, actuators, trajectory, settings, rows, salt: bytes) -> tuple[list[str], object, object, str]:
    """The header's constants: the robot's ``st_params`` lines, the actuator and trajectory structs, and the
    instantiation token of them, the variables and the sources."""
    structs = struct_types(*capacities(robot, actuators, trajectory))
    _, act, tr, _ = fill_structs(robot, actuators, trajectory, settings, structs)
    robot_lines = st_params_lines(robot)
    token = fg.instantiation_token(salt, [model_name(robot), *map(repr, rows), *robot_lines,
                                          repr(struct_fields(act)), repr(struct_fields(tr))])
    return robot_lines, act, tr, token


@_doc
def c_header(robot, actuators, trajectory, settings, salt: bytes = b"") -> str:
    """The C header ``variables.h``: the table, start values, the constants and the value mappings.

    Parameters
    ----------
    salt : bytes
        The hash of the C sources (part of the token).

    Returns
    -------
    str
        The header's text.
    """
    rows = table(robot, actuators, settings)
    prefixes, _ = element_names(robot)
    modes = [robot.joints[k].mode for k in robot.independent]
    robot_lines, act, tr, token = _constants(robot, actuators, trajectory, settings, rows, salt)
    vr = lambda name: _index(rows, name)  # noqa: E731
    out = [*fg.c_header_head(f"/* Generated by {GENERATOR}. Do not edit: rebuild from the robot, actuators and "
                             "trajectory. */", "TREE_CONTROLLER_VARIABLES_H",
                             ["#include <stdint.h>", "#include <string.h>", "", '#include "treectl.h"'],
                             model_name(robot), token, len(rows)),
           f"#define VR_BASE {vr('base.r[1]')}  /* x[12]: r, euler, v, w */",
           f"#define VR_PERIOD {vr('sample.period')}", "",
           *fg.c_variable_table(rows), "", *fg.c_start_float64(rows), *fg.c_start_sparse(rows, "Int32"), "",
           *robot_lines, "", "static const tc_actuators ACTUATORS = {"]
    out += [f"    .{p} = {x if isinstance(x, int) else fg.format_real(x)}," for p, x in struct_fields(act)]
    out += ["};", "", "static const tc_trajectory TRAJECTORY = {"]
    out += [f"    .{p} = {x if isinstance(x, int) else fg.format_real(x)}," for p, x in struct_fields(tr) if x != 0]
    out += ["};", "", "static void settings_from_values(tc_settings *s, const double *real, const int32_t *int32) {",
            "    memset(s, 0, sizeof *s);", f"    s->method = int32[{vr('method')}];"]
    for field, name in (("kp_bar_p", "gain.pos.kp_bar"), ("kd_bar_p", "gain.pos.kd_bar"), ("kp_bar_o", "gain.att.kp_bar"),
                        ("kd_bar_o", "gain.att.kd_bar"), ("ff_limit_F", "ff.limit_F"), ("ff_limit_T", "ff.limit_T")):
        out.append(f"    s->{field} = real[{vr(name)}];")
    for i in range(3):
        out += [f"    s->base_des_r[{i}] = real[{vr(f'base_des.r[{i + 1}]')}];",
                f"    s->base_des_euler[{i}] = real[{vr(f'base_des.euler[{i + 1}]')}];"]
    meas, outs = [], []
    for c, (p, mode) in enumerate(zip(prefixes, modes)):
        if mode == "torque":
            out += [f"    s->kp_joint[{c}] = real[{vr(p + '.kp')}];", f"    s->kd_joint[{c}] = real[{vr(p + '.kd')}];"]
            meas += [f"    q[{c}] = real[{vr(p + '.q')}];", f"    qd[{c}] = real[{vr(p + '.qd')}];"]
            outs.append(f"    real[{vr(p + '.tau')}] = o->tau[{c}];")
        else:
            outs += [f"    real[{vr(p + '.' + k)}] = o->{k}[{c}];" for k in ("q", "qd", "qdd")]
    outs += [f"    real[{vr(f'thruster.F[{i + 1}]')}] = o->thrust[{i}];" for i in range(len(actuators.thrusters))]
    outs += [f"    real[{vr(f'wheel.tau[{k + 1}]')}] = o->wheel_tau[{k}];" for k in range(len(actuators.wheels))]
    for name, field, off in (("cmd.F", "cmd", 0), ("cmd.T", "cmd", 3), ("ff.F", "ff", 0), ("ff.T", "ff", 3)):
        outs += [f"    real[{vr(f'{name}[{i + 1}]')}] = o->{field}[{off + i}];" for i in range(3)]
    flags = [f"    ok[{k}] = real[{vr(f'wheel.ok[{k + 1}]')}];" for k in range(len(actuators.wheels))]
    out += ["}", "", "/* the plant's wheel flags (tc_step's wheel_ok) */",
            "static void wheel_ok_from_values(const double *real, double *ok) {",
            *(flags or ["    (void)real; (void)ok;"]), "}", "",
            "/* the measured coordinates of the torque joints (the others' are not read) */",
            "static void measured_from_values(const double *real, double *q, double *qd) {",
            f"    (void)real; memset(q, 0, {max(robot.n_q, 1)} * sizeof(double)); "
            f"memset(qd, 0, {max(robot.n_q, 1)} * sizeof(double));", *meas, "}", "",
            "static void values_from_outputs(double *real, const tc_outputs *o) {", *outs, "}", "", "#endif", ""]
    return "\n".join(out)


@_doc
def capacities(robot, actuators, trajectory) -> tuple[int, int, int, int]:
    """The exact capacities of a controller FMU's structs.

    Returns
    -------
    tuple of int
        (TC_MAX_KNOTS, TC_MAX_THR, TC_MAX_WHEEL, TC_MAX_Q = ST_MAX_JOINTS), each at least 1.
    """
    knots = len(trajectory.t) if trajectory.kind == "table" else 1
    return (max(knots, 2), max(len(actuators.thrusters), 1), max(len(actuators.wheels), 1), max(len(robot.joints), 1))


@_doc
def preamble(robot, actuators, trajectory) -> list[str]:
    """The unity file's first lines: the cores static, their capacities exact.

    Returns
    -------
    list of str
        ``#define`` lines.
    """
    knots, thr, wheel, joints = capacities(robot, actuators, trajectory)
    return ["#define SATTREE_STATIC", "#define TREECTL_STATIC", f"#define ST_MAX_JOINTS {joints}",
            f"#define ST_MAX_FRAMES {max(len(robot.frames), 1)}", "#define ST_MAX_TORQUE 1",
            f"#define TC_MAX_KNOTS {knots}", f"#define TC_MAX_THR {thr}", f"#define TC_MAX_WHEEL {wheel}"]


def stop_time(trajectory) -> float:
    """The default experiment's stop time of a robot's controller FMUs and package: a second past the joint
    trajectory's end, at least 1 s.

    Parameters
    ----------
    trajectory : Trajectory
        The joint command.

    Returns
    -------
    float
        The stop time (s).
    """
    return max(trajectory.end_time + 1.0, 1.0)


def _model(robot, trajectory, rows, token: str) -> fg.Model:
    desc = (f"FF+PD base-stabilisation controller of the free-floating tree robot {robot.name} "
            "(docs/reference-model.md §8 with the robot's own model; fmu_src/core/treectl.h): the joint "
            f"{trajectory.kind} compiled in, its feedforward from the general tree core at zero base acceleration, "
            "torque-joint servos, thruster (non-negative least squares) and wheel (minimum norm over the working "
            "wheels, wheel.ok) allocation. "
            "doStep(t, h) computes the outputs from the inputs at t and holds them over the step.")
    units = {name: (base, {}) for name, base in unit_exponents(v.unit for v in rows).items()}
    return fg.Model(model_name(robot), model_name(robot), desc, token, GENERATOR, units,
                    stop_time=stop_time(trajectory), step_size=0.01, model_exchange=False)


@_doc
def model_description(robot, actuators, trajectory, settings, fmi_version: int, source_files: list[str],
                      salt: bytes = b"") -> str:
    """The FMI 2.0 or 3.0 modelDescription.xml.

    Parameters
    ----------
    fmi_version : int
        2 or 3.
    source_files : list of str
        The C files FMI 2's SourceFiles lists.
    salt : bytes
        The hash of the C sources.

    Returns
    -------
    str
        The XML text.
    """
    rows = table(robot, actuators, settings)
    token = _constants(robot, actuators, trajectory, settings, rows, salt)[3]
    model = _model(robot, trajectory, rows, token)
    return fg.model_description(model, rows, fmi_version, source_files)
