"""The Backstepping attitude law away from a zero desired attitude, against mutmut's survivors
(bench/mutation.md): every other test of it asks for euler_des = 0."""
import numpy as np

from satfmu.controller.laws import backstepping_torque


def test_backstepping_needs_no_torque_at_rest_on_a_desired_attitude_away_from_zero(params):
    J = params.base.inertia
    b = params.controller.backstepping
    des = np.array([0.3, -0.2, 0.5])
    np.testing.assert_array_equal(backstepping_torque(des, np.zeros(3), des, J, b.c1_o, b.c2_o), np.zeros(3))
    # an error of 0.01 rad about each axis from there asks for a torque about each axis
    off = backstepping_torque(des + 0.01, np.zeros(3), des, J, b.c1_o, b.c2_o)
    assert np.all(np.abs(off) > 0.0)
