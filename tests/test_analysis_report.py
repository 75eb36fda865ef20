"""`satfmu analyze` end to end on the plant FMU: report, figures, JSON, error bound, linear-vs-FMU check."""
import json
import math
import struct

import numpy as np
import pytest

from satfmu.analysis.channels import CHANNELS, gain_matrices
from satfmu.analysis.error_bound import constant_disturbance
from satfmu.cli import main
from satfmu.plant import load_parameters

REQUIRED = ["gain_margin", "gain_margin_db", "phase_crossover_rad_s", "phase_margin_deg", "gain_crossover_rad_s",
            "delay_margin_s", "Ms", "Mt", "bandwidth_rad_s", "zeta", "wn_rad_s"]


#: a folder name with HTML's metacharacters: the --params file's path is shown in the page
ODD_FOLDER = "p<b>&\"'"


@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    """A --params file in ODD_FOLDER that states the reference base mass (so the analysed set is the reference)."""
    folder = tmp_path_factory.mktemp("params") / ODD_FOLDER
    folder.mkdir()
    path = folder / "set.json"
    path.write_text(json.dumps({"plant.base.mass": load_parameters().base.mass}))
    return path


@pytest.fixture(scope="module")
def report(plant_fmus, params_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis")
    fmu_dir = plant_fmus[2].parent
    assert main(["analyze", "--out", str(out), "--fmu-dir", str(fmu_dir), "--mission-times", "0", "12.68",
                 "--params", str(params_file)]) == 0
    return out, json.loads((out / "analysis.json").read_text())


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def test_report_and_figures_are_written(report):
    out, doc = report
    html = (out / "analysis.html").read_text()
    assert set(doc["figures"]) == {"bode_position", "bode_attitude", "nyquist", "sensitivity", "pole_migration",
                                   "error_bound", "linear_vs_fmu"}
    for name, rel in doc["figures"].items():
        w, h = _png_size(out / rel)
        assert w > 300 and h > 200, name
    # self-contained: every figure embedded, no external references
    assert html.count("data:image/png;base64,") == len(doc["figures"])
    assert "src=\"http" not in html and "href=" not in html


def test_the_page_escapes_what_it_shows(report, params_file):
    """The --params path, with < > & " ', is text in the page: escaped in the source, itself in the parsed
    page (the assumptions table's 'parameter set' row), and no stray markup from it."""
    import lxml.html

    out, doc = report
    text = (out / "analysis.html").read_text(encoding="utf-8")
    assert doc["parameter_file"] == str(params_file)
    assert str(params_file) not in text
    assert "p&lt;b&gt;&amp;&#34;&#39;" in text
    page = lxml.html.fromstring(text)
    cells = {row[0].text_content(): row[1].text_content() for row in page.iter("tr") if len(row) == 2}
    mass = load_parameters().base.mass
    assert cells["parameter set"] == f"{params_file}; settings: plant.base.mass = {mass}"
    assert len(page.findall(".//b")) == 1       # the template's own bold sentence, none from the path


def test_json_has_a_finite_margin_for_every_channel(report):
    _, doc = report
    assert list(doc["channels"]) == list(CHANNELS)
    for name, c in doc["channels"].items():
        for key in REQUIRED:
            assert isinstance(c[key], float) and math.isfinite(c[key]), (name, key)
        assert c["gain_margin_db"] == pytest.approx(20 * math.log10(c["gain_margin"]))
        assert c["delay_margin_s"] == pytest.approx(math.radians(c["phase_margin_deg"]) / c["gain_crossover_rad_s"])
        assert c["stable"]
        pure = c["variants"]["pure_second_order"]
        assert pure["gain_margin"] is None and pure["gain_margin_infinite"]
    a = doc["assumptions"]
    assert a["actuator_lags"] == {"thrusters_s": 0.02, "wheels_s": 0.05}
    assert a["delay"] == {"seconds": 0.01, "model": "pade", "pade_order": 6}
    assert a["operating_point"]["time_s"] == 0.0
    for g in ("position", "attitude"):
        assert doc["sensitivity"][g]["dzeta_rel"] == pytest.approx(-0.5, rel=0.01)
        assert doc["sensitivity"][g]["dwn_rel"] == pytest.approx(-0.5, rel=0.01)
    assert [r["time_s"] for r in doc["mission"]["rows"]] == [0.0, 12.68]
    assert all(r["closed_loop_stable"] for r in doc["mission"]["rows"])


def test_reference_model_checks_pass(report):
    _, doc = report
    failed = [c for c in doc["reference_checks"] if not c["ok"]]
    assert not failed, failed
    assert doc["linearization"]["inertia_rel_error_vs_numpy"] < 1e-9
    assert doc["linearization"]["max_rel_diff_other_fmi_version"] < 1e-12


def test_error_bound_against_the_cosimulation(report):
    """The PD loop on the FMU settles where Kp e = d (Eq. 44 holds; with the isotropic Kp_p it is an equality).
    The slowest closed-loop mode (0.138 rad/s) decays by e^-12 over the 90 s run: 1e-4 relative is generous."""
    _, doc = report
    params = load_parameters()
    eb = doc["error_bound"]
    Kp, _ = gain_matrices(params)
    d = constant_disturbance(params)
    for g, s in (("position", slice(0, 3)), ("attitude", slice(3, 6))):
        settled = np.array(eb[g]["settled_error"])
        np.testing.assert_allclose(settled, np.linalg.solve(Kp[s, s], d[s]), rtol=1e-4)
        assert np.linalg.norm(settled) <= eb[g]["bound"] * (1 + 1e-4)
        assert eb[g]["within_bound"]
    # attitude: Kp_o = kp J_b is anisotropic, so the bound is strict
    assert eb["attitude"]["settled_error_norm"] < 0.99 * eb["attitude"]["bound"]


def test_linear_model_matches_the_fmu_on_a_thrust_pulse(report):
    """1 N for 0.5 s on thrusters 1, 5, 9, open loop, 20 s: linear and nonlinear agree within 1 %."""
    _, doc = report
    pl = doc["linear_vs_fmu"]
    assert pl["duration_s"] == 20.0
    assert pl["max_rel_error"]["position"] < 0.01 and pl["max_rel_error"]["attitude"] < 0.01
    assert pl["peak_response"]["position"] > 1e-3        # the pulse really moved the base (mm, mrad)
    assert pl["peak_response"]["attitude"] > 1e-3


def test_cli_reports_a_missing_fmu(tmp_path, capsys):
    assert main(["analyze", "--out", str(tmp_path / "a"), "--fmu-dir", str(tmp_path), "--no-mission"]) == 2
    assert "plant FMU not found" in capsys.readouterr().err


def test_cli_rejects_a_bad_assumption(tmp_path, capsys):
    assert main(["analyze", "--out", str(tmp_path / "a"), "--wheel-lag", "-1"]) == 2
    assert "wheel_lag_s" in capsys.readouterr().err
