"""Write the SSP 1.0 package of the transposition study: ``build/ssp/Transposition.ssp``.

Written for the weakest importer (libcosim, fmpy.ssp, OMSimulator), see architecture.md:

* a flat top-level system with two components, ``plant`` (CombinedSystem) and ``controller``
  (BaseControllerC, the native C FMU, or BaseController, the pythonfmu FMU); connectors generated from the FMUs' modelDescription.xml, every one typed
  (``ssc:Real`` with its unit, ``ssc:Integer`` ...), no hyphens in any name; only the inputs that
  are connected are declared (fmpy.ssp mis-wires a declared but unconnected input);
* connections by name: every controller output that is a plant input, every plant output that is
  a controller input;
* exactly one parameter binding per component, on the component (libcosim applies only the first
  binding of a component and ignores system-level bindings), from an ``.ssv`` file under
  ``resources/``: ``plant_nominal.ssv`` (the reference parameter set; ``plant_<case>.ssv`` with the
  case's changes for a case that changes the plant, e.g. a wheel failure) and ``controller_<case>.ssv``;
  every ``ssv:ParameterSet`` carries the one name :data:`PARAMETER_SET` (Ecos applies the sets of a
  single name per run: with one name per configuration it applies every component's values; the file
  names say which set is which);
* every study case its own variant per controller FMU and FMI version (:mod:`.cases`):
  ``<case>_c.ssd`` / ``<case>_c_fmi3.ssd`` (native controller), ``<case>.ssd`` / ``<case>_fmi3.ssd``
  (Python controller) at the root of the package, ``SystemStructure.ssd`` being the nominal FF+PD
  case with the default controller and FMI 2; both controllers share the parameter sets;
* a default experiment from 0 to the mission time with the control period as fixed master step
  (OSP annotation, placed last), the FMUs under ``resources/``; Integer rather than Enumeration.

Every file is checked against the SSP 1.0 schemas before the package is written.

It is one module because the pieces that write a package (the .ssv and .ssd writers, the wiring of
two FMUs by name, the schema check, the deterministic archive written only when it changed) serve
both this study's package and a URDF robot's pair package (:mod:`satfmu.ssp.tree_package`).
"""
from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from ..errors import BuildError
from .cases import CONTROLLER, CONTROLLER_FMUS, CONTROLLERS, DEFAULT_CONTROLLER, NOMINAL, PLANT, STUDY_CASES, Case
from .fmi import FMI_TO_SSP, fmi_major
from .reader import OSP_ANNOTATION, OSP_NS
from .schema import NS, validate_tree

PACKAGE_NAME = "Transposition.ssp"
PLANT_FMUS = {2: "CombinedSystem.fmu", 3: "CombinedSystem_fmi3.fmu"}
#: the ``name`` of every parameter set of the package: one name for all the bindings of a variant, so
#: that an importer applying the sets of one name (Ecos) applies the plant's and the controller's
PARAMETER_SET = "Transposition"

#: the SSP types the package is written with (Integer rather than Enumeration)
AUTHORED_TYPES = ("Real", "Integer", "Boolean", "String")


def _ssp_type(fmi_type: str) -> str | None:
    kind = FMI_TO_SSP.get(fmi_type)
    return kind if kind in AUTHORED_TYPES else None
_ZIP_DATE = (2000, 1, 1, 0, 0, 0)   # fixed time stamps: the same inputs give the same archive


class AuthoringError(BuildError, ValueError):
    """The FMUs cannot be assembled into the study's SSP (missing FMU, names that do not match...)."""


@dataclass(frozen=True)
class _FmuInfo:
    path: Path
    md: object                       # fmpy ModelDescription

    @property
    def fmi(self) -> int:
        return fmi_major(self.md)

    def variables(self, causality: str) -> list:
        return [v for v in self.md.modelVariables if v.causality == causality]


def read_fmu(path: Path) -> _FmuInfo:
    """An FMU's model description, for writing a package around it.

    Parameters
    ----------
    path : Path
        The FMU file.

    Returns
    -------
    _FmuInfo
        Its path and fmpy model description.

    Raises
    ------
    AuthoringError
        If the file is missing or the FMU has no Co-Simulation interface.
    """
    from fmpy import read_model_description

    if not path.is_file():
        raise AuthoringError(f"{path}: FMU not found (run `satfmu build` first)")
    md = read_model_description(str(path))
    if md.coSimulation is None:
        raise AuthoringError(f"{path}: the FMU has no Co-Simulation interface")
    return _FmuInfo(path, md)


