"""Bringing your own FMU (ssp/interface.py, satfmu run --fmu, docs/examples): the two controller
templates build, pass fmpy's validation and run in place of the study's controller; an FMU missing
a connector is refused before the run; the study's own FMUs satisfy the interface unchanged."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ssp_helpers import transposition_package

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"
STOP = 2.0
#: base excursion over the first 2 s under the study's built-in disturbance (0.08-0.13 N, 0.09-0.57 N.m):
#: the templates' PD keeps it at 0.026 mm and 0.0048 deg; with the gains at zero the same run drifts
#: 0.14 mm and 0.011 deg (the arms and the target add to the base's inertia), which leaves both
#: bounds (test_pd_holds_the_base)
POS_BOUND_MM, ATT_BOUND_DEG = 0.05, 0.007


@pytest.fixture(scope="module")
def package(plant_fmus):
    return transposition_package(plant_fmus)


@pytest.fixture(scope="module")
def templates(tmp_path_factory):
    """{"python": PDController.fmu, "c": PDControllerC.fmu}, built with the documented commands."""
    out = tmp_path_factory.mktemp("templates")
    pythonfmu = Path(sys.executable).with_name("pythonfmu")
    if not pythonfmu.is_file():
        pytest.skip("pythonfmu's command line is not installed beside this Python")
    if shutil.which(os.environ.get("CC", "gcc")) is None or shutil.which("sh") is None:
        pytest.skip("gcc (or $CC) and sh are needed to build the C template")
    subprocess.run([str(pythonfmu), "build", "-f", str(EXAMPLES / "python_controller" / "PDController.py"),
                    "-d", str(out)], check=True, capture_output=True, cwd=out)
    subprocess.run(["sh", str(EXAMPLES / "c_controller" / "build.sh"), str(out)], check=True, capture_output=True,
                   env={**os.environ, "PYTHON": sys.executable})
    return {"python": out / "PDController.fmu", "c": out / "PDControllerC.fmu"}


def _variables(fmu: Path) -> dict:
    from fmpy import read_model_description

    return {v.name: v for v in read_model_description(str(fmu)).modelVariables}


def _package_values(package, component="controller") -> dict:
    from satfmu.ssp.run import load_case

    return load_case("ffpd", ssp=package).component(component).parameters


def _base_excursion(result) -> tuple[float, float]:
    r, e = result.vector("plant.base.r"), result.vector("plant.base.euler")
    return float(np.abs(r - r[0]).max() * 1e3), float(np.degrees(np.abs(e - e[0]).max()))


@pytest.mark.parametrize("kind", ["python", "c"])
def test_template_passes_fmpy_validation(templates, kind):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(templates[kind])) == []


@pytest.mark.parametrize("kind", ["python", "c"])
def test_template_holds_the_reference_pose(templates, kind, params):
    """The held joint angles and the gains' scale are the reference model's (they are typed into the
    templates; this catches a change of plant/reference_model.json)."""
    v = _variables(templates[kind])
    q0 = np.concatenate([params.mission.arm_a_initial, params.mission.arm_b_initial])
    held = [float(v[f"armA.q0[{i}]"].start) for i in range(1, 8)] + [float(v[f"armB.q0[{i}]"].start) for i in range(1, 11)]
    np.testing.assert_allclose(held, q0, rtol=1e-15, atol=0)
    assert float(v["base.mass"].start) == params.base.mass
    np.testing.assert_array_equal([float(v[f"base.J[{i}]"].start) for i in (1, 2, 3)], np.diag(params.base.inertia))


@pytest.mark.parametrize("kind", ["python", "c"])
def test_template_runs_in_place_of_the_controller(package, templates, kind):
    from satfmu.ssp.run import run_case

    fmu = templates[kind]
    said: list[str] = []
    result = run_case("ffpd", ssp=package, stop=STOP, fmus={"controller": fmu}, report=said.append, progress=False)
    m = result.metrics()
    name = fmu.stem
    assert m["completed"] and m["end_time_s"] == pytest.approx(STOP)
    assert m["controller_model"]["model_name"] == name and m["controller_model"]["fmi_version"] == "2.0"
    assert m["plant_model"]["model_name"] == "CombinedSystem"
    assert m["label"] == name and "method" not in m and "controller" not in m and "uncertainty" not in m
    values = _package_values(package)
    mine = set(_variables(fmu))
    missing = [n for n in values if n not in mine]
    assert 0 < len(missing) < len(values)
    assert any(f"{len(missing)} of {len(values)} parameter values of the package are not variables of {fmu.name}"
               in line for line in said), said
    assert any("optional outputs cmd.F[1..3], cmd.T[1..3], ff.F[1..3], ff.T[1..3], target_des.r[1..3], "
               "target_des.euler[1..3]:" in line for line in said), said
    assert any("optional inputs wheel.ok[1..4]:" in line for line in said) == ("wheel.ok[1]" not in mine)
    pos, att = _base_excursion(result)
    assert pos < POS_BOUND_MM and att < ATT_BOUND_DEG, (pos, att)


def test_templates_agree(package, templates):
    """Two implementations of the same law (Python, C): the same base motion to round-off."""
    from satfmu.ssp.run import run_case

    runs = [run_case("ffpd", ssp=package, stop=STOP, fmus={"controller": templates[k]}, progress=False)
            for k in ("python", "c")]
    np.testing.assert_allclose(runs[0].vector("plant.base.r"), runs[1].vector("plant.base.r"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[0].vector("plant.base.euler"), runs[1].vector("plant.base.euler"), rtol=0,
                               atol=1e-12)


def test_pd_holds_the_base(package, templates):
    """With the gains at zero the same run leaves both bounds: they measure the PD, not the plant."""
    from satfmu.ssp.run import run_case

    zero = {f"controller.gain.{a}.{k}_bar": 0.0 for a in ("pos", "att") for k in ("kp", "kd")}
    result = run_case("ffpd", ssp=package, stop=STOP, fmus={"controller": templates["c"]}, parameters=zero,
                      progress=False)
    pos, att = _base_excursion(result)
    assert pos > 2 * POS_BOUND_MM and att > 1.4 * ATT_BOUND_DEG, (pos, att)


def _edited_fmu(src: Path, dest: Path, old: str, new: str) -> Path:
    """A copy of an FMU whose modelDescription.xml has ``old`` replaced by ``new`` (once)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "modelDescription.xml":
                text = data.decode()
                assert old in text
                data = text.replace(old, new, 1).encode()
            zout.writestr(info, data)
    return dest


