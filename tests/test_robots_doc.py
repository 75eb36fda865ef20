"""docs/robots.md's example: the files of docs/examples/serial7 fit tests/robots/serial7.urdf and
say what the page says of them (the build and the closed loop on serial7 are tests/test_tree_fmu.py's
and tests/test_tree_controller.py's)."""
from pathlib import Path

import numpy as np
import pytest

from satfmu.controller.tree_trajectory import load_trajectory
from satfmu.plant.actuators import load_actuators
from satfmu.plant.urdf import load_urdf

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "serial7"
#: the page's motion: shoulder pitch, elbow and wrist pitch out to these angles (rad), the rest still
PEAK = {"shoulder_pitch": 0.5, "elbow": -0.8, "wrist_pitch": 0.4}


@pytest.fixture(scope="module")
def robot():
    return load_urdf(ROOT / "tests" / "robots" / "serial7.urdf")


def _peak_vector(robot) -> np.ndarray:
    names = [robot.joints[k].name for k in robot.independent]
    return np.array([PEAK.get(name, 0.0) for name in names])


def test_the_page_names_files_that_exist():
    text = (ROOT / "docs" / "robots.md").read_text()
    for name in ("tests/robots/serial7.urdf", "docs/examples/serial7/actuators.json",
                 "docs/examples/serial7/trajectory.csv", "docs/examples/serial7/quintic.json"):
        assert name in text and (ROOT / name).is_file(), name


def test_actuators_control_every_direction():
    # six thrusters, one pair per axis: the cone of their directions is all of R^3 (each axis both
    # ways), so the controller's non-negative least squares realises any force exactly; three wheels
    # on independent axes realise any torque
    act = load_actuators(EXAMPLE / "actuators.json")
    directions = np.array([t.direction for t in act.thrusters])
    for axis in np.eye(3):
        assert np.max(directions @ axis) == pytest.approx(1.0, abs=1e-15)
        assert np.min(directions @ axis) == pytest.approx(-1.0, abs=1e-15)
    assert np.linalg.matrix_rank(np.array([w.axis for w in act.wheels])) == 3
    assert {w.max_torque for w in act.wheels} == {4.0}


def test_table_goes_out_and_back_over_60_s(robot):
    traj = load_trajectory(robot, EXAMPLE / "trajectory.csv")
    assert traj.kind == "table" and traj.t[0] == 0.0 and traj.end_time == 60.0
    peak = _peak_vector(robot)
    np.testing.assert_array_equal(traj.q[0], 0.0)
    np.testing.assert_array_equal(traj.q[-1], 0.0)
    # the table is sampled at 1e-6 rad from 0.5 sin^2(pi t / 60) * peak: at 30 s exactly the peak
    np.testing.assert_allclose(traj.q[traj.t == 30.0][0], peak, atol=0.0)
    expected = np.sin(np.pi * traj.t / 60.0)[:, None] ** 2 * peak
    np.testing.assert_allclose(traj.q, expected, atol=1e-6)


def test_quintic_moves_once_in_20_s_from_1_s(robot):
    traj = load_trajectory(robot, EXAMPLE / "quintic.json")
    assert traj.kind == "quintic" and (traj.t0, traj.T) == (1.0, 20.0)
    np.testing.assert_array_equal(traj.q0, 0.0)
    np.testing.assert_array_equal(traj.qf, _peak_vector(robot))
