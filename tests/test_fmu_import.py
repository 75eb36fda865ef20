"""One FMU-import module (satfmu/ssp/fmi.py): a value converted to a variable's type once, for the master,
the analysis's Instance and the Ecos runner alike; the FMU's log kept, not printed; the C core's folder and
the build folder facts of fmu_src, not of the plant package."""
from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from satfmu.errors import FMUError
from satfmu.ssp.fmi import VariableValueError, convert


def var(type_, min=None, max=None):
    """A model variable as fmpy describes it: type, and min / max as the XML's text (or None)."""
    return SimpleNamespace(type=type_, min=min, max=max)


@pytest.mark.parametrize("type_, value, expected", [
    ("Real", 1, 1.0), ("Float64", "2.5", 2.5), ("Float32", np.float64(0.25), 0.25),
    ("Integer", 2.0, 2), ("Int32", "3", 3), ("Enumeration", np.int64(1), 1), ("UInt8", "4.0", 4),
    ("Boolean", "true", True), ("Boolean", "0", False), ("Boolean", 1, True), ("String", 5, "5"),
])
def test_a_value_becomes_its_variables_type(type_, value, expected):
    got = convert(var(type_), value, "c.x")
    assert got == expected and type(got) is type(expected)


@pytest.mark.parametrize("type_, value", [
    ("Real", True), ("Real", "fast"), ("Integer", 2.5), ("Integer", True), ("Integer", "two"),
    ("Int64", math.inf), ("Integer", math.nan), ("Boolean", "yes"),
])
def test_a_value_of_another_type_is_refused_in_one_line(type_, value):
    with pytest.raises(VariableValueError) as info:
        convert(var(type_), value, "controller.method", "override")
    assert str(info.value) == f"controller.method is {type_}; {value!r} (override) is not a valid value"
    assert isinstance(info.value, FMUError)


def test_the_range_and_finiteness_are_checked():
    v = var("Real", min="0.0", max="10")
    assert convert(v, 10, "p.k") == 10.0 and convert(v, "0", "p.k") == 0.0
    with pytest.raises(VariableValueError, match=r"^p.k = -0.5 \(a.ssv\) is below its minimum 0.0$"):
        convert(v, -0.5, "p.k", "a.ssv")
    with pytest.raises(VariableValueError, match=r"^p.k = 10.5 is above its maximum 10$"):
        convert(v, 10.5, "p.k")
    assert math.isnan(convert(var("Real"), math.nan, "p.k"))          # NaN is a Real ...
    with pytest.raises(VariableValueError, match="p.k: value must be finite, got inf"):
        convert(var("Real"), math.inf, "p.k", finite=True)              # ... unless finite values are asked for
    assert convert(var("Integer", min="1", max="3"), 3.0, "p.n") == 3
    with pytest.raises(VariableValueError, match="below its minimum 1"):
        convert(var("Integer", min="1", max="3"), 0, "p.n")


def test_the_master_refuses_a_value_that_is_no_integer_in_one_line(plant_fmus):
    """`--set controller.method=inf` ended in an OverflowError traceback (int(inf)), 2.5 in one line."""
    from ssp_helpers import transposition_package

    from satfmu.ssp import Master, MasterError, load_case

    with Master(load_case("ffpd", ssp=transposition_package(plant_fmus))) as m:
        for value in (math.inf, 2.5):
            with pytest.raises(MasterError) as info:
                m.run(stop_time=0.1, parameters={"controller.method": value}, progress=False)
            assert str(info.value) == f"controller.method is Integer; {value!r} (override) is not a valid value"
            assert (info.value.component, info.value.variable) == ("controller", "method")


@pytest.mark.parametrize("version", [2, 3])
def test_the_analysis_instance_converts_and_keeps_the_log(plant_fmus, version, capfd):
    """Instance.set converts with the same rule (2.5 is no Integer: it was truncated to 2); the FMU's error
    messages land in the instance's log, nothing is printed."""
    from fmpy.fmi1 import FMICallException

    from satfmu.analysis.fmu_io import Instance

    with pytest.raises(FMUError, match=r"^solver.method is Int(eger|32); 2.5 is not a valid value$"):
        Instance(plant_fmus[version], "CS", {"solver.method": 2.5})
    with pytest.raises(FMUError, match=r"^thruster.F\[3\]: value must be finite, got nan$"):
        Instance(plant_fmus[version], "CS", {"thruster.F[3]": math.nan})
    with Instance(plant_fmus[version], "CS", {"solver.method": 3.0}) as inst:
        vr = inst.vars.ref("thruster.F[3]").vr
        setter = inst.fmu.setReal if version == 2 else inst.fmu.setFloat64
        with pytest.raises(FMICallException):
            setter([vr], [math.nan])                                   # past the conversion, to the FMU
        assert '"thruster.F[3]" = nan is not a finite number' in inst.log.text()
        inst.do_step(0.01)
        assert np.isfinite(inst.get(["base.r[1]"])).all()
    assert capfd.readouterr() == ("", "")


def test_the_ecos_runner_converts_start_values_to_the_variables_type(plant_fmus):
    pytest.importorskip("ecospy")
    from satfmu.ssp.ecos import EcosError, run_ecos_fmu

    with pytest.raises(EcosError, match=r"CombinedSystem.fmu: solver.method is Integer; 2.5 is not a valid value"):
        run_ecos_fmu(plant_fmus[2], ["base.r[1]"], 0.01, 0.02, start={"solver.method": 2.5})
    with pytest.raises(EcosError, match=r"no variable 'solver.methods' to give a start value"):
        run_ecos_fmu(plant_fmus[2], ["base.r[1]"], 0.01, 0.02, start={"solver.methods": 2})
    # an int for a Real and a float for an Integer reach Ecos as their variables' types
    r = run_ecos_fmu(plant_fmus[2], ["thruster.F[1]"], 0.01, 0.02, start={"thruster.F[1]": 1, "solver.method": 2.0})
    assert r.data[-1, 0] == 1.0


def test_the_plant_package_names_no_build_tree_path():
    """The C core's folder and the build folder are fmu_src's facts; plant/cdynamics.py asks for them."""
    import satfmu.fmu_src as fmu_src
    from satfmu.plant import cdynamics

    assert cdynamics.CORE_DIR is fmu_src.CORE_DIR and cdynamics.build_dir is fmu_src.build_dir
    assert all(Path(f).parent == fmu_src.CORE_DIR and Path(f).is_file()
               for f in (*cdynamics.CORE_SOURCES, *cdynamics.CORE_HEADERS))
    source = Path(cdynamics.__file__).read_text()
    assert not re.search(r"""["']fmu_src["']|["']core["']|["']build["']|parents\[""", source)
