"""The metrics' building blocks (ssp/results.py), on small arrays whose answers are known, against
mutmut's survivors (bench/mutation.md)."""
import math

import numpy as np

from satfmu.ssp.results import extremes, saturation, signed_max, wrap_angle


def test_signed_max_keeps_the_sign_of_the_largest_magnitude_per_column_and_ignores_nans():
    x = np.array([[1.0, -5.0, np.nan], [-3.0, 2.0, np.nan], [2.0, np.nan, np.nan]])
    assert signed_max(x) == [-3.0, -5.0, None]
    assert signed_max([0.5, -0.7, 0.6]) == [-0.7]
    assert signed_max(np.zeros((0, 4))) == [None] * 4
    assert signed_max(np.zeros(0)) == [None]
    assert signed_max([[-2.0]]) == [-2.0]                      # one sample is a sample, not none
    assert signed_max([[np.inf], [1.0]]) == [1.0]


def test_extremes_name_the_magnitude_and_the_signed_value():
    got = extremes("base_position", "mm", np.array([[1.0, -2.0], [-4.0, 1.5]]))
    assert got == {"base_position_absmax_mm": [4.0, 2.0], "base_position_extreme_mm": [-4.0, -2.0]}
    assert extremes("q", "deg", np.array([[np.nan]])) == {"q_absmax_deg": [None], "q_extreme_deg": [None]}


def test_angles_wrap_into_minus_pi_to_pi():
    a = np.array([0.0, math.pi, -math.pi, 3 * math.pi / 2, -3 * math.pi / 2, 7.0, -7.0])
    w = wrap_angle(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert w[1] == -math.pi and w[0] == 0.0


def test_saturation_counts_the_steps_with_any_working_actuator_limited():
    cmd = np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0], [np.nan, 2.0], [1.0, 2.0]])
    app = np.array([[1.0, 2.0], [0.5, 2.0], [1.0, 2.0 + 1e-12], [1.0, 2.0], [1.0, 1.0]])
    share, sat = saturation(cmd, app)
    assert share == 2 / 4                       # rows 1 and 4 of the 4 finite rows; 1e-12 is not a change
    assert sat.tolist() == [[False, False], [True, False], [False, False], [False, False], [False, True]]
    share, sat = saturation(cmd, app, np.array([True, False]))   # the second actuator does not count
    assert share == 1 / 4 and not sat[:, 1].any()
    assert saturation(np.full((2, 1), np.nan), np.zeros((2, 1)))[0] == 0.0
    # the tolerance is relative to the command above 1 and absolute below it
    assert saturation(np.array([[1e6]]), np.array([[1e6 + 1e-4]]))[0] == 0.0
    assert saturation(np.array([[1e-3]]), np.array([[1e-3 + 1e-8]]))[0] == 1.0
    assert saturation(np.array([[1e-3]]), np.array([[1e-3 + 1.5e-9]]))[0] == 1.0   # floor 1e-9, not more


def test_a_metric_that_is_not_finite_is_written_as_none():
    # compute_metrics passes np.nanmax of a signal through _clean: a run that diverged to inf
    # must give null in metrics.json (strict JSON has no Infinity), not inf
    from satfmu.ssp.results import _clean
    assert _clean(math.inf) is None and _clean(-math.inf) is None and _clean(math.nan) is None
    assert _clean(np.float64(2.5)) == 2.5 and type(_clean(np.float64(2.5))) is float
