"""The SSP reader on small hand-written packages: bindings applied with the SSP 1.0 precedence,
prefixes and parameter mappings, connection direction and transformations, sub-systems,
schema checks and clear errors."""
from __future__ import annotations

import pytest

from satfmu.ssp.reader import SSPError, list_variants, read_ssp
from satfmu.ssp.schema import validate_ssp

from ssp_helpers import MASS_CONNECTORS, NS, SPRING_CONNECTORS, binding, oscillator_system, ssd, ssv, write_package


def _read(tmp_path, body, extra=None, **kw):
    files = {"SystemStructure.ssd": ssd(body, **kw)}
    files.update(extra or {})
    pkg = write_package(tmp_path / "osc.ssp", files)
    assert validate_ssp(pkg) == []
    return read_ssp(pkg)


def test_component_binding_from_ssv_and_default_experiment(tmp_path):
    d = _read(tmp_path, oscillator_system(spring_bindings=binding("resources/stiff.ssv")),
              {"resources/stiff.ssv": ssv("stiff", {"k": 12.0, "c": 0.1})}, stop=3.0, step=0.005)
    spring = d.component("spring")
    assert {n: p.value for n, p in spring.parameters.items()} == {"k": 12.0, "c": 0.1}
    assert "stiff" in spring.parameters["k"].origin
    assert (d.start_time, d.stop_time, d.step_size) == (0.0, 3.0, 0.005)
    assert d.component("mass").parameters == {}
    assert d.warnings == []


def test_binding_precedence_later_binding_and_enclosing_system_win(tmp_path):
    # spring: two bindings, the second wins for k; the system binds spring.c (prefix) and wins over both
    spring = binding("resources/a.ssv") + binding(inline={"k": 30.0})
    system = binding(inline={"c": 0.9}, prefix="spring.")
    d = _read(tmp_path, oscillator_system(spring_bindings=spring, system_bindings=system),
              {"resources/a.ssv": ssv("a", {"k": 10.0, "c": 0.2})})
    values = {n: p.value for n, p in d.component("spring").parameters.items()}
    assert values == {"k": 30.0, "c": 0.9}


def test_parameter_mapping_renames_and_transforms(tmp_path):
    # the source gives the stiffness in kN/m under another name; the mapping converts to N/m
    ssm = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping {NS} version="1.0">'
           '<ssm:MappingEntry source="stiffness_kN_per_m" target="k">'
           '<ssc:LinearTransformation factor="1000.0" offset="0.0"/></ssm:MappingEntry></ssm:ParameterMapping>\n')
    d = _read(tmp_path, oscillator_system(spring_bindings=binding("resources/kn.ssv", mapping="resources/kn.ssm")),
              {"resources/kn.ssv": ssv("kn", {"stiffness_kN_per_m": 0.008, "c": 0.5}),
               "resources/kn.ssm": ssm})
    values = {n: p.value for n, p in d.component("spring").parameters.items()}
    assert values == {"k": pytest.approx(8.0, rel=1e-15), "c": 0.5}


def test_unknown_and_unsettable_names_are_ignored_with_a_warning(tmp_path):
    d = _read(tmp_path, oscillator_system(spring_bindings=binding(inline={"k": 9.0, "no_such_thing": 1.0}),
                                          system_bindings=binding(inline={"ghost.k": 2.0})))
    assert {n: p.value for n, p in d.component("spring").parameters.items()} == {"k": 9.0}
    assert any("no_such_thing" in w for w in d.warnings)
    assert any("ghost.k" in w for w in d.warnings)


@pytest.mark.parametrize("reverse", [False, True])
def test_connections_follow_the_data_flow_with_transformations(tmp_path, reverse):
    d = _read(tmp_path, oscillator_system(factor_F=2.0, offset_x=-0.25, reverse=reverse))
    flows = {(c.start, c.end): (c.factor, c.offset) for c in d.connections}
    assert flows == {("mass.x", "spring.x"): (1.0, -0.25), ("mass.v", "spring.v"): (1.0, 0.0),
                     ("spring.F", "mass.F"): (2.0, 0.0)}


