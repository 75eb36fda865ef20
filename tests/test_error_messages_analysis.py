"""The messages of the analysis' errors: loop assumptions, channels, the Eq. 44 bound, sensitivity, and the
Monte Carlo campaign file, its parameters and its runs file (issue 17).

Each test gives one bad setting or file of the kind `satfmu analyze` or `satfmu montecarlo --campaign`
takes and checks the words that say what is wrong, on one line.
"""
from __future__ import annotations

import json

import numpy as np

from satfmu.analysis.montecarlo.campaign import Campaign, CampaignError, Spec
from satfmu.errors import AnalysisError

from test_error_messages_helpers import raises_one_line


# -- loops and channels (analysis/channels.py, sensitivity.py, error_bound.py) -------------------

def test_loop_assumptions_name_the_setting():
    from satfmu.analysis.channels import LoopAssumptions
    raises_one_line(AnalysisError, "delay_model: must be one of ", LoopAssumptions, delay_model="thiran")
    raises_one_line(AnalysisError, "got 'thiran'", LoopAssumptions, delay_model="thiran")
    raises_one_line(AnalysisError, "delay_s: the zoh model needs a sample period > 0, got 0.0", LoopAssumptions,
                    delay_model="zoh", delay_s=0.0)


def test_channels_name_their_inputs():
    from satfmu.analysis.channels import BasePlant, decoupled_loop, dominant_mode, pair_zeta_wn
    raises_one_line(AnalysisError, "BasePlant.A: expected a finite (12, 12) matrix, got shape (3, 3)", BasePlant,
                    np.eye(3), np.zeros((12, 6)), np.eye(12), np.zeros((12, 6)))
    raises_one_line(AnalysisError, "channel needs Kp, Kd, M > 0, got Kp=1.0, Kd=0.0, M=5.0", decoupled_loop,
                    1.0, 0.0, 5.0, 0.0, None)
    raises_one_line(AnalysisError, "poles (-1+2j) and (-3+1j) are neither a complex pair nor both real",
                    pair_zeta_wn, -1 + 2j, -3 + 1j)
    raises_one_line(AnalysisError, "a second-order mode needs two poles, got [(-1+0j)]", dominant_mode, [-1.0])


def test_sensitivity_and_the_bound_name_their_arguments():
    from satfmu.analysis.error_bound import eq44
    from satfmu.analysis.sensitivity import normalised_sensitivity, sweep
    from satfmu.plant.parameters import load_parameters
    raises_one_line(AnalysisError, "h: relative step must be in (0, 0.1), got 0.5", normalised_sensitivity,
                    1.0, 1.0, 1.0, 0.0, None, h=0.5)
    raises_one_line(AnalysisError, "deltas: an uncertainty must be > -100 %, got min ", sweep, 1.0, 1.0, 1.0,
                    0.0, None, deltas=[-1.5, 0.1])
    raises_one_line(AnalysisError, "disturbance: expected 6 finite numbers [F; T], got ", eq44, load_parameters(),
                    np.zeros(5))


# -- the campaign (analysis/montecarlo/campaign.py) ---------------------------------------------

def _campaign(**d):
    return Campaign.from_dict(d, "c.json")


def test_a_campaign_names_its_keys():
    raises_one_line(CampaignError, "c.json: expected a table of runs, seed, methods", Campaign.from_dict, [1], "c.json")
    raises_one_line(CampaignError, "c.json: unknown key(s) ['colour']; a campaign has runs, seed", _campaign,
                    colour=1)
    raises_one_line(CampaignError, "c.json: master = 'newton': choose jacobi or gauss-seidel", _campaign,
                    master="newton")
    raises_one_line(CampaignError, "c.json: fmi = 4: choose 2 or 3", _campaign, fmi=4)
    raises_one_line(CampaignError, "c.json: controller = 'julia': choose c or python", _campaign, controller="julia")
    raises_one_line(CampaignError, "c.json: parameters: expected a table of parameter name -> value or distribution",
                    _campaign, parameters=[1])


