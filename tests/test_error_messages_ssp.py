"""The messages of the SSP side's errors: reader, system, interface, overrides, results, cases (issue 17).

Each test hands the code one broken input of the kind a user gives a command (a package, a parameter
file, a ``--fmu``, an output folder, a case) and checks the words that say what is wrong, on one line.
bench/raise_sites.py lists the raise sites these cover.
"""
from __future__ import annotations

import argparse
import re

import numpy as np
import pytest

from satfmu.ssp.overrides import ParameterFileError, read_parameter_source
from satfmu.ssp.reader import SSPError, list_variants, read_ssp
from satfmu.ssp.results import OutputError, OutputLock, Result, check_output_dir, check_stem, read_csv, \
    read_result, result_paths
from satfmu.ssp.system import Component, Connection, SystemDescription, SystemDescriptionError

from ssp_helpers import NS, binding, oscillator_system, ssd, write_package

from test_error_messages_helpers import raises_one_line


def _package(tmp_path, body: str, extra: dict | None = None):
    return write_package(tmp_path / "osc.ssp", {"SystemStructure.ssd": ssd(body), **(extra or {})})


# -- the reader (ssp/reader.py) ---------------------------------------------------------------

def test_a_file_that_is_not_an_archive(tmp_path):
    junk = tmp_path / "junk.ssp"
    junk.write_text("not a zip")
    raises_one_line(SSPError, f"{junk}: not a readable SSP archive (", read_ssp, junk)
    raises_one_line(SSPError, f"{junk}: not a readable SSP archive (", list_variants, junk)
    raises_one_line(SSPError, f"{tmp_path / 'none.ssp'}: no such file or directory", read_ssp, tmp_path / "none.ssp")


def test_a_missing_variant_and_broken_xml(tmp_path):
    folder = tmp_path / "pkg"
    folder.mkdir()
    raises_one_line(SSPError, f"{folder}: no variant 'SystemStructure.ssd' (variants: )", read_ssp, folder)
    (folder / "SystemStructure.ssd").write_text("<ssd:SystemStructureDescription")
    raises_one_line(SSPError, "SystemStructure.ssd: not well-formed XML (", read_ssp, folder)


def test_a_parameter_file_the_package_lacks(tmp_path):
    body = oscillator_system(spring_bindings=binding("resources/missing.ssv"))
    raises_one_line(SSPError, "resources/missing.ssv: no such file", read_ssp, _package(tmp_path, body))


#: components a reader cannot follow: (text of the oscillator system replaced, its replacement, the
#: message's start, the package's other files)
UNFOLLOWABLE = {
    "fragment URI": ('source="resources/SatfmuTestMass.fmu"', 'source="other.ssp#mass"',
                     "component 'mass': 'other.ssp#mass': references into other SSD/SSP files (fragment "
                     "identifiers) are not supported", None),
    "web URI": ('source="resources/SatfmuTestMass.fmu"', 'source="https://example.org/m.fmu"',
                "component 'mass': 'https://example.org/m.fmu': only relative URIs and file: URIs are supported",
                None),
    "an SSP component": ('<ssd:Component name="mass"', '<ssd:Component name="mass" type="application/x-ssp-package"',
                         "component 'mass' of type 'application/x-ssp-package': only FMU components are supported",
                         None),
    "no FMU archive": ("resources/SatfmuTestMass.fmu", "resources/mass.txt",
                       "component 'mass': FMU 'resources/mass.txt' is not a readable FMU archive (",
                       {"resources/mass.txt": "plain text"}),
}


@pytest.mark.parametrize("old, new, message, extra", UNFOLLOWABLE.values(), ids=UNFOLLOWABLE)
def test_components_a_reader_cannot_follow(tmp_path, old, new, message, extra):
    body = oscillator_system().replace(old, new)
    raises_one_line(SSPError, message, read_ssp, _package(tmp_path, body, extra))


def test_parameter_values_the_reader_cannot_take(tmp_path):
    def read(values_xml, **kw):
        ps = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet {NS} version="1.0" name="p">'
              f'<ssv:Parameters>{values_xml}</ssv:Parameters></ssv:ParameterSet>\n')
        body = oscillator_system(spring_bindings=binding("resources/p.ssv"))
        return read_ssp(_package(tmp_path, body, {"resources/p.ssv": ps}), validate=False, **kw)

    raises_one_line(SSPError, "resources/p.ssv (ParameterSet p): parameter 'k' has no value element", read,
                    '<ssv:Parameter name="k"/>')
    raises_one_line(SSPError, "resources/p.ssv (ParameterSet p): parameter 'k': Binary values are not supported",
                    read, '<ssv:Parameter name="k"><ssv:Binary value="00"/></ssv:Parameter>')
    raises_one_line(SSPError, "parameter 'k': 'stiff' is not a valid Real", read,
                    '<ssv:Parameter name="k"><ssv:Real value="stiff"/></ssv:Parameter>')


