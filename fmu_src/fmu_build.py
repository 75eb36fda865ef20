"""Package a C FMU (generic: knows FMI, not the model).

:func:`build_c_fmu` stages ``sources/`` (the C files and headers, flat, plus a
unity file that ``#include``\\ s every ``.c`` into one translation unit),
writes ``modelDescription.xml`` (and, for FMI 3, ``sources/buildDescription.xml``),
compiles the unity file *from the staged sources* with the project's compiler
helper (:mod:`satfmu.fmu_src.cc`), hidden visibility and the FMI headers of the
installed fmpy (``fmpy/c-code``), and zips it all into the ``.fmu``.

The FMI headers are not copied into ``sources/``: the standard leaves them to
the importer, and fmpy's ``build_platform_binary`` (CMake on ``fmpy/c-code``)
puts its own headers and ``sources/`` on the include path, compiling the files
listed in FMI 2 ``<SourceFiles>`` or the FMI 3 buildDescription.

Builds are idempotent and fast: the archive is deterministic (sorted entries,
fixed timestamps), and a stamp file next to the ``.fmu`` holds a hash of every
input (staged sources, modelDescription, compiler and flags, FMI headers); when
it matches, nothing is compiled.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable
from xml.sax.saxutils import quoteattr

from . import cc

#: the generic FMI layer (fmu_src/fmi/, model.h says what it does): the files every C FMU of satfmu
#: compiles around its model.c and config.h, and its two front ends
FMI_DIR = Path(__file__).resolve().parent / "fmi"
FMI_LAYER_SOURCES = (FMI_DIR / "instance.c", FMI_DIR / "cosimulation.c")
FMI_LAYER_HEADERS = (FMI_DIR / "model.h", FMI_DIR / "guard.h")
#: the value callbacks of a model with real[] and int32[] values and a parameter-built model (the controllers')
MODEL_VALUES_HEADER = FMI_DIR / "model_values.h"


def fmi_front_end(fmi_version: int) -> Path:
    """The FMI front end of the generic layer for one FMI version.

    Parameters
    ----------
    fmi_version : int
        2 or 3.

    Returns
    -------
    Path
        ``fmu_src/fmi/fmi2Functions.c`` or ``fmu_src/fmi/fmi3Functions.c``.

    Raises
    ------
    ValueError
        For any other version.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return FMI_DIR / f"fmi{fmi_version}Functions.c"


#: the FMI version -> the platform folder under binaries/ (this machine)
def platform_folder(fmi_version: int) -> str:
    import fmpy

    return fmpy.platform if fmi_version == 2 else fmpy.platform_tuple


