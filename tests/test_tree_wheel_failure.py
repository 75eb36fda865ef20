"""The tree controller reallocates around a failed wheel (issue 16 follow-up; fmu_src/core/treectl.c's allocation,
the tree controller FMU's wheel.ok[k] inputs, docs/urdf-plant.md): the wheel torques against numpy's minimum-norm
least squares over the working wheels, and the serial7 pair with a 4th, oblique wheel and wheel 1 failed early."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from satfmu.controller import tree_controller as tcm
from test_tree_controller import ACTUATORS as BASE_ACTUATORS, build_pair, make_case

OBLIQUE = list(np.ones(3) / np.sqrt(3.0))
#: tests/test_tree_controller.py's actuators with a 4th wheel on the diagonal: any three of the four axes span 3-D
ACTUATORS = {**BASE_ACTUATORS, "wheels": [*BASE_ACTUATORS["wheels"], {**BASE_ACTUATORS["wheels"][0], "axis": OBLIQUE}]}


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    folder, robot, _, actuators, trajectory = make_case(tmp_path_factory.mktemp("treewheel"), ACTUATORS)
    return folder, robot, actuators, trajectory


def _controller(robot, actuators, trajectory):
    return tcm.TreeController(robot, actuators, trajectory, tcm.default_settings(robot, actuators, trajectory))


def test_failed_wheel_gets_zero_and_the_others_realise_the_torque(setup):
    _, robot, actuators, trajectory = setup
    c = _controller(robot, actuators, trajectory)
    L = np.array([np.cross(t.position, t.direction) for t in actuators.thrusters]).T
    A = np.array([w.axis for w in actuators.wheels]).T
    rng = np.random.default_rng(13)
    for failed in range(4):
        ok = np.ones(4)
        ok[failed] = 0.0
        for _ in range(3):
            F0, T0 = rng.normal(0, 5, 3), rng.normal(0, 2, 3)
            thrust, wheel, tau_thr = c.allocate(F0, T0, ok)
            ref_thrust, ref_wheel, ref_tau = c.allocate(F0, T0)
            # the thrusters keep the force: the same NNLS, bit for bit
            np.testing.assert_array_equal(thrust, ref_thrust)
            np.testing.assert_array_equal(tau_thr, ref_tau)
            assert wheel[failed] == 0.0
            keep = ok > 0.5
            # numpy's minimum-norm least squares over the working axes; round-off on torques of order 10
            expect = np.linalg.pinv(A[:, keep]) @ -(T0 - tau_thr)
            np.testing.assert_allclose(wheel[keep], expect, atol=1e-12)
            # any three of the four axes span 3-D: the base gets the whole torque demand (round-off)
            np.testing.assert_allclose(L @ thrust - A @ wheel, T0, atol=1e-12)
    # a NaN flag counts as failed, as the reference controller's (satctl.c)
    np.testing.assert_array_equal(c.allocate(F0, T0, [1, np.nan, 1, 1])[1], c.allocate(F0, T0, [1, 0, 1, 1])[1])
    with pytest.raises(tcm.ParameterError, match="wheel_ok: 3 flags for 4 wheels"):
        c.step(1.0, np.zeros(12), wheel_ok=[1, 1, 1])


def test_working_wheels_that_do_not_span_leave_the_least_squares_remainder(setup):
    """Three orthogonal wheels, wheel 3 (z) failed: the z component of the wheels' share is left unrealised, the
    x and y components realised exactly."""
    import dataclasses

    _, robot, actuators, trajectory = setup
    three = dataclasses.replace(actuators, wheels=actuators.wheels[:3])
    c = _controller(robot, three, trajectory)
    L = np.array([np.cross(t.position, t.direction) for t in three.thrusters]).T
    A = np.array([w.axis for w in three.wheels]).T
    rng = np.random.default_rng(17)
    for _ in range(3):
        F0, T0 = rng.normal(0, 5, 3), rng.normal(0, 2, 3)
        thrust, wheel, tau_thr = c.allocate(F0, T0, [1.0, 1.0, 0.0])
        demand = -(T0 - tau_thr)                     # what the wheels should give (A tau = demand)
        assert wheel[2] == 0.0
        np.testing.assert_allclose(wheel[:2], demand[:2], atol=1e-12)   # orthonormal axes: the components
        remainder = (L @ thrust - A @ wheel) - T0    # the base's torque error: the demand along the failed z
        np.testing.assert_allclose(remainder, [0.0, 0.0, demand[2]], atol=1e-12)
        assert abs(demand[2]) > 1e-3                 # a real remainder, not a zero case


# --------------------------------------------------------------------------
# the pair in closed loop through its SSP package
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fmus(setup):
    return build_pair(setup[0])


def test_package_connects_the_wheel_flags(fmus):
    import zipfile

    package = zipfile.ZipFile(fmus / "serial7.ssp")
    for ssd in (package.read(n).decode() for n in ("SystemStructure.ssd", "ffpd_c_fmi3.ssd", "pd_c.ssd")):
        for k in range(1, 5):
                assert (f'startElement="plant" startConnector="wheel.ok[{k}]" endElement="controller" '
                    f'endConnector="wheel.ok[{k}]"') in ssd


def _series(path: Path, prefix: str) -> tuple[np.ndarray, np.ndarray]:
    """The run's time column and the columns whose names start with prefix (in file order)."""
    import csv

    rows = list(csv.reader(path.open()))
    data = np.array(rows[1:], dtype=float)
    return data[:, 0], data[:, [i for i, n in enumerate(rows[0]) if n.startswith(prefix)]]


