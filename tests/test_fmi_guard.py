"""The generic FMI layer's state machine (fmu_src/fmi/guard.h): one mask of allowed modes per FMI
function, checked by one guard that names the function by its ``__func__``.

* in the sources: every guarded front-end function names a mask guard.h defines, the generic code
  checks modes only through those masks, and no front-end function spells its own name as a string
  (the messages to the importer's logger before an instance exists aside);
* in the plant FMU (FMI 2 and 3, Co-Simulation): in each mode an instance reaches, every function of
  the life cycle is refused exactly where the FMI standard's state machine forbids it, with the
  message ``<function> must not be called in state <mode>.``, and passes the guard elsewhere.
"""
from __future__ import annotations

import re

import pytest

from plant_fmu_harness import FMICallException, Plant
from satfmu.fmu_src.fmu_build import FMI_DIR, FMI_LAYER_HEADERS, FMI_LAYER_SOURCES, fmi_front_end

FRONT_ENDS = {v: fmi_front_end(v).read_text() for v in (2, 3)}
GUARD_H = (FMI_DIR / "guard.h").read_text()
MASKS = set(re.findall(r"^#define (MASK_\w+) ", GUARD_H, re.M))


def test_the_mask_table_is_part_of_the_layer():
    assert FMI_DIR / "guard.h" in FMI_LAYER_HEADERS
    assert {"MASK_Terminate", "MASK_DoStep", "MASK_GetValues", "MASK_SetValues", "MASK_FMUState"} <= MASKS


@pytest.mark.parametrize("version", [2, 3])
def test_every_guard_names_a_mask_of_the_table(version):
    guards = re.findall(r"\bGUARD\((\w+)\);", FRONT_ENDS[version])
    assert len(guards) >= 18
    assert {f"MASK_{g}" for g in guards} <= MASKS
    # the old two-argument form (a name string and an inline mask) is gone
    assert not re.search(r'\bGUARD\("', FRONT_ENDS[version])


@pytest.mark.parametrize("version", [2, 3])
def test_front_end_functions_do_not_spell_their_own_names(version):
    literals = [m.group(0) for m in re.finditer(rf'"fmi{version}[A-Z]\w*(?=[":])', FRONT_ENDS[version])]
    # only the instantiation messages, written to the importer's callback before an instance exists
    assert all("Instantiate" in lit for lit in literals), literals


def test_generic_code_checks_modes_only_through_the_table():
    for path in FMI_LAYER_SOURCES:
        for mask in re.findall(r"checkState\(comp, function, ([^)]*)\)", path.read_text()):
            names = re.findall(r"[A-Za-z_]\w*", mask)
            assert names and all(n in MASKS or n == "allowed" for n in names if n != "setting"), (path.name, mask)


# ------------------------------------------------------------------ behaviour in the plant FMU

#: the FMI standard's Co-Simulation state machine, per call: the modes it may be made in
ALLOWED = {
    "SetupExperiment": {"Instantiated"},                       # FMI 2 only
    "EnterInitializationMode": {"Instantiated"},
    "ExitInitializationMode": {"InitializationMode"},
    "Terminate": {"StepMode"},
    "DoStep": {"StepMode"},
    "GetValues": {"InitializationMode", "StepMode", "Terminated"},
    "GetFMUState": {"Instantiated", "InitializationMode", "StepMode", "Terminated"},
}
MODES = ("Instantiated", "InitializationMode", "StepMode", "Terminated")


def _in_mode(fmu, mode: str) -> Plant:
    p = Plant(fmu, initialize=mode not in ("Instantiated", "InitializationMode"))
    if mode == "InitializationMode":
        if p.fmi3:
            p.fmu.enterInitializationMode(startTime=0.0)
        else:
            p.fmu.enterInitializationMode()
    elif mode == "Terminated":
        p.fmu.terminate()
    return p


def _call(p: Plant, call: str) -> None:
    """Make the call with valid arguments (only the mode can be wrong)."""
    f = p.fmu
    if call == "EnterInitializationMode" and p.fmi3:
        f.enterInitializationMode(startTime=0.0)
    elif call == "GetValues":
        vr = p.vr(["base.r[1]"])
        f.getFloat64(vr) if p.fmi3 else f.getReal(vr)
    elif call == "GetFMUState":
        state = f.getFMUState() if p.fmi3 else f.getFMUstate()
        (f.freeFMUState if p.fmi3 else f.freeFMUstate)(state)
    elif call == "DoStep":
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    elif call == "SetupExperiment":
        f.setupExperiment(startTime=0.0)
    else:
        getattr(f, call[0].lower() + call[1:])()


FUNCTION_NAMES = {"GetValues": {2: "fmi2GetReal", 3: "fmi3GetFloat64"},
                  "GetFMUState": {2: "fmi2GetFMUstate", 3: "fmi3GetFMUState"}}


@pytest.mark.parametrize("version, call", [(v, c) for v in (2, 3) for c in ALLOWED
                                           if not (v == 3 and c == "SetupExperiment")])
def test_each_call_is_refused_exactly_outside_its_modes(plant_fmus, version, call):
    name = FUNCTION_NAMES.get(call, {}).get(version, f"fmi{version}{call}")
    for mode in MODES:
        p = _in_mode(plant_fmus[version], mode)
        n = len(p.log)
        refused = f"{name} must not be called in state {mode}."
        try:
            _call(p, call)
            failed = False
        except FMICallException:
            failed = True
        messages = [m for _, m in p.log[n:]]
        if mode in ALLOWED[call]:
            assert refused not in messages, (mode, messages)
            assert not failed, (mode, messages)
        else:
            assert failed and messages == [refused], (mode, messages)
        p.free()
