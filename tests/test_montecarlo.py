"""Monte Carlo campaigns (analysis/montecarlo/): draws reproducible per (seed, index), the same rows on
one Dask worker and on two, a run replayed alone matches its row, a run with an impossible parameter
is recorded as failed while the others complete, an extended or killed campaign resumes without
redoing finished runs, and the summary's statistics are those of runs.csv. Short runs (2 s) and few
draws keep this file quick; bench/bench_montecarlo.py measures the speed-up."""
from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from satfmu.analysis import montecarlo as mc
from satfmu.analysis.montecarlo import Campaign, CampaignError, read_runs, run_campaign


#: 6 draws x 2 controllers; with this seed index 1 (only) draws model.uncertainty = 1.5, which the
#: controller FMU refuses (impossible: the fraction must be in (-1, 1)), and index 4 a delay of 2 periods
CAMPAIGN = {
    "runs": 6, "seed": 3, "methods": ["ffpd", "pd"], "stop": 2.0,
    "parameters": {
        "controller.model.uncertainty": {"dist": "choice", "values": [0.0, 0.02, 0.05, 1.5]},
        "controller.model.armA.mass_error[*]": {"dist": "normal", "std": 0.05},
        "controller.sensor.r_std[*]": 2e-5,
        "controller.sensor.euler_std[*]": 2e-5,
        "controller.sensor.r_bias[*]": {"dist": "uniform", "low": -1e-5, "high": 1e-5},
        "controller.sensor.delay": {"dist": "integers", "low": 0, "high": 2},
        "plant.dist.F0[*]": {"dist": "uniform", "low": 0.0, "high": 2.0, "relative": True},
        "plant.dist.period": {"dist": "uniform", "low": 20.0, "high": 80.0},
    },
}


def campaign(**changes) -> Campaign:
    return Campaign.from_dict({**CAMPAIGN, **changes})


def reproducible(rows: list[dict]) -> list[list[str]]:
    """Rows sorted by (index, method), without the wall time and worker columns."""
    keep = [c for c in rows[0] if c not in mc.TAIL]
    return [[r[c] for c in keep] for r in sorted(rows, key=lambda r: (int(r["index"]), r["method"]))]


@pytest.fixture(scope="module")
def one_worker(ssp, tmp_path_factory):
    """On one Dask worker: first 3 draws, then the campaign extended to 6 (resumes, runs the rest)."""
    out = tmp_path_factory.mktemp("mc1")
    first = run_campaign(campaign(runs=3), out, ssp=ssp, workers=1, progress=False, report=False)
    lines = (out / "runs.csv").read_text().splitlines()
    second = run_campaign(campaign(), out, ssp=ssp, workers=1, progress=False, report=False)
    return {"out": out, "first": first, "second": second, "lines_after_first": lines}


@pytest.fixture(scope="module")
def two_workers(ssp, tmp_path_factory):
    out = tmp_path_factory.mktemp("mc2")
    res = run_campaign(campaign(), out, ssp=ssp, workers=2, progress=False)
    return {"out": out, "res": res, "rows": read_runs(out / "runs.csv")}


def test_same_seed_gives_the_same_rows_on_one_worker_and_on_two(one_worker, two_workers):
    rows1, rows2 = read_runs(one_worker["out"] / "runs.csv"), two_workers["rows"]
    assert len(rows1) == len(rows2) == 12
    assert reproducible(rows1) == reproducible(rows2)
    assert len({r["worker"] for r in rows2}) == 2
    assert all(len({r["worker"] for r in part}) == 1 for part in (rows1[:6], rows1[6:]))   # each call: 1 worker
    # the draws vary from run to run, the same for both controllers of one index (paired)
    by_index = {}
    for r in rows2:
        by_index.setdefault(r["index"], set()).add(r["controller.model.armA.mass_error[3]"])
    assert all(len(v) == 1 for v in by_index.values()) and len(set.union(*by_index.values())) == 6


def test_extending_a_campaign_runs_only_the_new_draws(one_worker):
    first, second = one_worker["first"], one_worker["second"]
    assert (first["executed"], first["skipped"]) == (6, 0)
    assert (second["executed"], second["skipped"]) == (6, 6)
    lines = (one_worker["out"] / "runs.csv").read_text().splitlines()
    assert lines[:7] == one_worker["lines_after_first"]          # header + the first 6 rows untouched
    assert len({tuple(line.split(",")[:2]) for line in lines[1:]}) == 12


