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

Hostile packages are refused (:class:`SSPError`, naming the member/component and the limit):
archives over the :class:`PackageLimits` (the .ssp and each FMU in it), names and URIs that leave
the package (``file:`` URIs outside it only with ``allow_external``), connections joining two
outputs or two inputs, connectors whose type or kind disagrees with the FMU's variable.

It is one module because reading an SSD is one recursive walk in which the
package's files, the parameter bindings and the connectors are resolved against each other (a
binding's file is a URI of the package, a connector is checked against its FMU's variables);
package access (:class:`PackageLimits`, :func:`check_archive`, :func:`open_package`) is the part
other modules use without the walk.
"""
from __future__ import annotations

import dataclasses
import functools
import os
import shutil
import tempfile
import urllib.parse
import urllib.request
import weakref
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lxml import etree

from ..errors import PackageError
from .fmi import FMI_TO_SSP
from .schema import NS, PARSER, validate_tree
from .system import Component, Connection, Connector, Parameter, SystemDescription, SystemDescriptionError

DEFAULT_VARIANT = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"


class SSPError(PackageError):
    """The package cannot be read: missing file, invalid XML, unsupported construct."""


# --------------------------------------------------------------------------
# package access
# --------------------------------------------------------------------------

#: set to "1" to let URIs reach FMUs and parameter files outside the package (read_ssp(allow_external=True))
ALLOW_EXTERNAL_ENV = "SATFMU_SSP_ALLOW_EXTERNAL"
#: raises the package limits, e.g. "total=2G,member=1G,ratio=500,members=50000,xml=256M"
LIMITS_ENV = "SATFMU_SSP_LIMITS"
_XML_SUFFIXES = (".ssd", ".ssv", ".ssm", ".ssb", ".xml")
_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30}


@dataclass(frozen=True)
class PackageLimits:
    """What one archive (the .ssp, and each FMU inside it, which the master extracts) may hold.

    The study's package holds 69 members, 4 MiB uncompressed, the largest FMU 0.8 MiB, ratios up
    to 16 (its .ssd files); an FMU's members compress at most 12:1. Raise the limits with the
    environment variable ``SATFMU_SSP_LIMITS`` ("total=2G,member=1G,ratio=500") or the ``limits``
    argument of :func:`read_ssp`.

    Parameters
    ----------
    total : int, optional
        Uncompressed bytes of all members (default 512 MiB).
    member : int, optional
        Uncompressed bytes of one member (default 256 MiB).
    xml : int, optional
        Bytes of one XML document (default 64 MiB).
    ratio : float, optional
        Largest uncompressed / compressed size of a member over 1 MiB (default 100).
    members : int, optional
        Number of members (default 10 000).
    """
    total: int = 512 * 2**20      # uncompressed bytes of all members
    member: int = 256 * 2**20     # uncompressed bytes of one member
    xml: int = 64 * 2**20         # one XML document (.ssd, .ssv, .ssm, .ssb, modelDescription.xml)
    ratio: float = 100.0          # uncompressed / compressed size of a member larger than 1 MiB
    members: int = 10_000         # number of members

    @classmethod
    def from_env(cls) -> "PackageLimits":
        spec = os.environ.get(LIMITS_ENV, "").strip()
        if not spec:
            return cls()
        values: dict[str, Any] = {}
        for item in spec.split(","):
            key, _, text = item.strip().partition("=")
            key, text = key.strip(), text.strip().upper().removesuffix("IB").removesuffix("B")
            try:
                if key == "ratio":
                    values[key] = float(text)
                elif key in ("total", "member", "xml", "members"):
                    unit = text[-1:] if text[-1:] in _UNITS else ""
                    values[key] = int(float(text[:len(text) - len(unit)]) * _UNITS[unit])
                else:
                    raise ValueError(key)  # internal
                if not values[key] > 0:
                    raise ValueError(text)  # internal
            except (ValueError, IndexError):
                raise SSPError(f"{LIMITS_ENV}={spec!r}: expected comma-separated total=, member=, xml= (bytes, "
                               f"K/M/G suffixes), ratio= and members= with positive values; {item!r} is not "
                               "one") from None
        return cls(**values)


def _mib(n: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n:.0f} bytes"


def check_archive(zf: zipfile.ZipFile, label: str, limits: PackageLimits | None = None) -> list[zipfile.ZipInfo]:
    """The members of an archive, after checking their names (relative, no ``..``) and the limits.

    Parameters
    ----------
    zf : zipfile.ZipFile
        The open archive.
    label : str
        The archive's name, for the messages.
    limits : PackageLimits, optional
        The limits; default :meth:`PackageLimits.from_env`.

    Returns
    -------
    list of zipfile.ZipInfo
        The archive's members.

    Raises
    ------
    SSPError
        When a member's name leaves the folder or a limit is exceeded.
    """
    limits = limits or PackageLimits.from_env()
    hint = f"(raise it with {LIMITS_ENV})"
    infos = zf.infolist()
    if len(infos) > limits.members:
        raise SSPError(f"{label}: {len(infos)} members, more than the limit of {limits.members} {hint}")
    total = 0
    for info in infos:
        name = info.filename
        parts = name.replace("\\", "/").split("/")
        if name.startswith(("/", "\\")) or ".." in parts or "\0" in name or parts[0][1:2] == ":":
            raise SSPError(f"{label}: member {name!r} would be extracted outside the package folder")
        size = info.file_size
        if size > limits.member:
            raise SSPError(f"{label}: member {name!r} expands to {_mib(size)}, more than the per-member "
                           f"limit of {_mib(limits.member)} {hint}")
        if name.lower().endswith(_XML_SUFFIXES) and size > limits.xml:
            raise SSPError(f"{label}: XML document {name!r} expands to {_mib(size)}, more than the limit of "
                           f"{_mib(limits.xml)} {hint}")
        if size > 2**20 and size > limits.ratio * max(info.compress_size, 1):
            raise SSPError(f"{label}: member {name!r} expands {size / max(info.compress_size, 1):.0f}-fold "
                           f"({_mib(info.compress_size)} to {_mib(size)}), more than the compression-ratio "
                           f"limit of {limits.ratio:g} {hint}")
        total += size
        if total > limits.total:
            raise SSPError(f"{label}: the members expand to more than the limit of {_mib(limits.total)} in all "
                           f"{hint}")
    return infos


class _Workdir:
    """An extracted .ssp in a private folder (mkdtemp, 0700); removed when the last description that
    uses it is gone (or at exit), and at once if the extraction fails."""

    def __init__(self, archive: Path, limits: PackageLimits):
        self.path = Path(tempfile.mkdtemp(prefix="satfmu_ssp_"))
        self._finalizer = weakref.finalize(self, shutil.rmtree, str(self.path), True)
        try:
            with zipfile.ZipFile(archive) as zf:
                for info in check_archive(zf, str(archive), limits):
                    self._extract(zf, info, archive)
        except (zipfile.BadZipFile, OSError, EOFError, zlib.error, NotImplementedError) as exc:
            self._finalizer()
            raise SSPError(f"{archive}: not a readable SSP archive ({exc})") from None
        except BaseException:
            self._finalizer()
            raise

    def _extract(self, zf: zipfile.ZipFile, info: zipfile.ZipInfo, archive: Path) -> None:
        target = self.path.joinpath(*[p for p in info.filename.replace("\\", "/").split("/") if p])
        if info.is_dir():
            target.mkdir(parents=True, exist_ok=True)
            return
        target.parent.mkdir(parents=True, exist_ok=True)
        written = 0
        with zf.open(info) as src, open(target, "wb") as dst:
            while chunk := src.read(2**20):
                written += len(chunk)
                if written > info.file_size:   # zipfile stops at the declared size; never trust it alone
                    raise SSPError(f"{archive}: member {info.filename!r} holds more than the "
                                   f"{info.file_size} bytes its header declares")
                dst.write(chunk)

    def close(self) -> None:
        self._finalizer()


#: one extraction per package file (path, modification time, size) while anything uses it
_EXTRACTED: "weakref.WeakValueDictionary[tuple, _Workdir]" = weakref.WeakValueDictionary()


def _package_root(path: Path, limits: PackageLimits | None = None) -> tuple[Path, Any]:
    """(directory holding the SSD files, object keeping it alive)."""
    if not path.exists():
        raise SSPError(f"{path}: no such file or directory")
    if path.is_dir():
        return path.resolve(), None
    if path.suffix == ".ssp" or zipfile.is_zipfile(path):
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
        work = _EXTRACTED.get(key)
        if work is None:
            work = _Workdir(path, limits or PackageLimits.from_env())
            _EXTRACTED[key] = work
        return work.path.resolve(), work
    if path.suffix == ".ssd":
        return path.parent.resolve(), None
    raise SSPError(f"{path}: expected an .ssp archive, an extracted package directory or an .ssd file")


class Package:
    """An opened package (``with open_package(path) as pkg``): an archive stays extracted, once, for
    every :func:`read_ssp` of it until the package and the descriptions read from it are gone."""

    def __init__(self, path: Path, limits: PackageLimits | None = None):
        self.path = path
        self.root, self._keep = _package_root(path, limits)

    def __enter__(self) -> "Package":
        return self

    def __exit__(self, *exc) -> None:
        self._keep = None


def open_package(path: str | Path, limits: PackageLimits | None = None) -> Package:
    """An opened SSP package or folder (:class:`Package`), to use in a ``with`` block.

    Parameters
    ----------
    path : str or Path
        The .ssp archive or an extracted package folder.
    limits : PackageLimits, optional
        The archive's limits; default :meth:`PackageLimits.from_env`.

    Returns
    -------
    Package
        The package, extracted once for every :func:`read_ssp` of it.
    """
    return Package(Path(path), limits)


def list_variants(path: str | Path) -> list[str]:
    """The .ssd files at the root of a package, SystemStructure.ssd first.

    Parameters
    ----------
    path : str or Path
        An .ssp archive, a package directory or an .ssd file.

    Returns
    -------
    list of str
        The variants' file names (an .ssd file: its own name).

    Raises
    ------
    SSPError
        The path is not a readable SSP archive.
    """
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


def _parse(path: Path, validate: bool, limits: PackageLimits) -> etree._Element:
    if not path.is_file():
        raise SSPError(f"{path}: no such file")
    if path.stat().st_size > limits.xml:
        raise SSPError(f"{path}: {_mib(path.stat().st_size)}, more than the limit of {_mib(limits.xml)} for an XML "
                       f"document (raise it with {LIMITS_ENV})")
    try:
        root = etree.parse(str(path), PARSER).getroot()
    except etree.XMLSyntaxError as exc:
        raise SSPError(f"{path}: not well-formed XML ({exc})") from None
    if validate:
        problems = validate_tree(root, path.name)
        if problems:
            raise SSPError("schema violations:\n  " + "\n  ".join(problems))
    return root


@dataclass(frozen=True)
class _Ctx:
    """Where URIs of one SSD resolve: its folder, inside the package root unless external files are allowed."""
    ssd_dir: Path
    root: Path
    allow_external: bool
    limits: PackageLimits


def _resolve_uri(ctx: _Ctx, uri: str, what: str) -> Path:
    parts = urllib.parse.urlparse(uri)
    if parts.fragment:
        raise SSPError(f"{what}: {uri!r}: references into other SSD/SSP files (fragment identifiers) "
                       "are not supported")
    if parts.scheme == "file":
        path = Path(urllib.request.url2pathname(parts.path)).resolve()
    elif parts.scheme:
        raise SSPError(f"{what}: {uri!r}: only relative URIs and file: URIs are supported")
    else:
        path = (ctx.ssd_dir / urllib.parse.unquote(parts.path)).resolve()
    if not ctx.allow_external and not path.is_relative_to(ctx.root):
        raise SSPError(f"{what}: {uri!r} points outside the package ({path}); refused unless external files "
                       f"are allowed (read_ssp(..., allow_external=True) or {ALLOW_EXTERNAL_ENV}=1)")
    return path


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




@functools.lru_cache(maxsize=32)
def _fmu_variables_cached(path: str, mtime: float) -> dict[str, _Var]:
    from fmpy import read_model_description

    md = read_model_description(path, validate=False)
    out = {}
    for v in md.modelVariables:
        initial = v.initial
        if initial is None and v.start is not None:
            initial = "exact"
        out[v.name] = _Var(FMI_TO_SSP.get(v.type, v.type), v.causality, v.variability, initial, v.unit)
    return out


def fmu_variables(path: Path) -> dict[str, _Var]:
    """The variables of an FMU's modelDescription.xml by name, read once per file version (path, mtime).

    Parameters
    ----------
    path : Path
        The FMU.

    Returns
    -------
    dict
        Variable name -> its SSP type, causality, variability, initial and unit.

    Raises
    ------
    SSPError
        When the FMU is missing or its modelDescription.xml cannot be read.
    """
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
            raise ValueError(text)  # internal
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


def _bindings(elem: etree._Element, ctx: _Ctx, validate: bool, label: str) -> list[Parameter]:
    """The values of every ParameterBinding of an element, in document order, names prefixed and mapped."""
    out: list[Parameter] = []
    for b in elem.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        btype = b.get("type", "application/x-ssp-parameter-set")
        if btype != "application/x-ssp-parameter-set":
            raise SSPError(f"{label}: parameter binding of type {btype!r} is not supported")

        def base_for(node: etree._Element) -> _Ctx:
            if node.get("sourceBase", "SSD") == "component":
                raise SSPError(f"{label}: parameter sources inside the component (sourceBase='component') "
                               "are not supported")
            return ctx

        source = b.get("source")
        if source:
            path = _resolve_uri(base_for(b), source, label)
            root = _parse(path, validate, ctx.limits)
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
                mroot = _parse(mpath, validate, ctx.limits)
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


def _walk(system: etree._Element, path: str, depth: int, ctx: _Ctx, tree: _Tree, validate: bool,
          label: str) -> None:
    for name, con in _connectors(system).items():
        tree.nodes[(path, name)] = _Node(path, name, con.kind, False)
    order = len(tree.values)
    for p in _bindings(system, ctx, validate, f"{label}: system {path or system.get('name')!r}"):
        # system-level names are relative to this system: prepend its path
        tree.values.append((depth, order, Parameter(_join(path, p.name), p.type, p.value, p.origin)))
        order += 1
    elements = system.find("ssd:Elements", NS)
    for elem in (elements if elements is not None else []):
        if not isinstance(elem.tag, str):
            continue
        tag = etree.QName(elem).localname
        full = _join(path, _element_name(elem, tag, path, label))
        if tag == "System":
            _walk(elem, full, depth + 1, ctx, tree, validate, label)
        elif tag == "Component":
            _component(elem, full, depth + 1, ctx, tree, validate, label)
        else:
            tree.warnings.append(f"{label}: {tag} {full!r} is not supported and was ignored")
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        a = (_join(path, c.get("startElement")) if c.get("startElement") else path, c.get("startConnector"))
        b = (_join(path, c.get("endElement")) if c.get("endElement") else path, c.get("endConnector"))
        for end in (a, b):
            if end not in tree.nodes:
                raise SSPError(f"{label}: connection {a[0]}.{a[1]} -> {b[0]}.{b[1]}: "
                               f"{end[0] or 'the system'} has no connector {end[1]!r}")
        _check_direction(tree.nodes[a], tree.nodes[b], path, label)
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


def _element_name(elem: etree._Element, tag: str, path: str, label: str) -> str:
    """An element's name, refused if a folder named after it would leave its parent ("", ".", "..",
    separators, control characters): hosts (our master among them) extract each FMU into a folder
    named after its component."""
    name = elem.get("name") or ""
    if name.strip() in ("", ".", "..") or any(ch in name for ch in "/\\") or any(ord(ch) < 32 for ch in name):
        where = f" in {path!r}" if path else ""
        raise SSPError(f"{label}: {tag} name {name!r}{where} is not allowed (empty, '.', '..', path separators "
                       "and control characters could place files outside their folder)")
    return name


_SOURCE_KINDS = ("output", "calculatedParameter")


def _role(node: _Node, path: str) -> str | None:
    """"source" or "sink" of a connector in a connection of system `path`; None for inout. A system's
    own input is a source inside it, its output a sink."""
    if node.kind == "inout":
        return None
    source = node.kind in _SOURCE_KINDS
    if not node.is_component and node.owner == path:
        source = not source
    return "source" if source else "sink"


def _check_direction(a: _Node, b: _Node, path: str, label: str) -> None:
    ra, rb = _role(a, path), _role(b, path)
    if ra is not None and ra == rb:
        def desc(n: _Node) -> str:
            own = " (the system's own)" if not n.is_component and n.owner == path else ""
            return f"{_join(n.owner, n.name)} is {n.kind}{own}"
        what = "data sources (outputs)" if ra == "source" else "data sinks (inputs)"
        raise SSPError(f"{label}: connection {_join(a.owner, a.name)} -> {_join(b.owner, b.name)}: both ends are "
                       f"{what}: {desc(a)}, {desc(b)}; a connection joins an output to an input")



def _component(elem: etree._Element, full: str, depth: int, ctx: _Ctx, tree: _Tree, validate: bool,
               label: str) -> None:
    ctype = elem.get("type", "application/x-fmu-sharedlibrary")
    if ctype != "application/x-fmu-sharedlibrary":
        raise SSPError(f"{label}: component {full!r} of type {ctype!r}: only FMU components are supported")
    source = elem.get("source")
    path = _resolve_uri(ctx, source, f"{label}: component {full!r}")
    if not path.is_file():
        raise SSPError(f"{label}: component {full!r}: FMU {source!r} not found")
    try:    # the master extracts the FMU: the package limits hold for it too
        with zipfile.ZipFile(path) as zf:
            check_archive(zf, f"{label}: component {full!r}: FMU {source!r}", ctx.limits)
    except (zipfile.BadZipFile, OSError) as exc:
        raise SSPError(f"{label}: component {full!r}: FMU {source!r} is not a readable FMU archive ({exc})") from None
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
    for p in _bindings(elem, ctx, validate, f"{label}: component {full!r}"):
        tree.values.append((depth, order, Parameter(_join(full, p.name), p.type, p.value, p.origin)))
        order += 1


_CAUSALITY_ROLE = {"output": "source", "calculatedParameter": "source", "input": "sink", "parameter": "sink",
                   "structuralParameter": "sink"}


def _check_connectors(comp: Component, variables: dict[str, _Var], tree: _Tree, label: str) -> None:
    """Every connector of a component against the FMU's variable of its name: the same type and a
    kind that matches the causality (errors); a connector the FMU lacks is an error when connected."""
    for cname, con in comp.connectors.items():
        where = f"{label}: component {comp.name!r}: connector {cname!r}"
        var = variables.get(cname)
        if var is None:
            if (comp.name, cname) in tree.edges:
                raise SSPError(f"{where} is connected but {comp.path.name} has no variable {cname!r}")
            tree.warnings.append(f"{where}: {comp.path.name} has no variable {cname!r}; the connector is unused")
            continue
        if con.type is not None and con.type != var.type and (con.type, var.type) != ("Integer", "Enumeration"):
            raise SSPError(f"{where} is typed {con.type}, the FMU's variable {cname!r} is {var.type}")
        role = _role(_Node(comp.name, cname, con.kind, True), "")
        if role is not None and _CAUSALITY_ROLE.get(var.causality) not in (None, role):
            raise SSPError(f"{where} is of kind {con.kind}, the FMU's variable {cname!r} has causality "
                           f"{var.causality}")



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


def read_ssp(path: str | Path, variant: str | None = None, validate: bool = True,
             allow_external: bool | None = None, limits: PackageLimits | None = None) -> SystemDescription:
    """Read one variant (default SystemStructure.ssd) of an .ssp archive, a package directory or an .ssd.

    An archive is extracted once into a private folder while descriptions read from it live (every
    variant shares it), after checking its members against ``limits`` (default
    :meth:`PackageLimits.from_env`). URIs (FMUs, parameter files) must stay inside the package unless
    ``allow_external`` (default: environment variable ``SATFMU_SSP_ALLOW_EXTERNAL=1``).

    Parameters
    ----------
    path : str or Path
        An .ssp archive, a package directory or an .ssd file.
    variant : str or None
        The .ssd file name inside the package; None: ``SystemStructure.ssd`` (or the .ssd given).
    validate : bool
        Check every XML document against the SSP 1.0 schemas.
    allow_external : bool or None
        Allow ``file:`` URIs outside the package; None: ``$SATFMU_SSP_ALLOW_EXTERNAL``.
    limits : PackageLimits or None
        Size limits of the archive and its FMUs; None: :meth:`PackageLimits.from_env`.

    Returns
    -------
    SystemDescription
        The flattened system with its bindings applied and the reader's warnings.

    Raises
    ------
    SSPError
        An unreadable or hostile package (over a limit, a URI leaving it), schema violations, an
        unknown variant, or connections and connectors that disagree with the FMUs.
    """
    path = Path(path)
    limits = limits or PackageLimits.from_env()
    if allow_external is None:
        allow_external = os.environ.get(ALLOW_EXTERNAL_ENV, "") not in ("", "0")
    root_dir, keep = _package_root(path, limits)
    try:
        desc = _read(path, root_dir, variant, validate, _Ctx(root_dir, root_dir, allow_external, limits))
    except BaseException:
        del keep        # a failed read leaves no extraction behind (the traceback keeps no reference)
        raise
    desc.workdir = keep
    return desc


def _read(path: Path, root_dir: Path, variant: str | None, validate: bool, ctx: _Ctx) -> SystemDescription:
    if path.is_file() and path.suffix == ".ssd" and variant is None:
        ssd_path = path.resolve()
    else:
        name = variant or DEFAULT_VARIANT
        ssd_path = root_dir / name
        if "/" in name or "\\" in name or not ssd_path.is_file():
            raise SSPError(f"{path}: no variant {name!r} (variants: {', '.join(list_variants(path))})")
    ctx = dataclasses.replace(ctx, ssd_dir=ssd_path.parent)
    label = ssd_path.name
    root = _parse(ssd_path, validate, ctx.limits)
    if etree.QName(root).localname != "SystemStructureDescription":
        raise SSPError(f"{ssd_path}: expected an ssd:SystemStructureDescription document")
    system = root.find("ssd:System", NS)
    tree = _Tree()
    _walk(system, "", 0, ctx, tree, validate, label)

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
    for comp in tree.components:
        _check_connectors(comp, variables[comp.name], tree, label)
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
            elif not compatible_types(p.type, v.type):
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
                             path, ssd_path.name, tree.warnings)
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


def compatible_types(given: str, variable: str) -> bool:
    """A connector or parameter of SSP type ``given`` may stand for an FMU variable of SSP type ``variable``.

    Parameters
    ----------
    given : str
        The SSP type of the connector or parameter.
    variable : str
        The SSP type of the FMU variable.

    Returns
    -------
    bool
        True when they are the same or `given` may stand for `variable`.
    """
    if given == variable:
        return True
    return (given, variable) in {("Integer", "Enumeration"), ("Integer", "Real"), ("String", "Enumeration")}


def _value_type(given: str, variable: str) -> str:
    return "Real" if variable == "Real" else given


def read_for_run(path: Path, variant: str | None, step: float | None, stop: float | None,
                 error: type[Exception]) -> tuple[SystemDescription, float, float]:
    """A variant read (:func:`read_ssp`) for a run by another importer, and the run's step and stop time:
    the ones given, else the SSD's default experiment.

    Parameters
    ----------
    path : Path
        The .ssp archive, package directory or .ssd.
    variant : str or None
        The .ssd file name inside the package; None: the default one.
    step, stop : float or None
        The communication step and the stop time (s); None: the SSD's.
    error : type of Exception
        The importer's error class, raised when there is no step or stop time.

    Returns
    -------
    tuple
        (the system description, the step, the stop time).
    """
    desc = read_ssp(path, variant)
    step = desc.step_size if step is None else float(step)
    stop = desc.stop_time if stop is None else float(stop)
    if step is None or stop is None:
        raise error(f"{path}: give a step and a stop time (the SSD names none)")
    return desc, step, stop
