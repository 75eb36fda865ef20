"""Generate, from the variable table (:mod:`.variables`) and a parameter set,
the FMI 2.0 and FMI 3.0 modelDescription.xml of the CombinedSystem FMU and
the C header ``variables.h`` (value references, the variable table for the
generic FMI layer, start values, the state vector, the mapping of parameters
onto the core's ``sat_params`` and of the core's field names onto variable
names for error messages).

Everything is deterministic: the same table and parameters give the same
bytes (the instantiation token is a hash of the content), so builds are
idempotent.
"""
from __future__ import annotations

import hashlib
import math
import uuid
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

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


def _format_real(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"start value {x!r} is not finite")
    return repr(x)


def _starts(group: vt.Group, params) -> list:
    if group.start is None:
        return [None] * group.size
    value = group.start(params)
    if group.type == "Boolean":
        return [bool(value)]
    arr = np.asarray(value, dtype=float)
    if arr.shape != group.shape:
        raise ValueError(f"{group.name}: start values of shape {arr.shape}, the group has shape {group.shape}")
    return [float(x) for x in arr.reshape(-1)]


def scalars(params) -> list[Scalar]:
    """Every scalar variable in value-reference order (vr 0 = time)."""
    vt.check_parameters(params)
    out = [Scalar(0, "time", None, (), None)]
    seen = {"time"}
    for group in vt.TABLE:
        for idx, name, start in zip(group.element_indices(), group.element_names(), _starts(group, params)):
            if name in seen:
                raise ValueError(f"variable name {name} is defined twice")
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
                raise ValueError(f"{s.name}: derivative of an unknown state {key}")
            der_of[key] = s
    missing = [s.name for s in states if (s.group.c, s.index) not in der_of]
    if missing:
        raise ValueError(f"states without a derivative: {missing}")
    return states, [der_of[(s.group.c, s.index)] for s in states]


def instantiation_token(params, salt: bytes = b"") -> str:
    """A GUID derived from everything the binary and the modelDescription share; `salt` adds the C
    sources, so that a changed model or core (a different FMU state layout) gets a new token."""
    h = hashlib.sha256(salt)
    h.update(vt.MODEL_NAME.encode())
    h.update(vt.DESCRIPTION.encode())
    for s in scalars(params):
        g = s.group
        row = (s.vr, s.name, s.start, None if g is None else (g.type, g.causality, g.variability, g.initial,
                                                                 g.unit, g.core, g.state, g.derivative_of))
        h.update(repr(row).encode())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


# ----------------------------------------------------------------------------
# the C header
# ----------------------------------------------------------------------------

_C_CAUSALITY = {"parameter": "CausalityParameter", "calculatedParameter": "CausalityCalculatedParameter",
                "input": "CausalityInput", "output": "CausalityOutput", "local": "CausalityLocal",
                "independent": "CausalityIndependent"}
_C_VARIABILITY = {"constant": "VariabilityConstant", "fixed": "VariabilityFixed", "tunable": "VariabilityTunable",
                  "discrete": "VariabilityDiscrete", "continuous": "VariabilityContinuous"}
_C_INITIAL = {None: "InitialNone", "exact": "InitialExact", "approx": "InitialApprox",
              "calculated": "InitialCalculated"}


