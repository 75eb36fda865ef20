"""Build the BaseController FMUs: ``BaseController.fmu`` (FMI 2.0 CS, pythonfmu) and
``BaseController_fmi3.fmu`` (FMI 3.0 CS, pythonfmu3).

Each FMU's ``resources/`` holds
* ``<module>.py``: the lines of ``prelude.py`` (they hold Ctrl-C while the FMU loads), then the
  slave class (``fmi2_slave.py`` / ``fmi3_slave.py``), under a
  module name unique to this FMU, ``satfmu_base_controller_fmi<N>_<hash>`` with
  the hash of everything bundled, so that several controller FMUs (FMI 2 and 3,
  or two builds) can run in one Python process without sharing modules
  (PythonFMU issue #228);
* ``<module>_pkg/``: what the runtime imports of ``plant/`` (parameter set,
  kinematic tree, the C core's binding) and ``controller/`` (the settings and the
  C controller's binding ``ccontroller.py``; :data:`BUNDLED`, no SciPy), this
  folder's runtime and guard, and ``lib/libsatdyn.so`` (the C dynamics core and
  the controller numerics satctl, :data:`satfmu.plant.cdynamics.CORE_SOURCES`,
  compiled for this platform);
* pythonfmu's own Python files (added by its builder).

pythonfmu 0.7.0 writes an FMI 2 modelDescription without
``ModelStructure/InitialUnknowns`` and without units; :func:`fix_fmi2_model_description`
adds both, and every FMU must pass ``fmpy.validation.validate_fmu``.

Builds are deterministic (:func:`_finish_fmu`): pythonfmu stamps the modelDescription with a
``uuid1()`` guid / instantiationToken (clock and MAC address) and the build time, and zips its
staging folder in directory order with the source files' times and modes. The archive is
rewritten: the token is a hash of the FMU's content (:func:`content_token`: every file and the
modelDescription without the token and the date), ``generationDateAndTime`` is
``SOURCE_DATE_EPOCH`` if set, else the zip epoch (:func:`generation_date`), the entries are
sorted, with one fixed time stamp and modes 0644 (0755 for shared libraries), and no ``.pyc``.

The binary of a pythonfmu FMU is not linked against libpython: in a Python host
(fmpy, libcosimpy) it runs in the host's interpreter; a native tool must
preload libpython (controller/README.md).
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from datetime import datetime, timezone
from xml.etree import ElementTree as ET

from ...errors import BuildError
from ..fmu_build import ZIP_DATE
from ..fmu_generate import instantiation_token
from .variables import UNITS, VARIABLES

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]                 # the project root: plant/, controller/, fmu_src/
FMU_NAMES = {2: "BaseController.fmu", 3: "BaseController_fmi3.fmu"}
SLAVES = {2: HERE / "fmi2_slave.py", 3: HERE / "fmi3_slave.py"}
#: the first lines of both slave modules, written before the slave's own (see the file)
PRELUDE = HERE / "prelude.py"
RUNTIME_FILES = ("__init__.py", "guard.py", "runtime.py", "variables.py")


class ControllerBuildError(BuildError):
    """A controller FMU could not be built or does not validate."""


def default_out_dir() -> Path:
    from ...plant.cdynamics import build_dir
    return build_dir() / "fmus"


#: what the runtime imports from plant/ and controller/ (the C controller's binding and what it
#: needs; nothing that imports SciPy), and the parameter set. tests/test_controller_fmu_robust.py
#: checks that importing the FMU's slave module loads exactly these modules and no SciPy.
BUNDLED = {
    "plant": ("__init__.py", "cdynamics.py", "kinematics.py", "model.py", "newton_euler.py", "parameters.py",
              "rotations.py", "reference_model.json"),
    "controller": ("__init__.py", "ccontroller.py", "internal_model.py", "laws.py", "planning.py", "sensor.py",
                   "settings.py"),
}


def bundled_files() -> list[tuple[str, Path]]:
    """(path inside the bundled package, source file) of every Python and JSON file the FMU carries."""
    files = [(f"{folder}/{name}", ROOT / folder / name) for folder, names in BUNDLED.items() for name in names]
    files.append(("errors.py", ROOT / "satfmu" / "errors.py"))      # the error family the bundled modules raise
    files.append(("docstrings.py", ROOT / "satfmu" / "docstrings.py"))  # their shared Parameters sections
    files.append(("fmu_src/__init__.py", ROOT / "fmu_src" / "__init__.py"))
    files.append(("fmu_src/units.py", ROOT / "fmu_src" / "units.py"))      # the variable table's units
    files += [(f"fmu_src/controller_fmu/{n}", HERE / n) for n in RUNTIME_FILES]
    return files


#: the layout :func:`_finish_fmu` writes, part of the module name: a new layout (2: deterministic
#: archive and content token) replaces FMUs built before it even without ``--force``
ARCHIVE_FORMAT = 2

PACKAGE_INIT = '"""satfmu\'s base controller, bundled inside an FMU (see fmu_src/controller_fmu/build.py)."""\n'


