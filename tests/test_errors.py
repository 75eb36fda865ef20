"""One error family (satfmu/errors.py): every error class a module of satfmu defines for a user's input or
a failing FMU derives from SatfmuError through exactly one kind, and a command ends any of them in one
line, without a traceback."""
from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys

import pytest

from satfmu.errors import KINDS, SatfmuError

#: modules that load an FMU's slave class or an optional importer at import time: not walked
_SKIP = ("satfmu.fmu_src.controller_fmu.fmi2_slave", "satfmu.fmu_src.controller_fmu.fmi3_slave")


#: the installed packages (top-level folders mapped under satfmu, pyproject.toml's package-dir)
PACKAGES = ("satfmu", "satfmu.plant", "satfmu.controller", "satfmu.ssp", "satfmu.analysis", "satfmu.fmu_src")


def _modules():
    for package in PACKAGES:
        pkg = importlib.import_module(package)
        yield from (info.name for info in pkgutil.walk_packages(pkg.__path__, package + ".")
                    if not any(info.name.startswith(p + ".") for p in PACKAGES if p != package and p != "satfmu"))


def _error_classes():
    found = {}
    for name in sorted(set(_modules())):
        info = type("Info", (), {"name": name})
        if info.name in _SKIP or info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if isinstance(obj, type) and issubclass(obj, Exception) and obj.__module__ == info.name \
                    and not name.startswith("_") and name.endswith(("Error", "Timeout")):
                found[f"{info.name}.{name}"] = obj
    return found


def test_every_error_class_is_of_the_family_through_one_kind():
    classes = _error_classes()
    assert len(classes) >= 25                      # the walk did reach the modules
    outside = [n for n, c in classes.items() if not issubclass(c, SatfmuError)]
    assert not outside, f"not under SatfmuError: {outside}"
    for name, cls in classes.items():
        if cls is SatfmuError:
            continue
        kinds = [k for k in KINDS if issubclass(cls, k)]
        assert len(kinds) == 1 or cls in KINDS, (name, kinds)


@pytest.mark.parametrize("name", ["ParameterError", "FMUError", "AnalysisError", "OutputError"])
def test_the_modules_raise_the_familys_own_kinds(name):
    """The plant's ParameterError, the analysis's FMUError and AnalysisError, the results' OutputError are
    the family's classes themselves (one class per idea, not a look-alike)."""
    import satfmu.errors as errors
    from satfmu.analysis import channels, fmu_io
    from satfmu.plant import parameters
    from satfmu.ssp import results

    where = {"ParameterError": parameters, "FMUError": fmu_io, "AnalysisError": channels, "OutputError": results}
    assert getattr(where[name], name) is getattr(errors, name)


def test_a_compiler_error_inside_a_command_is_one_line(tmp_path):
    """`satfmu analyze` in an empty build folder builds the plant FMU first; with a compiler that fails,
    the CompilerError (a BuildError) ends the command in one line, status 2, no traceback."""
    env = {**os.environ, "SATFMU_BUILD_DIR": str(tmp_path / "build"), "CC": "false"}
    proc = subprocess.run([sys.executable, "-m", "satfmu", "analyze", "--out", str(tmp_path / "a")],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    # the message, then the compiler's command and output it quotes
    assert lines[0].startswith("satfmu analyze: C compilation failed (exit 1):"), proc.stderr
