"""Generate the FMI 2.0 and FMI 3.0 modelDescription.xml of the native BaseControllerC FMU and its
C header ``variables.h`` from the controller's one variable table,
:mod:`satfmu.fmu_src.controller_fmu.variables` (the pythonfmu FMUs' table: same names, causalities,
types, units, descriptions and start values, so either FMU drops into the same SSP), and a
parameter set.

The header holds the value references, the variable table of the generic FMI layer, the start
values, and what connects the FMU's values to the C controller (``satctl.h``):

* ``settings_from_values``: every parameter into its ``satctl_settings`` field. Where each one goes
  is taken from the ctypes binding both controller FMUs share
  (:func:`satfmu.controller.ccontroller.settings_struct`): each parameter is passed through it with
  a marker value and found in the struct, so the native FMU maps every parameter as the binding
  does, and a field of the struct no parameter reaches is an error;
* ``values_from_outputs``: every output from its ``satctl_outputs`` element (found the same way
  through :class:`~satfmu.controller.ccontroller.NativeOutputs`);
* ``ROBOT``: the ``satctl_robot`` of the parameter set, a constant written from
  :func:`~satfmu.controller.ccontroller.robot_struct` (itself on ``plant.cdynamics.param_fields``).

The XML, the C variable table and the token are :mod:`satfmu.fmu_src.fmu_generate` (shared with the
plant FMU). Deterministic: the same table and parameters give the same bytes.
"""
from __future__ import annotations

import ctypes
from dataclasses import fields, replace

import numpy as np

from ...errors import BuildError
from ...controller import ccontroller
from ...controller.settings import ControllerSettings
from ...docstrings import parameters_from
from .. import fmu_generate as fg
from ..controller_fmu.variables import UNITS, VARIABILITY, VARIABLES, input_starts

GENERATOR = "satfmu.fmu_src.controller_c_fmu.generate"
HEADER_NAME = "variables.h"
MODEL_NAME = "BaseControllerC"
DESCRIPTION = ("Base pose controller of the dual-arm space robot transposing a captured satellite "
               "(Hu et al., Sensors 2026), native C (satctl, libc and libm only): quintic mission planning "
               "and inverse kinematics of both arms at initialisation, FF+PD / PD / Backstepping, thruster "
               "and reaction-wheel allocation, measurement noise, bias and delay. doStep(t, h) computes the "
               "outputs for [t, t+h] from the inputs at t and holds them. The same variables as the "
               "pythonfmu BaseController FMU.")

#: the table's types -> the shared generator's
_TYPES = {"Real": "Float64", "Integer": "Int32"}


class GenerateError(BuildError, ValueError):
    """The variable table, the parameter set or the binding cannot make this FMU."""


def check_parameters(params) -> None:
    """The parameter set must fit satctl's fixed sizes (robot_struct checks the counts)."""
    try:
        ccontroller.robot_struct(params)
    except ValueError as exc:   # ParameterError, SettingsError
        raise GenerateError(f"the native controller FMU cannot be built for this parameter set: {exc}") from exc


def start_values(params) -> list:
    """The start value of each table variable (None for outputs): parameters from
    ControllerSettings.from_parameters, inputs from the base's initial state, as the pythonfmu
    runtime (fmu_src/controller_fmu/runtime.py, ControllerInstance) starts them.

    Parameters
    ----------
    params : Parameters
        The parameter set the settings and the inputs' start values are taken from.

    Returns
    -------
    list
        One start value per table variable (int, float or None).
    """
    settings = ControllerSettings.from_parameters(params)
    inputs = input_starts(params)
    out = []
    for v in VARIABLES:
        if v.causality == "parameter":
            value = getattr(settings, v.field)
            value = value if v.index is None else value[v.index]
            out.append(int(value) if v.type == "Integer" else float(value))
        elif v.causality == "input":
            out.append(float(inputs[v.index]))
        else:
            out.append(None)
    return out


def variables(params) -> list[fg.Variable]:
    """Every variable in value-reference order: time (vr 0), then the table (vr = position + 1)."""
    check_parameters(params)
    out = [fg.time_variable()]
    for v, start in zip(VARIABLES, start_values(params)):
        out.append(fg.Variable(len(out), v.name, _TYPES[v.type], v.causality, VARIABILITY[v.causality],
                               v.description, start=start, unit=v.unit or None))
    fg.check_variables(out)
    return out


