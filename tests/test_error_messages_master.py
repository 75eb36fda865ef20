"""The messages of the runners' errors: our master, the FMU import layer, libcosim and Ecos (issue 17).

The system is the two-FMU oscillator of ssp_helpers (pythonfmu FMUs, milliseconds to load), broken
in one place per check the way a user's package or command line could break it. libcosim runs in a
subprocess, as in tests/test_master_system.py: it aborts the process on a fatal error. Each message
is checked for the words that say what to do, and for being one line.
"""
from __future__ import annotations

import re
import subprocess
import sys
import textwrap

import pytest

from satfmu.ssp.fmi import FMUError, VariableValueError, convert, interface_of
from satfmu.ssp.master import Master, MasterError
from satfmu.ssp.reader import read_ssp
from satfmu.ssp.system import Connection

from ssp_helpers import nested_package, oscillator_system, ssd, write_package

from test_error_messages_helpers import raises_one_line


@pytest.fixture()
def package(tmp_path):
    return write_package(tmp_path / "osc.ssp", {"SystemStructure.ssd": ssd(oscillator_system())})


@pytest.fixture()
def system(package):
    return read_ssp(package)


# -- our master (ssp/master.py) ----------------------------------------------------------------

def test_the_master_names_its_loops_and_the_order(system):
    raises_one_line(MasterError, "unknown master loop 'fortran' (choose c or python; SATFMU_MASTER_LOOP may set it)",
                    Master, system, loop="fortran")
    raises_one_line(MasterError, "order ['mass'] must list every component exactly once: ['spring', 'mass']",
                    Master, system, order=["mass"])


def test_the_master_names_a_component_it_cannot_run(system, tmp_path):
    system.component("mass").implementation = "ModelExchange"
    raises_one_line(MasterError, "component 'mass': the SSD asks for the Model Exchange interface; this master "
                    "runs Co-Simulation FMUs only", Master, system)
    system.component("mass").implementation = "any"
    junk = tmp_path / "junk.fmu"
    junk.write_text("no zip")
    system.component("mass").path = junk
    raises_one_line(MasterError, f"component 'mass': cannot read {junk} (", Master, system)


def test_the_master_names_bad_connections_and_recordings(system):
    system.connections.append(Connection("mass", "x", "spring", "nope"))
    raises_one_line(MasterError, "connection mass.x -> spring.nope: spring has no variable 'nope'", Master, system)
    system.connections[-1] = Connection("spring", "x", "mass", "F")
    raises_one_line(MasterError, "connection spring.x -> mass.F: spring.x is not an output", Master, system)
    system.connections.pop()
    raises_one_line(MasterError, "cannot record ['mass.F']: not Real outputs of the system", Master, system,
                    record=["mass.x", "mass.F"])


def test_a_run_without_times_or_with_a_bad_timeout(system):
    with Master(system) as m:
        raises_one_line(MasterError, "timeout = -1: must be a number of seconds > 0", m.run, timeout=-1)
        system.stop_time = None
        raises_one_line(MasterError, "no stop time: the SSD has no default experiment stop time; give one", m.run)
        system.stop_time, system.step_size = 1.0, None
        raises_one_line(MasterError, "no communication step: the SSD names none; give one", m.run)


# -- the FMU import layer (ssp/fmi.py) ---------------------------------------------------------

def test_the_import_layer_names_the_interface(system):
    from fmpy import read_model_description
    md = read_model_description(str(system.component("mass").path))
    raises_one_line(FMUError, "interface: 'ME' or 'CS', got 'XX'", interface_of, md, "XX", "mass")
    raises_one_line(FMUError, "mass: the FMU has no Model Exchange interface", interface_of, md, "ME", "mass")
    md.fmiVersion = "1.0"
    raises_one_line(FMUError, "mass: FMI 1.0 is not supported (FMI 2.0 or 3.0)", interface_of, md, "CS", "mass")