def test_a_distribution_names_what_it_takes():
    raises_one_line(CampaignError, "p: unknown key(s) ['sigma'] for a normal distribution (it takes std, mean, and relative, same)",
                    Spec.parse, {"dist": "normal", "mean": 0, "std": 1, "sigma": 2}, "p")
    raises_one_line(CampaignError, 'p: "same" = 1: expected true or false', Spec.parse,
                    {"dist": "normal", "mean": 0, "std": 1, "same": 1}, "p")
    raises_one_line(CampaignError, 'p: "values" = []: expected a non-empty list', Spec.parse,
                    {"dist": "choice", "values": []}, "p")
    raises_one_line(CampaignError, "p: integers low = 3, high = 1: expected integers within +-2**63 with low <= high",
                    Spec.parse, {"dist": "integers", "low": 3, "high": 1}, "p")
    raises_one_line(CampaignError, "p.std = -1.0: must be >= 0", Spec.parse, {"dist": "normal", "mean": 0, "std": -1},
                    "p")
    raises_one_line(CampaignError, "p.low = 0.0: a loguniform range must be > 0", Spec.parse,
                    {"dist": "loguniform", "low": 0, "high": 1}, "p")
    raises_one_line(CampaignError, "p.mean = 'a': expected a finite number", Spec.parse,
                    {"dist": "normal", "mean": "a", "std": 1}, "p")


def test_a_campaign_file_that_is_not_toml(tmp_path):
    bad = tmp_path / "c.toml"
    bad.write_text("runs = [1,\n")
    raises_one_line(CampaignError, f"{bad}: not valid TOML: ", Campaign.from_file, bad)
    deep = tmp_path / "deep.toml"
    deep.write_text("runs = " + "[" * 100 + "]" * 100 + "\n")
    msg = raises_one_line(CampaignError, f"{deep}: ", Campaign.from_file, deep)
    assert "nested" in msg


# -- the campaign against the package's parameters (analysis/montecarlo/draws.py) ----------------

CATALOGUE = {"plant.base.mass": ("Real", 2000.0), "plant.flag": ("Boolean", True),
             "controller.sensor.delay": ("Integer", 0), "plant.note": ("String", "x"), "plant.free": ("Real", None)}


def _resolve(parameters: dict):
    from satfmu.analysis.montecarlo.draws import resolve
    return resolve(_campaign(parameters=parameters), CATALOGUE)


def test_drawn_parameters_name_their_type():
    raises_one_line(CampaignError, "parameters['plant.base.mass'] for plant.base.mass: a relative value must be a "
                    "number or a numeric distribution", _resolve,
                    {"plant.base.mass": {"dist": "choice", "values": [1.0, 2.0], "relative": True}})
    raises_one_line(CampaignError, "parameters['plant.free'] for plant.free: 'relative' needs a nominal value; "
                    "plant.free has None", _resolve,
                    {"plant.free": {"dist": "normal", "mean": 0, "std": 0.1, "relative": True}})
    raises_one_line(CampaignError, "plant.base.mass is Real; ['heavy'] are not all numbers", _resolve,
                    {"plant.base.mass": "heavy"})
    raises_one_line(CampaignError, "controller.sensor.delay is Integer; give an integer, an integers distribution or "
                    "a choice of integers", _resolve, {"controller.sensor.delay": 1.5})
    raises_one_line(CampaignError, "plant.flag is Boolean; give true/false or a choice", _resolve,
                    {"plant.flag": {"dist": "uniform", "low": 0, "high": 1}})


# -- the runs file (analysis/montecarlo/runs.py) ----------------------------------------------

def test_a_runs_file_that_is_not_one(tmp_path):
    from satfmu.analysis.montecarlo.runs import read_runs
    raises_one_line(CampaignError, f"{tmp_path}: cannot read the runs file (", read_runs, tmp_path)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"index,method\n0,caf\xe9\n")
    raises_one_line(CampaignError, f"{latin}, line 2: byte 0xe9 is not UTF-8, not a runs.csv; use --fresh or another "
                    "--out", read_runs, latin)
    bad_index = tmp_path / "index.csv"
    bad_index.write_text("index,method\nx1,pd\n")
    raises_one_line(CampaignError, f"{bad_index}, line 2: index: 'x1' is not a run index (a whole number >= 0); use "
                    "--fresh or another --out", read_runs, bad_index)
    huge = tmp_path / "huge.csv"          # one field above the csv module's field limit (131072 characters)
    huge.write_text("index,method\n0," + "x" * 200_000 + "\n")
    msg = raises_one_line(CampaignError, f"{huge}, line 2: field larger than field limit", read_runs, huge)
    assert msg.endswith(", not a runs.csv; use --fresh or another --out")


def test_a_folders_campaign_json_that_does_not_read(tmp_path):
    from satfmu.analysis.montecarlo.runs import read_description
    path = tmp_path / "campaign.json"
    path.write_text(json.dumps({"campaign": {"runs": 0}, "ssp_sha256": "x"}))
    msg = raises_one_line(CampaignError, f"{path}: campaign: ", read_description, path)
    assert "runs = 0: expected a whole number >= 1" in msg