def test_missing_connector_is_refused_before_the_run(package, templates, tmp_path):
    from satfmu.ssp.interface import InterfaceError
    from satfmu.ssp.run import run_case

    bad = _edited_fmu(templates["c"], tmp_path / "NoThruster3.fmu", 'name="thruster.F[3]"', 'name="thruster.f3"')
    with pytest.raises(InterfaceError, match=r"1 connector\(s\) of 'controller' missing: thruster\.F\[3\] "
                                             r"\(near: .*thruster\.f3"):
        run_case("ffpd", ssp=package, stop=STOP, fmus={"controller": bad}, out=tmp_path / "runs", progress=False)
    assert not list((tmp_path / "runs").glob("*.csv"))
    wrong_unit = _edited_fmu(templates["c"], tmp_path / "Degrees.fmu",
                             'name="base.euler[1]" valueReference="35" causality="input" variability="continuous" '
                             'description="measured base attitude, X-Y-Z Euler angles">\n      <Real unit="rad"',
                             'name="base.euler[1]" valueReference="35" causality="input" variability="continuous" '
                             'description="measured base attitude, X-Y-Z Euler angles">\n      <Real unit="deg"')
    with pytest.raises(InterfaceError, match=r"base\.euler\[1\] is in deg, the system's connector in rad"):
        run_case("ffpd", ssp=package, stop=STOP, fmus={"controller": wrong_unit}, progress=False)


def test_cli_run_with_own_fmu(package, templates, tmp_path):
    fmu = templates["c"]
    cmd = [sys.executable, "-m", "satfmu.cli", "run", "--ssp", str(package), "--stop", "0.5", "--no-progress",
           "--out", str(tmp_path)]
    ok = subprocess.run(cmd + ["--fmu", f"controller={fmu}"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.startswith("PDControllerC: controller PDControllerC (FMI 2.0, "), ok.stdout
    n = len(_package_values(package))
    assert f"of {n} parameter values of the package are not variables of PDControllerC.fmu" in ok.stderr
    bad = _edited_fmu(fmu, tmp_path / "NoTau.fmu", 'name="wheel.tau[2]"', 'name="wheel.torque[2]"')
    refused = subprocess.run(cmd + ["--fmu", f"controller={bad}"], capture_output=True, text=True)
    assert refused.returncode == 2 and "wheel.tau[2]" in refused.stderr and "Traceback" not in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    typo = subprocess.run(cmd + ["--fmu", f"controler={fmu}"], capture_output=True, text=True)
    assert typo.returncode == 2 and "expected controller=PATH or plant=PATH" in typo.stderr


@pytest.mark.parametrize("controller", ["c", "python"])
def test_study_fmus_satisfy_their_interface(package, controller):
    """The study's own FMUs: no warning, every value applied, the labels of before."""
    from satfmu.ssp.cases import Case
    from satfmu.ssp.interface import check_components
    from satfmu.ssp.run import load_case, run_labels

    case = Case("pd", 0.05)
    system = load_case(case, ssp=package, controller=controller)
    before = {c.name: dict(c.parameters) for c in system.components}
    checks = check_components(system)
    assert [w for c in checks.values() for w in c.warnings()] == []
    assert {c.name: c.parameters for c in system.components} == before
    labels = run_labels(case, system, checks, controller)
    assert labels["label"] == case.label == "PD, model uncertainty 5 %"
    assert (labels["method"], labels["uncertainty"], labels["controller"]) == ("pd", 0.05, controller)
    assert labels["controller_model"]["model_name"] == ("BaseControllerC" if controller == "c" else "BaseController")


def test_foreign_fmu_in_a_hand_edited_package(package, templates, tmp_path):
    """The C template put into a copy of the package in place of BaseControllerC.fmu (as a user
    would by hand): the same check, warning count and labels as --fmu."""
    from satfmu.ssp.run import run_case

    edited = tmp_path / "Edited.ssp"
    with zipfile.ZipFile(package) as zin, zipfile.ZipFile(edited, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info)
            if info.filename == "resources/BaseControllerC.fmu":
                data = templates["c"].read_bytes()
            zout.writestr(info, data)
    said: list[str] = []
    m = run_case("ffpd", ssp=edited, stop=0.5, report=said.append, progress=False).metrics()
    assert m["label"] == "PDControllerC" and "method" not in m and "controller" not in m
    values = _package_values(package)
    n_missing = sum(n not in _variables(templates["c"]) for n in values)
    assert any(f"{n_missing} of {len(values)} parameter values" in line for line in said), said


def test_docs_tables_are_the_interface(package):
    """docs/own-controller.md and docs/own-plant.md show the connector tables the code derives."""
    from satfmu.ssp.interface import connector_table, interface_of
    from satfmu.ssp.run import load_case

    system = load_case("ffpd", ssp=package)
    for component, doc in (("controller", "own-controller.md"), ("plant", "own-plant.md")):
        text = (ROOT / "docs" / doc).read_text()
        assert connector_table(interface_of(system, component)) in text, doc