def test_bindings_the_reader_does_not_support(tmp_path):
    inline = binding(inline={"k": 3.0})
    typed = inline.replace("<ssd:ParameterBinding", '<ssd:ParameterBinding type="text/csv"')
    raises_one_line(SSPError, "component 'spring': parameter binding of type 'text/csv' is not supported",
                    read_ssp, _package(tmp_path, oscillator_system(spring_bindings=typed)), validate=False)
    inside = binding("p.ssv").replace("<ssd:ParameterBinding", '<ssd:ParameterBinding sourceBase="component"')
    raises_one_line(SSPError, "component 'spring': parameter sources inside the component "
                    "(sourceBase='component') are not supported",
                    read_ssp, _package(tmp_path, oscillator_system(spring_bindings=inside)))
    raises_one_line(SSPError, "resources/notset.ssv: expected an ssv:ParameterSet document", read_ssp,
                    _package(tmp_path, oscillator_system(spring_bindings=binding("resources/notset.ssv")),
                             {"resources/notset.ssv": ssd("")}), validate=False)


def test_a_mapping_table_without_the_value(tmp_path):
    ssm = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping {NS} version="1.0">'
           '<ssm:MappingEntry source="mode" target="k"><ssc:IntegerMappingTransformation>'
           '<ssc:MapEntry source="1" target="10"/></ssc:IntegerMappingTransformation></ssm:MappingEntry>'
           '</ssm:ParameterMapping>\n')
    ps = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet {NS} version="1.0" name="p"><ssv:Parameters>'
          '<ssv:Parameter name="mode"><ssv:Integer value="2"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>\n')
    body = oscillator_system(spring_bindings=binding("resources/p.ssv", mapping="resources/p.ssm"))
    raises_one_line(SSPError, "value 2 of 'mode' is not in its mapping table", read_ssp,
                    _package(tmp_path, body, {"resources/p.ssv": ps, "resources/p.ssm": ssm}))


def test_connections_the_reader_refuses(tmp_path):
    body = oscillator_system()
    ghost = body.replace('endElement="spring" endConnector="v"', 'endElement="spring" endConnector="w"')
    raises_one_line(SSPError, "connection mass.v -> spring.w: spring has no connector 'w'", read_ssp,
                    _package(tmp_path, ghost))
    mapped = body.replace('endConnector="v"></ssd:Connection>',
                          'endConnector="v"><ssc:BooleanMappingTransformation><ssc:MapEntry source="true" '
                          'target="false"/></ssc:BooleanMappingTransformation></ssd:Connection>')
    raises_one_line(SSPError, "connection v -> v: BooleanMappingTransformation is not supported", read_ssp,
                    _package(tmp_path, mapped))


# -- the system (ssp/system.py) ----------------------------------------------------------------

def _system(components=("a", "b"), connections=()):
    return SystemDescription("S", [Component(n, f"{n}.fmu", None) for n in components], list(connections))


def test_the_system_names_unknown_and_duplicate_components():
    raises_one_line(SystemDescriptionError, "system 'S' has no component 'c' (components: a, b)",
                    _system().component, "c")
    raises_one_line(SystemDescriptionError, "system 'S': component names are not unique: ['a']",
                    _system(("a", "a")).check)
    raises_one_line(SystemDescriptionError, "connection a.y -> c.u: no component 'c'",
                    _system(connections=[Connection("a", "y", "c", "u")]).check)
    raises_one_line(SystemDescriptionError, "input b.u is driven twice: by a.y and by a.z",
                    _system(connections=[Connection("a", "y", "b", "u"), Connection("a", "z", "b", "u")]).check)


# -- --fmu (ssp/interface.py) ------------------------------------------------------------------

def test_fmu_replacements_name_the_file_and_the_component(tmp_path):
    from satfmu.ssp.interface import InterfaceError, check_components, use_fmu
    raises_one_line(InterfaceError, f"--fmu a={tmp_path / 'x.fmu'}: no such FMU file", use_fmu, _system(), "a",
                    tmp_path / "x.fmu")
    raises_one_line(InterfaceError, "--fmu c=...: the system has no component 'c' (components: a, b)",
                    check_components, _system(), {"c": tmp_path / "x.fmu"})


# -- parameter files (ssp/overrides.py) ---------------------------------------------------------

