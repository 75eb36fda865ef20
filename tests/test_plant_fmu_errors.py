"""Every bad input to the plant FMU is an fmi2Error / fmi3Error with a logger
message naming the variable and the value; the instance stays usable and
nothing is printed."""
from __future__ import annotations

import math

import pytest

from plant_fmu_harness import FMICallException, Plant

ERROR = 3  # fmi2Error == fmi3Error


def fails(call) -> FMICallException:
    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == ERROR
    return info.value


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value, text", [
    ("thruster.F[3]", math.nan, "nan"),
    ("armB.qdd[4]", math.inf, "inf"),
    ("dist.T[2]", -math.inf, "-inf"),
])
def test_non_finite_input_is_rejected(plant_fmus, version, name, value, text, capfd):
    p = Plant(plant_fmus[version])
    before = p.get([name])[0]
    fails(lambda: p.set({name: value}))
    assert f'"{name}" = {text} is not a finite number' in p.last_message
    assert p.get([name])[0] == before            # the value was not stored ...
    p.step(0.01)                                 # ... and the instance goes on
    p.free()
    assert capfd.readouterr() == ("", "")        # nothing printed by the FMU


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value, text", [
    ("base.mass", -1.0, "base.mass = -1: must be > 0"),
    ("armA.link[3].mass", 0.0, "armA.link[3].mass = 0: must be > 0"),
    ("armA.link[3].inertia.xx", -0.5, "armA.link[3].inertia.{xx,yy,zz,xy,xz,yz}: inertia must be positive definite"),
    ("target.inertia.zz", 1000.0, "target.inertia.{xx,yy,zz,xy,xz,yz}: principal moments"),
    ("solver.h", 0.0, "solver.h = 0: must be > 0"),
    ("solver.h", -1e-3, "solver.h = -0.001: must be > 0"),
    ("thruster.Fmax[5]", 0.0, "thruster.Fmax[5] = 0: must be > 0"),
    ("wheel.J[2]", -0.25, "wheel.J[2] = -0.25: must be > 0"),
    ("dist.period", 0.0, "dist.period = 0: must be > 0"),
])
def test_invalid_parameter_fails_initialization(plant_fmus, version, name, value, text):
    p = Plant(plant_fmus[version], start={name: value}, initialize=False)
    fails(p.initialize)
    assert text in p.last_message, p.last_message
    p.free()


def test_zero_direction_is_rejected(plant_fmus):
    p = Plant(plant_fmus[2], start={"wheel.axis[2,1]": 0.0, "wheel.axis[2,2]": 0.0, "wheel.axis[2,3]": 0.0},
              initialize=False)
    fails(p.initialize)
    assert "wheel.axis[2,1] = (0, 0, 0) (norm 0) is not a spin-axis direction" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_invalid_parameter_can_be_corrected_in_initialization_mode(plant_fmus, version):
    p = Plant(plant_fmus[version], start={"base.mass": -5.0}, initialize=False)
    fails(p.initialize)
    p.set({"base.mass": 2000.0})
    p.fmu.exitInitializationMode()
    p.step(0.01)
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_step_before_initialization_is_out_of_order(plant_fmus, version):
    p = Plant(plant_fmus[version], initialize=False)
    fails(lambda: p.step(0.01))
    assert "DoStep must not be called in state Instantiated" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_debug_logging_categories(plant_fmus, version):
    """logDebug turns the per-call debug messages on; an unknown category is an error that leaves them on."""
    p = Plant(plant_fmus[version])
    p.fmu.setDebugLogging(True, ["logDebug"])
    p.step(0.01)
    assert (0, f"fmi{version}DoStep") in p.log                # status OK: a debug message
    fails(lambda: p.fmu.setDebugLogging(True, ["logEverything"]))
    assert f'fmi{version}SetDebugLogging: unknown log category "logEverything".' in p.last_message
    n = len(p.log)
    p.step(0.01)
    assert (0, f"fmi{version}DoStep") in p.log[n:]
    p.fmu.setDebugLogging(False, [])
    n = len(p.log)
    p.step(0.01)
    assert p.log[n:] == []
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_second_exit_initialization_is_out_of_order(plant_fmus, version):
    p = Plant(plant_fmus[version])
    fails(p.fmu.exitInitializationMode)
    assert "ExitInitializationMode must not be called in state StepMode" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_fixed_parameter_after_initialization_is_rejected(plant_fmus, version):
    p = Plant(plant_fmus[version])
    fails(lambda: p.set({"base.mass": 2100.0}))
    assert 'parameter "base.mass" (variability fixed) cannot be set in state StepMode' in p.last_message
    p.free()