def inputs_block(rows: list[fg.Variable]) -> int:
    """The first value reference of the inputs, which must be satctl_step's x[12] (the measured state)
    and wheel_ok[4] (the plant's wheel flags) in order, one block."""
    table = [(r, v) for r, v in zip(rows[1:], VARIABLES) if v.causality == "input"]
    first = table[0][0].vr
    n = ccontroller.NINPUTS
    if [v.index for _, v in table] != list(range(n)) or [r.vr for r, _ in table] != list(range(first, first + n)) \
            or not all(v.name.startswith("wheel.ok[") for _, v in table[ccontroller.NMEAS:]):
        raise GenerateError("the inputs must be base.r, base.euler, base.v, base.w (satctl's x[12]) and then "  # internal
                            "wheel.ok[1..4], in one block")
    return first


# ----------------------------------------------------------------------------
# ctypes structs of the binding -> C lvalues and initialisers
# ----------------------------------------------------------------------------

def struct_fields(obj, path: str = "") -> list[tuple[str, object]]:
    """Every scalar of a ctypes structure or array as (C path, value), in memory order; the paths
    are C designators and lvalues, e.g. "model.arm_a_link[6].inertia[8]".

    Parameters
    ----------
    obj : ctypes.Structure, ctypes.Array or scalar
        The value.
    path : str
        The C path of ``obj`` itself ("" at the top).

    Returns
    -------
    list of tuple
        (path, value) per scalar.
    """
    if isinstance(obj, ctypes.Structure):
        out = []
        for name, *_ in obj._fields_:
            out += struct_fields(getattr(obj, name), f"{path}.{name}" if path else name)
        return out
    if isinstance(obj, ctypes.Array):
        out = []
        for i in range(len(obj)):
            out += struct_fields(obj[i], f"{path}[{i}]")
        return out
    return [(path, obj)]


def _c_value(value) -> str:
    return str(value) if isinstance(value, int) else fg.format_real(value)


def _zero_settings(params) -> ControllerSettings:
    """Settings with every number 0 (arrays of the same shapes), the background of the markers."""
    s = ControllerSettings.from_parameters(params)
    zero = {}
    for f in fields(s):
        value = getattr(s, f.name)
        zero[f.name] = np.zeros_like(value, dtype=float) if isinstance(value, np.ndarray) else type(value)(0)
    return replace(s, **zero)


_MARKER = 2**30 + 7   # an integer no setting holds, exact as a double


def settings_targets(params) -> list[tuple[int, str]]:
    """(position in VARIABLES, satctl_settings path) of every parameter, found through settings_struct."""
    out, reached = [], set()
    for pos, v in enumerate(VARIABLES):
        if v.causality != "parameter":
            continue
        probe = _zero_settings(params)
        if v.index is None:
            setattr(probe, v.field, _MARKER if v.type == "Integer" else float(_MARKER))
        else:
            getattr(probe, v.field)[v.index] = float(_MARKER)
        hits = [p for p, x in struct_fields(ccontroller.settings_struct(probe)) if x == _MARKER]
        if len(hits) != 1:
            raise GenerateError(f"{v.name}: reaches {len(hits)} fields of satctl_settings through the binding "  # internal
                                f"({hits}), expected exactly one")
        out.append((pos, hits[0]))
        reached.add(hits[0])
    missed = [p for p, _ in struct_fields(ccontroller.SatctlSettings()) if p not in reached]
    if missed:
        raise GenerateError(f"satctl_settings fields no parameter sets: {missed}")  # internal
    return out


def output_sources(rows: list[fg.Variable]) -> list[tuple[int, str]]:
    """(vr, satctl_outputs path) of every output: each element of the C struct gets a distinct value,
    read back through NativeOutputs as the table's field and index name it."""
    o = ccontroller.NativeOutputs()
    paths = [p for p, _ in struct_fields(o.struct)]
    if ctypes.sizeof(o.struct) != ctypes.sizeof(ctypes.c_double) * len(paths):
        raise GenerateError("satctl_outputs is expected to hold doubles only")  # internal
    flat = np.ctypeslib.as_array(ctypes.cast(ctypes.pointer(o.struct), ctypes.POINTER(ctypes.c_double)),
                                 shape=(len(paths),))
    flat[:] = np.arange(len(paths))
    out = []
    for row, v in zip(rows[1:], VARIABLES):
        if v.causality == "output":
            out.append((row.vr, paths[int(getattr(o, v.field)[v.index])]))
    if len({path for _, path in out}) != len(out):
        raise GenerateError("two outputs read the same element of satctl_outputs")  # internal
    return out