def test_parameter_files_name_the_file_and_the_entry(tmp_path):
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("plant = [1, 2\n")
    raises_one_line(ParameterFileError, f"{bad_toml}: not valid TOML: ", read_parameter_source, bad_toml)
    nan_toml = tmp_path / "nan.toml"
    nan_toml.write_text('"plant.base.mass" = %d\n' % 10**400)      # TOML reads it; the float range does not
    msg = raises_one_line(ParameterFileError, f"{nan_toml}: ", read_parameter_source, nan_toml)
    assert "integer of 401 digits is beyond the float range" in msg
    twice = tmp_path / "twice.toml"
    twice.write_text('"plant.base.mass" = 1.0\n[plant]\n"base.mass" = 2.0\n')
    raises_one_line(ParameterFileError, f"{twice}: plant.base.mass: given twice", read_parameter_source, twice)
    from satfmu.plant.parameters import reference_dict
    import json
    d = reference_dict()
    d["base"]["mass"] = -5.0
    bad_set = tmp_path / "set.json"
    bad_set.write_text(json.dumps(d))
    raises_one_line(ParameterFileError, f"{bad_set}: base.mass: must be > 0, got -5.0", read_parameter_source,
                    bad_set)


# -- results (ssp/results.py) ------------------------------------------------------------------

def test_result_names_and_formats():
    raises_one_line(OutputError, "'a/b': the results' name must be a plain file name (no directory, not '.' or "
                    "'..'): they go into the output directory", check_stem, "a/b")
    raises_one_line(OutputError, "unknown results format 'xlsx' (choose csv, ", result_paths, "out", "run",
                    format="xlsx")


def test_output_directories_that_cannot_be_used(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    raises_one_line(OutputError, f"{blocker}: not a directory (a file is in the way)", check_output_dir, blocker)
    raises_one_line(OutputError, f"{blocker / 'sub'}: cannot create the output directory: a parent is a file",
                    check_output_dir, blocker / "sub")
    with OutputLock(tmp_path / "out", "run"):
        # a second holder in this process: flock locks per open file, so it is refused as another run's would be
        raises_one_line(OutputError, "run: another run (satfmu pid ", OutputLock(tmp_path / "out", "run").__enter__)
        raises_one_line(OutputError, "is writing these results; wait for it or choose another --name",
                        OutputLock(tmp_path / "out", "run").__enter__)


def test_reading_back_a_file_that_is_no_time_series(tmp_path):
    csv = tmp_path / "x.csv"
    csv.write_text("t,a\n0,1\n")
    raises_one_line(ValueError, f"{csv}: not a satfmu time series (first column must be 'time')", read_csv, csv)
    raises_one_line(ValueError, f"{tmp_path / 'x.txt'}: not a satfmu time series (.csv, ", read_result,
                    tmp_path / "x.txt")
    r = Result(np.array([0.0, 1.0]), ["a"], np.zeros((2, 1)))
    with pytest.raises(KeyError, match=re.escape("no recorded variable 'b'")):
        r["b"]


# -- cases and the run command's arguments (ssp/cases.py, ssp/cli.py) -------------------------

def test_cases_name_the_choices():
    from satfmu.ssp.cases import Case, case_by_name, check_controller, check_fmi
    raises_one_line(ValueError, "unknown method 'lqr' (choose from ffpd, pd, backstepping)", Case, "lqr")
    raises_one_line(ValueError, "wheel failure (5, 1.0): expected (wheel 1..4, time >= 0 s)", Case, "ffpd",
                    wheel_failure=(5, 1.0))
    raises_one_line(ValueError, "FMI version must be 2 or 3, got 4", check_fmi, 4)
    raises_one_line(ValueError, "controller must be one of c, python (c = the native C FMU, python = the "
                    "pythonfmu FMU), got 'julia'", check_controller, "julia")
    raises_one_line(ValueError, "unknown case 'nope' (cases: ", case_by_name, "nope")


def test_run_arguments_name_the_expected_form(tmp_path):
    from satfmu.ssp.cli import _fmu_option as fmu, _wheel_failure as wheel
    raises_one_line(argparse.ArgumentTypeError, "expected K@T, wheel K in 1..4 failing at T >= 0 s (e.g. 1@20), "
                    "got '7@x'", wheel, "7@x")
    raises_one_line(argparse.ArgumentTypeError, "=PATH with PATH an .fmu file, e.g. ", fmu, "controller")
    raises_one_line(argparse.ArgumentTypeError, f"{tmp_path / 'c.fmu'}: no such FMU file", fmu,
                    f"controller={tmp_path / 'c.fmu'}")
