"""Read any SSP 1.0 package (ours or another tool's) into a plain :class:`SystemDescription`.

Unlike ``fmpy.ssp`` the reader applies what the SSD says:

* parameter bindings on components and on (sub-)systems, from ``.ssv`` files or inline, with
  their ``prefix`` and their parameter mapping (``.ssm`` or inline, including its
  transformations), in the precedence SSP 1.0 defines: later bindings of one element win over
  earlier ones, and bindings of an enclosing system win over those of the elements inside it;
* connections in the direction of the data flow (start/end in the SSD do not say which is the
  source), with their linear transformation, traced through the connectors of sub-systems, so a
  hierarchy is flattened into components named ``sub.component``;
* the default experiment, and a fixed master step when the SSD names one (the OSP annotation
  ``osp:FixedStepAlgorithm`` or ``ssd:SimulationInformation/FixedStepMaster``).

A package can hold several variants (``SystemStructure.ssd`` plus further ``.ssd`` files at its
root, as SSP 1.0 allows); :func:`list_variants` names them and ``read_ssp(path, variant=...)`` picks
one. Values that match no settable variable of the FMU are ignored with a warning, as the standard
says, and the warnings are kept in ``SystemDescription.warnings``.
"""
from __future__ import annotations

import functools
import shutil
import tempfile
import urllib.parse
import urllib.request
import weakref
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lxml import etree

from .schema import NS, validate_tree
from .system import Component, Connection, Connector, Parameter, SystemDescription, SystemDescriptionError

DEFAULT_VARIANT = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"


class SSPError(ValueError):
    """The package cannot be read: missing file, invalid XML, unsupported construct."""


# --------------------------------------------------------------------------
# package access
# --------------------------------------------------------------------------

class _Workdir:
    """An extracted .ssp; removed when the last description that uses it is gone."""

    def __init__(self, archive: Path):
        self.path = Path(tempfile.mkdtemp(prefix="satfmu_ssp_"))
        self._finalizer = weakref.finalize(self, shutil.rmtree, str(self.path), True)
        try:
            with zipfile.ZipFile(archive) as zf:
                zf.extractall(self.path)
        except (zipfile.BadZipFile, OSError) as exc:
            self._finalizer()
            raise SSPError(f"{archive}: not a readable SSP archive ({exc})") from None


def _package_root(path: Path) -> tuple[Path, Any]:
    """(directory holding the SSD files, object keeping it alive)."""
    if not path.exists():
        raise SSPError(f"{path}: no such file or directory")
    if path.is_dir():
        return path, None
    if path.suffix == ".ssp" or zipfile.is_zipfile(path):
        work = _Workdir(path)
        return work.path, work
    if path.suffix == ".ssd":
        return path.parent, None
    raise SSPError(f"{path}: expected an .ssp archive, an extracted package directory or an .ssd file")


def list_variants(path: str | Path) -> list[str]:
    """The .ssd files at the root of a package, SystemStructure.ssd first."""
    path = Path(path)
    if path.is_file() and path.suffix == ".ssd":
        return [path.name]
    if path.is_dir():
        names = [p.name for p in path.glob("*.ssd")]
    else:
        try:
            with zipfile.ZipFile(path) as zf:
                names = [n for n in zf.namelist() if "/" not in n and n.endswith(".ssd")]
        except (zipfile.BadZipFile, OSError) as exc:
            raise SSPError(f"{path}: not a readable SSP archive ({exc})") from None
    return sorted(names, key=lambda n: (n != DEFAULT_VARIANT, n))


def _parse(path: Path, validate: bool) -> etree._Element:
    if not path.is_file():
        raise SSPError(f"{path}: no such file")
    try:
        root = etree.parse(str(path)).getroot()
    except etree.XMLSyntaxError as exc:
        raise SSPError(f"{path}: not well-formed XML ({exc})") from None
    if validate:
        problems = validate_tree(root, path.name)
        if problems:
            raise SSPError("schema violations:\n  " + "\n  ".join(problems))
    return root


def _resolve_uri(base_dir: Path, uri: str, what: str) -> Path:
    parts = urllib.parse.urlparse(uri)
    if parts.fragment:
        raise SSPError(f"{what}: {uri!r}: references into other SSD/SSP files (fragment identifiers) "
                       "are not supported")
    if parts.scheme == "file":
        return Path(urllib.request.url2pathname(parts.path))
    if parts.scheme:
        raise SSPError(f"{what}: {uri!r}: only relative URIs and file: URIs are supported")
    return (base_dir / urllib.parse.unquote(parts.path)).resolve()


