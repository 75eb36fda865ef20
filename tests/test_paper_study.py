"""The paper's study on the reference model, through the FMUs and the SSP package: the qualitative
result of the paper (FF+PD beats PD and Backstepping on every axis), the uncertainty trend, the
convergence of the maxima with the communication step, and the files `satfmu paper` writes."""
from __future__ import annotations

import json

import numpy as np
import pytest

from satfmu.analysis.paper import run_paper
from satfmu.ssp.cases import UNCERTAINTIES, Case

BASE = ("base_pos_max_mm", "base_att_max_deg")
TARGET = ("target_pos_max_mm", "target_att_max_deg")


@pytest.fixture(scope="module")
def study(plant_fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    # the full 60 s mission; the step study on FF+PD with h = 40, 20, 10 ms
    res = run_paper(out, build_dir=plant_fmus[2].parent.parent, analysis=False, progress=False,
                    study_steps=(0.04, 0.02, 0.01), study_methods=("ffpd",))
    return out, res["metrics"]


def _mag(metrics, case, key):
    return np.abs(np.array(metrics[case][key], dtype=float))


def test_ffpd_beats_pd_and_backstepping_on_every_axis(study):
    _, m = study
    for key in BASE + TARGET:
        ffpd, pd, bs = (_mag(m, c, key) for c in ("ffpd", "pd", "backstepping"))
        print(f"{key}: FF+PD {ffpd}, PD {pd}, Backstepping {bs}")
        assert np.all(ffpd < pd), key
        assert np.all(ffpd < bs), key
    # and the paper's regime (§10): FF+PD within 0.1 mm / 0.1 deg on the base, PD above 0.1 mm on x, y, z
    assert np.all(_mag(m, "ffpd", "base_pos_max_mm") < 0.1) and np.all(_mag(m, "ffpd", "base_att_max_deg") < 0.1)
    assert np.all(_mag(m, "pd", "base_pos_max_mm") > 0.1) and _mag(m, "pd", "base_att_max_deg")[2] > 0.1


def test_the_base_error_grows_with_model_uncertainty(study):
    _, m = study
    cases = [Case("ffpd", u).name for u in (0.0,) + tuple(UNCERTAINTIES)]
    for key in BASE:
        values = np.array([_mag(m, c, key) for c in cases])
        print(key, dict(zip(cases, values.tolist())))
        assert np.all(np.diff(values, axis=0) > 0), key
    # the paper at 15 %: base position < 0.09 mm, attitude < 0.11 deg
    assert np.max(_mag(m, "ffpd_u15", "base_pos_max_mm")) < 0.09
    assert np.max(_mag(m, "ffpd_u15", "base_att_max_deg")) < 0.11


def test_the_maxima_converge_as_the_step_shrinks(study):
    out, _ = study
    rows = json.loads((out / "metrics.json").read_text())["step_study"]["ffpd"]
    assert [r["step_s"] for r in rows] == [0.04, 0.02, 0.01]
    vec = [np.array(r["base_pos_max_mm"] + r["base_att_max_deg"]) for r in rows]
    d1, d2 = np.max(np.abs(vec[1] - vec[0])), np.max(np.abs(vec[2] - vec[1]))
    print(f"successive differences of the maxima: {d1:.3g}, {d2:.3g}")
    assert d2 < d1
    assert d2 < 1e-3 * np.max(np.abs(vec[2]))  # converged to 0.1 %


def test_the_study_writes_its_tables_and_figures(study):
    out, metrics = study
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["cases"]) == {"ffpd", "pd", "backstepping", "ffpd_u02", "ffpd_u05", "ffpd_u10", "ffpd_u15"}
    assert "| FF+PD | base position (mm) |" in (out / "table4.md").read_text()
    assert "| 15 % |" in (out / "table5.md").read_text()
    pngs = sorted((out / "figures").glob("*.png"))
    assert len(pngs) == 7
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert (out / "runs" / "ffpd.csv").exists() and (out / "index.md").exists()
