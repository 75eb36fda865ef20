"""The mission planner's pieces, against mutmut's survivors (bench/mutation.md).

mutmut forks its workers from a process that has planned the reference mission once, and the
controller keeps plans per process (base_controller.planned_mission), so a test that wants the
planner itself to run clears that cache first.
"""
import math
import re

import numpy as np
import pytest

from satfmu.controller import base_controller
from satfmu.controller.base_controller import BaseController, ControllerSettings
from satfmu.controller.planning import (Mission, PlanningError, central_differences, sample_times,
                                        target_trajectory)


def _mission(**change):
    args = dict(tf=8.0, target_initial_position=[1.0, 2.0, 3.0], target_initial_euler_zyx=[0.1, 0.2, 0.3],
                target_final_position=[2.0, 0.0, 3.5], target_final_euler_zyx=[0.4, -0.2, 0.0])
    return Mission(**{**args, **change})


@pytest.mark.parametrize("tf, dt, n", [(1.0, 0.25, 5), (1.0, 0.3, 5), (60.0, 0.01, 6001), (0.05, 0.1, 2)])
def test_samples_run_from_zero_to_the_first_instant_at_or_after_tf(tf, dt, n):
    t = sample_times(tf, dt)
    assert len(t) == n and t[0] == 0.0
    assert t[-1] >= tf - 1e-9 * dt and t[-2] < tf
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-12)


@pytest.mark.parametrize("dt", [0.0, -0.1, math.inf, math.nan])
def test_a_control_period_not_finite_and_positive_is_refused(dt):
    with pytest.raises(PlanningError, match=re.escape(f"control period = {dt!r}: must be finite and > 0 s")):
        sample_times(1.0, dt)


def test_the_target_rates_are_the_derivatives_of_its_path():
    # tf = 8 s, not 1: the rates carry 1/tf and 1/tf^2 (a central difference, error O(h^2) ~ 1e-9 here)
    m, h = _mission(), 1e-4
    for t in (0.7, 2.0, 4.1, 7.5):
        X0, V, A = target_trajectory(m, t)
        Xm, Vm, _ = target_trajectory(m, t - h)
        Xp, Vp, _ = target_trajectory(m, t + h)
        np.testing.assert_allclose(V, (Xp - Xm) / (2 * h), rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(A, (Vp - Vm) / (2 * h), rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(target_trajectory(m, 8.0)[0], m.final)


def test_a_mission_vector_of_the_wrong_length_is_refused_with_its_name():
    with pytest.raises(PlanningError, match=re.escape("mission.target_final_position = [1.0, 2.0]: "
                                                      "expected 3 finite numbers")):
        _mission(target_final_position=[1.0, 2.0])


def test_a_missions_vectors_are_read_only_copies():
    given = np.array([1.0, 2.0, 3.0])
    m = _mission(target_initial_position=given)
    assert not m.target_initial_position.flags.writeable
    given[0] = 9.0
    assert m.target_initial_position[0] == 1.0


def test_the_planner_samples_the_target_path_and_differences_the_joints():
    settings = ControllerSettings.from_parameters()
    saved = dict(base_controller._PLAN_CACHE)
    base_controller._PLAN_CACHE.clear()
    try:
        plan = BaseController(settings).initialize()
    finally:
        base_controller._PLAN_CACHE.clear()
        base_controller._PLAN_CACHE.update(saved)
    dt = float(settings.control_period)
    assert plan.dt == dt
    want = settings.mission()
    assert plan.mission.tf == want.tf
    np.testing.assert_array_equal(np.concatenate([plan.mission.initial, plan.mission.final]),
                                  np.concatenate([want.initial, want.final]))
    np.testing.assert_array_equal(plan.t, sample_times(plan.mission.tf, dt))
    for k in (0, 1, len(plan.t) // 2, len(plan.t) - 1):
        np.testing.assert_array_equal(plan.target[k], target_trajectory(plan.mission, plan.t[k])[0])
    assert plan.q.shape == (len(plan.t), 17)
    qd, qdd = central_differences(plan.q, dt)
    np.testing.assert_array_equal(plan.qd, qd)
    np.testing.assert_array_equal(plan.qdd, qdd)
    assert isinstance(plan.ik_iterations, int) and plan.ik_iterations >= len(plan.t)
