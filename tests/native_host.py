"""The small C importer tests/controller_fmu_native.c for the pythonfmu controller FMU (FMI 2): built,
pointed at an unpacked FMU, and the environment a native host needs (libpython preloaded)."""
from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from pathlib import Path

from fmpy import read_model_description

from satfmu.fmu_src import cc
from satfmu.fmu_src.fmu_build import fmi_headers_dir


def libpython() -> Path:
    libdir, name = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    return Path(libdir) / name if libdir and name else Path("/nonexistent")


def native_host(fmu: Path, tmp_path: Path, steps: int, outputs: list[str]) -> tuple[list[str], dict]:
    """(command, environment without Python) of the driver running ``fmu`` for ``steps`` steps and
    printing ``outputs`` at the end; :func:`with_libpython` makes the environment a working one."""
    driver = cc.compile_program([Path(__file__).with_name("controller_fmu_native.c")], tmp_path / "native",
                                include_dirs=[fmi_headers_dir()], libraries=("dl",))
    shutil.unpack_archive(fmu, tmp_path / "fmu", "zip")
    (binary,) = (tmp_path / "fmu" / "binaries").rglob("*.so")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cmd = [str(driver), str(binary), (tmp_path / "fmu" / "resources").as_uri(), md.guid, str(steps),
           *(str(vr[n]) for n in outputs)]
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    return cmd, env


def with_libpython(env: dict) -> dict:
    """``env`` with libpython preloaded and this Python's site-packages on PYTHONPATH."""
    site = [p for p in sys.path if p.endswith("site-packages")]
    return {**env, "LD_PRELOAD": str(libpython()), "PYTHONPATH": os.pathsep.join(site)}