def test_output_cannot_be_set(plant_fmus):
    p = Plant(plant_fmus[2])
    fails(lambda: p.set({"base.r[1]": 1.0}))
    assert 'output "base.r[1]"' in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("h", [0.0, -0.01, math.nan])
def test_non_positive_step_is_rejected(plant_fmus, version, h):
    p = Plant(plant_fmus[version])
    fails(lambda: p.step(h))
    assert f"communicationStepSize = {h:g} must be a finite number > 0" in p.last_message
    p.step(0.01)
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_mismatched_communication_point_is_rejected(plant_fmus, version):
    p = Plant(plant_fmus[version])
    p.step(0.01)
    fails(lambda: p.step(0.01, t=0.5))
    assert "currentCommunicationPoint = 0.5 does not match the FMU's time 0.01" in p.last_message
    p.free()


def test_unknown_value_reference_is_rejected(plant_fmus):
    p = Plant(plant_fmus[2])
    fails(lambda: p.fmu.getReal([100000]))
    assert "unknown value reference 100000" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_boolean_array_with_a_bad_reference_sets_nothing(plant_fmus, version):
    """A Boolean set is checked as a whole, as a Real set: one bad value reference, nothing is set."""
    p = Plant(plant_fmus[version], initialize=False)
    builtin = p.vr(["dist.builtin"])[0]
    fails(lambda: p.fmu.setBoolean([builtin, 100000], [False, False]))
    assert "unknown value reference 100000" in p.last_message
    p.initialize()
    assert list(p.fmu.getBoolean([builtin, builtin])) == [True, True]   # the start value, twice
    fails(lambda: p.fmu.getBoolean([builtin, p.vr(["base.mass"])[0]]))
    assert '(base.mass) is not of type Boolean' in p.last_message
    p.free()


def test_wrong_guid_is_refused(plant_fmus):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(plant_fmus[2]))
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=extract(str(plant_fmus[2])),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong")
    listener = Plant(plant_fmus[2], initialize=False)      # lends its logging callbacks
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(callbacks=listener._callbacks)
    assert "GUID does not match" in listener.last_message
    listener.free()


@pytest.mark.parametrize("version", [2, 3])
def test_non_finite_model_exchange_state_is_rejected(plant_fmus, version):
    p = Plant(plant_fmus[version], "ME")
    x = p.states()
    x[8] = math.nan
    fails(lambda: p.set_states(x))
    assert 'state 9 ("base.v[2]") = nan is not a finite number' in p.last_message
    p.free()


def test_zero_quaternion_is_rejected(plant_fmus):
    p = Plant(plant_fmus[2], "ME")
    x = p.states()
    x[3:7] = 0.0
    p.set_states(x)
    fails(p.derivatives)
    assert "base.quat = (0, 0, 0, 0) is not an attitude" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_a_step_that_would_take_hours_is_refused_at_once(plant_fmus, version):
    """doStep with H = 1e6 s in the fixed 1 ms RK4 substeps is 1e9 substeps (hours): refused before it
    starts, with the count and the limit (1e6 substeps), and the instance stays usable."""
    p = Plant(plant_fmus[version], start={"solver.method": 0, "solver.h": 1e-3})
    fails(lambda: p.step(1e6))
    assert "communicationStepSize = 1e+06 needs 1e+09 solver substeps of 0.001 s (limit 1e+06)" in p.last_message
    p.step(0.01)
    p.free()
