"""The paper's study on the reference model, through the FMUs and the SSP package: the qualitative
result of the paper (FF+PD beats PD and Backstepping on every axis), the uncertainty trend, the
convergence of the maxima with the communication step, and the files `satfmu paper` writes."""
from __future__ import annotations

import json

import numpy as np
import pytest

from satfmu.analysis.paper import reference_values, run_paper, table4, table5
from satfmu.ssp.cases import STUDY_CASES, UNCERTAINTIES, Case

from reference_data import load_snapshot

BASE = ("base_pos_extreme_mm", "base_att_extreme_deg")
TARGET = ("target_pos_extreme_mm", "target_att_extreme_deg")
#: Table 4's base columns (tests/data/table4_snapshot.json) and its relative tolerance
SNAPSHOT, SNAPSHOT_RTOL = load_snapshot("table4")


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
    # and the paper's regime (docs/reference-model.md §10): FF+PD within 0.1 mm / 0.1 deg on the base,
    # PD above 0.1 mm on x, y, z
    assert np.all(_mag(m, "ffpd", "base_pos_extreme_mm") < 0.1) and np.all(_mag(m, "ffpd", "base_att_extreme_deg") < 0.1)
    assert np.all(_mag(m, "pd", "base_pos_extreme_mm") > 0.1) and _mag(m, "pd", "base_att_extreme_deg")[2] > 0.1


def test_table4_base_columns_are_the_snapshot(study):
    """The study's FF+PD, PD and Backstepping base maxima (signed) are tests/data/table4_snapshot.json's."""
    _, m = study
    for method, want in SNAPSHOT.items():
        for key, values in want.items():
            np.testing.assert_allclose(m[method][key], values, rtol=SNAPSHOT_RTOL, atol=0, err_msg=f"{method} {key}")


def test_the_prediction_is_the_snapshot_to_0_7_percent():
    """analysis/paper_reference.json's "prediction" of Table 4 (docs/reference-model.md §9.5, the design-time
    linearised simulation) agrees with today's co-simulation (the snapshot) to 0.7 % on every entry (measured
    0.62 %, PD's attitude about x: 0.0243 against 0.02415 deg): it checks the co-simulation no closer than that."""
    pred = reference_values()["prediction"]["table4"]
    assert set(pred) == set(SNAPSHOT)
    for method, want in SNAPSHOT.items():
        for key, pred_key in (("base_pos_extreme_mm", "base_pos_mm"), ("base_att_extreme_deg", "base_att_deg")):
            np.testing.assert_allclose(np.abs(want[key]), pred[method][pred_key], rtol=0.007, err_msg=method)


def test_the_base_error_grows_with_model_uncertainty(study):
    _, m = study
    cases = [Case("ffpd", u).name for u in (0.0,) + tuple(UNCERTAINTIES)]
    for key in BASE:
        values = np.array([_mag(m, c, key) for c in cases])
        print(key, dict(zip(cases, values.tolist())))
        assert np.all(np.diff(values, axis=0) > 0), key
    # the paper at 15 %: base position < 0.09 mm, attitude < 0.11 deg
    assert np.max(_mag(m, "ffpd_u15", "base_pos_extreme_mm")) < 0.09
    assert np.max(_mag(m, "ffpd_u15", "base_att_extreme_deg")) < 0.11


def test_the_maxima_converge_as_the_step_shrinks(study):
    out, _ = study
    rows = json.loads((out / "metrics.json").read_text())["step_study"]["ffpd"]
    assert [r["step_s"] for r in rows] == [0.04, 0.02, 0.01]
    vec = [np.array(r["base_pos_extreme_mm"] + r["base_att_extreme_deg"]) for r in rows]
    d1, d2 = np.max(np.abs(vec[1] - vec[0])), np.max(np.abs(vec[2] - vec[1]))
    print(f"successive differences of the maxima: {d1:.3g}, {d2:.3g}")
    assert d2 < d1
    assert d2 < 1e-3 * np.max(np.abs(vec[2]))  # converged to 0.1 %


