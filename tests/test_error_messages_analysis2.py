"""The messages of the analysis' FMU side (issue 17): the FMU driver's names and instances
(analysis/fmu_io.py), the linearisation's arguments and the state reduction (linearize.py), the
plant's operating point, runs and pulse check (plant_fmu.py), the report's missing plant FMU
(report.py) and a plant with feedthrough (channels.py).

Each test hands the public API one bad argument of the kind a user of `satfmu analyze` or of the
analysis package gives (a variable name, a state vector, an FMU folder) and checks the words that
say what is wrong, on one line. The plant FMUs are the session's (conftest.py ``plant_fmus``).
"""
from __future__ import annotations

import numpy as np
import pytest

from satfmu.analysis.fmu_io import FMUError, Instance, VariableIndex
from satfmu.analysis.linearize import LinearModel, linearize, reduce_states
from satfmu.analysis.plant_fmu import (POSE_OUTPUTS, WRENCH_INPUTS, OperatingPoint, fmu_path,
                                       initial_operating_point, pulse_check, simulate)
from satfmu.errors import AnalysisError

from test_error_messages_helpers import raises_one_line


# -- names and instances (analysis/fmu_io.py) ------------------------------------------------------

ARRAYS_MD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{arrays}">
  <CoSimulation modelIdentifier="Arrays"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="r" valueReference="1" causality="output" variability="continuous"><Dimension start="3"/></Float64>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="1"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>