# --------------------------------------------------------------------------
# FMU variables (for checking parameter bindings)
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class _Var:
    type: str                 # SSP type of the variable: Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    initial: str | None
    unit: str | None

    @property
    def settable_before_init(self) -> bool:
        """FMI 2/3: variability not constant and initial exact/approx (SSP 1.0, ParameterBinding)."""
        if self.variability == "constant":
            return False
        if self.causality in ("parameter", "input", "structuralParameter"):
            return True
        return self.initial in ("exact", "approx")


_FMI_TO_SSP = {
    "Real": "Real", "Float64": "Real", "Float32": "Real",
    "Integer": "Integer", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer", "UInt16": "Integer",
    "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer",
    "Enumeration": "Enumeration", "Boolean": "Boolean", "String": "String", "Binary": "Binary",
    "Clock": "Clock",
}


@functools.lru_cache(maxsize=32)
def _fmu_variables_cached(path: str, mtime: float) -> dict[str, _Var]:
    from fmpy import read_model_description

    md = read_model_description(path, validate=False)
    out = {}
    for v in md.modelVariables:
        initial = v.initial
        if initial is None and v.start is not None:
            initial = "exact"
        out[v.name] = _Var(_FMI_TO_SSP.get(v.type, v.type), v.causality, v.variability, initial, v.unit)
    return out


def fmu_variables(path: Path) -> dict[str, _Var]:
    try:
        return _fmu_variables_cached(str(path), path.stat().st_mtime)
    except FileNotFoundError:
        raise SSPError(f"{path}: FMU not found") from None
    except Exception as exc:  # fmpy raises plain Exceptions for broken FMUs
        raise SSPError(f"{path}: cannot read the FMU's modelDescription.xml ({exc})") from None


# --------------------------------------------------------------------------
# parameter sets and mappings
# --------------------------------------------------------------------------

def _convert(kind: str, text: str, where: str) -> Any:
    try:
        if kind == "Real":
            return float(text)
        if kind == "Integer":
            return int(text)
        if kind == "Boolean":
            if text in ("true", "1"):
                return True
            if text in ("false", "0"):
                return False
            raise ValueError(text)
        return text
    except (TypeError, ValueError):
        raise SSPError(f"{where}: {text!r} is not a valid {kind}") from None


def _parameter_set(elem: etree._Element, where: str) -> list[Parameter]:
    name = elem.get("name", "")
    origin = f"{where} (ParameterSet {name})" if name else where
    out = []
    for p in elem.findall("ssv:Parameters/ssv:Parameter", NS):
        pname = p.get("name")
        typed = [c for c in p if isinstance(c.tag, str) and etree.QName(c).namespace == NS["ssv"]]
        if not typed:
            raise SSPError(f"{origin}: parameter {pname!r} has no value element")
        kind = etree.QName(typed[0]).localname
        if kind == "Binary":
            raise SSPError(f"{origin}: parameter {pname!r}: Binary values are not supported")
        value = _convert(kind, typed[0].get("value"), f"{origin}: parameter {pname!r}")
        out.append(Parameter(pname, kind, value, origin))
    return out


@dataclass
class _MappingEntry:
    target: str
    factor: float = 1.0
    offset: float = 0.0
    table: dict | None = None     # Boolean/Integer/Enumeration mapping: source value -> target value


def _mapping(elem: etree._Element, where: str) -> dict[str, _MappingEntry]:
    out = {}
    for e in elem.findall("ssm:MappingEntry", NS):
        entry = _MappingEntry(e.get("target"))
        lin = e.find("ssc:LinearTransformation", NS)
        if lin is not None:
            entry.factor = float(lin.get("factor", "1.0"))
            entry.offset = float(lin.get("offset", "0.0"))
        for tag, kind in (("BooleanMappingTransformation", "Boolean"),
                          ("IntegerMappingTransformation", "Integer"),
                          ("EnumerationMappingTransformation", "String")):
            t = e.find(f"ssc:{tag}", NS)
            if t is not None:
                entry.table = {_convert(kind, m.get("source"), where): _convert(kind, m.get("target"), where)
                               for m in t.findall("ssc:MapEntry", NS)}
        out[e.get("source")] = entry
    return out