def _el(parent, ns: str, tag: str, **attrib) -> etree._Element:
    attrib = {k: str(v) for k, v in attrib.items() if v is not None}
    return etree.SubElement(parent, f"{{{NS[ns]}}}{tag}", attrib)


def _real(x: float) -> str:
    if not math.isfinite(x):
        raise AuthoringError(f"parameter value {x!r} is not finite")
    return repr(float(x))


def _check_name(name: str, what: str) -> str:
    if "-" in name:
        raise AuthoringError(f"{what} {name!r} contains a hyphen, which OMSimulator and others reject")
    return name


# --------------------------------------------------------------------------
# parameter sets (.ssv)
# --------------------------------------------------------------------------

def fmu_parameter_values(info: _FmuInfo) -> dict[str, tuple[str, object]]:
    """Every settable scalar parameter of an FMU with its start value: name -> (SSP type, value).

    The FMU builders generate these start values from the parameter set (plant/reference_model.json
    via plant/parameters.py), so this is the parameter set expressed in the FMU's variable names.
    Enumerations and array variables are left out (Integer rather than Enumeration).

    Parameters
    ----------
    info : _FmuInfo
        The FMU (its path and model description).

    Returns
    -------
    dict
        Parameter name -> (SSP type, start value).
    """
    out = {}
    for v in info.variables("parameter"):
        if v.variability == "constant" or v.start is None or v.dimensions:
            continue
        kind = _ssp_type(v.type)
        if kind is None:
            continue
        if kind == "Real":
            value = float(v.start)
        elif kind == "Integer":
            value = int(v.start)
        elif kind == "Boolean":
            value = str(v.start).lower() in ("true", "1")
        else:
            value = str(v.start)
        out[_check_name(v.name, f"{info.path.name}: parameter")] = (kind, value)
    return out


