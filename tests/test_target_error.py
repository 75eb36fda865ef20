"""The target tracking error (ssp/results.py): the plant's target is paired with the plan its joints
follow at the same instant, derived from the master algorithm (Jacobi: one step late; Gauss-Seidel
with the controller first: in step), and its position error splits into base translation, base
rotation x lever arm and arm tracking, which add up to the total. Synthetic results built from the
master's protocol, constructed poses, and two short runs of the study's package."""
from __future__ import annotations

import numpy as np
import pytest

from satfmu.plant.rotations import euler_xyz_to_matrix
from satfmu.ssp import Master, load_case, read_csv
from satfmu.ssp.master import ALGORITHMS
from satfmu.ssp.results import (TARGET_ERROR_PARTS, Result, actuation_delay, compute_metrics, plan_rows,
                                target_error_parts, tracking_error)

from ssp_helpers import transposition_package

H = 0.01
CONTROLLER_FIRST = {"controller": "BaseControllerC.fmu", "plant": "CombinedSystem.fmu"}
PLANT_FIRST = {"plant": "CombinedSystem.fmu", "controller": "BaseControllerC.fmu"}


def _info(master: str, order: dict = CONTROLLER_FIRST) -> dict:
    return {"master": master, "components": dict(order)}


def test_every_master_algorithm_has_a_delay_and_an_unknown_one_has_none():
    assert actuation_delay(_info("jacobi")) == 1 and actuation_delay(_info("jacobi", PLANT_FIRST)) == 1
    assert actuation_delay(_info("gauss-seidel")) == 0 and actuation_delay(_info("gauss-seidel", PLANT_FIRST)) == 1
    for algorithm in ALGORITHMS:                       # a new master algorithm must say how it pairs
        assert actuation_delay(_info(algorithm)) in (0, 1), algorithm
    assert actuation_delay({}) is None and actuation_delay({"master": "libcosim fixed-step"}) is None


# ---------------------------------------------------------------------------------------------
# synthetic results that follow the master's protocol
# ---------------------------------------------------------------------------------------------

def _plan(t):
    """A planned target pose moving from t = 0 with nonzero rate (so the first rows matter too)."""
    t = np.asarray(t, dtype=float)[:, None]
    return np.hstack([4.4 + 0.02 * t + 0.003 * t ** 2, -0.3 + 0.05 * t, 0.55 - 0.01 * t ** 2,
                      0.01 * t, -0.004 * t, 0.002 * t + 0.001 * t ** 2])


def _synthetic(master: str, order: dict, n: int = 40) -> Result:
    """A Result as the master records it, in plan instants (not through plan_rows):

    * the controller's row 0 (initialisation) and row k + 1 (read after the step from t_k) hold the
      plan of t_0 and t_k;
    * the plant gets its joint inputs in initialisation (the plan of t_0) and before each step from
      t_k: under Jacobi the outputs read at t_k (row k), under Gauss-Seidel those of the components
      stepped before it (row k + 1 if the controller is first, else row k); it extrapolates the plan
      it got by h, so at t_(k+1) its joints (and, with the base at rest at the desired pose, its
      target) are the plan of that instant + h."""
    times = H * np.arange(n)
    ctrl = np.concatenate([[0], np.arange(n - 1)])     # index of the plan instant held in each row
    controller_first = list(order).index("controller") < list(order).index("plant")
    fresh = master == "gauss-seidel" and controller_first
    plant = np.zeros(n, dtype=int)                     # in initialisation: the plan of t_0
    for k in range(n - 1):
        given = ctrl[k + 1] if fresh else ctrl[k]
        plant[k + 1] = given + 1                       # extrapolated by h
    des, tgt = _plan(times[ctrl]), _plan(times[plant])
    cols = ([f"plant.target.r[{i}]" for i in (1, 2, 3)] + [f"plant.target.euler[{i}]" for i in (1, 2, 3)]
            + [f"plant.base.r[{i}]" for i in (1, 2, 3)] + [f"plant.base.euler[{i}]" for i in (1, 2, 3)]
            + [f"controller.target_des.r[{i}]" for i in (1, 2, 3)]
            + [f"controller.target_des.euler[{i}]" for i in (1, 2, 3)])
    data = np.hstack([tgt, np.zeros((n, 6)), des])
    return Result(times, cols, data, _info(master, order))


@pytest.mark.parametrize("master,order", [("jacobi", CONTROLLER_FIRST), ("gauss-seidel", CONTROLLER_FIRST),
                                          ("gauss-seidel", PLANT_FIRST)])