def _apply_mapping(p: Parameter, mapping: dict[str, _MappingEntry]) -> Parameter:
    entry = mapping.get(p.name)
    if entry is None:
        return p
    value = p.value
    if entry.table is not None:
        if value not in entry.table:
            raise SSPError(f"{p.origin}: value {value!r} of {p.name!r} is not in its mapping table")
        value = entry.table[value]
    elif p.type == "Real":
        value = entry.factor * value + entry.offset
    return Parameter(entry.target, p.type, value, p.origin + f", mapped {p.name} -> {entry.target}")


def _bindings(elem: etree._Element, ssd_dir: Path, validate: bool, label: str) -> list[Parameter]:
    """The values of every ParameterBinding of an element, in document order, names prefixed and mapped."""
    out: list[Parameter] = []
    for b in elem.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        btype = b.get("type", "application/x-ssp-parameter-set")
        if btype != "application/x-ssp-parameter-set":
            raise SSPError(f"{label}: parameter binding of type {btype!r} is not supported")

        def base_for(node: etree._Element) -> Path:
            if node.get("sourceBase", "SSD") == "component":
                raise SSPError(f"{label}: parameter sources inside the component (sourceBase='component') "
                               "are not supported")
            return ssd_dir

        source = b.get("source")
        if source:
            path = _resolve_uri(base_for(b), source, label)
            root = _parse(path, validate)
            if etree.QName(root).localname != "ParameterSet":
                raise SSPError(f"{path}: expected an ssv:ParameterSet document")
            params = _parameter_set(root, source)
        else:
            inline = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            if inline is None:
                continue
            if validate:
                problems = validate_tree(inline, f"{label} (inline parameter set)")
                if problems:
                    raise SSPError("schema violations:\n  " + "\n  ".join(problems))
            params = _parameter_set(inline, f"{label} (inline)")
        prefix = b.get("prefix", "")
        if prefix:
            params = [Parameter(prefix + p.name, p.type, p.value, p.origin) for p in params]
        m = b.find("ssd:ParameterMapping", NS)
        if m is not None:
            msource = m.get("source")
            if msource:
                mpath = _resolve_uri(base_for(m), msource, label)
                mroot = _parse(mpath, validate)
                mapping = _mapping(mroot, msource)
            else:
                inline_m = m.find("ssm:ParameterMapping", NS)
                mapping = _mapping(inline_m, f"{label} (inline mapping)") if inline_m is not None else {}
            params = [_apply_mapping(p, mapping) for p in params]
        out += params
    return out


# --------------------------------------------------------------------------
# the system tree
# --------------------------------------------------------------------------

@dataclass
class _Node:
    """A connector in the flattened tree: of a component (is_component) or of a (sub-)system."""
    owner: str           # full path of the component or system ("" for the top-level system)
    name: str
    kind: str
    is_component: bool


