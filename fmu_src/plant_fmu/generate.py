"""Generate, from the variable table (:mod:`.variables`) and a parameter set,
the FMI 2.0 and FMI 3.0 modelDescription.xml of the CombinedSystem FMU and
the C header ``variables.h`` (value references, the variable table for the
generic FMI layer, start values, the state vector, the mapping of parameters
onto the core's ``sat_params`` and of the core's field names onto variable
names for error messages). The XML, the C variable table and the token are
written by :mod:`satfmu.fmu_src.fmu_generate` (shared with the native
controller FMU) from the rows :func:`described` makes of the table.

Everything is deterministic: the same table and parameters give the same
bytes (the instantiation token is a hash of the content), so builds are
idempotent.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fmu_generate as fg
from . import variables as vt

GENERATOR = "satfmu.fmu_src.plant_fmu.generate"
HEADER_NAME = "variables.h"


@dataclass(frozen=True)
class Scalar:
    """One scalar variable, as it appears in a modelDescription."""
    vr: int
    name: str
    group: vt.Group | None       # None for time
    index: tuple                 # 0-based position inside the group
    start: float | bool | None


def _starts(group: vt.Group, params) -> list:
    if group.start is None:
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
    params : Parameters
        The parameter set the start values come from.

    Returns
    -------
    list of Scalar
        The scalars, ``out[vr].vr == vr``.
    """
    vt.check_parameters(params)
    out = [Scalar(0, "time", None, (), None)]
    seen = {"time"}
    for group in vt.TABLE:
        for idx, name, start in zip(group.element_indices(), group.element_names(), _starts(group, params)):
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
    rows = []
    for s in scalars(params):
        g = s.group
        rows.append(repr((s.vr, s.name, s.start, None if g is None else (
            g.type, g.causality, g.variability, g.initial, g.unit, g.core, g.state, g.derivative_of))))
    return fg.instantiation_token(salt, [vt.MODEL_NAME, vt.DESCRIPTION, *rows])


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


def c_header(params, salt: bytes = b"") -> str:
    """The C header ``variables.h`` of the plant (CombinedSystem) FMU: value references, the
    variable table, start values, the state vector, the parameters' mapping onto the core, the
    instantiation token.

    Parameters
    ----------
    params : Parameters
        The parameter set the FMU is built for.
    salt : bytes
        The hash of the C sources the instantiation token starts from.

    Returns
    -------
    str
        The header's text.
    """
    sc = scalars(params)
    states, ders = _states_and_derivatives(sc)
    first = group_first_vr(sc)
    rows = described(sc)
    out = [f"/* Generated by {GENERATOR} from fmu_src/plant_fmu/variables.py and the parameter set.",
           " * Do not edit: change the variable table or the parameter file and rebuild. */",
           "#ifndef PLANT_VARIABLES_H", "#define PLANT_VARIABLES_H", "",
           "#include <stdbool.h>", "#include <string.h>", "", '#include "satdyn.h"', "",
           f'#define MODEL_IDENTIFIER "{vt.MODEL_NAME}"',
           f'#define INSTANTIATION_TOKEN "{instantiation_token(params, salt)}"',
           f"#define N_VARIABLES {len(sc)}", f"#define NX {len(states)}", "", "#define VR_TIME 0"]
    for g in vt.TABLE:
        out.append(f"#define VR_{g.c} {first[g.c]}")
        out.append(f"#define N_{g.c} {g.size}")
    out += ["", *fg.c_variable_table(rows), "", "/* start values (0 where the variable has none) */",
            *fg.c_start_float64(rows), *fg.c_start_sparse(rows, "Boolean"),
            *fg.c_start_sparse(rows, "Int32")]
    out += ["", "/* the continuous state vector: value references of states and derivatives */",
            "static const ValueReference STATE_VRS[NX] = {" + ", ".join(str(s.vr) for s in states) + "};",
            "static const ValueReference DERIVATIVE_VRS[NX] = {" + ", ".join(str(s.vr) for s in ders) + "};",
            "static const double STATE_NOMINALS[NX] = {"
            + ", ".join(fg.format_real(s.group.nominal or 1.0) for s in states) + "};", "",
            "/* the parameters of the dynamics core, from the values indexed by value reference */",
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
    out += ["};", f"#define N_CORE_FIELD_NAMES {len(pairs)}", "", "#endif", ""]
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


def _model(params, salt: bytes) -> fg.Model:
    return fg.Model(vt.MODEL_NAME, vt.MODEL_NAME, vt.DESCRIPTION, instantiation_token(params, salt), GENERATOR,
                    {name: (u.base, u.display) for name, u in vt.UNITS.items()},
                    stop_time=params.mission.tf, step_size=params.controller.control_period)


def model_description_fmi2(params, source_files: list[str], salt: bytes = b"") -> str:
    """The FMI 2.0 modelDescription.xml of the plant (CombinedSystem) FMU.

    Parameters
    ----------
    params : Parameters
        The parameter set the FMU is built for.
    source_files : list of str
        The C files the SourceFiles elements list.
    salt : bytes
        The hash of the C sources the instantiation token starts from.

    Returns
    -------
    str
        The XML text.
    """
    sc = scalars(params)
    _states_and_derivatives(sc)
    return fg.model_description_fmi2(_model(params, salt), described(sc), source_files)


def model_description_fmi3(params, salt: bytes = b"") -> str:
    """The FMI 3.0 modelDescription.xml of the plant (CombinedSystem) FMU.

    Parameters
    ----------
    params : Parameters
        The parameter set the FMU is built for.
    salt : bytes
        The hash of the C sources the instantiation token starts from.

    Returns
    -------
    str
        The XML text.
    """
    sc = scalars(params)
    _states_and_derivatives(sc)
    return fg.model_description_fmi3(_model(params, salt), described(sc))
