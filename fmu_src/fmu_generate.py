"""What the generators of the C FMUs share (the plant, ``plant_fmu/generate.py``, and the
native controller, ``controller_c_fmu/generate.py``): the FMI 2.0 and FMI 3.0
modelDescription.xml of a list of scalar variables, the C variable table of the
generic FMI layer (``fmi/model.h``) with the start values, the instantiation
token, and the formatting both need.

A model's generator turns its own variable table into :class:`Variable` rows
(value references index the C table; vr 0 is ``time``) and a :class:`Model`;
everything here is deterministic, so equal inputs give equal bytes.

It is one module because the C table and the two modelDescription writers read the same
:class:`Variable` rows with the same FMI defaults (:func:`effective_initial`): what the C layer
and the XML say about a variable change together.
"""
from __future__ import annotations

import hashlib
import math
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

#: the log categories of the generic FMI layer (fmi/instance.c, setDebugLogging)
LOG_CATEGORIES = (("logStatusError", "errors: bad arguments, values, parameters or call sequences"),
                  ("logStatusWarning", "warnings"),
                  ("logDebug", "every FMI call (only with loggingOn)"))

TYPES = ("Float64", "Int32", "Boolean")
#: the arguments of the C FMUs' generators (``c_header``, ``model_description``) beside their
#: ``params``, described once for their ``satfmu.docstrings.parameters_from`` tables
GENERATOR_ARGUMENTS = {
    "fmi_version": ("int", "2 or 3."),
    "source_files": ("list of str", "The C files FMI 2's SourceFiles elements list (FMI 3: unused)."),
    "salt": ("bytes", "The hash of the C sources the instantiation token starts from."),
}


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a C FMU.

    type: ``Float64``, ``Int32`` or ``Boolean`` (FMI 2 Real, Integer, Boolean).
    initial: as declared in the modelDescription (None: the FMI default, see :func:`effective_initial`).
    derivative: for a state derivative, the value reference of its state.
    dependencies: for an output, the value references of the knowns it depends on (None: not declared).

    Parameters
    ----------
    vr : int
        The value reference, the variable's index in the C table (0 is ``time``).
    name : str
        The variable's name in the modelDescription.
    type : str
        ``Float64``, ``Int32`` or ``Boolean``.
    causality, variability : str
        The FMI causality and variability.
    description : str or None
        The modelDescription's description attribute.
    initial : str or None
        ``exact``, ``approx``, ``calculated`` or None (the FMI default).
    start : float, int, bool or None
        The start value.
    unit, display_unit : str or None
        The unit and display unit of a Float64 variable.
    nominal : float or None
        The nominal value of a Float64 variable.
    derivative : int or None
        For a state derivative, the value reference of its state.
    dependencies : tuple of int or None
        For an output, the value references of the knowns it depends on.
    """
    vr: int
    name: str
    type: str
    causality: str
    variability: str
    description: str | None = None
    initial: str | None = None
    start: float | int | bool | None = None
    unit: str | None = None
    display_unit: str | None = None
    nominal: float | None = None
    derivative: int | None = None
    dependencies: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Model:
    """What a modelDescription says about the model besides its variables.

    units: unit name -> (base-unit exponents, display units {name: factor}) for every unit used.

    Parameters
    ----------
    name : str
        The modelName.
    identifier : str
        The modelIdentifier (the name of the binary).
    description : str
        The model's description attribute.
    token : str
        The GUID (FMI 2) or instantiationToken (FMI 3), see :func:`instantiation_token`.
    generator : str
        The generationTool attribute.
    units : mapping
        Unit name -> (base-unit exponents, display units {name: factor}) for every unit used.
    stop_time, step_size : float
        The DefaultExperiment's stopTime and stepSize.
    model_exchange : bool
        Whether the FMU also declares Model Exchange.
    """
    name: str
    identifier: str
    description: str
    token: str
    generator: str
    units: Mapping[str, tuple[Mapping[str, int], Mapping[str, float]]]
    stop_time: float
    step_size: float
    model_exchange: bool = True


def time_variable() -> Variable:
    """The independent variable, vr 0.

    Returns
    -------
    Variable
        ``time`` in seconds, causality independent.
    """
    return Variable(0, "time", "Float64", "independent", "continuous", "simulation time", unit="s")


def format_real(x: float) -> str:
    """The shortest text that reads back as the same double.

    Parameters
    ----------
    x : float
        A finite number.

    Returns
    -------
    str
        Its ``repr`` as a double.
    """
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"start value {x!r} is not finite")  # internal
    return repr(x)


def c_string(s: str) -> str:
    """A C string literal of a text, its backslashes and double quotes escaped.

    Parameters
    ----------
    s : str
        The text.

    Returns
    -------
    str
        The literal, in double quotes.
    """
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def effective_initial(causality: str, initial: str | None) -> str | None:
    """The FMI default of `initial` where the table leaves it open."""
    if initial is not None:
        return initial
    if causality == "parameter":
        return "exact"
    if causality in ("input", "independent"):
        return None
    return "calculated"


def source_salt(paths: Iterable[Path]) -> bytes:
    """The salt of :func:`instantiation_token` for an FMU built from C files: their contents' hash, so that a
    new core or model file is a new FMU.

    Parameters
    ----------
    paths : iterable of Path
        The C sources and headers, in a fixed order.

    Returns
    -------
    bytes
        The SHA-256 digest of their bytes, one after the other.
    """
    h = hashlib.sha256()
    for path in paths:
        h.update(Path(path).read_bytes())
    return h.digest()


def instantiation_token(salt: bytes, parts: Iterable[str]) -> str:
    """A GUID from `salt` (e.g. a hash of the C sources) and the texts that describe the model.

    Parameters
    ----------
    salt : bytes
        The hash's seed.
    parts : iterable of str
        The texts hashed after it.

    Returns
    -------
    str
        The GUID in braces.
    """
    h = hashlib.sha256(salt)
    for part in parts:
        h.update(part.encode())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


# ----------------------------------------------------------------------------
# the C variable table and start values (for fmi/model.h)
# ----------------------------------------------------------------------------

_C_TYPE = {"Float64": "TypeFloat64", "Int32": "TypeInt32", "Boolean": "TypeBoolean"}
_C_CAUSALITY = {"parameter": "CausalityParameter", "calculatedParameter": "CausalityCalculatedParameter",
                "input": "CausalityInput", "output": "CausalityOutput", "local": "CausalityLocal",
                "independent": "CausalityIndependent"}
_C_VARIABILITY = {"constant": "VariabilityConstant", "fixed": "VariabilityFixed", "tunable": "VariabilityTunable",
                  "discrete": "VariabilityDiscrete", "continuous": "VariabilityContinuous"}
_C_INITIAL = {None: "InitialNone", "exact": "InitialExact", "approx": "InitialApprox",
              "calculated": "InitialCalculated"}


def check_variables(variables: list[Variable]) -> None:
    """Value references 0..n-1 in order (vr 0 = time), unique names, known types.

    Parameters
    ----------
    variables : list of Variable
        The model's variables by value reference.
    """
    names = set()
    for i, v in enumerate(variables):
        if v.vr != i:
            raise ValueError(f"{v.name}: value reference {v.vr} at position {i} (they must be 0, 1, 2, ...)")  # internal
        if v.name in names:
            raise ValueError(f"variable name {v.name} is defined twice")  # internal
        if v.type not in TYPES:
            raise ValueError(f"{v.name}: type {v.type!r}, expected one of {TYPES}")  # internal
        names.add(v.name)
    if not variables or variables[0].causality != "independent":
        raise ValueError("value reference 0 must be the independent variable time")  # internal


def c_header_head(comment: str, guard: str, includes: list[str], model_identifier: str, token: str,
                  n_variables: int) -> list[str]:
    """The first lines of a generated ``variables.h``: its comment, include guard and includes, and the
    defines the generic FMI layer reads from every model (``MODEL_IDENTIFIER``, ``INSTANTIATION_TOKEN``,
    ``N_VARIABLES``).

    Parameters
    ----------
    comment : str
        The C comment at the top (one or more lines).
    guard : str
        The include guard's macro.
    includes : list of str
        The ``#include`` lines (and blank lines between groups).
    model_identifier : str
        The FMU's model identifier.
    token : str
        Its instantiation token.
    n_variables : int
        The number of variables (with ``time``).

    Returns
    -------
    list of str
        The lines.
    """
    return [*comment.splitlines(), f"#ifndef {guard}", f"#define {guard}", "", *includes, "",
            f'#define MODEL_IDENTIFIER "{model_identifier}"', f'#define INSTANTIATION_TOKEN "{token}"',
            f"#define N_VARIABLES {n_variables}"]


def c_variable_table(variables: list[Variable]) -> list[str]:
    """``MODEL_VARIABLES``: one VariableInfo per value reference.

    Parameters
    ----------
    variables : list of Variable
        The model's variables by value reference (checked by :func:`check_variables`).

    Returns
    -------
    list of str
        The C lines of the table.
    """
    check_variables(variables)
    out = ["static const VariableInfo MODEL_VARIABLES[N_VARIABLES] = {"]
    for v in variables:
        row = (c_string(v.name), _C_TYPE[v.type], _C_CAUSALITY[v.causality], _C_VARIABILITY[v.variability],
               _C_INITIAL[effective_initial(v.causality, v.initial)])
        out.append("    {" + ", ".join(row) + "},")
    out.append("};")
    return out


def c_start_float64(variables: list[Variable]) -> list[str]:
    """``START_FLOAT64``: the start value of every Float64 variable by vr (0 elsewhere).

    Parameters
    ----------
    variables : list of Variable
        The model's variables by value reference.

    Returns
    -------
    list of str
        The C lines of the array.
    """
    reals = [format_real(v.start) if v.type == "Float64" and v.start is not None else "0.0" for v in variables]
    out = ["static const double START_FLOAT64[N_VARIABLES] = {"]
    out += ["    " + ", ".join(reals[k:k + 6]) + "," for k in range(0, len(reals), 6)]
    return out + ["};"]


def c_start_sparse(variables: list[Variable], type_: str) -> list[str]:
    """``START_BOOLEAN`` (bool) or ``START_INT32`` (int32_t): the non-zero start values by vr.

    Parameters
    ----------
    variables : list of Variable
        The model's variables by value reference.
    type_ : str
        ``Boolean`` or ``Int32``.

    Returns
    -------
    list of str
        The C lines of the array (a designated initialiser).
    """
    ctype, zero = {"Boolean": ("bool", "false"), "Int32": ("int32_t", "0")}[type_]
    if type_ == "Boolean":
        entries = [f"[{v.vr}] = true" for v in variables if v.type == type_ and v.start is True]
    else:
        entries = [f"[{v.vr}] = {int(v.start)}" for v in variables if v.type == type_ and v.start]
    return [f"static const {ctype} START_{type_.upper()}[N_VARIABLES] = {{",
            "    " + (", ".join(entries) if entries else zero), "};"]


# ----------------------------------------------------------------------------
# modelDescription.xml
# ----------------------------------------------------------------------------

def attrs(**kw) -> str:
    """XML attributes in the given order, None left out, booleans as true/false."""
    parts = []
    for k, v in kw.items():
        if v is None:
            continue
        if isinstance(v, bool):
            v = "true" if v else "false"
        parts.append(f"{k.rstrip('_')}={quoteattr(str(v))}")
    return " ".join(parts)


def _unit_definitions(model: Model, variables: list[Variable]) -> list[str]:
    used = {v.unit for v in variables if v.unit} | {"s"}
    lines = ["  <UnitDefinitions>"]
    for name in sorted(used):
        base, display = model.units[name]
        lines.append(f"    <Unit name={quoteattr(name)}>")
        lines.append("      <BaseUnit " + " ".join(f'{k}="{v}"' for k, v in base.items()) + "/>")
        for dname, factor in display.items():
            lines.append(f"      <DisplayUnit name={quoteattr(dname)} factor={quoteattr(repr(factor))}/>")
        lines.append("    </Unit>")
    lines.append("  </UnitDefinitions>")
    return lines


def _common_elements(model: Model, variables: list[Variable]) -> list[str]:
    """UnitDefinitions, LogCategories and DefaultExperiment (the same in FMI 2 and 3)."""
    lines = _unit_definitions(model, variables) + ["  <LogCategories>"]
    lines += [f"    <Category {attrs(name=name, description=desc)}/>" for name, desc in LOG_CATEGORIES]
    lines.append("  </LogCategories>")
    lines.append("  <DefaultExperiment " + attrs(startTime="0.0", stopTime=repr(float(model.stop_time)),
                                                stepSize=repr(float(model.step_size))) + "/>")
    return lines


def _head(v: Variable) -> str:
    return attrs(name=v.name, valueReference=v.vr, description=v.description, causality=v.causality,
                 variability=v.variability, initial=v.initial)


def _start(v: Variable) -> str | bool | int | None:
    if v.start is None:
        return None
    return {"Boolean": bool, "Int32": int}.get(v.type, format_real)(v.start)


def _real_attrs(v: Variable, derivative: int | None) -> str:
    return attrs(unit=v.unit, displayUnit=v.display_unit, nominal=None if v.nominal is None else repr(float(v.nominal)),
                 start=_start(v), derivative=derivative)


def _structure(variables: list[Variable]) -> tuple[list[Variable], list[Variable], list[int]]:
    """The outputs, the state derivatives (in the order of their states) and the sorted value
    references of the initial unknowns: outputs, states and derivatives whose (effective) initial is
    approx or calculated."""
    outputs = [v for v in variables if v.causality == "output"]
    derivatives = sorted((v for v in variables if v.derivative is not None), key=lambda v: v.derivative)
    states = {d.derivative for d in derivatives}
    unknowns = [v for v in variables if v.causality == "output" or v.vr in states or v.derivative is not None]
    initial = sorted({v.vr for v in unknowns if effective_initial(v.causality, v.initial) in ("approx", "calculated")})
    return outputs, derivatives, initial


def model_description_fmi2(model: Model, variables: list[Variable], source_files: list[str]) -> str:
    """The FMI 2.0 modelDescription.xml of a model (Co-Simulation, and Model Exchange if it says so).

    Parameters
    ----------
    model : Model
        What the modelDescription says besides the variables.
    variables : list of Variable
        The variables by value reference, vr 0 ``time`` (left implicit in FMI 2).
    source_files : list of str
        The C files the SourceFiles elements list.

    Returns
    -------
    str
        The XML text.
    """
    # The independent variable is left implicit in FMI 2 (allowed, FMI 2.0.4 §2.2.7): the FMI Library
    # (libcosim's parser) reports a declared "time" without a start value as an error.
    check_variables(variables)
    declared = variables[1:]
    index = {v.vr: i + 1 for i, v in enumerate(declared)}                 # FMI 2 refers by 1-based position
    files = "".join(f"<File name={quoteattr(f)}/>" for f in source_files)
    caps = dict(canGetAndSetFMUstate=True, canSerializeFMUstate=True, providesDirectionalDerivative=False,
                canNotUseMemoryManagementFunctions=False, canBeInstantiatedOnlyOncePerProcess=False)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription " + attrs(
                 fmiVersion="2.0", modelName=model.name, guid=model.token, description=model.description,
                 generationTool=model.generator, variableNamingConvention="structured",
                 numberOfEventIndicators=0) + ">"]
    if model.model_exchange:
        lines += ["  <ModelExchange " + attrs(modelIdentifier=model.identifier, completedIntegratorStepNotNeeded=True,
                                              **caps) + ">",
                  f"    <SourceFiles>{files}</SourceFiles>", "  </ModelExchange>"]
    lines += ["  <CoSimulation " + attrs(modelIdentifier=model.identifier, canHandleVariableCommunicationStepSize=True,
                                         canInterpolateInputs=False, maxOutputDerivativeOrder=0,
                                         canRunAsynchronuously=False, **caps) + ">",
              f"    <SourceFiles>{files}</SourceFiles>", "  </CoSimulation>",
              *_common_elements(model, variables), "  <ModelVariables>"]
    for v in declared:
        lines.append(f"    <!-- index {index[v.vr]} -->")
        if v.type == "Float64":
            typ = "<Real " + _real_attrs(v, None if v.derivative is None else index[v.derivative]) + "/>"
        else:
            typ = f"<{'Boolean' if v.type == 'Boolean' else 'Integer'} " + attrs(start=_start(v)) + "/>"
        lines.append(f"    <ScalarVariable {_head(v)}>{typ}</ScalarVariable>")
    lines.append("  </ModelVariables>")
    outputs, derivatives, initial = _structure(declared)
    sections = {"Outputs": [], "Derivatives": [], "InitialUnknowns": []}
    for v in outputs:
        deps = "" if v.dependencies is None else f' dependencies="{" ".join(str(index[d]) for d in v.dependencies)}"'
        sections["Outputs"].append(f'      <Unknown index="{index[v.vr]}"{deps}/>')
    sections["Derivatives"] = [f'      <Unknown index="{index[d.vr]}"/>' for d in derivatives]
    sections["InitialUnknowns"] = [f'      <Unknown index="{index[vr]}"/>' for vr in initial]
    lines.append("  <ModelStructure>")
    for tag, unknowns in sections.items():
        if unknowns:                        # the schema wants no empty list
            lines += [f"    <{tag}>", *unknowns, f"    </{tag}>"]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def model_description_fmi3(model: Model, variables: list[Variable]) -> str:
    """The FMI 3.0 modelDescription.xml of a model (Co-Simulation, and Model Exchange if it says so).

    Parameters
    ----------
    model : Model
        What the modelDescription says besides the variables.
    variables : list of Variable
        The variables by value reference, vr 0 ``time``.

    Returns
    -------
    str
        The XML text.
    """
    check_variables(variables)
    caps = dict(canGetAndSetFMUState=True, canSerializeFMUState=True, providesDirectionalDerivatives=False,
                providesAdjointDerivatives=False, canBeInstantiatedOnlyOncePerProcess=False)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription " + attrs(
                 fmiVersion="3.0", modelName=model.name, instantiationToken=model.token,
                 description=model.description, generationTool=model.generator,
                 variableNamingConvention="structured") + ">"]
    if model.model_exchange:
        lines.append("  <ModelExchange " + attrs(modelIdentifier=model.identifier, needsCompletedIntegratorStep=False,
                                                 **caps) + "/>")
    lines += ["  <CoSimulation " + attrs(modelIdentifier=model.identifier, canHandleVariableCommunicationStepSize=True,
                                         maxOutputDerivativeOrder=0, providesIntermediateUpdate=False,
                                         mightReturnEarlyFromDoStep=False, canReturnEarlyAfterIntermediateUpdate=False,
                                         hasEventMode=False, **caps) + "/>",
              *_common_elements(model, variables), "  <ModelVariables>"]
    for v in variables:
        if v.type == "Boolean":
            lines.append(f"    <Boolean {_head(v)} " + attrs(start=_start(v)) + "/>")
        else:
            extra = _real_attrs(v, v.derivative) if v.type == "Float64" else attrs(start=_start(v))
            lines.append(f"    <{v.type} {_head(v)}{' ' + extra if extra else ''}/>")
    lines.append("  </ModelVariables>")
    outputs, derivatives, initial = _structure(variables)
    lines.append("  <ModelStructure>")
    for v in outputs:
        deps = "" if v.dependencies is None else f' dependencies="{" ".join(str(d) for d in v.dependencies)}"'
        lines.append(f'    <Output valueReference="{v.vr}"{deps}/>')
    lines += [f'    <ContinuousStateDerivative valueReference="{d.vr}"/>' for d in derivatives]
    lines += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in initial]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def model_description(model: Model, variables: list[Variable], fmi_version: int, source_files=()) -> str:
    """:func:`model_description_fmi2` or :func:`model_description_fmi3`, by FMI version.

    Parameters
    ----------
    model : Model
        The model.
    variables : list of Variable
        Its scalar variables in value-reference order.
    fmi_version : int
        2 or 3.
    source_files : sequence of str
        FMI 2's SourceFiles (FMI 3: unused).

    Returns
    -------
    str
        The XML text.
    """
    if fmi_version == 2:
        return model_description_fmi2(model, variables, list(source_files))
    return model_description_fmi3(model, variables)