def module_name(fmi_version: int) -> str:
    """The FMU's unique slave module name: ``satfmu_base_controller_fmi<N>_<hash>``, the hash
    (8 hex digits of SHA-256) over everything bundled: the slave, the Python and JSON files,
    the C core's sources, the pythonfmu version that wraps them and :data:`ARCHIVE_FORMAT`."""
    from ...plant import cdynamics

    if fmi_version == 2:
        from pythonfmu import __version__ as wrapper
    else:
        from pythonfmu3 import __version__ as wrapper
    h = hashlib.sha256(f"pythonfmu {wrapper}\narchive {ARCHIVE_FORMAT}\n{PACKAGE_INIT}".encode())
    sources = [("prelude.py", PRELUDE), ("slave.py", SLAVES[fmi_version]), *bundled_files(),
               *((f"core/{f.name}", f) for f in (*cdynamics.CORE_SOURCES, *cdynamics.CORE_HEADERS))]
    for arcname, f in sources:
        h.update(arcname.encode() + b"\0" + f.read_bytes() + b"\0")
    return f"satfmu_base_controller_fmi{fmi_version}_{h.hexdigest()[:8]}"


def stage_package(pkg_dir: Path) -> None:
    """Copy the controller's code, the parameter set and the compiled C core into ``pkg_dir``."""
    from ...plant import cdynamics

    pkg_dir.mkdir(parents=True)
    (pkg_dir / "__init__.py").write_text(PACKAGE_INIT)
    for arcname, f in bundled_files():
        (pkg_dir / arcname).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(f, pkg_dir / arcname)
    cdynamics.build_library(pkg_dir / "lib" / cdynamics.LIBRARY_NAME, force=True)


def built_module_name(fmu: Path) -> str | None:
    """The slave module name recorded in an existing FMU (None if there is no readable FMU)."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return z.read("resources/slavemodule.txt").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def _indent(elem: ET.Element, level: int = 0) -> None:
    pad = "\n" + "  " * level
    if len(elem):
        if not (elem.text or "").strip():
            elem.text = pad + "  "
        for child in elem:
            _indent(child, level + 1)
        if not (child.tail or "").strip():
            child.tail = pad
    if level and not (elem.tail or "").strip():
        elem.tail = pad


def fix_fmi2_model_description(xml: bytes) -> bytes:
    """Add units (UnitDefinitions and Real@unit) and ModelStructure/InitialUnknowns to pythonfmu's output."""
    root = ET.fromstring(xml)
    units = {v.name: v.unit for v in VARIABLES if v.type == "Real" and v.unit}
    used = set()
    variables = root.find("ModelVariables")
    outputs = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        unit = units.get(sv.get("name"))
        real = sv.find("Real")
        if unit and real is not None:
            real.set("unit", unit)
            used.add(unit)
        if sv.get("causality") == "output":
            outputs.append(index)
    if used:
        defs = ET.Element("UnitDefinitions")
        for name in sorted(used):
            unit = ET.SubElement(defs, "Unit", name=name)
            ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNITS[name].items()})
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, defs)
    structure = root.find("ModelStructure")
    if structure.find("InitialUnknowns") is None:
        # every output is calculated from the parameters and inputs during initialisation
        initial = ET.SubElement(structure, "InitialUnknowns")
        for index in outputs:
            ET.SubElement(initial, "Unknown", index=str(index))
    for elem in root.iter():
        elem.text = None if elem.text is not None and not elem.text.strip() else elem.text
        elem.tail = None
    _indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


