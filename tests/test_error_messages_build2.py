"""The messages of the build's environment errors (issue 17): an fmpy without its FMI headers
(fmu_src/fmu_build.py) and a pythonfmu / pythonfmu3 that fails to build the controller FMU
(fmu_src/controller_fmu/build.py).

Each test gives the builder one broken piece of the environment a user's installation may have and
checks the words that name the piece and what it was asked to do, on one line.
"""
from __future__ import annotations

import importlib

import pytest

from test_error_messages_helpers import raises_one_line


def test_an_fmpy_without_its_fmi_headers_is_named(monkeypatch, tmp_path):
    import fmpy

    from satfmu.fmu_src import cc
    from satfmu.fmu_src.fmu_build import fmi_headers_dir
    assert (fmi_headers_dir() / "fmi2Functions.h").is_file()                # the installed fmpy has them
    (tmp_path / "c-code").mkdir()
    (tmp_path / "c-code" / "fmi2Functions.h").write_text("/* FMI 2 only */\n")
    monkeypatch.setattr(fmpy, "__file__", str(tmp_path / "__init__.py"))  # an fmpy with the FMI 2 header only
    raises_one_line(cc.CompilerError, f"the FMI headers are missing from the fmpy installation ({tmp_path / 'c-code'})",
                    fmi_headers_dir)


@pytest.mark.parametrize("fmi_version, module, label", [(2, "pythonfmu.builder", "pythonfmu"),
                                                         (3, "pythonfmu3.builder", "pythonfmu3")])
def test_a_pythonfmu_that_fails_to_build_is_named(monkeypatch, tmp_path, fmi_version, module, label):
    """The builder's own exception text is kept after the name of the tool and the FMI version; nothing is
    written to the output folder."""
    from satfmu.fmu_src.controller_fmu.build import ControllerBuildError, build_controller_fmu
    builder = importlib.import_module(module).FmuBuilder

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(builder, "build_FMU", staticmethod(broken))
    raises_one_line(ControllerBuildError, f"{label} could not build the FMI {fmi_version} controller FMU: [Errno 28] "
                    "No space left on device", build_controller_fmu, fmi_version, tmp_path)
    assert list(tmp_path.iterdir()) == []
