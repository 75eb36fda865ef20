"""Thruster and reaction-wheel allocation (paper Eq. 23-29, docs/reference-model.md §7)."""
import itertools

import numpy as np
import pytest

from satfmu.controller.allocation import AllocationError, Allocator


def actuator_wrench(params, thrust, wheel_tau):
    """Body-frame wrench the actuators exert on the base, summed straight from the layout:
    each thruster pushes f_i u_i at r_i; wheel k exerts -wheel.tau[k] a_k (docs/reference-model.md §7.2)."""
    F = np.zeros(3)
    T = np.zeros(3)
    for f, th in zip(thrust, params.thrusters):
        F += f * th.direction
        T += np.cross(th.position, f * th.direction)
    for tau, wheel in zip(wheel_tau, params.wheels):
        T -= tau * wheel.axis
    return F, T


def wrenches():
    rng = np.random.default_rng(4)
    # every sign pattern of the force (both thrusters of each pair get used), plus zeros and random
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        yield np.array(signs) * rng.uniform(0.01, 5.0, 3), rng.normal(0.0, 2.0, 3)
    yield np.zeros(3), np.zeros(3)
    yield np.array([0.0, -0.3, 0.0]), np.array([0.0, 0.0, 1.7])
    for _ in range(20):
        yield rng.normal(0.0, 1.0, 3), rng.normal(0.0, 1.0, 3)


@pytest.mark.parametrize("failed", [0, 1, 2, 3])
def test_actuators_reproduce_the_commanded_wrench(params, failed):
    alloc = Allocator(params, failed)
    thrust, wheel_tau = np.empty(12), np.empty(4)
    for F0, T0 in wrenches():
        tau_thr = alloc.allocate(F0, T0, thrust, wheel_tau)
        F, T = actuator_wrench(params, thrust, wheel_tau)
        scale = 1.0 + np.max(np.abs(np.concatenate([F0, T0])))
        np.testing.assert_allclose(F, F0, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(T, T0, rtol=0, atol=1e-12 * scale)
        assert np.all(thrust >= 0.0)
        # only the firing pairs 1&4, 5&8, 9&12, and one thruster per pair
        idle = [i for i in range(12) if i not in (0, 3, 4, 7, 8, 11)]
        assert not thrust[idle].any()
        for a, b in ((0, 3), (4, 7), (8, 11)):
            assert thrust[a] == 0.0 or thrust[b] == 0.0
        # Eq. 26 with this layout: +0.6 |F0x| about y0, +0.6 |F0y| about z0, +0.6 |F0z| about x0
        np.testing.assert_allclose(tau_thr, 0.6 * np.abs(F0[[2, 0, 1]]), rtol=0, atol=1e-15)
        if failed:
            assert wheel_tau[failed - 1] == 0.0
        else:
            assert wheel_tau[3] == 0.0            # the oblique backup wheel stays off


def test_nominal_wheel_torques_are_minus_the_demand(params):
    """Eq. 29: with wheels 1-3 on the base axes, wheel.tau[k] = -tau_RW,k, tau_RW = T0 - tau_thr (Eq. 27)."""
    alloc = Allocator(params, 0)
    thrust, wheel_tau = np.empty(12), np.empty(4)
    F0, T0 = np.array([0.3, -0.4, 0.2]), np.array([0.25, 0.8, -1.7])
    tau_thr = alloc.allocate(F0, T0, thrust, wheel_tau)
    np.testing.assert_allclose(wheel_tau[:3], -(T0 - tau_thr), rtol=0, atol=1e-15)
    assert thrust[0] == 0.3 and thrust[7] == 0.4 and thrust[8] == 0.2


def test_bad_failed_wheel_is_rejected(params):
    for bad in (-1, 4, 1.5, True):
        with pytest.raises(AllocationError, match="wheel.failed"):
            Allocator(params, bad)


@pytest.mark.parametrize("impl", ["python", "c"])
@pytest.mark.parametrize("euler", [(0.5, -0.4, 0.7), (-0.9, 0.3, -1.2)])
def test_the_actuators_exert_the_commanded_inertial_wrench_at_a_large_attitude(params, impl, euler):
    """The controller turns its inertial command [F_c; T_c] into the base frame (R^T) before allocating:
    at a base attitude of tens of degrees the actuators' body wrench, turned back by R, is the command
    to 1e-12 of its size (the allocation is exact, the test above). A frame change with R instead of
    R^T misses it by |R - R^T| ~ 1 of the command, where the mission's small attitudes hide it."""
    from satfmu.controller.base_controller import BaseController
    from satfmu.controller.ccontroller import NativeController
    from satfmu.controller.settings import ControllerSettings
    from satfmu.plant.rotations import euler_xyz_to_matrix

    settings = ControllerSettings.from_parameters(params, method=2)          # PD: the command is -G x
    ctl = (BaseController if impl == "python" else NativeController)(settings, params)
    ctl.initialize()
    r = np.asarray(settings.base_desired_position, dtype=float) + [0.01, -0.02, 0.015]
    out = ctl.step(0.0, r, np.array(euler), np.array([0.001, 0.0, -0.002]), np.array([0.0, 0.01, -0.02]))
    F, T = actuator_wrench(params, out.thrust, out.wheel_tau)
    R = euler_xyz_to_matrix(np.array(euler))
    scale = np.max(np.abs(out.cmd))
    assert scale > 1e-3
    np.testing.assert_allclose(R @ F, out.cmd[:3], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(R @ T, out.cmd[3:], rtol=0, atol=1e-12 * scale)