#: the attribute of the modelDescription's root that pythonfmu fills with uuid1(), per FMI version
TOKEN_ATTRIBUTE = {2: "guid", 3: "instantiationToken"}
_SHARED_LIBRARY = (".so", ".dll", ".dylib")


def generation_date() -> str:
    """The FMUs' ``generationDateAndTime``: ``SOURCE_DATE_EPOCH`` (seconds, reproducible-builds.org)
    if set, else the time stamp of the archive entries (1980-01-01, the zip epoch); never the clock."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "").strip()
    if epoch:
        try:
            when = datetime.fromtimestamp(int(epoch), tz=timezone.utc)
        except (ValueError, OverflowError, OSError) as exc:
            raise ControllerBuildError(f"SOURCE_DATE_EPOCH={epoch!r} is not a time in seconds since 1970") from exc
    else:
        when = datetime(*ZIP_DATE, tzinfo=timezone.utc)
    return when.strftime("%Y-%m-%dT%H:%M:%SZ")


def set_root_attributes(xml: bytes, values: dict[str, str]) -> bytes:
    """Replace the values of existing attributes of the modelDescription's root element (the
    rest of the document byte for byte)."""
    root = re.search(rb"<fmiModelDescription\b[^>]*>", xml)
    if root is None:
        raise ControllerBuildError("modelDescription.xml has no fmiModelDescription element")
    tag = root.group()
    for name, value in values.items():
        tag, n = re.subn(rb'(\s' + re.escape(name.encode()) + rb'=)"[^"]*"',
                         lambda m: m.group(1) + b'"' + value.encode() + b'"', tag)
        if n != 1:
            raise ControllerBuildError(f"the fmiModelDescription element has {n} {name!r} attributes, not 1")  # internal
    return xml[:root.start()] + tag + xml[root.end():]


def content_token(files: dict[str, bytes], fmi_version: int) -> str:
    """The FMU's guid / instantiationToken: a GUID from a hash of every file of the FMU (name and
    bytes: the slave, the bundled sources and parameter set, the compiled core, pythonfmu's files
    and binary) and of the modelDescription (the variable table, start values, units, capabilities)
    with the token and the generation date left out. A change of content gives a new token; a
    rebuild of the same content the same one."""
    h = hashlib.sha256(f"satfmu pythonfmu FMI {fmi_version}\0".encode())
    for name in sorted(files):
        data = files[name]
        if name == "modelDescription.xml":
            data = set_root_attributes(data, {TOKEN_ATTRIBUTE[fmi_version]: "", "generationDateAndTime": ""})
        h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return instantiation_token(h.digest(), ())


def write_archive(files: dict[str, bytes], output: Path) -> None:
    """Zip ``files`` deterministically into ``output``, like the C FMUs (fmu_build.write_fmu_archive):
    sorted names, the fixed time stamp ZIP_DATE, Unix modes 0644 (0755 for shared libraries), deflated."""
    tmp = output.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.create_system = 3                        # Unix, whatever the building platform
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.endswith(_SHARED_LIBRARY) else 0o644) << 16
            dst.writestr(info, files[name])
    tmp.replace(output)


def _finish_fmu(fmu: Path, platform_dir: str, fmi_version: int, fix_model_description=None) -> None:
    """Rewrite the built FMU: keep only this platform's binary (the bundled C core is compiled for
    this platform alone), transform modelDescription.xml if asked, stamp it with the content token
    and the fixed generation date, and write a deterministic archive (:func:`write_archive`)."""
    files = {}
    with zipfile.ZipFile(fmu) as src:
        for item in src.infolist():
            parts = item.filename.split("/")
            if item.is_dir() or "__pycache__" in parts or item.filename.endswith((".pyc", ".pyo")):
                continue
            if parts[0] == "binaries" and len(parts) > 2 and parts[1] != platform_dir:
                continue
            files[item.filename] = src.read(item.filename)
    xml = files["modelDescription.xml"]
    if fix_model_description is not None:
        xml = fix_model_description(xml)
    files["modelDescription.xml"] = xml
    token = content_token(files, fmi_version)
    files["modelDescription.xml"] = set_root_attributes(
        xml, {TOKEN_ATTRIBUTE[fmi_version]: token, "generationDateAndTime": generation_date()})
    write_archive(files, fmu)


def _forget_modules(prefix: str) -> None:
    """Drop the staged modules the builders imported, so that loading the FMU in this process
    later imports its own copy from the FMU's resources."""
    for name in [m for m in sys.modules if m == prefix or m.startswith(prefix + "_pkg") or m.startswith(prefix + ".")]:
        del sys.modules[name]