@dataclass
class _Tree:
    components: list[Component] = field(default_factory=list)
    nodes: dict[tuple[str, str], _Node] = field(default_factory=dict)
    edges: dict[tuple[str, str], list[tuple[tuple[str, str], float, float]]] = field(default_factory=dict)
    # (depth, parameter with a name relative to the top-level system)
    values: list[tuple[int, int, Parameter]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _connectors(elem: etree._Element) -> dict[str, Connector]:
    out = {}
    for c in elem.findall("ssd:Connectors/ssd:Connector", NS):
        ctype, unit = None, None
        for child in c:
            if isinstance(child.tag, str) and etree.QName(child).namespace == NS["ssc"]:
                ctype = etree.QName(child).localname
                unit = child.get("unit")
                break
        out[c.get("name")] = Connector(c.get("name"), c.get("kind"), ctype, unit)
    return out


def _walk(system: etree._Element, path: str, depth: int, ssd_dir: Path, tree: _Tree, validate: bool,
          label: str) -> None:
    for name, con in _connectors(system).items():
        tree.nodes[(path, name)] = _Node(path, name, con.kind, False)
    order = len(tree.values)
    for p in _bindings(system, ssd_dir, validate, f"{label}: system {path or system.get('name')!r}"):
        # system-level names are relative to this system: prepend its path
        tree.values.append((depth, order, Parameter(_join(path, p.name), p.type, p.value, p.origin)))
        order += 1
    elements = system.find("ssd:Elements", NS)
    for elem in (elements if elements is not None else []):
        if not isinstance(elem.tag, str):
            continue
        tag = etree.QName(elem).localname
        full = _join(path, elem.get("name"))
        if tag == "System":
            _walk(elem, full, depth + 1, ssd_dir, tree, validate, label)
        elif tag == "Component":
            _component(elem, full, depth + 1, ssd_dir, tree, validate, label)
        else:
            tree.warnings.append(f"{label}: {tag} {full!r} is not supported and was ignored")
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        a = (_join(path, c.get("startElement")) if c.get("startElement") else path, c.get("startConnector"))
        b = (_join(path, c.get("endElement")) if c.get("endElement") else path, c.get("endConnector"))
        for end in (a, b):
            if end not in tree.nodes:
                raise SSPError(f"{label}: connection {a[0]}.{a[1]} -> {b[0]}.{b[1]}: "
                               f"{end[0] or 'the system'} has no connector {end[1]!r}")
        factor, offset = 1.0, 0.0
        lin = c.find("ssc:LinearTransformation", NS)
        if lin is None:
            lin = c.find("ssd:LinearTransformation", NS)  # written by some tools, not SSP 1.0
        if lin is not None:
            factor, offset = float(lin.get("factor", "1.0")), float(lin.get("offset", "0.0"))
        for tag in ("BooleanMappingTransformation", "IntegerMappingTransformation",
                    "EnumerationMappingTransformation"):
            if c.find(f"ssc:{tag}", NS) is not None:
                raise SSPError(f"{label}: connection {a[1]} -> {b[1]}: {tag} is not supported")
        # the edge carries the transformation of the data flowing from `a` to `b`;
        # the direction is decided later from the connector kinds
        tree.edges.setdefault(a, []).append((b, factor, offset))
        tree.edges.setdefault(b, []).append((a, factor, offset))


def _component(elem: etree._Element, full: str, depth: int, ssd_dir: Path, tree: _Tree, validate: bool,
               label: str) -> None:
    ctype = elem.get("type", "application/x-fmu-sharedlibrary")
    if ctype != "application/x-fmu-sharedlibrary":
        raise SSPError(f"{label}: component {full!r} of type {ctype!r}: only FMU components are supported")
    source = elem.get("source")
    path = _resolve_uri(ssd_dir, source, f"{label}: component {full!r}")
    if not path.is_file():
        raise SSPError(f"{label}: component {full!r}: FMU {source!r} not found")
    connectors = _connectors(elem)
    hint = None
    for ann in elem.findall("ssd:Annotations/ssc:Annotation", NS):
        if ann.get("type") == OSP_ANNOTATION:
            h = ann.find(f"{{{OSP_NS}}}StepSizeHint")
            if h is not None:
                hint = float(h.get("value"))
    comp = Component(full, source, path, elem.get("implementation", "any"), connectors, {}, hint)
    tree.components.append(comp)
    for name, con in connectors.items():
        tree.nodes[(full, name)] = _Node(full, name, con.kind, True)
    order = len(tree.values)
    for p in _bindings(elem, ssd_dir, validate, f"{label}: component {full!r}"):
        tree.values.append((depth, order, Parameter(_join(full, p.name), p.type, p.value, p.origin)))
        order += 1


def _trace_sources(tree: _Tree, start: tuple[str, str]) -> tuple[list, list]:
    """Component outputs that feed `start` (through system connectors) and the system connectors
    where the chain ends unconnected; each with the linear map (factor, offset) to `start`."""
    sources, open_ends = [], []
    seen = {start}
    stack = [(start, 1.0, 0.0)]
    while stack:
        node, a, b = stack.pop()
        fed = False
        for other, f, o in tree.edges.get(node, []):
            if other in seen:
                continue
            seen.add(other)
            n = tree.nodes[other]
            # value at `node` = f * value at `other` + o, so start = a * (f x + o) + b
            fa, fb = a * f, a * o + b
            if n.is_component:
                if n.kind in ("output", "calculatedParameter"):
                    sources.append((other, fa, fb))
                    fed = True
            else:
                stack.append((other, fa, fb))
                fed = True
        if not tree.nodes[node].is_component and not fed:
            open_ends.append((node, a, b))
    return sources, open_ends


def read_ssp(path: str | Path, variant: str | None = None, validate: bool = True) -> SystemDescription:
    """Read one variant (default SystemStructure.ssd) of an .ssp archive, a package directory or an .ssd."""
    path = Path(path)
    root_dir, keep = _package_root(path)
    if path.is_file() and path.suffix == ".ssd" and variant is None:
        ssd_path = path
    else:
        name = variant or DEFAULT_VARIANT
        ssd_path = root_dir / name
        if not ssd_path.is_file():
            raise SSPError(f"{path}: no variant {name!r} (variants: {', '.join(list_variants(path))})")
    label = ssd_path.name
    root = _parse(ssd_path, validate)
    if etree.QName(root).localname != "SystemStructureDescription":
        raise SSPError(f"{ssd_path}: expected an ssd:SystemStructureDescription document")
    system = root.find("ssd:System", NS)
    tree = _Tree()
    _walk(system, "", 0, ssd_path.parent, tree, validate, label)

    # connections in data-flow direction, through sub-system connectors
    connections, system_inputs = [], {}
    for comp in tree.components:
        for cname, con in comp.connectors.items():
            if con.kind not in ("input", "parameter"):
                continue
            sources, open_ends = _trace_sources(tree, (comp.name, cname))
            if len(sources) > 1:
                names = ", ".join(f"{owner}.{var}" for (owner, var), _, _ in sources)
                raise SSPError(f"{label}: input {comp.name}.{cname} is driven by several outputs: {names}")
            if sources:
                (scomp, svar), f, o = sources[0]
                connections.append(Connection(scomp, svar, comp.name, cname, f, o))
            for (owner, sname), f, o in open_ends:
                system_inputs.setdefault(_join(owner, sname), []).append((comp.name, cname, f, o))

    # parameter values: deepest level first, so enclosing systems override (SSP 1.0 precedence)
    by_name = {c.name: c for c in tree.components}
    variables = {c.name: fmu_variables(c.path) for c in tree.components}
    for _, _, p in sorted(tree.values, key=lambda x: (-x[0], x[1])):
        targets = []
        if p.name in system_inputs:
            targets = [(by_name[c], v, p.value * f + o if p.type == "Real" else p.value)
                       for c, v, f, o in system_inputs[p.name]]
        else:
            comp = _owner(p.name, by_name)
            if comp is not None:
                targets = [(comp, p.name[len(comp.name) + 1:], p.value)]
        if not targets:
            tree.warnings.append(f"{p.origin}: {p.name!r} matches no component variable; ignored")
            continue
        for comp, var, value in targets:
            v = variables[comp.name].get(var)
            if v is None:
                tree.warnings.append(f"{p.origin}: component {comp.name!r} has no variable {var!r}; ignored")
            elif not v.settable_before_init:
                tree.warnings.append(f"{p.origin}: {comp.name}.{var} (causality {v.causality}, variability "
                                     f"{v.variability}) cannot be set before initialisation; ignored")
            elif not _compatible(p.type, v.type):
                tree.warnings.append(f"{p.origin}: {comp.name}.{var} is {v.type}, the binding gives "
                                     f"{p.type} {p.value!r}; ignored")
            else:
                comp.parameters[var] = Parameter(var, _value_type(p.type, v.type), value, p.origin)

    start, stop, step = 0.0, None, None
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        start = float(exp.get("startTime", "0.0"))
        stop = float(exp.get("stopTime")) if exp.get("stopTime") is not None else None
        for ann in exp.findall("ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") == OSP_ANNOTATION:
                alg = ann.find(f"{{{OSP_NS}}}Algorithm/{{{OSP_NS}}}FixedStepAlgorithm")
                if alg is not None:
                    step = float(alg.get("baseStepSize"))
    if step is None:
        fsm = system.find("ssd:SimulationInformation/ssd:FixedStepMaster", NS)
        if fsm is not None:
            step = float(fsm.get("stepSize"))
    desc = SystemDescription(root.get("name"), tree.components, connections, start, stop, step,
                             path, ssd_path.name, tree.warnings, keep)
    try:
        desc.check()
    except SystemDescriptionError as exc:
        raise SSPError(f"{label}: {exc}") from None
    return desc


def _owner(name: str, components: dict[str, Component]) -> Component | None:
    """The component whose path is the longest prefix of a hierarchical variable name."""
    best = None
    for cname, comp in components.items():
        if name.startswith(cname + ".") and (best is None or len(cname) > len(best.name)):
            best = comp
    return best


def _compatible(given: str, variable: str) -> bool:
    if given == variable:
        return True
    return (given, variable) in {("Integer", "Enumeration"), ("Integer", "Real"), ("String", "Enumeration")}


def _value_type(given: str, variable: str) -> str:
    return "Real" if variable == "Real" else given
