"""The messages of the master's connections and instances and of the Ecos runner's loading (issue 17).

Our master (ssp/master.py) is handed the synthetic oscillator of ssp_helpers with one component swapped
for the plant FMU (an Integer variable connected) or for a copy of the plant FMU whose GUID no longer
matches its binary (instantiation fails, and the FMU's log says why). The Ecos runner (ssp/ecos.py) is
given an FMU path that does not exist, a start value its variable cannot take, a package Ecos's loader
cannot read and an ecospy whose native library does not load. Ecos runs in a subprocess, as in
tests/test_ecos.py: an exception inside Ecos can abort the process.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
import zipfile

import pytest

from satfmu.ssp.master import Master, MasterError
from satfmu.ssp.reader import read_ssp
from satfmu.ssp.system import Connection

from ssp_helpers import nested_package, oscillator_system, ssd, write_package

from test_error_messages_helpers import raises_one_line


@pytest.fixture()
def package(tmp_path):
    return write_package(tmp_path / "osc.ssp", {"SystemStructure.ssd": ssd(oscillator_system())})


def _foreign_guid(fmu, out):
    """A copy of ``fmu`` whose modelDescription.xml names another GUID than the binary was built with."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data, n = re.subn(rb'guid="[^"]*"', b'guid="{00000000-0000-0000-0000-000000000000}"', data)
                assert n == 1
            dst.writestr(item, data)
    return out


# -- our master (ssp/master.py) ------------------------------------------------------------------

def test_the_master_names_a_connection_that_is_not_real(package, plant_fmus):
    system = read_ssp(package)
    system.component("spring").path = plant_fmus[2]          # the plant has an Integer parameter, solver.method
    system.connections.insert(0, Connection("spring", "solver.method", "mass", "F"))
    raises_one_line(MasterError, "connection spring.solver.method -> mass.F: only Real (Float64) connections are "
                    "supported, this one is Integer -> Real", Master, system)


def test_the_master_names_a_failed_instantiation_with_the_fmus_log(package, plant_fmus, tmp_path):
    system = read_ssp(package)
    bad = _foreign_guid(plant_fmus[2], tmp_path / "Foreign.fmu")
    system.component("mass").path = bad
    system.connections.clear()

    def run():
        with Master(system) as master:      # the instances are made when the run starts
            master.run()
    msg = raises_one_line(MasterError, "component 'mass': instantiation of Foreign.fmu failed (", run)
    assert msg.endswith("FMU log: [Error] fmi2Instantiate: the GUID does not match this FMU's "
                        "modelDescription.xml."), msg


# -- Ecos (ssp/ecos.py) --------------------------------------------------------------------------

@pytest.fixture()
def ecos():
    from satfmu.ssp import ecos
    try:
        ecos.ecos_version()
    except ecos.EcosError as err:
        pytest.skip(str(err))
    return ecos


_ECOS = textwrap.dedent("""
    import json, sys
    from satfmu.ssp.ecos import EcosError, run_ecos, run_ecos_fmu
    a = json.loads(sys.argv[1])
    try:
        if "fmu" in a:
            run_ecos_fmu(a["fmu"], a["record"], 0.01, 0.1)
        else:
            run_ecos(a["ssp"], step=0.01, stop=0.1, record=a["record"])
    except EcosError as exc:
        print("EcosError: " + str(exc))
        sys.exit(3)
""")


def _ecos_error(**args) -> list:
    """The lines the runner's EcosError printed in a subprocess (exit 3)."""
    proc = subprocess.run([sys.executable, "-c", _ECOS, json.dumps(args)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 3, f"exit {proc.returncode}:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return proc.stdout.strip().splitlines()


def test_ecos_names_an_fmu_it_cannot_find(ecos, tmp_path):
    """The message's first line says what failed; Ecos's own warnings follow, one line each (``_logged``)."""
    missing = tmp_path / "Missing.fmu"
    lines = _ecos_error(fmu=str(missing), record=["x"])
    assert lines[0] == f"EcosError: Ecos could not load Missing.fmu: Unable to resolve model: {missing}", lines
    assert all(line.startswith("  Ecos: ") for line in lines[1:]), lines


def test_ecos_refuses_a_file_that_is_not_an_fmu_before_its_loader_crashes(ecos, tmp_path):
    """Ecos's loader ends the process (SIGSEGV) on a file that is not a zip archive: the runner refuses it."""
    bogus = tmp_path / "Bogus.fmu"
    bogus.write_text("not a zip")
    assert _ecos_error(fmu=str(bogus), record=["x"]) == [f"EcosError: {bogus.resolve()}: not an FMU (not a zip archive)"]


def test_ecos_names_a_package_its_loader_cannot_read(ecos, tmp_path):
    """A sub-system: our reader flattens it, Ecos's loader looks for the top level's components only."""
    pkg = nested_package(tmp_path / "nested.ssp")
    lines = _ecos_error(ssp=str(pkg), record=["mass.x"])
    assert lines[0].startswith("EcosError: Ecos could not load SystemStructure.ssd: "), lines
    assert "mass" in lines[0] and all(line.startswith("  Ecos: ") for line in lines[1:]), lines


def test_ecos_names_a_start_value_its_variable_cannot_take(ecos, plant_fmus):
    """Checked before Ecos loads anything (so in this process)."""
    raises_one_line(ecos.EcosError, "CombinedSystem.fmu: dist.builtin is Boolean; 'maybe' is not a valid value",
                    ecos.run_ecos_fmu, plant_fmus[2], ["base.r[1]"], 0.01, 0.1, start={"dist.builtin": "maybe"})
    raises_one_line(ecos.EcosError, "CombinedSystem.fmu: no variable 'base.mas' to give a start value",
                    ecos.run_ecos_fmu, plant_fmus[2], ["base.r[1]"], 0.01, 0.1, start={"base.mas": 2000.0})


def test_ecos_names_a_native_library_that_does_not_load(monkeypatch, tmp_path):
    """An ecospy whose libecosc.so is there but one of its libraries is not: the error names it, and the
    TBB runtime when that is the one missing."""
    from satfmu.ssp import ecos
    fake = tmp_path / "ecospy"
    fake.mkdir()
    (fake / "__init__.py").write_text('raise OSError("libtbb.so.12: cannot open shared object file: '
                                      'No such file or directory")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "ecospy", raising=False)
    raises_one_line(ecos.EcosError, "ecospy is installed but its native library does not load: libtbb.so.12: "
                    "cannot open shared object file: No such file or directory (it needs Intel TBB's runtime: "
                    "apt-get install libtbb12)", ecos.ecos_version)