def test_the_study_writes_its_tables_and_figures(study):
    out, metrics = study
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["cases"]) == {"ffpd", "pd", "backstepping", "ffpd_u02", "ffpd_u05", "ffpd_u10", "ffpd_u15",
                                 "ffpd_comp", "pd_comp", "backstepping_comp", "ffpd_accel", "ffpd_wheelfail"}
    for name, m in doc["cases"].items():
        assert set(m) == set(doc["cases"]["ffpd"]), name
    # the stored series are the main signals, compressed: the whole output well under 30 MB (measured
    # 14 MB of runs for the 12 cases; every output of every run would be ~160 MB as .npz, 270 MB as CSV)
    size = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    assert size < 30e6, f"{size / 1e6:.1f} MB"
    assert "| FF+PD | base position (mm) |" in (out / "table4.md").read_text()
    assert "| FF+PD | target position error (mm) | " in (out / "table4.md").read_text()
    assert "| 15 % |" in (out / "table5.md").read_text()
    for name, m in doc["cases"].items():     # the target error's parts reach metrics.json, in mm
        assert set(m["target_error_parts"]) == {f"{k}_{x}_mm" for k in ("base_translation", "base_rotation",
                                                                         "arm_tracking") for x in ("absmax", "extreme")}
        # the base starts at the desired pose, so the translation part's extremes are the base's
        assert m["target_error_parts"]["base_translation_extreme_mm"] == pytest.approx(m["base_pos_extreme_mm"], abs=1e-12)
    pngs = sorted((out / "figures").glob("*.png"))
    for name in ("target_error_parts.png", "target_error_parts_comp.png", "wheel_failure.png"):
        assert (out / "figures" / name) in pngs
    assert len(pngs) == 10
    t4b = (out / "table4b.md").read_text()
    assert "| FF+PD | base position (mm) |" in t4b and "## FF+PD with reaction wheel 1 failing at 20 s" in t4b
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert (out / "runs" / "ffpd.npz").exists() and (out / "index.md").exists()
    # by default the step study's runs keep their metrics only (analysis/paper.py SERIES_CHANNELS, --full-series)
    assert [f.name for f in (out / "runs").glob("ffpd_h40ms*")] == ["ffpd_h40ms_metrics.json"]


def test_compensated_tracking_puts_the_target_on_its_plan_and_keeps_the_base(study):
    """Table 4b: FF+PD with compensated arm tracking keeps the target centroid within 0.1 mm of its plan on
    every axis (the paper's own figure; the planned mode's lever arm gives millimetres) with the base
    errors within 10 % of the planned mode's; the ordering FF+PD < Backstepping < PD holds on every base
    axis, as in Table 4."""
    _, m = study
    comp = {c: f"{c}_comp" for c in ("ffpd", "pd", "backstepping")}
    assert np.all(_mag(m, comp["ffpd"], "target_pos_extreme_mm") < 0.1)
    assert np.max(_mag(m, "ffpd", "target_pos_extreme_mm")) > 1.0       # what compensation removes
    for c, name in comp.items():
        for key in BASE:
            ratio = _mag(m, name, key) / _mag(m, c, key)
            print(f"{name} {key}: {ratio}")
            assert np.all(np.abs(ratio - 1.0) <= 0.10), (name, key, ratio)
    for key in BASE:
        ffpd, pd, bs = (_mag(m, comp[c], key) for c in ("ffpd", "pd", "backstepping"))
        assert np.all(ffpd < bs) and np.all(bs < pd), key


def test_the_wheel_failure_case_completes_with_the_backup_wheel(study):
    """Wheel 1 fails in the plant at 20 s: the mission completes, the base errors stay within 3x the
    nominal FF+PD's, and the plant has applied no torque to wheel 1 after 20 s while the backup wheel 4,
    idle before, takes over."""
    out, m = study
    assert m["ffpd_wheelfail"]["end_time_s"] == pytest.approx(60.0)
    for key in BASE:
        assert np.all(_mag(m, "ffpd_wheelfail", key) <= 3.0 * np.max(_mag(m, "ffpd", key))), key
    from satfmu.ssp.results import read_result
    r = read_result(out / "runs" / "ffpd_wheelfail.npz")       # the study cases' series (analysis.paper.SERIES_CHANNELS)
    after, before = r.time >= 20.0, r.time < 20.0
    assert np.all(r["plant.wheel.tau_applied[1]"][after] == 0.0)
    assert np.all(r["plant.wheel.ok[1]"][after] == 0.0) and np.all(r["plant.wheel.ok[1]"][before] == 1.0)
    assert np.all(r["plant.wheel.tau_applied[4]"][before] == 0.0)
    assert np.max(np.abs(r["plant.wheel.tau_applied[4]"][after])) > 0.1


def test_the_estimated_base_acceleration_changes_ffpd_by_at_most_ten_percent(study):
    """FF+PD with the base acceleration estimated in the feedforward closes the loop on the base alone;
    the reference model (docs/reference-model.md §8.1) puts the change of the FF+PD base errors at <= 10 %."""
    _, m = study
    for key in BASE:
        ratio = _mag(m, "ffpd_accel", key) / _mag(m, "ffpd", key)
        print(key, ratio)
        assert np.all(np.abs(ratio - 1.0) <= 0.10), (key, ratio)


