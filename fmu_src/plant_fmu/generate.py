"""Generate, from a plant's variable table and the values its start values are read from, the FMI 2.0
and FMI 3.0 modelDescription.xml of a plant FMU and the C header ``variables.h`` (value references,
the variable table for the generic FMI layer, start values, the state vector, the joint coordinates'
variables, and what the dynamics core needs). The XML, the C variable table and the token are written
by :mod:`satfmu.fmu_src.fmu_generate` (shared with the native controller FMU) from the rows
:func:`described` makes of the table.

A plant is a :class:`PlantSpec`: the CombinedSystem plant (:func:`reference_spec`: the table of
:mod:`.variables` and a parameter set, whose parameters map onto the reference's ``sat_params``, which
the FMU turns into the general core's tree when they are set, ``fmu_src/core/sattree_reference.h``) or
the plant of any tree robot (:func:`satfmu.fmu_src.plant_fmu.build.tree_spec`: the table of :mod:`.tree`,
the robot compiled in); both run on the general core ``sattree``. Every function that
takes ``params`` takes either a parameter set (the CombinedSystem plant) or a :class:`PlantSpec`.

Everything is deterministic: the same table and parameters give the same
bytes (the instantiation token is a hash of the content), so builds are
idempotent.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...docstrings import parameters_from
from .. import fmu_generate as fg
from . import variables as vt

GENERATOR = "satfmu.fmu_src.plant_fmu.generate"
HEADER_NAME = "variables.h"
#: the arguments of the generators, described once
GENERATOR_ARGUMENTS = {"params": ("Parameters or PlantSpec",
                                  "The parameter set the CombinedSystem FMU is built for, or a plant."),
                       **fg.GENERATOR_ARGUMENTS}


@dataclass(frozen=True)
class PlantSpec:
    """What a plant FMU is generated from.

    Parameters
    ----------
    name, description : str
        The model name (and identifier), and the modelDescription's description.
    table : tuple of Group
        The variable table, in value-reference order.
    source : object
        What the groups' ``start`` functions read (a parameter set, a :class:`~.tree.TreeSource`).
    stop_time, step_size : float
        The DefaultExperiment.
    robot : Robot or None
        The robot compiled in (the tree core), None for the CombinedSystem plant (the reference core).
    """
    name: str
    description: str
    table: tuple
    source: Any
    stop_time: float
    step_size: float
    robot: Any = None


def reference_spec(params) -> PlantSpec:
    """The CombinedSystem plant of a parameter set.

    Parameters
    ----------
    params : Parameters
        The parameter set (checked against the reference core's structure).

    Returns
    -------
    PlantSpec
        The table of :mod:`.variables` with start values from `params`.
    """
    vt.check_parameters(params)
    return PlantSpec(vt.MODEL_NAME, vt.DESCRIPTION, tuple(vt.TABLE), params, params.mission.tf,
                     params.controller.control_period)


def as_spec(params) -> PlantSpec:
    """A :class:`PlantSpec` as it is, a parameter set as its CombinedSystem plant (:func:`reference_spec`).

    Parameters
    ----------
    params : PlantSpec or Parameters
        The plant.

    Returns
    -------
    PlantSpec
        The plant's spec.
    """
    return params if isinstance(params, PlantSpec) else reference_spec(params)


@dataclass(frozen=True)
class Scalar:
    """One scalar variable, as it appears in a modelDescription."""
    vr: int
    name: str
    group: vt.Group | None       # None for time
    index: tuple                 # 0-based position inside the group
    start: float | bool | None


def _starts(group: vt.Group, params) -> list:
    if group.start is None or group.size == 0:
        return [None] * group.size
    value = group.start(params)
    if group.type == "Boolean":
        return [bool(value)]
    if group.type == "Int32":
        return [int(value)]
    arr = np.asarray(value, dtype=float)
    if arr.shape != group.shape:
        raise ValueError(f"{group.name}: start values of shape {arr.shape}, the group has shape {group.shape}")  # internal
    return [float(x) for x in arr.reshape(-1)]


def scalars(params) -> list[Scalar]:
    """Every scalar variable in value-reference order (vr 0 = time).

    Parameters
    ----------
    params : Parameters or PlantSpec
        The parameter set the start values come from (the CombinedSystem plant), or a plant.

    Returns
    -------
    list of Scalar
        The scalars, ``out[vr].vr == vr``.
    """
    spec = as_spec(params)
    out = [Scalar(0, "time", None, (), None)]
    seen = {"time"}
    for group in spec.table:
        for idx, name, start in zip(group.element_indices(), group.element_names(), _starts(group, spec.source)):
            if name in seen:
                raise ValueError(f"variable name {name} is defined twice")  # internal
            seen.add(name)
            out.append(Scalar(len(out), name, group, idx, start))
    return out


def group_first_vr(scalars_: list[Scalar]) -> dict[str, int]:
    first = {}
    for s in scalars_:
        if s.group is not None and s.group.c not in first:
            first[s.group.c] = s.vr
    return first


def _states_and_derivatives(scalars_: list[Scalar]) -> tuple[list[Scalar], list[Scalar]]:
    states = [s for s in scalars_ if s.group is not None and s.group.state]
    by_state = {(s.group.c, s.index): s for s in states}
    der_of = {}
    for s in scalars_:
        if s.group is not None and s.group.derivative_of:
            key = (s.group.derivative_of, s.index)
            if key not in by_state:
                raise ValueError(f"{s.name}: derivative of an unknown state {key}")  # internal
            der_of[key] = s
    missing = [s.name for s in states if (s.group.c, s.index) not in der_of]
    if missing:
        raise ValueError(f"states without a derivative: {missing}")  # internal
    return states, [der_of[(s.group.c, s.index)] for s in states]


def instantiation_token(params, salt: bytes = b"") -> str:
    """A GUID derived from everything the binary and the modelDescription share; `salt` adds the C
    sources, so that a changed model or core (a different FMU state layout) gets a new token."""
    spec = as_spec(params)
    rows = []
    for s in scalars(spec):
        g = s.group
        rows.append(repr((s.vr, s.name, s.start, None if g is None else (
            g.type, g.causality, g.variability, g.initial, g.unit, g.core, g.state, g.derivative_of))))
    extra = [] if spec.robot is None else robot_c_lines(spec, scalars(spec))
    return fg.instantiation_token(salt, [spec.name, spec.description, *rows, *extra])


def described(sc: list[Scalar]) -> list[fg.Variable]:
    """The scalars as rows of the shared generator (time, vr 0, first)."""
    states = {(s.group.c, s.index): s.vr for s in sc if s.group is not None and s.group.state}
    out = []
    for s in sc:
        g = s.group
        if g is None:
            out.append(fg.time_variable())
            continue
        deps = _dependencies(s, sc)
        out.append(fg.Variable(
            s.vr, s.name, g.type, g.causality, g.variability, g.description, g.initial, s.start, g.unit,
            g.display_unit, g.nominal, derivative=states[(g.derivative_of, s.index)] if g.derivative_of else None,
            dependencies=None if deps is None else tuple(d.vr for d in deps)))
    return out


# ----------------------------------------------------------------------------
# the C header
# ----------------------------------------------------------------------------

def _core_targets(group: vt.Group, idx: tuple) -> list[str]:
    """The sat_params lvalues one scalar fills."""
    if group.is_inertia:
        lead, comp = idx[:-1], vt.INERTIA[idx[-1]]
        field = group.core.format(*lead)
        i, j = vt.INERTIA_COMPONENTS[comp]
        cells = {3 * i + j, 3 * j + i}
        return [f"{field}[{k}]" for k in sorted(cells)]
    return [group.core.format(*idx)]


def _core_names(scalars_: list[Scalar]) -> list[tuple[str, str]]:
    """(core field as the core names it in messages, variable name) pairs."""
    pairs = []
    seen = set()
    for s in scalars_:
        g = s.group
        if g is None or g.core is None:
            continue
        if g.is_inertia:
            lead = s.index[:-1]
            core = g.core.format(*lead)
            labels = [g.dims[k][i] for k, i in enumerate(lead)]
            name = g.name.rsplit(".", 1)[0].format(*labels)
            if core not in seen:
                seen.add(core)
                pairs.append((core, f"{name}.{{{','.join(vt.INERTIA)}}}"))
        else:
            core = g.core.format(*s.index)
            if core not in seen:
                seen.add(core)
                pairs.append((core, s.name))
    return pairs


def _coordinates(sc: list[Scalar]) -> list[str]:
    """The joint coordinates' variables: per coordinate the vr of each role (q, qd, u, q0, qd0; 0 where it has
    none) and of the derivatives of a torque joint's states, and the range of the prescribed joints' inputs."""
    roles: dict[str, dict[int, int]] = {r: {} for r in ("q", "qd", "u", "q0", "qd0")}
    der_of = {(s.group.derivative_of, s.index): s.vr for s in sc if s.group is not None and s.group.derivative_of}
    torque, der_q, der_qd = set(), {}, {}
    for s in sc:
        g = s.group
        if g is None or g.coord is None:
            continue
        role, first = g.coord
        c = first + (int(np.ravel_multi_index(s.index, g.shape)) if g.dims else 0)
        roles[role][c] = s.vr
        if g.state:   # a torque joint's q or qd
            torque.add(c)
            (der_q if role == "q" else der_qd)[c] = der_of[(g.c, s.index)]
    n = len(roles["q"])
    inputs = sorted(vr for role in ("q", "qd", "u") for c, vr in roles[role].items() if c not in torque)
    if inputs and inputs != list(range(inputs[0], inputs[-1] + 1)):
        raise ValueError("the prescribed joints' inputs must have consecutive value references")  # internal
    size = max(n, 1)

    def array(ctype, name, values):
        return f"static const {ctype} {name}[N_COORDS_ALLOC] = {{" + (", ".join(values) or "0") + "};"

    return ["/* the joint coordinates: per coordinate the value reference of its position, rate and input (the",
            " * acceleration of a prescribed joint, the generalized force of a torque joint); of a torque joint",
            " * also its derivatives and start values (0: none); the prescribed joints' inputs are the value",
            " * references JOINT_INPUT_FIRST .. JOINT_INPUT_END - 1 */",
            f"#define N_COORDS {n}", f"#define N_COORDS_ALLOC {size}",
            f"#define JOINT_INPUT_FIRST {inputs[0] if inputs else 0}",
            f"#define JOINT_INPUT_END {inputs[-1] + 1 if inputs else 0}",
            *(array("ValueReference", f"COORD_{r.upper()}", [str(roles[r].get(c, 0)) for c in range(n)])
              for r in ("q", "qd", "u", "q0", "qd0")),
            array("ValueReference", "COORD_DER_Q", [str(der_q.get(c, 0)) for c in range(n)]),
            array("ValueReference", "COORD_DER_QD", [str(der_qd.get(c, 0)) for c in range(n)]),
            array("bool", "COORD_TORQUE", ["true" if c in torque else "false" for c in range(n)])]


def _reference_core_lines(sc: list[Scalar]) -> list[str]:
    """The reference core's part of variables.h: its parameters from the variables, its field names."""
    out = ["/* the parameters of the dynamics core, from the values indexed by value reference */",
           "static void core_params_from_values(sat_params *p, const double v[N_VARIABLES]) {",
           "    memset(p, 0, sizeof *p);"]
    for s in sc:
        if s.group is not None and s.group.core is not None:
            out.append("    " + " = ".join(f"p->{t}" for t in _core_targets(s.group, s.index)) + f" = v[{s.vr}];")
    out += ["}", "", "/* the core's field names (in its messages) -> variable names */",
            "static const char *const CORE_FIELD_NAMES[][2] = {"]
    pairs = _core_names(sc)
    for core, name in pairs:
        out.append(f"    {{{fg.c_string(core)}, {fg.c_string(name)}}},")
    return out + ["};", f"#define N_CORE_FIELD_NAMES {len(pairs)}"]