# ----------------------------------------------------------------------------
# the C header
# ----------------------------------------------------------------------------

def instantiation_token(params, salt: bytes = b"") -> str:
    """From the C sources (salt), the variables and the robot constant: a new build with another
    state layout, variable table or robot gets a new token."""
    rows = [repr(r) for r in variables(params)]
    robot = repr(struct_fields(ccontroller.robot_struct(params)))
    return fg.instantiation_token(salt, [MODEL_NAME, DESCRIPTION, *rows, robot])


#: the arguments of the generators, described once
GENERATOR_ARGUMENTS = {"params": ("Parameters", "The parameter set the FMU is built for."), **fg.GENERATOR_ARGUMENTS}


@parameters_from(GENERATOR_ARGUMENTS, returns=("str", "The header's text."))
def c_header(params, salt: bytes = b"") -> str:
    """The C header ``variables.h`` of the native controller (BaseControllerC) FMU: value
    references, the variable table and start values, the instantiation token.
    """
    rows = variables(params)
    first_input = inputs_block(rows)
    comment = (f"/* Generated by {GENERATOR} from fmu_src/controller_fmu/variables.py and the parameter set.\n"
               " * Do not edit: change the variable table or the parameter file and rebuild. */")
    out = [*fg.c_header_head(comment, "CONTROLLER_VARIABLES_H",
                             ["#include <stdbool.h>", "#include <stdint.h>", "#include <string.h>", "",
                              '#include "satctl.h"'], MODEL_NAME, instantiation_token(params, salt), len(rows)), "",
           "/* the measured base state x[12] = base.r, base.euler, base.v, base.w, then wheel.ok[1..4] */",
           f"#define VR_INPUTS {first_input}",
           f"#define VR_WHEEL_OK {first_input + ccontroller.NMEAS}", "",
           *fg.c_variable_table(rows), "", "/* start values (0 where the variable has none) */",
           *fg.c_start_float64(rows), *fg.c_start_sparse(rows, "Int32"), "",
           "/* the controller's settings from the parameter values, indexed by value reference */",
           "static void settings_from_values(satctl_settings *s, const double real[N_VARIABLES],",
           "                                 const int32_t int32[N_VARIABLES]) {",
           "    memset(s, 0, sizeof *s);"]
    for pos, path in settings_targets(params):
        vr = pos + 1
        out.append(f"    s->{path} = {'int32' if VARIABLES[pos].type == 'Integer' else 'real'}[{vr}];")
    out += ["}", "", "/* the outputs of one step into the values, indexed by value reference */",
            "static void values_from_outputs(double real[N_VARIABLES], const satctl_outputs *o) {"]
    out += [f"    real[{vr}] = o->{path};" for vr, path in output_sources(rows)]
    out += ["}", "", "/* the robot as the controller knows it: the parameter set */",
            "static const satctl_robot ROBOT = {"]
    out += [f"    .{path} = {_c_value(value)}," for path, value in struct_fields(ccontroller.robot_struct(params))]
    out += ["};", "", "#endif", ""]
    return "\n".join(out)


# ----------------------------------------------------------------------------
# modelDescription.xml
# ----------------------------------------------------------------------------

def _model(params, salt: bytes) -> fg.Model:
    return fg.Model(MODEL_NAME, MODEL_NAME, DESCRIPTION, instantiation_token(params, salt), GENERATOR,
                    {name: (base, {}) for name, base in UNITS.items()}, stop_time=params.mission.tf,
                    step_size=params.controller.control_period, model_exchange=False)


@parameters_from(GENERATOR_ARGUMENTS, returns=("str", "The XML text."))
def model_description(params, fmi_version: int, source_files=(), salt: bytes = b"") -> str:
    """The FMI 2.0 or 3.0 modelDescription.xml of the native controller (BaseControllerC) FMU."""
    return fg.model_description(_model(params, salt), variables(params), fmi_version, source_files)


__all__ = ["GenerateError", "c_header", "model_description",
           "start_values", "variables"]