def test_a_value_outside_a_variables_range_is_named():
    class Var:
        type, min, max = "Real", "0", "10"
    raises_one_line(VariableValueError, "plant.k = 12.0 (override) is above its maximum 10", convert, Var(), 12,
                    "plant.k", "override")
    raises_one_line(VariableValueError, "plant.k = -1.0 is below its minimum 0", convert, Var(), -1, "plant.k")
    raises_one_line(VariableValueError, "plant.k: value must be finite, got inf", convert, Var(), float("inf"),
                    "plant.k", finite=True)


# -- libcosim (ssp/libcosim.py), in a subprocess ------------------------------------------------

_LIBCOSIM = textwrap.dedent("""
    import sys
    from satfmu.errors import SatfmuError
    from satfmu.ssp.libcosim import run_libcosim
    try:
        run_libcosim(sys.argv[1], sys.argv[2], step=float(sys.argv[3]) if sys.argv[3] else None,
                     stop=float(sys.argv[4]) if sys.argv[4] else None, record=sys.argv[5:] or None)
    except SatfmuError as exc:
        print(type(exc).__name__ + ": " + str(exc))
        sys.exit(3)
""")


def _libcosim_error(ssp, variant="SystemStructure.ssd", step="", stop="", record=()):
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(ssp), variant, step, stop, *record],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 3, f"exit {proc.returncode}:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    return lines[0]


def test_libcosim_names_a_missing_step_and_unknown_recordings(tmp_path, package):
    bare = ssd(oscillator_system())
    bare = re.sub(r"<ssd:DefaultExperiment.*</ssd:DefaultExperiment>", "", bare)
    no_times = write_package(tmp_path / "bare.ssp", {"SystemStructure.ssd": bare})
    assert _libcosim_error(no_times) == f"LibcosimError: {no_times}: give a step and a stop time (the SSD names none)"
    assert _libcosim_error(package, step="0.01", stop="0.1", record=["ghost.x"]) == \
        "LibcosimError: cannot record 'ghost.x': no component of that name"
    assert _libcosim_error(package, step="0.01", stop="0.1", record=["mass.nothing"]) == \
        "LibcosimError: cannot record 'mass.nothing': libcosim knows no variable 'nothing' of mass"


def test_libcosim_names_a_variant_it_cannot_load(tmp_path):
    """A sub-system: our reader flattens it, libcosim reads flat systems only."""
    pkg = nested_package(tmp_path / "nested.ssp")
    assert [c.name for c in read_ssp(pkg).components] == ["sub.spring", "mass"]
    line = _libcosim_error(pkg, step="0.01", stop="0.1")
    assert line.startswith("LibcosimError: libcosim could not load SystemStructure.ssd: "), line


# -- Ecos (ssp/ecos.py) ------------------------------------------------------------------------

def test_ecos_names_its_clock_and_a_missing_install(monkeypatch, tmp_path, package):
    from satfmu.ssp import ecos
    raises_one_line(ecos.EcosError, "start time 1.0 s: Ecos starts its clock at 0 whatever start time it is given",
                    ecos._steps, 1.0, 2.0, 0.1)
    raises_one_line(ecos.EcosError, "step 0.0 s must be positive", ecos._steps, 0.0, 2.0, 0.0)
    raises_one_line(ecos.EcosError, "cannot record 'ghost.x': no component of that name", ecos.run_ecos, package,
                    step=0.01, stop=0.1, record=["ghost.x"])
    bare = re.sub(r"<ssd:DefaultExperiment.*</ssd:DefaultExperiment>", "", ssd(oscillator_system()))
    no_times = write_package(tmp_path / "bare.ssp", {"SystemStructure.ssd": bare})
    raises_one_line(ecos.EcosError, f"{no_times}: give a step and a stop time (the SSD names none)", ecos.run_ecos,
                    no_times)
    monkeypatch.setitem(sys.modules, "ecospy", None)
    raises_one_line(ecos.EcosError, "pip install 'ecospy>=0.7', or the project's test extra: pip install -e "
                    "'.[test]'", ecos._ecospy)