def test_sub_system_is_flattened_and_transformations_compose(tmp_path):
    # the spring sits in a sub-system; x enters through the sub-system connector with factor 2,
    # then 0.5 inside, so the flattened connection mass.x -> sub.spring.x has factor 1 and offset 0.5*3
    sub = ('<ssd:System name="sub"><ssd:Connectors>'
           '<ssd:Connector name="xin" kind="input"><ssc:Real/></ssd:Connector>'
           '<ssd:Connector name="Fout" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>'
           '<ssd:ParameterBindings>' + binding(inline={"spring.k": 5.0}) + '</ssd:ParameterBindings>'
           '<ssd:Elements><ssd:Component name="spring" source="resources/SatfmuTestSpring.fmu">'
           + SPRING_CONNECTORS + '</ssd:Component></ssd:Elements><ssd:Connections>'
           '<ssd:Connection startConnector="xin" endElement="spring" endConnector="x">'
           '<ssc:LinearTransformation factor="0.5"/></ssd:Connection>'
           '<ssd:Connection startElement="spring" startConnector="F" endConnector="Fout"/>'
           '</ssd:Connections></ssd:System>')
    mass = '<ssd:Component name="mass" source="resources/SatfmuTestMass.fmu">' + MASS_CONNECTORS + '</ssd:Component>'
    body = ('<ssd:System name="top"><ssd:Elements>' + sub + mass + '</ssd:Elements><ssd:Connections>'
            '<ssd:Connection startElement="mass" startConnector="x" endElement="sub" endConnector="xin">'
            '<ssc:LinearTransformation factor="2.0" offset="3.0"/></ssd:Connection>'
            '<ssd:Connection startElement="sub" startConnector="Fout" endElement="mass" endConnector="F"/>'
            '</ssd:Connections></ssd:System>')
    d = _read(tmp_path, body)
    assert sorted(c.name for c in d.components) == ["mass", "sub.spring"]
    flows = {(c.start, c.end): (c.factor, c.offset) for c in d.connections}
    assert flows == {("mass.x", "sub.spring.x"): (1.0, 1.5), ("sub.spring.F", "mass.F"): (1.0, 0.0)}
    assert d.component("sub.spring").parameters["k"].value == 5.0
    # the spring's v input is declared but not connected: it stays unconnected (no mis-wiring)
    assert not any(c.end == "sub.spring.v" for c in d.connections)


def test_variants_are_listed_and_selected(tmp_path):
    files = {"SystemStructure.ssd": ssd(oscillator_system(), name="nominal"),
             "soft.ssd": ssd(oscillator_system(spring_bindings=binding(inline={"k": 2.0})), name="soft")}
    pkg = write_package(tmp_path / "osc.ssp", files)
    assert list_variants(pkg) == ["SystemStructure.ssd", "soft.ssd"]
    assert read_ssp(pkg).name == "nominal"
    soft = read_ssp(pkg, "soft.ssd")
    assert soft.component("spring").parameters["k"].value == 2.0
    with pytest.raises(SSPError, match="no variant 'hard.ssd'"):
        read_ssp(pkg, "hard.ssd")


def test_schema_violation_is_reported_with_its_line(tmp_path):
    bad = ssd(oscillator_system()).replace('kind="input"', 'kind="sideways"', 1)
    pkg = write_package(tmp_path / "bad.ssp", {"SystemStructure.ssd": bad})
    problems = validate_ssp(pkg)
    assert problems and "sideways" in problems[0] and problems[0].startswith("SystemStructure.ssd:")
    with pytest.raises(SSPError, match="schema violations"):
        read_ssp(pkg)


def test_missing_fmu_and_doubly_driven_input_are_errors(tmp_path):
    missing = ssd(oscillator_system().replace("SatfmuTestMass.fmu", "Nowhere.fmu"))
    with pytest.raises(SSPError, match="Nowhere.fmu"):
        read_ssp(write_package(tmp_path / "a.ssp", {"SystemStructure.ssd": missing}))
    twice = oscillator_system().replace(
        "</ssd:Connections>", '<ssd:Connection startElement="mass" startConnector="v" endElement="mass" '
                              'endConnector="F"/></ssd:Connections>')
    with pytest.raises(SSPError, match="mass.F is driven by several outputs"):
        read_ssp(write_package(tmp_path / "b.ssp", {"SystemStructure.ssd": ssd(twice)}))
