"""Validation of SSP 1.0 files against the normative XML schemas that fmpy ships."""
from __future__ import annotations

import functools
import zipfile
from pathlib import Path

from lxml import etree

NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
}

#: root element (namespace, local name) -> schema file
_SCHEMAS = {
    (NS["ssd"], "SystemStructureDescription"): "SystemStructureDescription.xsd",
    (NS["ssv"], "ParameterSet"): "SystemStructureParameterValues.xsd",
    (NS["ssm"], "ParameterMapping"): "SystemStructureParameterMapping.xsd",
    (NS["ssb"], "SignalDictionary"): "SystemStructureSignalDictionary.xsd",
}


def schema_dir() -> Path:
    import fmpy.ssp

    return Path(fmpy.ssp.__file__).parent / "schema"


@functools.lru_cache(maxsize=None)
def _schema(filename: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(schema_dir() / filename)))


def validate_tree(root: etree._Element, label: str) -> list[str]:
    """Problems of one SSP XML document (empty list = valid).

    Parameters
    ----------
    root : lxml.etree._Element
        The document's root element.
    label : str
        The document's name, for the messages.

    Returns
    -------
    list of str
        One message per problem.
    """
    qname = etree.QName(root)
    key = (qname.namespace, qname.localname)
    if key not in _SCHEMAS:
        return [f"{label}: root element {{{qname.namespace}}}{qname.localname} is not an SSP 1.0 document"]
    schema = _schema(_SCHEMAS[key])
    if schema.validate(root):
        return []
    return [f"{label}:{e.line}: {e.message}" for e in schema.error_log]


def validate_ssp(path: str | Path) -> list[str]:
    """Schema problems of every .ssd, .ssv and .ssm in an .ssp archive or directory, or of one file.

    Parameters
    ----------
    path : str or Path
        An .ssp archive, a package folder, or one .ssd/.ssv/.ssm/.ssb file.

    Returns
    -------
    list of str
        One message per problem (empty = valid).
    """
    path = Path(path)
    problems: list[str] = []
    suffixes = (".ssd", ".ssv", ".ssm", ".ssb")
    if path.is_dir():
        files = sorted(p for p in path.rglob("*") if p.suffix in suffixes)
        if not (path / "SystemStructure.ssd").is_file():
            problems.append(f"{path}: no SystemStructure.ssd")
        for f in files:
            problems += _validate_file(f, str(f.relative_to(path)))
    elif path.suffix == ".ssp":
        from .reader import SSPError, check_archive

        try:
            zf = zipfile.ZipFile(path)
        except (zipfile.BadZipFile, FileNotFoundError) as exc:
            return [f"{path}: not a readable SSP archive ({exc})"]
        with zf:
            try:    # the package limits before reading any member into memory
                check_archive(zf, str(path))
            except SSPError as exc:
                return [str(exc)]
            names = zf.namelist()
            if "SystemStructure.ssd" not in names:
                problems.append(f"{path}: no SystemStructure.ssd at the root of the archive")
            for name in sorted(n for n in names if Path(n).suffix in suffixes):
                problems += _validate_bytes(zf.read(name), name)
    elif path.suffix in suffixes:
        problems += _validate_file(path, str(path))
    else:
        problems.append(f"{path}: expected an .ssp archive, a directory or an .ssd/.ssv/.ssm file")
    return problems


def _validate_file(path: Path, label: str) -> list[str]:
    from .reader import LIMITS_ENV, PackageLimits

    limit = PackageLimits.from_env().xml
    if path.stat().st_size > limit:
        return [f"{label}: {path.stat().st_size} bytes, more than the limit of {limit} for an XML document "
                f"(raise it with {LIMITS_ENV})"]
    return _validate_bytes(path.read_bytes(), label)


#: no entity expansion, no DTD or network access: SSP documents need none of them
PARSER = etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True, huge_tree=False)


def _validate_bytes(data: bytes, label: str) -> list[str]:
    try:
        root = etree.fromstring(data, PARSER)
    except etree.XMLSyntaxError as exc:
        return [f"{label}: not well-formed XML ({exc})"]
    return validate_tree(root, label)