"""


def test_names_of_fmi3_array_elements(tmp_path):
    """An FMI 3 model with the array r[3] and the scalar k, as the driver resolves names for any FMU."""
    from fmpy import read_model_description
    path = tmp_path / "modelDescription.xml"
    path.write_text(ARRAYS_MD)
    index = VariableIndex(read_model_description(str(path)))
    assert index.ref("r[2]").index == 1 and index.ref("r[2]").size == 3      # a good name resolves
    raises_one_line(FMUError, "r: an array variable; address one element as r[i]", index.ref, "r")
    raises_one_line(FMUError, "r[4]: index out of the array's dimensions [3]", index.ref, "r[4]")
    raises_one_line(FMUError, "r[1,1]: index out of the array's dimensions [3]", index.ref, "r[1,1]")
    raises_one_line(FMUError, "k[1]: k is a scalar, not an array", index.ref, "k[1]")
    raises_one_line(FMUError, "zz: no such variable in Arrays", index.ref, "zz")


def test_an_fmu_path_that_is_no_file(tmp_path):
    raises_one_line(FMUError, f"{tmp_path / 'none.fmu'}: no such FMU (build it with `satfmu build`)", Instance,
                    tmp_path / "none.fmu")


@pytest.mark.parametrize("version", [2, 3])
def test_the_plant_instance_names_what_it_cannot_do(plant_fmus, version):
    with Instance(plant_fmus[version], "CS") as cs:
        assert cs.get(["base.r[1]"]).shape == (1,)                              # a Real reads
        raises_one_line(FMUError, "dist.builtin: get() reads Real variables only", cs.get,
                        ["base.r[1]", "dist.builtin"])
        raises_one_line(FMUError, "evaluate needs a Model Exchange instance", cs.evaluate, np.zeros(17), {},
                        POSE_OUTPUTS)
        raises_one_line(FMUError, "dist.builtin[1]: dist.builtin is a scalar, not an array", cs.set,
                        {"dist.builtin[1]": True})


# -- the linearisation (analysis/linearize.py) -------------------------------------------------------

def test_linearize_names_its_method_and_step(plant_fmus):
    raises_one_line(AnalysisError, "method: one of ('auto', 'central', 'directional'), got 'forward'", linearize,
                    plant_fmus[2], WRENCH_INPUTS, POSE_OUTPUTS, method="forward")
    raises_one_line(AnalysisError, "step_factor: must be in (0, 0.01), got 0.1", linearize, plant_fmus[2],
                    WRENCH_INPUTS, POSE_OUTPUTS, step_factor=0.1)


def test_linearize_names_an_input_and_a_state_vector_that_do_not_fit(plant_fmus, params):
    op = initial_operating_point(params)
    start = op.start_values(params, False)
    raises_one_line(AnalysisError, "inputs: base.r[1] is not an input of the FMU", linearize, plant_fmus[2],
                    ["dist.F[1]", "base.r[1]"], POSE_OUTPUTS, start)
    msg = raises_one_line(AnalysisError, "states: expected 17 values (['base.r[1]', 'base.r[2]', ", linearize,
                          plant_fmus[2], WRENCH_INPUTS, POSE_OUTPUTS, start, states=np.zeros(3))
    assert msg.endswith("'wheel.speed[4]']), got shape (3,)")


def _toy(qdot=(0.0, 0.0, 0.0, 0.0)):
    """A linear model with the unit quaternion q1..q4 and one more state s."""
    states = ["q1", "q2", "q3", "q4", "s"]
    return LinearModel(np.zeros((5, 5)), np.zeros((5, 1)), np.zeros((1, 5)), np.zeros((1, 1)), states, ["u"],
                       ["y"], np.array([1.0, 0, 0, 0, 0]), np.zeros(1), np.zeros(1), np.array([*qdot, 0.0]))


def test_select_names_an_unknown_channel():
    raises_one_line(AnalysisError, "select: 'v' is not in list (inputs ['u'], outputs ['y'])", _toy().select, ["v"])
    raises_one_line(AnalysisError, "select: 'z' is not in list (inputs ['u'], outputs ['y'])", _toy().select,
                    None, ["z"])


def test_the_state_reduction_names_its_arguments():
    q = ["q1", "q2", "q3", "q4"]
    states = "['q1', 'q2', 'q3', 'q4', 's']"
    raises_one_line(AnalysisError, f"quaternions: expected 4 state names of {states}, got ['q1', 'q2', 'q3', 'x']",
                    reduce_states, _toy(), quaternions=[q[:3] + ["x"]])
    raises_one_line(AnalysisError, f"drop: t is not a state ({states})", reduce_states, _toy(), drop=["t"])
    raises_one_line(AnalysisError, "drop: a quaternion state cannot be dropped", reduce_states, _toy(),
                    quaternions=[q], drop=["q2"])
    raises_one_line(AnalysisError, "quaternion ['q1', 'q2', 'q3', 'q4']: |dq/dt| = 0.1 at the operating point; "
                    "the tangent reduction needs no rotation there", reduce_states, _toy((0, 0.1, 0, 0)),
                    quaternions=[q])


# -- the plant's operating point, runs and pulse check (analysis/plant_fmu.py) -----------------------

def test_the_plant_fmu_path_names_the_fmi_version(tmp_path):
    assert fmu_path(3, tmp_path) == tmp_path / "CombinedSystem_fmi3.fmu"
    raises_one_line(AnalysisError, "fmi_version: one of [2, 3], got 4", fmu_path, 4, tmp_path)


def test_an_operating_point_names_its_bad_entries():
    z = np.zeros(17)
    raises_one_line(AnalysisError, "operating point qd: expected a finite vector, got shape (2,): [0.0, nan]",
                    OperatingPoint, 0.0, z, [0.0, float("nan")], z)
    raises_one_line(AnalysisError, "operating point q: expected a finite vector, got shape (2, 1): [[0.0], [0.0]]",
                    OperatingPoint, 0.0, [[0.0], [0.0]], z, z)
    # a 2-D numpy array: still one line (its repr would span two)
    raises_one_line(AnalysisError, "operating point q: expected a finite vector, got shape (2, 3): [[1.0, 1.0, 1.0], "
                    "[1.0, 1.0, 1.0]]", OperatingPoint, 0.0, np.ones((2, 3)), z, z)
    raises_one_line(AnalysisError, "thrust_bias_fraction: must be in (0, 1), got 1.0", OperatingPoint, 0.0, z, z, z,
                    1.0)
    short = OperatingPoint(0.0, np.zeros(7), np.zeros(7), np.zeros(7))
    raises_one_line(AnalysisError, "operating point: q, qd, qdd need the same length > 7", short.joint_inputs)
    uneven = OperatingPoint(0.0, z, np.zeros(16), z)
    raises_one_line(AnalysisError, "operating point: q, qd, qdd need the same length > 7", uneven.joint_inputs)


def test_a_run_and_a_pulse_name_their_durations_and_amplitude(plant_fmus, params):
    op = initial_operating_point(params)
    raises_one_line(AnalysisError, "simulate: duration and step must be > 0, got 0.0, 0.01", simulate,
                    plant_fmus[2], params, op, 0.0, 0.01, lambda t, y: {})
    raises_one_line(AnalysisError, "simulate: duration and step must be > 0, got 1.0, -0.01", simulate,
                    plant_fmus[2], params, op, 1.0, -0.01, lambda t, y: {})
    fmax = min(t.max_thrust for t in params.thrusters)
    # the amplitude is checked before anything is run or linearised: no linear model needed
    raises_one_line(AnalysisError, f"amplitude: must be in (0, Fmax], got {2 * fmax!r}", pulse_check, params,
                    plant_fmus[2], None, amplitude=2 * fmax)
    raises_one_line(AnalysisError, "amplitude: must be in (0, Fmax], got 0.0", pulse_check, params, plant_fmus[2],
                    None, amplitude=0.0)


# -- the report (analysis/report.py) and the channels (analysis/channels.py) --------------------------

def test_the_report_names_a_missing_plant_fmu(tmp_path):
    from satfmu.analysis.report import run_analysis
    raises_one_line(FMUError, f"{tmp_path / 'CombinedSystem_fmi3.fmu'}: plant FMU not found; build it first with "
                    "`satfmu build`", run_analysis, fmu_dir=tmp_path, fmi_version=3)


def test_the_channels_refuse_a_plant_with_feedthrough(params):
    from satfmu.analysis import channels as ch
    from satfmu.analysis.channels import BasePlant, mimo_loops
    from satfmu.plant import build_model
    from satfmu.plant import newton_euler as ne
    op = initial_operating_point(params)
    H = ne.composite_inertia(build_model(params), np.eye(3), op.q)
    rigid = BasePlant.rigid_body(H)
    Kp, Kd = ch.gain_matrices(params)
    assert mimo_loops(rigid, Kp, Kd, None).closed_loop_poles.shape == (12,)    # strictly proper: fine
    D = np.zeros((12, 6))
    D[0, 0] = 1e-3                                                             # force -> position at once
    leaky = BasePlant(rigid.A, rigid.B, rigid.C, D)
    raises_one_line(AnalysisError, "the loop has a direct feedthrough; the channels need a strictly proper plant",
                    mimo_loops, leaky, Kp, Kd, None)


# -- the Monte Carlo campaign: replaying a run, a TOML file nested too deep ---------------------------

def test_a_replay_names_the_campaigns_methods():
    from satfmu.analysis.montecarlo.campaign import Campaign, CampaignError
    from satfmu.analysis.montecarlo.execution import replay
    campaign = Campaign.from_dict({"methods": ["ffpd", "pd"]}, "c.json")
    raises_one_line(CampaignError, "method 'backstepping' is not one of the campaign's (ffpd, pd)", replay, campaign,
                    0, "backstepping")


@pytest.mark.parametrize("depth, words", [
    (5000, "not valid TOML: arrays and tables nested too deep"),              # deeper than the TOML parser goes
    (40, "a[0][0][0]"),                                                       # deeper than a campaign may nest
])
def test_a_campaign_file_nested_too_deep_is_named(tmp_path, depth, words):
    from satfmu.analysis.montecarlo.campaign import Campaign, CampaignError
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * depth + "]" * depth + "\n")
    msg = raises_one_line(CampaignError, f"{path}: {words}", Campaign.from_file, path)
    assert depth > 1000 or msg.endswith(": arrays and objects nested deeper than 32 levels"), msg