def robot_c_lines(spec: PlantSpec, sc: list[Scalar]) -> list[str]:
    """The tree core's part of variables.h: the robot compiled in (:func:`.tree.robot_c_lines`).

    Parameters
    ----------
    spec : PlantSpec
        A plant with a robot.
    sc : list of Scalar
        Its scalars.

    Returns
    -------
    list of str
        The C lines.
    """
    from .tree import robot_c_lines as lines

    first = group_first_vr(sc)
    frames = [(first[f"FRAME{f}_R"], first[f"FRAME{f}_EULER"]) for f in range(len(spec.robot.frames))]
    return lines(spec.robot, frames)


@parameters_from(GENERATOR_ARGUMENTS, returns=("str", "The header's text."))
def c_header(params, salt: bytes = b"") -> str:
    """The C header ``variables.h`` of a plant FMU: value references, the variable table, start values,
    the state vector, the joint coordinates' variables, the core's part (the CombinedSystem plant: the
    parameters' mapping onto the reference core; a tree plant: the robot), the instantiation token.
    """
    spec = as_spec(params)
    sc = scalars(spec)
    states, ders = _states_and_derivatives(sc)
    first = group_first_vr(sc)
    rows = described(sc)
    core = ['#include "sattree_reference.h" /* sized by the unity file\'s preamble */'] if spec.robot is None \
        else robot_c_lines(spec, sc)
    comment = (f"/* Generated by {GENERATOR} from the plant's variable table and its start values.\n"
               " * Do not edit: change the variable table or the parameter file and rebuild. */")
    out = [*fg.c_header_head(comment, "PLANT_VARIABLES_H", ["#include <stdbool.h>", "#include <string.h>", "", *core],
                             spec.name, instantiation_token(spec, salt), len(sc)),
           f"#define NX {len(states)}", "", "#define VR_TIME 0"]
    for g in spec.table:
        out.append(f"#define VR_{g.c} {first.get(g.c, 0)}")
        out.append(f"#define N_{g.c} {g.size}")
    out += ["", *fg.c_variable_table(rows), "", "/* start values (0 where the variable has none) */",
            *fg.c_start_float64(rows), *fg.c_start_sparse(rows, "Boolean"),
            *fg.c_start_sparse(rows, "Int32")]
    out += ["", "/* the continuous state vector: value references of states and derivatives */",
            "static const ValueReference STATE_VRS[NX] = {" + ", ".join(str(s.vr) for s in states) + "};",
            "static const ValueReference DERIVATIVE_VRS[NX] = {" + ", ".join(str(s.vr) for s in ders) + "};",
            "static const double STATE_NOMINALS[NX] = {"
            + ", ".join(fg.format_real(s.group.nominal or 1.0) for s in states) + "};", "",
            *_coordinates(sc), ""]
    if spec.robot is None:
        out += _reference_core_lines(sc)
    out += ["", "#endif", ""]
    return "\n".join(out)


# ----------------------------------------------------------------------------
# modelDescription.xml
# ----------------------------------------------------------------------------

def _dependencies(s: Scalar, sc: list[Scalar]) -> list[Scalar] | None:
    """The knowns an output depends on (None: not declared, i.e. possibly every one)."""
    g = s.group
    if g is None or g.depends is None:
        return None
    if g.depends == "self":
        return [s]
    if g.depends == "none":
        return []
    return [x for x in sc if x.group is not None and x.group.c == g.depends]


@parameters_from(GENERATOR_ARGUMENTS, returns=("str", "The XML text."))
def model_description(params, fmi_version: int, source_files=(), salt: bytes = b"") -> str:
    """The FMI 2.0 or 3.0 modelDescription.xml of a plant FMU."""
    spec = as_spec(params)
    sc = scalars(spec)
    _states_and_derivatives(sc)
    model = fg.Model(spec.name, spec.name, spec.description, instantiation_token(spec, salt), GENERATOR,
                     {name: (u.base, u.display) for name, u in vt.UNITS.items()},
                     stop_time=spec.stop_time, step_size=spec.step_size)
    return fg.model_description(model, described(sc), fmi_version, source_files)