def parameter_set_xml(values: dict[str, tuple[str, object]], description: str) -> etree._Element:
    """An .ssv parameter set (named :data:`PARAMETER_SET`) of typed values.

    Parameters
    ----------
    values : dict
        Parameter name -> (SSP type "Real", "Integer", "Boolean" or "String", value).
    description : str
        The set's description.

    Returns
    -------
    lxml.etree._Element
        The ParameterSet element.
    """
    root = etree.Element(f"{{{NS['ssv']}}}ParameterSet", {"version": "1.0", "name": PARAMETER_SET,
                                                          "description": description,
                                                          "generationTool": "satfmu"},
                         nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
    params = _el(root, "ssv", "Parameters")
    for pname, (kind, value) in values.items():
        p = _el(params, "ssv", "Parameter", name=pname)
        if kind == "Real":
            _el(p, "ssv", "Real", value=_real(value))
        elif kind == "Integer":
            _el(p, "ssv", "Integer", value=int(value))
        elif kind == "Boolean":
            _el(p, "ssv", "Boolean", value="true" if value else "false")
        else:
            _el(p, "ssv", "String", value=value)
    return root


# --------------------------------------------------------------------------
# the system structure (.ssd)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class _Wiring:
    """Connections of the two FMUs by variable name, and the connectors each needs."""
    to_plant: list[str]          # controller output = plant input
    to_controller: list[str]     # plant output = controller input
    unconnected_plant_inputs: list[str]


def wire_by_name(plant: _FmuInfo, controller: _FmuInfo) -> _Wiring:
    """Connect a controller and a plant by variable name, checking types.

    Parameters
    ----------
    plant, controller : _FmuInfo
        The two FMUs (:func:`read_fmu`).

    Returns
    -------
    _Wiring
        The connections each way and the plant inputs left unconnected.

    Raises
    ------
    AuthoringError
        When a controller input has no plant output of its name, a connection's types differ, or nothing
        connects.
    """
    p_in = {v.name: v for v in plant.variables("input")}
    p_out = {v.name: v for v in plant.variables("output")}
    c_in = {v.name: v for v in controller.variables("input")}
    c_out = {v.name: v for v in controller.variables("output")}
    to_plant = [n for n in c_out if n in p_in]
    to_controller = [n for n in p_out if n in c_in]
    missing = [n for n in c_in if n not in p_out]
    if missing:
        raise AuthoringError(f"controller inputs without a plant output of the same name: {missing}")
    for n in to_plant + to_controller:
        a, b = (c_out[n], p_in[n]) if n in to_plant else (p_out[n], c_in[n])
        if _ssp_type(a.type) != _ssp_type(b.type):
            raise AuthoringError(f"connection {n}: types differ ({a.type} vs {b.type})")
    if not to_plant:
        raise AuthoringError("no controller output matches a plant input by name")
    return _Wiring(to_plant, to_controller, [n for n in p_in if n not in to_plant])


def _units(infos: list[_FmuInfo]) -> dict[str, object]:
    units = {}
    for info in infos:
        for u in info.md.unitDefinitions:
            units.setdefault(u.name, u.baseUnit)
    return units


def _connector(parent, var, kind: str, units: dict) -> None:
    c = _el(parent, "ssd", "Connector", name=_check_name(var.name, "connector"), kind=kind)
    kind_type = _ssp_type(var.type)
    if kind_type is None:
        raise AuthoringError(f"connector {var.name!r}: FMI type {var.type} has no SSP 1.0 equivalent here")
    unit = var.unit if (kind_type == "Real" and var.unit in units) else None
    _el(c, "ssc", kind_type, unit=unit)


def _component(elements, name: str, fmu: str, info: _FmuInfo, inputs: list[str], ssv: str,
               units: dict) -> None:
    comp = _el(elements, "ssd", "Component", name=name, type="application/x-fmu-sharedlibrary",
               source=f"resources/{fmu}", implementation="CoSimulation")
    connectors = _el(comp, "ssd", "Connectors")
    by_name = {v.name: v for v in info.md.modelVariables}
    for n in inputs:
        _connector(connectors, by_name[n], "input", units)
    for v in info.variables("output"):
        _connector(connectors, v, "output", units)
    bindings = _el(comp, "ssd", "ParameterBindings")
    _el(bindings, "ssd", "ParameterBinding", type="application/x-ssp-parameter-set", source=f"resources/{ssv}")


def _ssd(case: Case, fmi: int, impl: str, plant: _FmuInfo, controller: _FmuInfo, wiring: _Wiring,
         plant_ssv: str, stop_time: float, step: float) -> etree._Element:
    return pair_ssd(
        "Transposition_" + case.variant(fmi, impl).removesuffix(".ssd"),
        f"Transposition of a captured target satellite by a dual-arm space robot; base controller {case.label} "
        f"({controller.path.name}); FMI {fmi}.0 FMUs", "Transposition",
        "BaseController FMU (planning, control, allocation) coupled to the CombinedSystem plant FMU (free-floating "
        "base, Arm-a with the target, Arm-b)",
        (CONTROLLER_FMUS[impl, fmi], controller, f"{case.parameter_set}.ssv"), (PLANT_FMUS[fmi], plant, plant_ssv),
        wiring, stop_time, step)


def pair_ssd(name: str, description: str, system_name: str, system_description: str, controller: tuple,
              plant: tuple, wiring: _Wiring, stop_time: float, step: float) -> etree._Element:
    """The .ssd of a controller and a plant connected by name.

    Parameters
    ----------
    name, description : str
        The document's name and description.
    system_name, system_description : str
        The system's.
    controller, plant : tuple
        Each (its FMU's file name under resources/, its :func:`read_fmu` info, its parameter set's file
        name under resources/).
    wiring : _Wiring
        :func:`wire_by_name`'s connections.
    stop_time, step : float
        The default experiment's stop time and the fixed master step (s).

    Returns
    -------
    lxml.etree._Element
        The SystemStructureDescription.
    """
    root = etree.Element(f"{{{NS['ssd']}}}SystemStructureDescription",
                         {"version": "1.0", "name": name, "description": description, "generationTool": "satfmu"},
                         nsmap={"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"], "osp": OSP_NS})
    system = _el(root, "ssd", "System", name=system_name, description=system_description)
    elements = _el(system, "ssd", "Elements")
    units = _units([plant[1], controller[1]])
    _component(elements, CONTROLLER, controller[0], controller[1], wiring.to_controller, controller[2], units)
    _component(elements, PLANT, plant[0], plant[1], wiring.to_plant, plant[2], units)
    connections = _el(system, "ssd", "Connections")
    for n in wiring.to_plant:
        _el(connections, "ssd", "Connection", startElement=CONTROLLER, startConnector=n,
            endElement=PLANT, endConnector=n)
    for n in wiring.to_controller:
        _el(connections, "ssd", "Connection", startElement=PLANT, startConnector=n,
            endElement=CONTROLLER, endConnector=n)
    if units:
        unit_root = _el(root, "ssd", "Units")
        for uname, base in units.items():
            u = _el(unit_root, "ssc", "Unit", name=uname)
            attrs = {}
            if base is not None:
                for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                    if getattr(base, k):
                        attrs[k] = getattr(base, k)
                if base.factor != 1.0:
                    attrs["factor"] = repr(base.factor)
                if base.offset != 0.0:
                    attrs["offset"] = repr(base.offset)
            _el(u, "ssc", "BaseUnit", **attrs)
    exp = _el(root, "ssd", "DefaultExperiment", startTime="0.0", stopTime=repr(float(stop_time)))
    ann = _el(_el(exp, "ssd", "Annotations"), "ssc", "Annotation", type=OSP_ANNOTATION)
    alg = etree.SubElement(ann, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(float(step)))
    return root



