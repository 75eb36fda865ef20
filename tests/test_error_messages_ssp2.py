"""The messages of the SSP reader's limits, names and connection directions, in full (issue 17).

tests/test_hardening_packages.py checks that these packages are refused, with fragments of the
messages; here each whole message is checked, on one line, for a package or setting a user gives
`satfmu validate` or `satfmu run --ssp`.
"""
from __future__ import annotations

import pytest

from satfmu.ssp.reader import PackageLimits, SSPError, read_ssp

from ssp_helpers import oscillator_system, ssd, write_package

from test_error_messages_helpers import raises_one_line


@pytest.mark.parametrize("spec, item", [("total=-1", "total=-1"), ("member=2G, xml=lots", " xml=lots"),
                                        ("ratio=", "ratio="), ("members=10,colour=red", "colour=red")])
def test_a_limits_setting_names_the_item_it_cannot_read(monkeypatch, spec, item):
    monkeypatch.setenv("SATFMU_SSP_LIMITS", spec)
    raises_one_line(SSPError, f"SATFMU_SSP_LIMITS={spec!r}: expected comma-separated total=, member=, xml= (bytes, "
                    f"K/M/G suffixes), ratio= and members= with positive values; {item!r} is not one",
                    PackageLimits.from_env)


def test_a_good_limits_setting_reads(monkeypatch):
    monkeypatch.setenv("SATFMU_SSP_LIMITS", "total=2G, ratio=500")
    limits = PackageLimits.from_env()
    assert (limits.total, limits.ratio) == (2 * 1024 ** 3, 500.0)


@pytest.mark.parametrize("name", ["..", ".", "a/b", " "])
def test_a_component_name_that_would_leave_its_folder_is_named(tmp_path, name):
    body = oscillator_system().replace('<ssd:Component name="mass"', f'<ssd:Component name="{name}"')
    pkg = write_package(tmp_path / "osc.ssp", {"SystemStructure.ssd": ssd(body)})
    raises_one_line(SSPError, f"SystemStructure.ssd: Component name {name!r} is not allowed (empty, '.', '..', path "
                    "separators and control characters could place files outside their folder)", read_ssp, pkg)


@pytest.mark.parametrize("ends, words", [
    (("mass", "x", "spring", "F"), "mass.x -> spring.F: both ends are data sources (outputs): mass.x is output, "
                                   "spring.F is output"),
    (("mass", "F", "spring", "x"), "mass.F -> spring.x: both ends are data sinks (inputs): mass.F is input, "
                                   "spring.x is input"),
])
def test_a_connection_joining_two_outputs_or_two_inputs_is_named(tmp_path, ends, words):
    a, ac, b, bc = ends
    body = oscillator_system().replace('startElement="spring" startConnector="F" endElement="mass" endConnector="F"',
                                       f'startElement="{a}" startConnector="{ac}" endElement="{b}" endConnector="{bc}"')
    pkg = write_package(tmp_path / "osc.ssp", {"SystemStructure.ssd": ssd(body)})
    msg = raises_one_line(SSPError, f"SystemStructure.ssd: connection {words}; a connection joins an output to an "
                          "input", read_ssp, pkg)
    assert msg.startswith("SystemStructure.ssd: connection "), msg
