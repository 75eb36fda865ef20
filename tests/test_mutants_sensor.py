"""The sensor model's generator state, sensor choice and acceleration estimate, against mutmut's
survivors (bench/mutation.md)."""
import re

import numpy as np
import pytest

from satfmu.controller.sensor import AccelerationEstimate, Sensor, SensorError, Xoshiro256pp, sensor_for

MASK = 2 ** 64 - 1
STATE_MESSAGE = "sensor state: the random generator's state must be 4 integers in 0..2^64-1, not all zero, got "


def test_the_generator_seeds_with_zero_by_default():
    a, b = Xoshiro256pp(), Xoshiro256pp(0)
    assert [a.next() for _ in range(3)] == [b.next() for _ in range(3)]
    assert Xoshiro256pp(0).get_state() != Xoshiro256pp(1).get_state()


@pytest.mark.parametrize("state", [[1, 2, 3], [1, 2, 3, 4, 5], [True, 2, 3, 4], [1.0, 2, 3, 4], [-1, 2, 3, 4],
                                   [MASK + 1, 2, 3, 4], [0, 0, 0, 0]])
def test_a_generator_state_out_of_its_range_is_refused(state):
    with pytest.raises(SensorError, match=re.escape(STATE_MESSAGE + repr(state))):
        Xoshiro256pp().set_state(state)


@pytest.mark.parametrize("state", [[0, 0, 0, 1], [MASK, MASK, MASK, MASK]])
def test_a_generator_state_at_the_ends_of_its_range_is_taken(state):
    rng = Xoshiro256pp()
    rng.set_state(state)
    assert rng.get_state() == state


def test_a_sensor_with_unit_noise_is_noisy_and_takes_its_numbers_in_any_shape():
    x = np.arange(12.0)
    s = Sensor(np.ones((2, 6)), np.zeros(12), 0, 5)
    m = s.measure(x)
    assert m.shape == (12,)
    assert np.all(m != x)


def test_a_sensor_state_that_does_not_fit_is_refused_with_its_shape():
    s = Sensor(np.full(12, 0.1), np.zeros(12), 2, 1)
    good = s.get_state()
    for bad, n, shape in (({**good, "noise": [0.0] * 11}, 0, "(11,)"),
                          ({**good, "history": [[0.0] * 12] * 3}, 3, "(12,)"),
                          ({**good, "history": [[0.0] * 11]}, 1, "(12,)")):
        with pytest.raises(SensorError, match=re.escape(f"sensor state does not fit this sensor (delay 2): "
                                                        f"{n} delayed samples, noise of shape {shape}")):
            s.set_state(bad)


def test_noise_alone_or_bias_alone_makes_a_sensor():
    z = np.zeros(12)
    assert sensor_for(z, z, 0, 1) is None
    assert sensor_for(np.full(12, 1e-3), z, 0, 1) is not None
    assert sensor_for(z, np.full(12, 1e-3), 0, 1) is not None
    assert sensor_for(z, z, 1, 1) is not None


def test_the_first_estimate_and_one_at_the_same_instant_hold_the_last():
    est = AccelerationEstimate(0.05)
    np.testing.assert_array_equal(est.estimate(0.1, np.ones(6)), np.zeros(6))   # nothing to difference yet
    a = est.estimate(0.2, np.full(6, 2.0))
    np.testing.assert_allclose(a, 0.1 / 0.15 * 10.0, rtol=1e-12)               # f = dt/(tau+dt), raw = 10
    np.testing.assert_array_equal(est.estimate(0.2, np.full(6, 5.0)), a)        # no time step: held