def test_a_plant_that_follows_the_plan_as_the_master_delays_it_has_zero_error(master, order):
    r = _synthetic(master, order)
    m = compute_metrics(r)
    # the plant is exactly on the plan it was given: every error is exactly zero (the same floats)
    assert m["target_pos_extreme_mm"] == [0.0] * 3 and m["target_att_extreme_deg"] == [0.0] * 3
    for k in TARGET_ERROR_PARTS:
        assert m["target_error_parts"][f"{k}_extreme_mm"] == [0.0] * 3, k
    # every plant row is compared when its plan is recorded: all under Jacobi, all but the last in step
    in_step = master == "gauss-seidel" and list(order)[0] == "controller"
    assert len(plan_rows(r)) == len(r) - (1 if in_step else 0)


@pytest.mark.parametrize("master,other", [("jacobi", "gauss-seidel"), ("gauss-seidel", "jacobi")])
def test_the_other_masters_pairing_leaves_the_one_step_timing_error(master, other):
    """Pairing by the wrong master's rule (for Jacobi: the former constant one-row lag) leaves the
    plan's motion over one step, v h, in the error: the zero above is not an accident."""
    r = _synthetic(master, CONTROLLER_FIRST)
    wrong = Result(r.time, r.columns, r.data, _info(other))
    err = np.abs(tracking_error(wrong, "plant.target.r", "controller.target_des.r"))
    v_h = np.abs(np.diff(_plan(r.time)[:, :3], axis=0))
    # away from the first rows, row j is off by one step of the plan's motion, plan(t_j) - plan(t_(j-1))
    # (to the round-off of 5 m positions)
    rows = min(len(err), len(v_h) + 1)
    np.testing.assert_allclose(err[3:rows], v_h[2:rows - 1], rtol=0, atol=1e-13)
    assert np.all(v_h[2:] > 1e-6)


def test_a_result_without_its_master_has_no_target_metrics(tmp_path):
    r = _synthetic("jacobi", CONTROLLER_FIRST)
    back = read_csv(r.write_csv(tmp_path / "r.csv"))        # a CSV keeps no info
    m = back.metrics()
    assert "target_pos_extreme_mm" not in m and "target_error_parts" not in m and "base_pos_extreme_mm" in m
    with pytest.raises(ValueError, match="master"):
        plan_rows(back)


# ---------------------------------------------------------------------------------------------
# the three parts on constructed poses
# ---------------------------------------------------------------------------------------------

R_D_EULER = np.array([0.02, -0.03, 0.05])       # a desired base pose away from the identity
R_D_POS = np.array([0.1, -0.2, 0.05])


def _posed(base_shift: bool, base_turn: bool, arm_off: bool, n: int = 30) -> Result:
    """Plant target p_t = r_b + R_b rho from a base pose and a relative target position rho, each the
    desired one (r_d, R_d, rho_d = R_d^T (p_d - r_d)) unless that cause is switched on; the causes
    grow from zero at t_0, so row 0 is the desired base pose (the default r_d, R_d)."""
    t = H * np.arange(n)
    s = t / t[-1]
    p_d = _plan(t)[:, :3]
    R_d = euler_xyz_to_matrix(R_D_EULER)
    rho_d = (p_d - R_D_POS) @ R_d
    r_b = R_D_POS + (np.outer(s, [2e-4, -1e-4, 3e-4]) if base_shift else 0.0)
    e_b = R_D_EULER + (np.outer(s, [1e-3, 2e-3, -1.5e-3]) if base_turn else 0.0)
    rho = rho_d + (np.outer(s, [-5e-4, 4e-4, 1e-4]) if arm_off else 0.0)
    R_b = np.array([euler_xyz_to_matrix(e) for e in np.broadcast_to(e_b, (n, 3))])
    p_t = np.broadcast_to(r_b, (n, 3)) + np.einsum("kij,kj->ki", R_b, rho)
    des = np.vstack([p_d[:1], p_d[:-1]])              # controller rows: plan of t_0, then of t_(k-1)
    cols = ([f"plant.target.r[{i}]" for i in (1, 2, 3)] + [f"plant.base.r[{i}]" for i in (1, 2, 3)]
            + [f"plant.base.euler[{i}]" for i in (1, 2, 3)] + [f"controller.target_des.r[{i}]" for i in (1, 2, 3)])
    data = np.hstack([p_t, np.broadcast_to(r_b, (n, 3)), np.broadcast_to(e_b, (n, 3)), des])
    # Gauss-Seidel, controller first: plant row j pairs with row j + 1, the plan of t_j = p_d[j]
    return Result(t, cols, data, _info("gauss-seidel"))


# Tolerances: positions are ~5 m, so one rounding is ~1e-15 m and the few operations of a part
# stay below ~1e-14 m; 1e-13 m is that with a margin and still 1e-9 of the smallest cause (1e-4 m).
ROUND_OFF = 1e-13