def test_closed_loop_with_a_failed_wheel_stays_bounded(fmus, tmp_path, capsys):
    """serial7 with wheel 1 (x) failed at 0.2 s, before the motion starts (`satfmu run --wheel-fail 1@0.2`):
    wheels 2-4 span 3-D, so the base gets the same commanded torque as with all four (the plant clips nothing: the
    peak wheel torque, ~35 N.m, is below tau_max = 60 N.m). The wheels enter the base dynamics only through their
    total spin momentum, whose rate is sum_k tau_k a_k less the same rotor-inertia term in both runs (the failed
    rotor still spins freely), so the base motion is the all-working run's: the peak base errors agree to
    round-off (measured: equal to 1e-14 relative; asserted to 1e-6, far above the round-off of 300 steps, far
    below any physical change), while the torque really moves: wheel 1 gets 0 from the failure on and wheel 2's
    speed ends more than 10 % away from the all-working run's."""
    from satfmu.cli import main

    peaks, runs = {}, {}
    for name, extra in (("ok", []), ("fail", ["--wheel-fail", "1@0.2"])):
        assert main(["run", "--ssp", str(fmus / "serial7.ssp"), "--method", "ffpd", "--out", str(tmp_path),
                     "--name", name, "--no-progress", "--stop", "3", *extra]) == 0
        m = json.loads((tmp_path / f"{name}_metrics.json").read_text())
        peaks[name] = np.array([max(m["base_pos_absmax_mm"]), max(m["base_att_absmax_deg"])])
        runs[name] = {k: _series(tmp_path / f"{name}.csv", k) for k in ("controller.wheel.tau[", "plant.wheel.speed[")}
    capsys.readouterr()
    assert (peaks["ok"] > 1e-3).all(), peaks          # a real motion: ~1e-2 mm and ~1e-2 deg
    np.testing.assert_allclose(peaks["fail"], peaks["ok"], rtol=1e-6)
    t, tau = runs["fail"]["controller.wheel.tau["]
    assert np.abs(tau[t > 0.2 + 1e-9, 0]).max() == 0.0 and np.abs(tau[:, 1:]).max() > 1.0
    assert np.abs(tau).max() < 60.0                   # nothing clipped: the argument above holds
    speed_ok, speed_fail = runs["ok"]["plant.wheel.speed["][1], runs["fail"]["plant.wheel.speed["][1]
    assert abs(speed_fail[-1, 1] - speed_ok[-1, 1]) > 0.1 * abs(speed_ok[-1, 1]), (speed_ok[-1], speed_fail[-1])
