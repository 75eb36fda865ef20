"""The messages of the build's errors and of the controller FMU's runtime (issue 17): the compiler
(CC, sources), the controller FMU builder (SOURCE_DATE_EPOCH, FMI version), the SSP author, and what
the pythonfmu controller instance tells an importer (value references, FMU states).

Each test gives one bad input of the kind a user's environment, command or importer gives and
checks the words that say what is wrong, on one line.
"""
from __future__ import annotations


import numpy as np
import pytest

from test_error_messages_helpers import raises_one_line


# -- the compiler (fmu_src/cc.py) -------------------------------------------------------------

def test_the_compiler_is_named_when_it_is_missing(monkeypatch, tmp_path):
    from satfmu.fmu_src.cc import CompilerError, compile_shared, find_compiler
    monkeypatch.setenv("CC", "no-such-cc -O2")
    raises_one_line(CompilerError, "CC='no-such-cc -O2': 'no-such-cc' is not an executable on PATH", find_compiler)
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    raises_one_line(CompilerError, "no C compiler found: install one (e.g. `apt-get install gcc`) or set CC; "
                    "looked for cc, gcc, clang on PATH", find_compiler)
    raises_one_line(CompilerError, "no C source files given", compile_shared, [], tmp_path / "x.so")
    raises_one_line(CompilerError, f"C source file {tmp_path / 'none.c'} does not exist", compile_shared,
                    [tmp_path / "none.c"], tmp_path / "x.so")


# -- the controller FMU builder (fmu_src/controller_fmu/build.py) -----------------------------

def test_the_controller_builder_names_its_inputs(monkeypatch, tmp_path):
    from satfmu.fmu_src.controller_fmu.build import ControllerBuildError, build_controller_fmu, generation_date
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    raises_one_line(ControllerBuildError, "SOURCE_DATE_EPOCH='yesterday' is not a time in seconds since 1970",
                    generation_date)
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    raises_one_line(ControllerBuildError, "FMI version 1: the controller FMU exists for FMI 2 and 3",
                    build_controller_fmu, 1, tmp_path)


def test_the_fmu_builders_name_the_fmi_version(tmp_path):
    from satfmu.fmu_src.fmu_build import build_c_fmu, fmi_front_end
    raises_one_line(ValueError, "fmi_version must be 2 or 3, got 4", fmi_front_end, 4)
    raises_one_line(ValueError, "fmi_version must be 2 or 3, got 1", build_c_fmu, tmp_path / "x.fmu",
                    model_identifier="x", fmi_version=1, model_description=None, sources=None)


def test_the_native_controller_generator_names_the_parameter_set():
    import dataclasses

    from satfmu.fmu_src.controller_c_fmu.generate import GenerateError, check_parameters
    from satfmu.plant.parameters import load_parameters
    p = load_parameters()
    five = dataclasses.replace(p, wheels=p.wheels + (p.wheels[3],))
    raises_one_line(GenerateError, "the native controller FMU cannot be built for this parameter set: wheels: "
                    "expected 4 reaction wheels (3 on the axes + 1 backup), got 5", check_parameters, five)


# -- the SSP author (ssp/author.py) -----------------------------------------------------------

def test_the_author_names_a_missing_fmu(tmp_path):
    from satfmu.ssp.author import AuthoringError, build_ssp
    (tmp_path / "fmus").mkdir()
    msg = raises_one_line(AuthoringError, ": FMU not found (run `satfmu build` first)", build_ssp, tmp_path)
    assert msg.startswith(str(tmp_path / "fmus"))


# -- the pythonfmu controller's runtime (fmu_src/controller_fmu/runtime.py) -------------------

@pytest.fixture()
def instance():
    from satfmu.fmu_src.controller_fmu.runtime import ControllerInstance
    return ControllerInstance()


def test_the_runtime_names_a_set_that_does_not_fit(instance):
    from satfmu.fmu_src.controller_fmu.runtime import FmuError
    raises_one_line(FmuError, "2 value references but 1 values", instance.set_values, [1, 2], [1.0])


def test_the_runtime_refuses_a_state_that_is_not_its_own(instance):
    from satfmu.fmu_src.controller_fmu.runtime import FmuError, state_from_bytes, state_to_bytes
    raises_one_line(FmuError, "not a BaseController FMU state (KeyError('settings'))", instance.set_state, {})
    state = instance.get_state()
    state["inputs"] = [0.0] * 3
    raises_one_line(FmuError, f"FMU state holds 3 inputs, expected {instance.inputs.size}", instance.set_state, state)
    # a blob another program wrote: the importer hears why (the checksum header is missing)
    raises_one_line(FmuError, "cannot deserialize the FMU state (4 bytes): ", instance.set_state,
                    state_from_bytes(b"junk"))
    msg = raises_one_line(FmuError, "not a BaseController FMU state of this version (no checksum header)",
                          instance.set_state, state_from_bytes(b"junk"))
    assert msg.startswith("cannot deserialize")
    # a sealed blob whose JSON is no object
    blob = state_to_bytes([1, 2])
    raises_one_line(FmuError, "not a JSON object", instance.set_state, state_from_bytes(blob))
    # damaged held outputs in a state of a stepping instance
    good = instance.get_state()
    good["phase"], good["outputs"] = "stepping", {k: "x" for k in good["outputs"]}
    raises_one_line(FmuError, "FMU state: bad held outputs (", instance.set_state, good)
    assert np.all(np.isfinite(instance.inputs))
