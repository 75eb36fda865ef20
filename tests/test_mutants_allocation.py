"""The allocator's layout checks, written against the mutants mutmut left alive (bench/mutation.md).

The parameter sets here are built with ``dataclasses.replace`` from the reference set, which skips
``load_parameters``' checks, so that the allocator's own checks are the ones exercised.
"""
import dataclasses
import re

import numpy as np
import pytest

from satfmu.controller.allocation import AllocationError, Allocator


def with_direction(params, index, direction):
    """The parameter set with thruster ``index`` (0-based) pushing along ``direction``."""
    thrusters = list(params.thrusters)
    thrusters[index] = dataclasses.replace(thrusters[index], direction=np.asarray(direction, dtype=float))
    return dataclasses.replace(params, thrusters=tuple(thrusters))


def test_the_default_is_no_failed_wheel(params):
    alloc = Allocator(params)
    assert alloc.failed_wheel == 0
    assert alloc.working.tolist() == [0, 1, 2]


def test_a_pair_given_minus_thruster_first_allocates_as_plus_first(params):
    a, b = params.thruster_pairs["x"]
    swapped = dataclasses.replace(params, thruster_pairs={**params.thruster_pairs, "x": (b, a)})
    ref, alloc = Allocator(params), Allocator(swapped)
    assert alloc.pair_plus.tolist() == ref.pair_plus.tolist()
    assert alloc.pair_minus.tolist() == ref.pair_minus.tolist()
    thrust, wheel_tau, t_ref, w_ref = np.empty(12), np.empty(4), np.empty(12), np.empty(4)
    for F0 in (np.array([2.0, -1.0, 0.5]), np.array([-2.0, 1.0, -0.5])):
        T0 = np.array([0.3, -0.2, 0.1])
        alloc.allocate(F0, T0, thrust, wheel_tau)
        ref.allocate(F0, T0, t_ref, w_ref)
        assert np.array_equal(thrust, t_ref) and np.array_equal(wheel_tau, w_ref)
        assert (thrust >= 0.0).all()


@pytest.mark.parametrize("which", [0, 1])
@pytest.mark.parametrize("tilt", [1e-10, 0.6])
def test_a_pair_thruster_off_its_axis_is_refused_with_the_pair_named(params, which, tilt):
    # 1e-10 passes np.allclose's default atol (1e-8) but not the allocator's 1e-12; 0.6 fails any
    # tolerance below 1; either thruster of the pair, the other one left exact
    a, b = params.thruster_pairs["x"]
    i = (a, b)[which] - 1
    d = params.thrusters[i].direction
    tilted = np.array([d[0], tilt, 0.0]) / np.hypot(d[0], tilt)
    with pytest.raises(AllocationError, match=re.escape(f"thruster_pairs.x = ({a}, {b}): the pair must push "
                                                        "along +x0 and -x0, got directions")):
        Allocator(with_direction(params, i, tilted))


def test_a_pair_pushing_the_same_way_is_refused(params):
    a, b = params.thruster_pairs["y"]
    same = with_direction(params, b - 1, params.thrusters[a - 1].direction)
    with pytest.raises(AllocationError, match=re.escape(f"thruster_pairs.y = ({a}, {b})")):
        Allocator(same)


def test_three_wheels_are_refused_with_the_count(params):
    three = dataclasses.replace(params, wheels=params.wheels[:3])
    with pytest.raises(AllocationError, match=re.escape("wheels: expected 4 reaction wheels "
                                                        "(3 on the axes + 1 backup), got 3")):
        Allocator(three)


def test_a_backup_wheel_on_a_working_axis_is_refused_when_it_must_replace_another(params):
    wheels = list(params.wheels)
    wheels[3] = dataclasses.replace(wheels[3], axis=wheels[0].axis)   # backup parallel to wheel 1
    singular = dataclasses.replace(params, wheels=tuple(wheels))
    Allocator(singular, 1)   # wheel 1 failed: axes of wheels 2, 3 and the backup (= wheel 1's) span 3-D
    with pytest.raises(AllocationError, match=re.escape("wheel.failed = 2: the working wheels' axes "
                                                        "do not span 3-D")):
        Allocator(singular, 2)