def test_a_run_with_an_impossible_parameter_fails_alone(two_workers):
    rows = two_workers["rows"]
    failed = [r for r in rows if r["status"] == "failed"]
    impossible = {(r["index"], r["method"]) for r in rows if float(r["controller.model.uncertainty"]) >= 1}
    assert {(r["index"], r["method"]) for r in failed} == impossible == {("1", "ffpd"), ("1", "pd")}
    for r in failed:
        assert float(r["controller.model.uncertainty"]) == 1.5
        assert "model.uncertainty = 1.5: must be in (-1, 1)" in r["error"]
        assert r["base_pos_err_mm"] == ""
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 10 and all(r["error"] == "" for r in ok)
    for r in ok:     # completed to the stop time, errors finite and sub-millimetre / sub-degree
        assert float(r["end_time_s"]) == 2.0
        assert 0 < float(r["base_pos_err_mm"]) < 0.1 and 0 < float(r["base_att_err_deg"]) < 0.1
    assert two_workers["res"]["failed"] == 2


def test_a_run_replayed_alone_matches_its_row(ssp, two_workers):
    rows = {(int(r["index"]), r["method"]): r for r in two_workers["rows"]}
    index = 4                                      # delay 2, noise, bias, model error, disturbance drawn
    assert rows[(index, "ffpd")]["controller.sensor.delay"] == "2"
    prepared = mc.prepare(campaign(), ssp)
    row = mc.replay(campaign(), index, "ffpd", ssp)
    assert mc.row_cells(row, prepared.columns) == [rows[(index, "ffpd")][c] for c in prepared.columns
                                                    if c not in mc.TAIL]


def test_summary_statistics_are_those_of_the_rows(two_workers):
    out, rows = two_workers["out"], two_workers["rows"]
    summary = json.loads((out / "summary.json").read_text())
    for method in ("ffpd", "pd"):
        ok = [r for r in rows if r["method"] == method and r["status"] == "ok"]
        x = np.array([float(r["base_att_err_deg"]) for r in ok])
        s = summary["methods"][method]["metrics"]["base_att_err_deg"]
        assert s["n"] == 5 and s["failures"] == 1 and summary["methods"][method]["failures"] == 1
        assert s["mean"] == pytest.approx(x.mean(), rel=1e-12) and s["std"] == pytest.approx(x.std(ddof=1), rel=1e-12)
        assert s["p95"] == pytest.approx(np.percentile(x, 95), rel=1e-12) and s["max"] == x.max()
        assert x.max() >= s["p99"] >= s["p95"] >= np.median(x)
        # the scalar error is the largest axis magnitude of the signed per-axis extremes
        for r in ok:
            axes = [abs(float(r[f"base_att_extreme_deg[{i}]"])) for i in (1, 2, 3)]
            assert float(r["base_att_err_deg"]) == max(axes)
    md = (out / "summary.md").read_text()
    assert "| FF+PD | max base position error (mm) | 5 |" in md and "## Failures (2)" in md
    for name in ("errors_histogram.png", "errors_ecdf.png", "scatter_base_pos_err_mm.png"):
        assert (out / "figures" / name).stat().st_size > 10_000