def effective_initial(g: vt.Group | None) -> str | None:
    """The FMI default of `initial` where the table leaves it open."""
    if g is None:
        return None
    if g.initial is not None:
        return g.initial
    if g.causality == "parameter":
        return "exact"
    if g.causality == "input":
        return None
    return "calculated"


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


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
    sc = scalars(params)
    n = len(sc)
    states, ders = _states_and_derivatives(sc)
    first = group_first_vr(sc)
    out = [f"/* Generated by {GENERATOR} from fmu_src/plant_fmu/variables.py and the parameter set.",
           " * Do not edit: change the variable table or the parameter file and rebuild. */",
           "#ifndef PLANT_VARIABLES_H", "#define PLANT_VARIABLES_H", "",
           "#include <stdbool.h>", "#include <string.h>", "", '#include "satdyn.h"', "",
           f'#define MODEL_IDENTIFIER "{vt.MODEL_NAME}"',
           f'#define INSTANTIATION_TOKEN "{instantiation_token(params, salt)}"',
           f"#define N_VARIABLES {n}", f"#define NX {len(states)}", "", "#define VR_TIME 0"]
    for g in vt.TABLE:
        out.append(f"#define VR_{g.c} {first[g.c]}")
        out.append(f"#define N_{g.c} {g.size}")
    out += ["", "static const VariableInfo MODEL_VARIABLES[N_VARIABLES] = {"]
    for s in sc:
        g = s.group
        if g is None:
            row = (_c_string("time"), "TypeFloat64", "CausalityIndependent", "VariabilityContinuous", "InitialNone")
        else:
            row = (_c_string(s.name), "TypeBoolean" if g.type == "Boolean" else "TypeFloat64",
                   _C_CAUSALITY[g.causality], _C_VARIABILITY[g.variability], _C_INITIAL[effective_initial(g)])
        out.append("    {" + ", ".join(row) + "},")
    out += ["};", "", "/* start values (0 where the variable has none) */",
            "static const double START_FLOAT64[N_VARIABLES] = {"]
    reals = [("0.0" if (s.start is None or isinstance(s.start, bool)) else _format_real(s.start)) for s in sc]
    for k in range(0, n, 6):
        out.append("    " + ", ".join(reals[k:k + 6]) + ",")
    out += ["};", "static const bool START_BOOLEAN[N_VARIABLES] = {"]
    trues = [f"[{s.vr}] = true" for s in sc if s.start is True]
    out.append("    " + (", ".join(trues) if trues else "false"))
    out += ["};", "", "/* the continuous state vector: value references of states and derivatives */",
            "static const ValueReference STATE_VRS[NX] = {" + ", ".join(str(s.vr) for s in states) + "};",
            "static const ValueReference DERIVATIVE_VRS[NX] = {" + ", ".join(str(s.vr) for s in ders) + "};",
            "static const double STATE_NOMINALS[NX] = {"
            + ", ".join(_format_real(s.group.nominal or 1.0) for s in states) + "};", "",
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
        out.append(f"    {{{_c_string(core)}, {_c_string(name)}}},")
    out += ["};", f"#define N_CORE_FIELD_NAMES {len(pairs)}", "", "#endif", ""]
    return "\n".join(out)


# ----------------------------------------------------------------------------
# modelDescription.xml
# ----------------------------------------------------------------------------

def _attrs(**kw) -> str:
    parts = []
    for k, v in kw.items():
        if v is None:
            continue
        if isinstance(v, bool):
            v = "true" if v else "false"
        parts.append(f"{k.rstrip('_')}={quoteattr(str(v))}")
    return " ".join(parts)


def _unit_definitions(used: set[str]) -> list[str]:
    lines = ["  <UnitDefinitions>"]
    for name in sorted(used):
        u = vt.UNITS[name]
        lines.append(f"    <Unit name={quoteattr(name)}>")
        lines.append("      <BaseUnit " + " ".join(f'{k}="{v}"' for k, v in u.base.items()) + "/>")
        for dname, factor in u.display.items():
            lines.append(f"      <DisplayUnit name={quoteattr(dname)} factor={quoteattr(repr(factor))}/>")
        lines.append("    </Unit>")
    lines.append("  </UnitDefinitions>")
    return lines


LOG_CATEGORIES = (("logStatusError", "errors: bad arguments, values, parameters or call sequences"),
                  ("logStatusWarning", "warnings"),
                  ("logDebug", "every FMI call (only with loggingOn)"))


def _log_categories() -> list[str]:
    lines = ["  <LogCategories>"]
    for name, desc in LOG_CATEGORIES:
        lines.append(f"    <Category {_attrs(name=name, description=desc)}/>")
    lines.append("  </LogCategories>")
    return lines


def _default_experiment(params) -> str:
    return ("  <DefaultExperiment "
            + _attrs(startTime="0.0", stopTime=repr(float(params.mission.tf)),
                     stepSize=repr(float(params.controller.control_period))) + "/>")


def _units_used(sc: list[Scalar]) -> set[str]:
    """The units the variables declare, and seconds (time)."""
    return {s.group.unit for s in sc if s.group is not None and s.group.unit} | {"s"}


def _outputs_and_initial_unknowns(sc: list[Scalar], states: list[Scalar],
                                  ders: list[Scalar]) -> tuple[list[Scalar], list[int]]:
    """The outputs, and the sorted value references of the initial unknowns: outputs, states and
    derivatives whose (effective) initial is approx or calculated."""
    outputs = [s for s in sc if s.group is not None and s.group.causality == "output"]
    initial = sorted({s.vr for s in outputs + states + ders if effective_initial(s.group) in ("approx", "calculated")})
    return outputs, initial


def _dependencies(s: Scalar, sc: list[Scalar]) -> list[Scalar] | None:
    """The knowns an output depends on (None: not declared, i.e. possibly every one)."""
    g = s.group
    if g is None or g.depends is None:
        return None
    if g.depends == "self":
        return [s]
    return [x for x in sc if x.group is not None and x.group.c == g.depends]


def model_description_fmi2(params, source_files: list[str], salt: bytes = b"") -> str:
    # The independent variable is left implicit in FMI 2 (allowed, FMI 2.0.4 §2.2.7): the FMI Library
    # (libcosim's parser) reports a declared "time" without a start value as an error.
    sc = scalars(params)[1:]
    states, ders = _states_and_derivatives(sc)
    index = {s.vr: i + 1 for i, s in enumerate(sc)}                  # FMI 2 refers by 1-based position
    state_index = {(s.group.c, s.index): index[s.vr] for s in states}
    used = _units_used(sc)
    files = "".join(f"<File name={quoteattr(f)}/>" for f in source_files)
    caps = dict(canGetAndSetFMUstate=True, canSerializeFMUstate=True, providesDirectionalDerivative=False,
                canNotUseMemoryManagementFunctions=False, canBeInstantiatedOnlyOncePerProcess=False)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription " + _attrs(
                 fmiVersion="2.0", modelName=vt.MODEL_NAME, guid=instantiation_token(params, salt),
                 description=vt.DESCRIPTION, generationTool=GENERATOR, variableNamingConvention="structured",
                 numberOfEventIndicators=0) + ">",
             "  <ModelExchange " + _attrs(modelIdentifier=vt.MODEL_NAME, completedIntegratorStepNotNeeded=True,
                                          **caps) + ">",
             f"    <SourceFiles>{files}</SourceFiles>", "  </ModelExchange>",
             "  <CoSimulation " + _attrs(modelIdentifier=vt.MODEL_NAME, canHandleVariableCommunicationStepSize=True,
                                         canInterpolateInputs=False, maxOutputDerivativeOrder=0,
                                         canRunAsynchronuously=False, **caps) + ">",
             f"    <SourceFiles>{files}</SourceFiles>", "  </CoSimulation>",
             *_unit_definitions(used), *_log_categories(), _default_experiment(params), "  <ModelVariables>"]
    for s in sc:
        g = s.group
        lines.append(f"    <!-- index {index[s.vr]} -->")
        head = _attrs(name=s.name, valueReference=s.vr, description=g.description, causality=g.causality,
                      variability=g.variability, initial=g.initial)
        if g.type == "Boolean":
            typ = "<Boolean " + _attrs(start=None if s.start is None else bool(s.start)) + "/>"
        else:
            deriv = None
            if g.derivative_of:
                deriv = state_index[(g.derivative_of, s.index)]
            typ = "<Real " + _attrs(unit=g.unit, displayUnit=g.display_unit,
                                    nominal=None if g.nominal is None else repr(float(g.nominal)),
                                    start=None if s.start is None else _format_real(s.start),
                                    derivative=deriv) + "/>"
        lines.append(f"    <ScalarVariable {head}>{typ}</ScalarVariable>")
    lines.append("  </ModelVariables>")
    outputs, initial = _outputs_and_initial_unknowns(sc, states, ders)
    lines += ["  <ModelStructure>", "    <Outputs>"]
    for s in outputs:
        deps = _dependencies(s, sc)
        extra = "" if deps is None else f' dependencies="{" ".join(str(index[d.vr]) for d in deps)}"'
        lines.append(f'      <Unknown index="{index[s.vr]}"{extra}/>')
    lines += ["    </Outputs>", "    <Derivatives>"]
    lines += [f'      <Unknown index="{index[d.vr]}"/>' for d in ders]
    lines += ["    </Derivatives>", "    <InitialUnknowns>"]
    lines += [f'      <Unknown index="{index[vr]}"/>' for vr in initial]
    lines += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def model_description_fmi3(params, salt: bytes = b"") -> str:
    sc = scalars(params)
    states, ders = _states_and_derivatives(sc)
    state_vr = {(s.group.c, s.index): s.vr for s in states}
    used = _units_used(sc)
    caps = dict(canGetAndSetFMUState=True, canSerializeFMUState=True, providesDirectionalDerivatives=False,
                providesAdjointDerivatives=False, canBeInstantiatedOnlyOncePerProcess=False)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription " + _attrs(
                 fmiVersion="3.0", modelName=vt.MODEL_NAME, instantiationToken=instantiation_token(params, salt),
                 description=vt.DESCRIPTION, generationTool=GENERATOR, variableNamingConvention="structured") + ">",
             "  <ModelExchange " + _attrs(modelIdentifier=vt.MODEL_NAME, needsCompletedIntegratorStep=False,
                                          **caps) + "/>",
             "  <CoSimulation " + _attrs(modelIdentifier=vt.MODEL_NAME, canHandleVariableCommunicationStepSize=True,
                                         maxOutputDerivativeOrder=0, providesIntermediateUpdate=False,
                                         mightReturnEarlyFromDoStep=False, canReturnEarlyAfterIntermediateUpdate=False,
                                         hasEventMode=False, **caps) + "/>",
             *_unit_definitions(used), *_log_categories(), _default_experiment(params), "  <ModelVariables>"]
    for s in sc:
        g = s.group
        if g is None:
            lines.append('    <Float64 ' + _attrs(name="time", valueReference=0, description="simulation time",
                                                 causality="independent", variability="continuous", unit="s")
                         + "/>")
            continue
        head = _attrs(name=s.name, valueReference=s.vr, description=g.description, causality=g.causality,
                      variability=g.variability, initial=g.initial)
        if g.type == "Boolean":
            lines.append(f"    <Boolean {head} " + _attrs(start=None if s.start is None else bool(s.start)) + "/>")
        else:
            deriv = state_vr[(g.derivative_of, s.index)] if g.derivative_of else None
            extra = _attrs(unit=g.unit, displayUnit=g.display_unit,
                           nominal=None if g.nominal is None else repr(float(g.nominal)),
                           start=None if s.start is None else _format_real(s.start), derivative=deriv)
            lines.append(f"    <Float64 {head}{' ' + extra if extra else ''}/>")
    lines.append("  </ModelVariables>")
    outputs, initial = _outputs_and_initial_unknowns(sc, states, ders)
    lines.append("  <ModelStructure>")
    for s in outputs:
        deps = _dependencies(s, sc)
        extra = "" if deps is None else f' dependencies="{" ".join(str(d.vr) for d in deps)}"'
        lines.append(f'    <Output valueReference="{s.vr}"{extra}/>')
    lines += [f'    <ContinuousStateDerivative valueReference="{d.vr}"/>' for d in ders]
    lines += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in initial]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)