def build_controller_fmu(fmi_version: int, out_dir: str | Path | None = None) -> Path:
    """Build one controller FMU (FMI 2 or 3) into ``out_dir`` (default ``build/fmus``) and validate it."""
    from fmpy.validation import validate_fmu

    if fmi_version not in FMU_NAMES:
        raise ControllerBuildError(f"FMI version {fmi_version!r}: the controller FMU exists for FMI 2 and 3")
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="satfmu_controller_") as tmp:
        tmp = Path(tmp)
        staging = tmp / "stage"
        module = module_name(fmi_version)
        pkg_dir = staging / f"{module}_pkg"
        stage_package(pkg_dir)
        script = staging / f"{module}.py"
        script.write_text(PRELUDE.read_text().rstrip("\n") + "\n\n\n" + SLAVES[fmi_version].read_text())
        if fmi_version == 2:
            from pythonfmu.builder import FmuBuilder
            from pythonfmu.osutil import get_platform
            options = dict(canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                           canHandleVariableCommunicationStepSize=True)
        else:
            from pythonfmu3.builder import FmuBuilder
            from pythonfmu3.osutil import get_platform
            options = dict(canGetAndSetFMUState=True, canSerializeFMUState=True,
                           canHandleVariableCommunicationStepSize=True)
        built_dir = tmp / "out"
        path_before = list(sys.path)
        try:
            built = Path(FmuBuilder.build_FMU(script, dest=built_dir, project_files=[pkg_dir], **options))
        except Exception as exc:
            raise ControllerBuildError(f"pythonfmu{'3' if fmi_version == 3 else ''} could not build the "
                                       f"FMI {fmi_version} controller FMU: {exc}") from exc
        finally:
            sys.path[:] = path_before
            _forget_modules(module)
        _finish_fmu(built, get_platform(), fmi_version, fix_fmi2_model_description if fmi_version == 2 else None)
        target = out_dir / FMU_NAMES[fmi_version]
        shutil.move(str(built), target)
    problems = validate_fmu(str(target))
    if problems:
        raise ControllerBuildError(f"{target} does not pass fmpy.validation.validate_fmu:\n  " + "\n  ".join(problems))
    return target


def build_controller_fmus(out_dir: str | Path | None = None) -> list[Path]:
    """Build ``BaseController.fmu`` (FMI 2.0 CS) and ``BaseController_fmi3.fmu`` (FMI 3.0 CS)."""
    return [build_controller_fmu(v, out_dir) for v in (2, 3)]


def build(build_dir: str | Path = "build", force: bool = False) -> list[tuple[Path, bool]]:
    """``satfmu build`` entry: both controller FMUs under ``build_dir/fmus``; an FMU whose bundled
    sources have not changed (same unique module name) is left alone unless ``force``."""
    out_dir = Path(build_dir) / "fmus"
    results = []
    for version, name in FMU_NAMES.items():
        target = out_dir / name
        if not force and built_module_name(target) == module_name(version):
            results.append((target, False))
        else:
            results.append((build_controller_fmu(version, out_dir), True))
    return results