# --------------------------------------------------------------------------
# the package
# --------------------------------------------------------------------------

def checked_xml(root: etree._Element, label: str) -> bytes:
    """A generated SSP file's bytes, after checking it against the SSP 1.0 schemas.

    Parameters
    ----------
    root : lxml.etree._Element
        The document.
    label : str
        Its name, for the schema messages.

    Returns
    -------
    bytes
        The UTF-8 XML with its declaration.

    Raises
    ------
    AuthoringError
        If the document breaks the schema (an internal error: the writers make valid files).
    """
    problems = validate_tree(root, label)
    if problems:
        raise AuthoringError("the generated file violates the SSP 1.0 schema:\n  " + "\n  ".join(problems))  # internal
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def build_ssp(build_dir: str | Path | None = None, fmu_dir: str | Path | None = None,
              out: str | Path | None = None, force: bool = False) -> tuple[Path, bool]:
    """Write ``<build_dir>/ssp/Transposition.ssp`` from the FMUs in ``<build_dir>/fmus``.

    Returns (path, rebuilt): the archive is deterministic, and an identical existing file is left
    alone (``force`` rewrites it). The FMI 2 plant and both FMI 2 controller FMUs are required; the
    FMI 3 variants of a controller are written when the FMI 3 plant and that FMI 3 controller exist.

    Parameters
    ----------
    build_dir : str, Path or None
        The build folder; None: the build-folder rule (:func:`satfmu.fmu_src.build_dir`).
    fmu_dir : str, Path or None
        The folder of the FMUs; None: ``<build_dir>/fmus``.
    out : str, Path or None
        The archive to write; None: ``<build_dir>/ssp/Transposition.ssp``.
    force : bool
        Rewrite the archive even when the existing one is identical.

    Returns
    -------
    tuple of (Path, bool)
        The archive's path and whether it was (re)written.

    Raises
    ------
    AuthoringError
        An FMU is missing, lacks Co-Simulation or is of another FMI version than its name says, the
        FMUs' connectors do not match, or the package written violates the SSP 1.0 schema.
    """
    from satfmu.fmu_src import build_dir as default_build_dir
    from satfmu.plant import load_parameters

    build_dir = Path(build_dir) if build_dir is not None else default_build_dir()
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else build_dir / "fmus"
    out = Path(out) if out is not None else build_dir / "ssp" / PACKAGE_NAME
    params = load_parameters()
    stop_time, step = params.mission.tf, params.controller.control_period

    def read(path: Path, fmi: int) -> _FmuInfo:
        info = read_fmu(path)
        if info.fmi != fmi:
            raise AuthoringError(f"{path}: expected an FMI {fmi} FMU, it is FMI {info.md.fmiVersion}")
        return info

    plants: dict[int, _FmuInfo] = {}
    pairs: dict[tuple[str, int], _FmuInfo] = {}
    for fmi in (2, 3):
        plant = fmu_dir / PLANT_FMUS[fmi]
        for impl in CONTROLLERS:
            controller = fmu_dir / CONTROLLER_FMUS[impl, fmi]
            if fmi == 3 and not (plant.is_file() and controller.is_file()):
                continue
            if fmi not in plants:
                plants[fmi] = read(plant, fmi)
            pairs[impl, fmi] = read(controller, fmi)

    files: dict[str, bytes] = {}
    plant_sets: dict[tuple, str] = {}
    controller_set = None          # (FMU name, its parameter values): every controller FMU must agree
    for (impl, fmi), controller in pairs.items():
        plant = plants[fmi]
        wiring = wire_by_name(plant, controller)
        plant_values = fmu_parameter_values(plant)
        key = tuple(sorted(plant_values.items()))
        if key not in plant_sets:
            name = "plant_nominal" + ("" if not plant_sets else f"_fmi{fmi}")
            plant_sets[key] = name + ".ssv"
            files[f"resources/{name}.ssv"] = checked_xml(
                parameter_set_xml(plant_values, "the reference parameter set (plant/reference_model.json)"), name)
        nominal_ssv = plant_sets[key]
        nominal_controller = fmu_parameter_values(controller)
        if controller_set is None:
            controller_set = (controller.path.name, nominal_controller)
        else:
            _check_same_parameters(controller.path.name, nominal_controller, *controller_set)
        for case in STUDY_CASES:
            ssv_name = f"resources/{case.parameter_set}.ssv"
            if ssv_name not in files:     # written once, from the first controller FMU's start values
                values = dict(controller_set[1])
                for pname, (kind, value) in case.controller_values().items():
                    if pname not in values:
                        raise AuthoringError(f"{controller_set[0]}: no parameter {pname!r} to select the case "
                                             f"{case.name}")
                    values[pname] = (kind, value)
                files[ssv_name] = checked_xml(parameter_set_xml(values,
                                              f"controller of case {case.name}: {case.label}"), ssv_name)
            plant_ssv = nominal_ssv
            if case.plant_values():     # the case's plant set: the nominal values with its changes
                plant_ssv = case.plant_parameter_set + nominal_ssv.removesuffix(".ssv").removeprefix("plant_nominal") \
                    + ".ssv"
                if f"resources/{plant_ssv}" not in files:
                    values = dict(plant_values)
                    for pname, (kind, value) in case.plant_values().items():
                        if pname not in values:
                            raise AuthoringError(f"{plant.path.name}: no parameter {pname!r} to make the case "
                                                 f"{case.name}")
                        values[pname] = (kind, value)
                    files[f"resources/{plant_ssv}"] = checked_xml(
                        parameter_set_xml(values, f"plant of case {case.name}: {case.label}"),
                        plant_ssv)
            variant = case.variant(fmi, impl)
            ssd = checked_xml(_ssd(case, fmi, impl, plant, controller, wiring, plant_ssv, stop_time, step), variant)
            files[variant] = ssd
            if fmi == 2 and impl == DEFAULT_CONTROLLER and case == NOMINAL:
                files["SystemStructure.ssd"] = ssd
        files[f"resources/{PLANT_FMUS[fmi]}"] = plant.path.read_bytes()
        files[f"resources/{CONTROLLER_FMUS[impl, fmi]}"] = controller.path.read_bytes()

    return write_package(files, out, force)