def fmi_headers_dir() -> Path:
    """The official FMI headers shipped with the installed fmpy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file() or not (path / "fmi3Functions.h").is_file():
        raise cc.CompilerError(f"the FMI headers are missing from the fmpy installation ({path})")
    return path


def shared_library_suffix() -> str:
    import sys

    return {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


@dataclass
class CSources:
    """The C sources of one FMU, compiled as one translation unit.

    files: ``.c`` files, included into the unity file in this order.
    headers: ``.h`` files the sources include (copied flat into ``sources/``).
    generated: ``{file name: text}`` of generated files (copied into ``sources/``).
    preamble: lines at the top of the unity file (e.g. ``#define SATDYN_STATIC``).

    Parameters
    ----------
    files : list of Path
        The ``.c`` files.
    headers : list of Path, optional
        The ``.h`` files.
    generated : dict of str to str, optional
        The generated files.
    preamble : list of str, optional
        The unity file's first lines.
    """
    files: list[Path]
    headers: list[Path] = field(default_factory=list)
    generated: dict[str, str] = field(default_factory=dict)
    preamble: list[str] = field(default_factory=list)


def unity_source(name: str, sources: CSources, fmi_version: int) -> str:
    lines = [f"/* {name}: unity build of this FMU (FMI {fmi_version}.0): every C file of sources/ in one",
             " * translation unit. Compile it alone, with the FMI headers and sources/ on the include path",
             " * and libm, e.g. cc -shared -fPIC -I<FMI headers> -Isources sources/" + name + " -lm. */",
             *sources.preamble, ""]
    lines += [f'#include "{Path(f).name}"' for f in sources.files]
    return "\n".join(lines) + "\n"


def build_description_fmi3(model_identifier: str, source_files: list[str]) -> str:
    files = "\n".join(f"      <SourceFile name={quoteattr(f)}/>" for f in source_files)
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<fmiBuildDescription fmiVersion="3.0">',
        f"  <BuildConfiguration modelIdentifier={quoteattr(model_identifier)} "
        f"description={quoteattr('one translation unit (unity build); needs the FMI 3 headers and libm')}>",
        '    <SourceFileSet language="C11">',
        files,
        "    </SourceFileSet>",
        '    <Library name="m"/>',
        "  </BuildConfiguration>",
        "</fmiBuildDescription>", ""])


#: fixed timestamp of every archive entry (the zip epoch), so equal inputs give equal bytes
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def write_fmu_archive(folder: Path, output: Path) -> Path:
    """Zip a staged FMU folder deterministically into ``output`` (written atomically)."""
    output.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=output.name + ".", suffix=".tmp", dir=output.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(p for p in folder.rglob("*") if p.is_file()):
                rel = path.relative_to(folder).as_posix()
                info = zipfile.ZipInfo(rel, date_time=ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = (0o755 if os.access(path, os.X_OK) else 0o644) << 16
                zf.writestr(info, path.read_bytes())
        os.replace(tmp, output)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return output


def _stamp(parts: list[bytes]) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()


def stamp_path(output: Path) -> Path:
    return output.with_name("." + output.name + ".stamp")


#: FMU binaries export only the FMI functions, and on Linux must resolve every symbol at link time
#: (-z defs): a model callback the generic layer needs but the model lacks fails the build, not the
#: importer's dlopen
VISIBILITY_FLAGS = ("-fvisibility=hidden",) + (("-Wl,-z,defs",) if sys.platform.startswith("linux") else ())


def build_c_fmu(output: str | Path, *, model_identifier: str, fmi_version: int,
                model_description: Callable[[list[str]], str], sources: CSources,
                force: bool = False) -> tuple[Path, bool]:
    """Build a C FMU; returns (path, whether it was (re)built).

    model_description: called with the list of source files to declare (the unity
        file), returns the modelDescription.xml text.

    Parameters
    ----------
    output : str or Path
        The .fmu to write.
    model_identifier : str
        The FMU's model identifier (keyword only, as the rest).
    fmi_version : int
        2 or 3.
    model_description : callable
        Source files -> modelDescription.xml text.
    sources : CSources
        The C sources.
    force : bool, optional
        Build even when the FMU is up to date (default False).

    Returns
    -------
    tuple
        (the FMU's path, whether it was built).

    Raises
    ------
    ValueError
        When `fmi_version` is not 2 or 3.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    output = Path(output)
    unity = f"{model_identifier}_unity.c"
    with tempfile.TemporaryDirectory(prefix=f"{model_identifier}-fmi{fmi_version}-", dir=None) as tmp:
        stage = Path(tmp) / "fmu"
        src = stage / "sources"
        src.mkdir(parents=True)
        names = set()
        for path in [*sources.files, *sources.headers]:
            path = Path(path)
            if path.name in names:
                raise ValueError(f"two source files named {path.name}: sources/ is flat")  # internal
            names.add(path.name)
            shutil.copyfile(path, src / path.name)
        for name, text in sources.generated.items():
            if name in names:
                raise ValueError(f"generated file {name} clashes with a source file")  # internal
            names.add(name)
            (src / name).write_text(text)
        (src / unity).write_text(unity_source(unity, sources, fmi_version))
        if fmi_version == 3:
            (src / "buildDescription.xml").write_text(build_description_fmi3(model_identifier, [unity]))
        (stage / "modelDescription.xml").write_text(model_description([unity]))

        headers = fmi_headers_dir()
        inputs = [str(fmi_version).encode(), model_identifier.encode(),
                  " ".join([*cc.find_compiler(), *cc.STRICT_FLAGS, *cc.OPT_FLAGS, *VISIBILITY_FLAGS]).encode()]
        inputs += [p.relative_to(stage).as_posix().encode() + b"\0" + p.read_bytes()
                   for p in sorted(stage.rglob("*")) if p.is_file()]
        inputs += [h.read_bytes() for h in sorted(headers.glob("fmi*.h"))]
        stamp = _stamp(inputs)
        sp = stamp_path(output)
        if not force and output.is_file() and sp.is_file() and sp.read_text().strip() == stamp:
            return output, False

        binary = stage / "binaries" / platform_folder(fmi_version) / (model_identifier + shared_library_suffix())
        cc.compile_shared([src / unity], binary, include_dirs=[src, headers], extra_flags=VISIBILITY_FLAGS)
        write_fmu_archive(stage, output)
        sp.write_text(stamp + "\n")
    return output, True