def _made_up_metrics() -> dict:
    """Table input with distinct values per axis: target attitude in the metrics' (psi, theta, phi) order."""
    metrics = {}
    for i, case in enumerate(STUDY_CASES):
        scale = 2.0 if case.method != "ffpd" else 1.0 + 0.1 * i
        metrics[case.name] = {
            "base_pos_extreme_mm": [0.01 * scale, 0.02 * scale, 0.03 * scale],
            "base_att_extreme_deg": [0.001 * scale, 0.002 * scale, 0.003 * scale],
            "target_pos_extreme_mm": [1.0 * scale, 2.0 * scale, 3.0 * scale],
            "target_att_extreme_deg": [0.3 * scale, 0.2 * scale, 0.1 * scale] if case.method == "ffpd" else [0.4, 0.4, 0.4],
            "target_error_parts": {"base_translation_extreme_mm": [0.5, 0.25, 0.125],
                                   "base_rotation_extreme_mm": [1.5, -2.5, 3.5],
                                   "arm_tracking_extreme_mm": [1e-12, -2e-12, 3e-12]}}
    return metrics


def test_the_tables_print_the_target_attitude_in_x_y_z_order_with_its_euler_names():
    """The metrics hold the target's Z-Y-X Euler errors as (psi, theta, phi) = about (z, y, x); the
    tables (titled x, y, z) and the paper (along x_I, y_I, z_I) list x first: printed (phi, theta,
    psi), and the improvement over PD compares phi with phi: (0.4 - 0.1) / 0.4 = 75 % on x."""
    metrics, ref = _made_up_metrics(), reference_values()
    t4, t5 = table4(metrics, ref), table5(metrics, ref)
    label = "target attitude error (deg; Z-Y-X Euler phi, theta, psi)"
    assert f"| FF+PD | {label} | 0.1, 0.2, 0.3 | - | - | - | 0.083, -0.06, -0.072 |" in t4
    assert f"| PD | {label} | 75, 50, 25 | 69.78, 68.9, 69.84 |" in t4
    assert "| target attitude error (deg) |" not in t4      # the former label, read as x, y, z
    # the target position rows carry the three parts of the error
    assert ("| method | quantity | ours | base translation (mm) | base rotation x lever arm (mm) | "
            "arm tracking (mm) | paper |") in t4
    assert ("| FF+PD | target position error (mm) | 1, 2, 3 | 0.5, 0.25, 0.125 | 1.5, -2.5, 3.5 | "
            "1e-12, -2e-12, 3e-12 |") in t4
    assert "| PD | target position error (mm) | 50, 50, 50 | 67.04, 64.62, 48.9 |" in t4
    # the base rows keep their order (X-Y-Z Euler angles are about x, y, z already)
    assert "| PD | base attitude (deg) | 50, 50, 50 | 66.13, 69.55, 69.05 |" in t4
    assert "| target attitude (deg; Z-Y-X Euler phi, theta, psi) |" in t5
    u15 = [line for line in t5.splitlines() if line.startswith("| 15 % |")][0]
    s = metrics["ffpd_u15"]["target_att_extreme_deg"]
    assert u15.endswith(f"| {s[2]:.4g}, {s[1]:.4g}, {s[0]:.4g} |")


def test_set_reaches_every_run_of_the_study_and_the_index_says_so(plant_fmus, tmp_path):
    """`satfmu paper --set ...`: every run gets the values on top of its case (a four times stiffer
    position gain changes PD's base errors), each run's metrics record them, and index.md says the
    study is not on the default parameters."""
    kw = dict(build_dir=plant_fmus[2].parent.parent, analysis=False, progress=False, step_study=False,
              check_controllers=False, stop=2.0)
    plain = run_paper(tmp_path / "plain", **kw)["metrics"]
    res = run_paper(tmp_path / "set", parameters={"controller.gain.pos.kp_bar": 6.76}, **kw)
    for name, m in res["metrics"].items():
        assert m["parameters"] == {"controller.gain.pos.kp_bar": 6.76}, name
    assert res["metrics"]["pd"]["base_pos_extreme_mm"] != plain["pd"]["base_pos_extreme_mm"]
    assert "`controller.gain.pos.kp_bar = 6.76`" in (tmp_path / "set" / "index.md").read_text()
    assert "parameters" not in plain["pd"]