@pytest.mark.parametrize("absent", TARGET_ERROR_PARTS)
def test_each_part_is_zero_when_only_its_cause_is_absent(absent):
    r = _posed(base_shift=absent != "base_translation", base_turn=absent != "base_rotation",
               arm_off=absent != "arm_tracking")
    parts = target_error_parts(r)
    for k in TARGET_ERROR_PARTS:
        size = np.max(np.abs(parts[k]))
        if k == absent:
            assert size < ROUND_OFF, (k, size)
        else:
            assert size > 1e-5, (k, size)       # the causes present give parts of 1e-4 m and more
    total = parts["base_translation"] + parts["base_rotation"] + parts["arm_tracking"]
    np.testing.assert_allclose(parts["total"], total, rtol=0, atol=ROUND_OFF)
    # an explicit desired base pose equal to row 0's gives the same split
    same = target_error_parts(r, base_desired=(R_D_POS, R_D_EULER))
    for k in TARGET_ERROR_PARTS:
        np.testing.assert_allclose(same[k], parts[k], rtol=0, atol=ROUND_OFF)


def test_the_parts_are_what_their_definitions_say():
    """Base translation is r_b - r_d; with the arm on its plan the rotation part is (R_b - R_d) rho_d."""
    r = _posed(base_shift=True, base_turn=True, arm_off=False)
    parts = target_error_parts(r)
    rows = len(parts["time"])
    assert rows == len(r) - 1                          # Gauss-Seidel: the last row's plan is not recorded
    np.testing.assert_array_equal(parts["base_translation"], r.vector("plant.base.r")[:rows] - R_D_POS)
    p_d = r.vector("controller.target_des.r")[1:rows + 1]
    R_d = euler_xyz_to_matrix(R_D_EULER)
    expected = np.array([(euler_xyz_to_matrix(e) - R_d) @ (R_d.T @ (p - R_D_POS))
                         for e, p in zip(r.vector("plant.base.euler")[:rows], p_d)])
    np.testing.assert_allclose(parts["base_rotation"], expected, rtol=0, atol=ROUND_OFF)


# ---------------------------------------------------------------------------------------------
# two short runs of the study's package
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs(plant_fmus):
    with Master(load_case("ffpd", ssp=transposition_package(plant_fmus))) as m:
        return {a: m.run(stop_time=2.0, algorithm=a, progress=False) for a in ALGORITHMS}


@pytest.mark.parametrize("master", ALGORITHMS)
def test_on_a_real_run_the_timing_term_is_gone_and_the_parts_add_up(runs, master):
    r = runs[master]
    assert r.info["master"] == master and list(r.info["components"]) == ["controller", "plant"]
    parts = target_error_parts(r)
    total = parts["base_translation"] + parts["base_rotation"] + parts["arm_tracking"]
    # the identity, to round-off of 5 m positions (see ROUND_OFF)
    np.testing.assert_allclose(parts["total"], total, rtol=0, atol=ROUND_OFF)
    # one step of the plan's motion, v h, per axis (a few micrometres over these first 2 s)
    v_h = np.max(np.abs(np.diff(r.vector("controller.target_des.r"), axis=0)), axis=0)
    assert np.all(v_h > 1e-6)
    # the plant's joints are on the plan they are compared with: what is left of the target error
    # beyond the base's pose (arm tracking) is the plan's IK residual and round-off (~1e-15 m seen;
    # the IK stops below 1e-12), a millionth of v h, where the former pairing left v h itself
    arm = np.max(np.abs(parts["arm_tracking"]), axis=0)
    assert np.all(arm < 1e-11) and np.all(arm < 1e-5 * v_h), arm
    # the former constant one-row lag is right for Gauss-Seidel only: under Jacobi it adds v h
    old = np.arange(1, len(r))
    diff = np.max(np.abs(tracking_error(r, "plant.target.r", "controller.target_des.r", rows=old)
                         - tracking_error(r, "plant.target.r", "controller.target_des.r")[:len(old)]), axis=0)
    if master == "jacobi":
        np.testing.assert_allclose(diff, v_h, rtol=1e-6)
    else:
        np.testing.assert_array_equal(diff, 0.0)
    m = r.metrics()
    assert set(m["target_error_parts"]) == {f"{k}_{x}_mm" for k in TARGET_ERROR_PARTS for x in ("absmax", "extreme")}
    for k in TARGET_ERROR_PARTS:
        ext = [parts[k][np.argmax(np.abs(parts[k][:, i])), i] * 1e3 for i in range(3)]
        assert m["target_error_parts"][f"{k}_extreme_mm"] == pytest.approx(ext, rel=0, abs=1e-15)