def write_package(files: dict[str, bytes], out: Path, force: bool = False) -> tuple[Path, bool]:
    """Write an SSP archive of ``files`` (deterministic, :func:`_archive`) to ``out`` unless the file there
    already holds the same bytes; through a temporary file, so that a reader never sees half an archive.

    Parameters
    ----------
    files : dict
        Archive member name -> contents.
    out : Path
        The .ssp file.
    force : bool
        Write even when ``out`` holds the same bytes.

    Returns
    -------
    tuple
        ``(out, written)``.
    """
    data = _archive(files)
    if not force and out.is_file() and out.read_bytes() == data:
        return out, False
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".ssp.tmp")
    tmp.write_bytes(data)
    tmp.replace(out)
    return out, True


#: start values of the same parameter in two controller FMUs may differ by the last digit: pythonfmu
#: writes 16 significant digits, the native FMU's generator 17 (the shortest exact repr)
_START_RTOL = 4e-16


def _check_same_parameters(name: str, values: dict, first_name: str, first: dict) -> None:
    """Every controller FMU shares the parameter sets: the same parameters, types and start values."""
    if list(values) != list(first):
        missing, extra = sorted(set(first) - set(values)), sorted(set(values) - set(first))
        raise AuthoringError(f"{name} and {first_name} have different parameters (missing {missing[:5]}, extra "
                             f"{extra[:5]}{', or another order' if not missing and not extra else ''}); one "
                             f"parameter set cannot serve both")
    for pname, (kind, value) in values.items():
        kind0, value0 = first[pname]
        same = (kind == kind0 and (value == value0 or kind == "Real"
                                   and abs(value - value0) <= _START_RTOL * max(abs(value), abs(value0))))
        if not same:
            raise AuthoringError(f"parameter {pname}: {name} starts at {kind} {value!r}, {first_name} at {kind0} "
                                 f"{value0!r}; one parameter set cannot serve both")


def _archive(files: dict[str, bytes]) -> bytes:
    """A deterministic ZIP: SystemStructure.ssd first, then sorted names, fixed time stamps."""
    import io

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name in sorted(files, key=lambda n: (n != "SystemStructure.ssd", n)):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_STORED if name.endswith(".fmu") else zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, files[name])
    return buf.getvalue()


def build(build_dir: str | Path, force: bool = False) -> list[tuple[Path, bool]]:
    """The ``satfmu build`` builder (see satfmu/build.py): the package from the FMUs in build_dir/fmus."""
    path, rebuilt = build_ssp(build_dir, force=force)
    return [(path, rebuilt)]
