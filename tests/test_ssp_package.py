"""The study's SSP package (build/ssp/Transposition.ssp) as written by ssp/author.py, checked as a
standard document (SSP 1.0 schemas) and against the weakest-importer rules, and its parameter
sets against the parameter set they are generated from."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest
from lxml import etree

from satfmu.plant import load_parameters
from satfmu.ssp import STUDY_CASES, list_variants, read_ssp
from satfmu.ssp.cases import CONTROLLER_FMUS, CONTROLLERS, DEFAULT_CONTROLLER
from satfmu.ssp.author import build_ssp
from satfmu.ssp.reader import NS
from satfmu.ssp.schema import validate_ssp



@pytest.fixture(scope="module")
def archive(ssp):
    with zipfile.ZipFile(ssp) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _xml(archive, name):
    return etree.fromstring(archive[name])


def test_every_file_validates_against_the_ssp_1_0_schemas(ssp, archive):
    assert validate_ssp(ssp) == []
    # SystemStructure.ssd + one variant per case, FMI version and controller FMU
    assert sum(n.endswith(".ssd") for n in archive) == 1 + 2 * len(CONTROLLERS) * len(STUDY_CASES)
    # plant_nominal.ssv, a controller set per case, a plant set per case that changes the plant
    assert sum(n.endswith(".ssv") for n in archive) == 1 + len(STUDY_CASES) + sum(bool(c.plant_values())
                                                                              for c in STUDY_CASES)


def test_one_variant_per_case_fmi_version_and_controller(ssp, archive):
    expected = {"SystemStructure.ssd"} | {c.variant(v, impl) for c in STUDY_CASES for v in (2, 3)
                                          for impl in CONTROLLERS}
    assert set(list_variants(ssp)) == expected
    assert {"ffpd.ssd", "ffpd_c.ssd", "pd_c_fmi3.ssd", "ffpd_u15_fmi3.ssd"} <= expected
    assert DEFAULT_CONTROLLER == "c" and archive["SystemStructure.ssd"] == archive["ffpd_c.ssd"]
    for name in ("CombinedSystem.fmu", "CombinedSystem_fmi3.fmu", *CONTROLLER_FMUS.values()):
        assert f"resources/{name}" in archive
    for case in STUDY_CASES:
        for fmi in (2, 3):
            for impl in CONTROLLERS:
                source = {c.get("name"): c.get("source") for c in
                          _xml(archive, case.variant(fmi, impl)).iterfind(".//ssd:Component", NS)}
                assert source["controller"] == f"resources/{CONTROLLER_FMUS[impl, fmi]}"


@pytest.mark.parametrize("variant", ["SystemStructure.ssd", "pd_fmi3.ssd", "ffpd_u05_c_fmi3.ssd"])
def test_written_for_the_weakest_importer(archive, variant):
    root = _xml(archive, variant)
    system = root.find("ssd:System", NS)
    # a flat top-level system of two FMU components, bindings only on the components, one each
    assert system.find("ssd:Elements/ssd:System", NS) is None
    assert system.find("ssd:ParameterBindings", NS) is None
    comps = system.findall("ssd:Elements/ssd:Component", NS)
    assert sorted(c.get("name") for c in comps) == ["controller", "plant"]
    for c in comps:
        assert c.get("source").startswith("resources/") and c.get("source").endswith(".fmu")
        bindings = c.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert len(bindings) == 1 and bindings[0].get("source").startswith("resources/")
        for con in c.findall("ssd:Connectors/ssd:Connector", NS):
            types = [etree.QName(t).localname for t in con if etree.QName(t).namespace == NS["ssc"]]
            assert types in (["Real"], ["Integer"], ["Boolean"], ["String"]), con.get("name")
    names = [e.get("name") for e in root.iter() if e.get("name") is not None]
    assert not [n for n in names if "-" in n]
    assert root.find(".//ssc:Enumeration", NS) is None
    exp = root.find("ssd:DefaultExperiment", NS)
    assert float(exp.get("startTime")) == 0.0 and float(exp.get("stopTime")) == load_parameters().mission.tf
    # annotations come last wherever they appear
    for parent in root.iter():
        kids = [etree.QName(k).localname for k in parent if isinstance(k.tag, str)]
        if "Annotations" in kids:
            assert kids[-1] == "Annotations"


def test_connectors_and_connections_come_from_the_model_descriptions(ssp):
    from fmpy import read_model_description

    for fmi, impl in ((f, i) for f in (2, 3) for i in CONTROLLERS):
        system = read_ssp(ssp, STUDY_CASES[0].variant(fmi, impl))
        plant, ctrl = system.component("plant"), system.component("controller")
        p_md, c_md = read_model_description(str(plant.path)), read_model_description(str(ctrl.path))
        c_in = {v.name for v in c_md.modelVariables if v.causality == "input"}
        c_out = {v.name for v in c_md.modelVariables if v.causality == "output"}
        p_in = {v.name for v in p_md.modelVariables if v.causality == "input"}
        p_out = {v.name for v in p_md.modelVariables if v.causality == "output"}
        flows = {(c.start, c.end) for c in system.connections}
        expected = ({(f"controller.{n}", f"plant.{n}") for n in c_out & p_in}
                    | {(f"plant.{n}", f"controller.{n}") for n in p_out & c_in})
        assert flows == expected and all(c.is_identity for c in system.connections)
        assert c_in <= p_out                              # every measurement the controller needs
        assert {f"controller.{n}" for n in c_in} <= {e for _, e in flows}
        # declared inputs are exactly the connected ones (fmpy.ssp mis-wires unconnected inputs)
        assert {n for n, c in plant.connectors.items() if c.kind == "input"} == c_out & p_in
        assert {n for n, c in plant.connectors.items() if c.kind == "output"} == p_out


def test_plant_parameter_set_is_the_reference_parameter_set(archive):
    """plant_nominal.ssv holds every plant parameter with the value the plant's variable table
    derives from plant/reference_model.json."""
    from satfmu.fmu_src.plant_fmu.generate import scalars

    expected = {s.name: s.start for s in scalars(load_parameters())
                if s.group is not None and s.group.causality == "parameter"}
    root = _xml(archive, "resources/plant_nominal.ssv")
    got = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
        v = p[0]
        kind = etree.QName(v).localname
        got[p.get("name")] = (v.get("value") == "true") if kind == "Boolean" else float(v.get("value"))
    assert got.keys() == expected.keys()
    for name, value in expected.items():
        assert got[name] == value, name


@pytest.mark.parametrize("case", STUDY_CASES, ids=lambda c: c.name)
def test_controller_parameter_sets_select_each_case(archive, case):
    from satfmu.controller.base_controller import ControllerSettings
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES

    settings = ControllerSettings.from_parameters(load_parameters(), method=case.method_id,
                                                  uncertainty=case.uncertainty, arm_tracking=int(case.compensated),
                                                  ff_base_accel=int(case.estimated_accel))
    root = _xml(archive, f"resources/{case.parameter_set}.ssv")
    got = {p.get("name"): float(p[0].get("value")) for p in root.findall("ssv:Parameters/ssv:Parameter", NS)}
    params = [v for v in VARIABLES if v.causality == "parameter"]
    assert got.keys() == {v.name for v in params}
    for v in params:
        value = getattr(settings, v.field)
        value = value if v.index is None else np.asarray(value)[v.index]
        # pythonfmu writes start values with 16 significant digits, so 1 ulp may be lost on the way
        assert got[v.name] == pytest.approx(float(value), rel=4e-16, abs=0.0), v.name
    assert got["method"] == case.method_id and got["model.uncertainty"] == case.uncertainty


def test_the_wheel_failure_case_has_its_own_plant_set(archive):
    """plant_ffpd_wheelfail.ssv is plant_nominal.ssv with wheel 1 failing at 20 s; its variants bind it,
    every other case the nominal set; the plant's wheel.ok outputs feed the controller's inputs."""
    def values(name):
        root = _xml(archive, f"resources/{name}.ssv")
        return {p.get("name"): p[0].get("value") for p in root.findall("ssv:Parameters/ssv:Parameter", NS)}
    nominal, failed = values("plant_nominal"), values("plant_ffpd_wheelfail")
    assert {k for k in nominal if nominal[k] != failed[k]} == {"wheel.fail_time[1]"}
    assert float(failed["wheel.fail_time[1]"]) == 20.0 and float(nominal["wheel.fail_time[1]"]) >= 1e300
    for case in STUDY_CASES:
        root = _xml(archive, case.variant(2, "c"))
        sources = {b.get("source") for b in root.iter("{*}ParameterBinding")}
        plant_set = "plant_ffpd_wheelfail" if case.name == "ffpd_wheelfail" else "plant_nominal"
        assert f"resources/{plant_set}.ssv" in sources, case.name
        ends = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"))
                for c in root.iter("{*}Connection")}
        assert {("plant", f"wheel.ok[{k}]", "controller") for k in (1, 2, 3, 4)} <= ends


def test_the_reader_applies_the_case_bindings(ssp):
    for case, impl in ((c, i) for c in STUDY_CASES for i in CONTROLLERS):
        for fmi in (2, 3):
            system = read_ssp(ssp, case.variant(fmi, impl))
            ctrl = system.component("controller").parameters
            assert ctrl["method"].value == case.method_id and ctrl["model.uncertainty"].value == case.uncertainty
            assert ctrl["arm.tracking"].value == int(case.compensated)
            plant_changes = {k: system.component("plant").parameters[k].value for k in case.plant_values()}
            assert plant_changes == {k: v for k, (_, v) in case.plant_values().items()}
            assert len(system.component("plant").parameters) > 100
            assert system.warnings == []
            assert system.step_size == load_parameters().controller.control_period


def test_fmpy_ssp_reads_the_package(ssp):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp))
    assert sorted(c.name for c in ssd.system.elements) == ["controller", "plant"]
    assert len(ssd.system.connections) == len(read_ssp(ssp).connections)


def test_building_again_changes_nothing(ssp):
    root = ssp.parent.parent
    before = ssp.read_bytes()
    path, rebuilt = build_ssp(root)
    assert path == ssp and not rebuilt and ssp.read_bytes() == before