def test_killed_campaign_resumes_without_redoing_finished_runs(ssp, two_workers, tmp_path):
    """`satfmu montecarlo --workers 0` killed (SIGKILL) after a few rows; running it again executes
    exactly the missing runs, and the completed file has the rows of the uninterrupted campaign."""
    spec = tmp_path / "campaign.json"
    spec.write_text(json.dumps(CAMPAIGN))
    out = tmp_path / "mc"
    cmd = [sys.executable, "-m", "satfmu.cli", "montecarlo", "--campaign", str(spec), "--workers", "0",
           "--out", str(out), "--ssp", str(ssp), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs = out / "runs.csv"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.exists() and runs.read_bytes().count(b"\n") >= 4:      # header + 3 rows
                break
            time.sleep(0.01)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    done = runs.read_bytes().count(b"\n") - 1       # complete rows (a row cut by the kill runs again)
    assert 3 <= done < 12, "the campaign was not interrupted part-way"
    res = run_campaign(campaign(), out, ssp=ssp, workers=0, progress=False, report=False)
    assert (res["executed"], res["skipped"]) == (12 - done, done)
    assert reproducible(read_runs(runs)) == reproducible(two_workers["rows"])


def test_a_different_campaign_in_the_same_folder_is_refused(ssp, two_workers):
    with pytest.raises(CampaignError, match="holds another campaign"):
        run_campaign(campaign(seed=1), two_workers["out"], ssp=ssp, workers=0, progress=False, report=False)


# ------------------------------------------------------------------ the campaign description

CATALOGUE = {"controller.method": ("Integer", 1), "controller.sensor.delay": ("Integer", 0),
             "controller.sensor.seed": ("Integer", 0), "controller.sensor.r_std[1]": ("Real", 0.0),
             "controller.sensor.r_std[2]": ("Real", 0.0), "plant.dist.F0[1]": ("Real", 0.11),
             "plant.dist.F0[2]": ("Real", 0.13), "plant.dist.builtin": ("Boolean", True)}


def test_draws_depend_on_seed_index_and_name_only():
    c = Campaign.from_dict({"parameters": {"plant.dist.F0[*]": {"dist": "uniform", "low": 0, "high": 2,
                                                                 "relative": True},
                                           "controller.sensor.delay": {"dist": "integers", "low": 0, "high": 3}}})
    v = mc.resolve(c, CATALOGUE)
    assert [x.name for x in v] == ["controller.sensor.delay", "controller.sensor.seed", "plant.dist.F0[1]",
                                   "plant.dist.F0[2]"]
    a, b = mc.draw_parameters(v, 0, 5), mc.draw_parameters(v, 0, 5)
    assert a == b and a != mc.draw_parameters(v, 0, 6) and a != mc.draw_parameters(v, 1, 5)
    assert 0 <= a["plant.dist.F0[1]"] <= 2 * 0.11 and a["plant.dist.F0[1]"] / 0.11 != a["plant.dist.F0[2]"] / 0.13
    assert isinstance(a["controller.sensor.delay"], int) and 0 <= a["controller.sensor.seed"] <= 2**31 - 1
    # another distribution added to the campaign leaves these draws unchanged
    c2 = Campaign.from_dict({"parameters": {**c.to_dict()["parameters"], "controller.sensor.r_std[*]": 1e-5}})
    a2 = mc.draw_parameters(mc.resolve(c2, CATALOGUE), 0, 5)
    assert {k: a2[k] for k in a} == a and a2["controller.sensor.r_std[2]"] == 1e-5
    # `same`: one draw for every matched variable
    c3 = Campaign.from_dict({"parameters": {"plant.dist.F0[*]": {"dist": "uniform", "low": 0, "high": 1, "same": True}}})
    a3 = mc.draw_parameters(mc.resolve(c3, CATALOGUE), 0, 5)
    assert a3["plant.dist.F0[1]"] == a3["plant.dist.F0[2]"]


def test_distributions_have_their_moments():
    """2000 runs: normal mean/std, uniform and integer ranges, a loguniform's log is uniform."""
    n = 2000
    cases = {"controller.sensor.r_std[1]": {"dist": "normal", "mean": 1.0, "std": 0.5},
             "controller.sensor.r_std[2]": {"dist": "loguniform", "low": 1e-6, "high": 1e-4},
             "plant.dist.F0[1]": {"dist": "uniform", "low": -1.0, "high": 3.0},
             "controller.sensor.delay": {"dist": "integers", "low": 0, "high": 2}}
    v = mc.resolve(Campaign.from_dict({"parameters": cases}), CATALOGUE)
    x = [mc.draw_parameters(v, 9, i) for i in range(n)]
    normal = np.array([d["controller.sensor.r_std[1]"] for d in x])
    assert abs(normal.mean() - 1.0) < 5 * 0.5 / math.sqrt(n) and abs(normal.std() / 0.5 - 1) < 5 / math.sqrt(2 * n)
    logu = np.log10([d["controller.sensor.r_std[2]"] for d in x])
    assert logu.min() >= -6 and logu.max() <= -4 and abs(logu.mean() + 5) < 5 * (2 / math.sqrt(12)) / math.sqrt(n)
    uni = np.array([d["plant.dist.F0[1]"] for d in x])
    assert uni.min() >= -1 and uni.max() < 3 and abs(uni.mean() - 1) < 5 * (4 / math.sqrt(12)) / math.sqrt(n)
    counts = np.bincount([d["controller.sensor.delay"] for d in x], minlength=3)
    assert len(counts) == 3 and np.all(np.abs(counts - n / 3) < 5 * math.sqrt(n * (1 / 3) * (2 / 3)))


@pytest.mark.parametrize("table, message", [
    ({"runs": 0}, "runs = 0: expected a whole number >= 1"),
    ({"methods": ["ffpd", "lqr"]}, "methods = .*expected distinct names from ffpd, pd, backstepping"),
    ({"colour": 1}, r"unknown key\(s\) \['colour'\]"),
    ({"parameters": {"plant.dist.period": {"dist": "gauss", "std": 1}}}, '"dist" = .gauss.: choose one of normal'),
    ({"parameters": {"plant.dist.period": {"dist": "uniform", "low": 3, "high": 1}}}, "low = 3.0 must be < high = 1.0"),
    ({"parameters": {"plant.dist.period": {"dist": "normal"}}}, "a normal distribution needs std"),
    ({"parameters": {"plant.dist.period": {"dist": "normal", "std": 1, "scale": 2}}}, r"unknown key\(s\) \['scale'\]"),
    ({"parameters": {"plant.dist.period": {"dist": "choice", "values": [{"dist": "normal", "std": 1}, 30.0]}}},
     "a choice is among fixed values, not distributions"),
])
def test_bad_campaigns_are_rejected_with_the_key(table, message):
    with pytest.raises(CampaignError, match=message):
        Campaign.from_dict(table)


@pytest.mark.parametrize("parameters, message", [
    ({"controller.sensor.dealy": 1}, r"matches no parameter of the package \(did you mean controller.sensor.delay"),
    ({"controller.sensor.delay": {"dist": "normal", "std": 1.0}}, "controller.sensor.delay is Integer"),
    ({"controller.*": 1}, "controller.method: the controller is chosen by 'methods'"),
    ({"plant.dist.builtin": {"dist": "uniform", "low": 0, "high": 1}}, "plant.dist.builtin is Boolean"),
    ({"controller.sensor.delay": {"dist": "integers", "low": 0, "high": 2, "relative": True}},
     "'relative' needs a Real parameter"),
])
def test_campaign_keys_must_name_package_parameters(parameters, message):
    with pytest.raises(CampaignError, match=message):
        mc.resolve(Campaign.from_dict({"parameters": parameters}), CATALOGUE)


def test_cli_reads_toml_and_reports_bad_files(tmp_path, capsys):
    from satfmu.cli import build_parser, main

    spec = tmp_path / "c.toml"
    spec.write_text('runs = 7\nseed = 4\nmethods = ["pd"]\n[parameters]\n'
                    '"controller.sensor.delay" = {dist = "integers", low = 0, high = 1}\n')
    args = build_parser().parse_args(["montecarlo", "--campaign", str(spec), "--seed", "9", "--stop", "3"])
    c = mc.campaign_from_args(args)
    assert (c.runs, c.seed, c.methods, c.stop) == (7, 9, ("pd",), 3.0)
    assert list(c.parameters) == ["controller.sensor.delay"]
    spec.write_text("runs = ")
    assert main(["montecarlo", "--campaign", str(spec)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_runs_file_drops_a_row_cut_short_and_refuses_other_columns(tmp_path):
    path = tmp_path / "runs.csv"
    cols = ["index", "method", "x"]
    f = mc.RunsFile(path, cols)
    f.append({"index": 0, "method": "pd", "x": 0.1})
    f.append({"index": 1, "method": "pd", "x": 1e-300})
    f.close()
    with path.open("a") as raw:
        raw.write("2,pd,0.12")                  # killed mid-row: no newline
    f = mc.RunsFile(path, cols)
    assert f.done == {(0, "pd"), (1, "pd")}
    f.close()
    assert path.read_text() == "index,method,x\n0,pd,0.1\n1,pd,1e-300\n"
    assert [float(r["x"]) for r in read_runs(path)] == [0.1, 1e-300]
    with pytest.raises(CampaignError, match="its columns are not this campaign's"):
        mc.RunsFile(path, ["index", "method", "y"])


def test_the_campaign_defaults_are_the_built_in_campaign():
    """One set of defaults: Campaign() (the dataclass) is the built-in campaign a file without keys gives."""
    assert Campaign().to_dict() == Campaign.from_dict({}).to_dict()
    assert Campaign().methods == ("ffpd", "pd", "backstepping")
