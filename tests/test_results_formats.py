"""The files a run writes (docs/results.md) and the metrics' names and meanings (docs/metrics.md):
units from the FMUs' modelDescriptions, CSV / .mat / .npz round trips, applied against commanded
actuator peaks and the saturation shares, per-axis magnitudes beside the signed extremes."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.io


from satfmu.ssp import run_case
from satfmu.ssp.cases import WHEEL_FAILURE_CASE
from satfmu.ssp.results import (FORMATS, Result, compute_metrics, extremes, matlab_names, read_csv, read_result,
                                units_path)

DOCS = Path(__file__).resolve().parent.parent / "docs"
THRUST = [f"controller.thruster.F[{i}]" for i in range(1, 13)]
TORQUE = [f"controller.wheel.tau[{k}]" for k in range(1, 5)]


@pytest.fixture(scope="module")
def nominal(ssp, tmp_path_factory):
    """The 60 s FF+PD mission (Jacobi, 10 ms), written as CSV."""
    out = tmp_path_factory.mktemp("nominal")
    return run_case("ffpd", ssp=ssp, out=out, stem="nominal", progress=False), out


@pytest.fixture(scope="module")
def coarse(ssp):
    """The same mission at h = 2 s: the PD terms of 2 s steps ask for hundreds of newtons."""
    return run_case("ffpd", ssp=ssp, step=2.0, progress=False)


def test_every_column_has_the_unit_its_fmu_declares(nominal):
    r, out = nominal
    known = {"plant.base.r[1]": "m", "plant.base.euler[3]": "rad", "plant.base.v[2]": "m/s",
             "plant.base.w[1]": "rad/s", "plant.wheel.speed[4]": "rad/s", "plant.wheel.ok[1]": "1",
             "plant.thruster.F_applied[7]": "N", "plant.wheel.tau_applied[2]": "N.m",
             "plant.momentum.L[3]": "N.m.s", "controller.thruster.F[12]": "N", "controller.armA.qdd[1]": "rad/s2",
             "controller.target_des.euler[1]": "rad"}
    for name, unit in known.items():
        assert r.units[name] == unit, name
    assert all(r.units[c] for c in r.columns), [c for c in r.columns if not r.units[c]]
    # the CSV keeps one plain header line; the units are in the sidecar, which read_csv reads back
    lines = (out / "nominal.csv").read_text().splitlines()
    assert lines[0].split(",")[0] == "time" and float(lines[1].split(",")[0]) == 0.0
    side = json.loads(units_path(out / "nominal.csv").read_text())
    assert list(side) == ["time"] + r.columns and side["time"] == "s"
    assert read_csv(out / "nominal.csv").units == r.units


def test_the_plant_declares_wheel_ok_dimensionless_in_both_fmi_versions(plant_fmus):
    from fmpy import read_model_description

    for fmi in (2, 3):
        md = read_model_description(str(plant_fmus[fmi]))
        units = {v.name: v.unit for v in md.modelVariables}
        assert units["wheel.ok[1]"] == "1" and units["thruster.u[3,2]"] == "1", fmi
        assert "1" in {u.name for u in md.unitDefinitions}


def test_mat_and_npz_round_trips_equal_the_csv(nominal, tmp_path):
    r, out = nominal
    csv = read_result(out / "nominal.csv")
    for fmt in ("mat", "npz"):
        series, _ = r.write(tmp_path, "r", format=fmt)
        back = read_result(series)
        assert back.columns == r.columns and back.units == r.units, fmt
        np.testing.assert_array_equal(back.time, r.time)
        np.testing.assert_array_equal(back.data, r.data)            # float64 both: bit for bit
        # the CSV holds 12 significant digits: a relative difference of at most 5e-12
        np.testing.assert_allclose(csv.data, back.data, rtol=1e-11, atol=0)
    # MATLAB's view: one variable per signal, a units struct, the metrics
    mat = scipy.io.loadmat(tmp_path / "r.mat", simplify_cells=True)
    np.testing.assert_array_equal(mat["plant_base_euler_1"], r["plant.base.euler[1]"])
    assert mat["units"]["plant_base_euler_1"] == "rad" and mat["units"]["time"] == "s"
    m = json.loads((tmp_path / "r_metrics.json").read_text())
    np.testing.assert_array_equal(mat["metrics"]["base_pos_absmax_mm"], m["base_pos_absmax_mm"])
    assert mat["metrics"]["master"] == "jacobi" and mat["metrics"]["warnings"].size == 0
    # metrics keys that are no MATLAB names (--set values) become struct fields; null becomes NaN
    r.write_mat(tmp_path / "p.mat", {"parameters": {"controller.gain.pos.kp_bar": "2.0"}, "x": [1.0, None]})
    p = scipy.io.loadmat(tmp_path / "p.mat", simplify_cells=True)["metrics"]
    assert p["parameters"]["controller_gain_pos_kp_bar"] == "2.0" and np.isnan(p["x"][1])
    # the npz loads without pickles and is far smaller than the CSV
    with np.load(tmp_path / "r.npz", allow_pickle=False) as z:
        assert json.loads(str(z["metrics"]))["base_pos_absmax_mm"] == m["base_pos_absmax_mm"]
    assert (tmp_path / "r.npz").stat().st_size < 0.6 * (out / "nominal.csv").stat().st_size


def test_a_selection_of_channels_and_a_run_of_metrics_only(nominal, tmp_path):
    r, _ = nominal
    series, js = r.write(tmp_path, "sel", format="npz", channels=["plant.base.r", "plant.wheel.ok[2]"])
    back = read_result(series)
    assert back.columns == ["plant.base.r[1]", "plant.base.r[2]", "plant.base.r[3]", "plant.wheel.ok[2]"]
    np.testing.assert_array_equal(back.data[:, :3], r.vector("plant.base.r"))
    # the metrics are those of the whole result, not of the stored channels
    assert json.loads(js.read_text())["peak_thrust_N"] == r.metrics()["peak_thrust_N"]
    series, js = r.write(tmp_path, "none", format="csv", channels=())
    assert series is None and js.exists() and not (tmp_path / "none.csv").exists()
    with pytest.raises(KeyError, match="plant.nothing"):
        r.select(["plant.nothing"])


def test_matlab_names_are_valid_and_unique():
    cols = ["plant.base.r[1]", "plant.base_r[1]", "1x.y", "a" * 80 + ".b", "a" * 80 + ".c", "..."]
    names = matlab_names(cols)
    assert names[0] == "plant_base_r_1" and len(set(names)) == len(names)
    assert all(re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", n) for n in names), names


def test_a_2_s_step_saturates_and_says_so(coarse, params):
    m = coarse.metrics()
    fmax = max(t.max_thrust for t in params.thrusters)
    tau_max = max(w.max_torque for w in params.wheels)
    assert m["peak_thrust_cmd_N"] > 100 * fmax and m["peak_thrust_N"] == fmax
    assert m["peak_wheel_torque_cmd_Nm"] > 10 * tau_max and m["peak_wheel_torque_Nm"] == tau_max
    # independently of the plant's applied outputs: under Jacobi step k applies the command recorded in
    # row k; a thruster saturates when it is asked for more than Fmax or less than 0
    cmd = np.column_stack([coarse[c] for c in THRUST])[:-1]
    limits = np.array([t.max_thrust for t in params.thrusters])
    expected = np.mean(np.any((cmd > limits) | (cmd < 0.0), axis=1))
    assert 0 < expected < 1 and m["thrust_saturation_share"] == pytest.approx(expected, abs=1e-15)
    tau = np.column_stack([coarse[c] for c in TORQUE])[:-1]
    over = np.mean(np.any(np.abs(tau) > np.array([w.max_torque for w in params.wheels]), axis=1))
    assert over > 0 and m["wheel_saturation_share"] >= over     # the speed limit may cut more steps
    assert len(m["warnings"]) == 2
    assert m["warnings"][0].startswith(f"thrusters saturated during {100 * expected:.3g} % of the run")
    assert f"limited to {fmax:g} N" in m["warnings"][0]


def test_satfmu_run_prints_the_warning(ssp, tmp_path, capsys):
    from satfmu.cli import main

    assert main(["run", "--step", "2", "--ssp", str(ssp), "--out", str(tmp_path), "--name", "h2",
                 "--format", "npz", "--no-progress"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert sum(line.startswith("satfmu run: WARNING: thrusters saturated during") for line in err) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h2.npz", "h2_metrics.json"]
    m = json.loads((tmp_path / "h2_metrics.json").read_text())
    assert m["thrust_saturation_share"] > 0 and m["warnings"][0] in "\n".join(err)


def test_the_nominal_run_does_not_saturate(nominal):
    r, _ = nominal
    m = r.metrics()
    assert m["thrust_saturation_share"] == 0.0 and m["wheel_saturation_share"] == 0.0 and m["warnings"] == []
    assert m["peak_thrust_N"] == m["peak_thrust_cmd_N"] and m["peak_wheel_torque_Nm"] == m["peak_wheel_torque_cmd_Nm"]


def test_a_failed_wheel_is_not_a_saturated_one(ssp):
    r = run_case(WHEEL_FAILURE_CASE, ssp=ssp, progress=False)
    m = r.metrics()
    wheel, t_fail = WHEEL_FAILURE_CASE.wheel_failure
    after = r.time > t_fail + 0.05
    # the plant applies nothing to the failed wheel, whatever is commanded (the command is not zero)
    assert np.all(r[f"plant.wheel.tau_applied[{wheel}]"][after] == 0.0)
    assert np.max(np.abs(r[f"controller.wheel.tau[{wheel}]"])) > 0.1
    assert m["wheel_saturation_share"] == 0.0 and m["warnings"] == []


def test_absmax_is_the_magnitude_of_the_signed_extreme(nominal):
    r, _ = nominal
    m = r.metrics()
    parts = m["target_error_parts"]
    pairs = [(m[f"{q}_absmax_{u}"], m[f"{q}_extreme_{u}"]) for q, u in
             (("base_pos", "mm"), ("base_att", "deg"), ("target_pos", "mm"), ("target_att", "deg"),
              ("wheel_speed", "rad_s"))]
    pairs += [(parts[f"{p}_absmax_mm"], parts[f"{p}_extreme_mm"]) for p in ("base_translation", "base_rotation",
                                                                              "arm_tracking")]
    for absmax, extreme in pairs:
        assert all(a >= 0 and abs(e) == a for a, e in zip(absmax, extreme)), (absmax, extreme)
    # and it is max |r - r(0)| of the series
    d = (r.vector("plant.base.r") - r.vector("plant.base.r")[0]) * 1e3
    assert m["base_pos_absmax_mm"] == list(np.max(np.abs(d), axis=0))
    # a negative extreme keeps its sign, its magnitude is the absmax
    x = np.array([[0.5, -3.0], [-2.0, 1.0], [np.nan, 2.0]])
    assert extremes("q", "u", x) == {"q_absmax_u": [2.0, 3.0], "q_extreme_u": [-2.0, -3.0]}


def _keys(m: dict, prefix: str = "") -> set[str]:
    out = set()
    for k, v in m.items():
        out.add(prefix + k)
        if isinstance(v, dict) and k == "target_error_parts":
            out |= _keys(v)
    return out


def test_every_metric_key_is_in_the_glossary(nominal, coarse):
    text = (DOCS / "metrics.md").read_text()
    documented = set(re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", text))
    keys = _keys(nominal[0].metrics()) | _keys(coarse.metrics())
    # what a run that stopped or was interrupted adds (ssp/master.py Master.run)
    keys |= {"error", "interrupted", "parameters"}
    # a result without the master's info still names its keys (a CSV read back)
    keys |= _keys(compute_metrics(Result(np.zeros(1), [], np.zeros((1, 0)))))
    assert not keys - documented, sorted(keys - documented)


def test_the_results_document_names_every_format():
    text = (DOCS / "results.md").read_text()
    for fmt in FORMATS:
        assert f"<name>.{fmt}" in text, fmt
    assert "scipy.io.loadmat" in text and "read_result" in text and "units.json" in text
