"""sat_outputs (the plant FMU's output call) against the three separate core calls.

sat_outputs shares the joint trig, the Arm-b segment constants and one
velocity-level recursion that sums the mass and first moment alongside the
momentum, but each result is computed with the same operations in the same
order as its own call (sat_target_pose, sat_momentum, sat_center_of_mass), so
the test is bit for bit, not a tolerance. The same holds for the centre of mass,
which sums only mass and first moment: it equals the first moment of the full
composite inertia (sat_composite_inertia) bit for bit.
"""
import ctypes

import numpy as np
import pytest

from satfmu.plant import load_parameters
from satfmu.plant.cdynamics import CoreModel
from satfmu.plant.rotations import euler_xyz_to_matrix

from test_core import _general_params


@pytest.fixture(scope="module", params=["reference", "general"])
def core(request):
    return CoreModel(load_parameters() if request.param == "reference" else _general_params())


def _states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield dict(r=rng.uniform(-5, 5, 3), R=euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3)),
                   v=rng.uniform(-0.5, 0.5, 3), w=rng.uniform(-0.2, 0.2, 3),
                   q=rng.uniform(-np.pi, np.pi, 17), qd=rng.uniform(-1, 1, 17), hw=rng.uniform(-30, 30, 3))


def _same(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_outputs_are_the_three_calls_bit_for_bit(core):
    for s in _states(200, 11):
        pose, P, L, com = core.outputs(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        ref_pose = core.target_pose(s["r"], s["R"], s["q"])
        P_ref, L_ref = core.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        com_ref = core.center_of_mass(s["r"], s["R"], s["q"])
        assert _same(pose.p, ref_pose.p) and _same(pose.R, ref_pose.R)
        assert _same(P, P_ref) and _same(L, L_ref)
        assert _same(com, com_ref)


def test_outputs_with_null_rates_and_wheels_are_the_three_calls(core):
    """qd = NULL (joints at rest) and h_wheels = NULL (zero), as in sat_momentum."""
    lib, d = core._lib, ctypes.c_double
    for s in _states(20, 12):
        core._set_pose(s["r"], s["R"])
        core._set_twist(s["v"], s["w"])
        core._q[:] = s["q"]
        for qd_null, hw_null in ((True, False), (False, True), (True, True)):
            core._qd[:] = s["qd"]
            core._hw[:] = s["hw"]
            pqd = None if qd_null else core._pqd
            phw = None if hw_null else core._phw
            out = [(d * n)() for n in (3, 9, 3, 3, 3)]
            ref = [(d * n)() for n in (3, 9, 3, 3, 3)]
            lib.sat_outputs(core._m, core._d, core._b, core._pq, pqd, phw, *map(ctypes.addressof, out))
            lib.sat_target_pose(core._m, core._d, core._b, core._pq, ctypes.addressof(ref[0]),
                                ctypes.addressof(ref[1]))
            lib.sat_momentum(core._m, core._d, core._b, core._pq, pqd, phw, ctypes.addressof(ref[2]),
                             ctypes.addressof(ref[3]))
            lib.sat_center_of_mass(core._m, core._d, core._b, core._pq, ctypes.addressof(ref[4]))
            for a, b in zip(out, ref):
                assert bytes(a) == bytes(b)


def test_center_of_mass_is_the_first_moment_of_the_composite_inertia(core):
    """sat_center_of_mass sums only mass and first moment; they are the bits of sat_composite_inertia's."""
    for s in _states(50, 13):
        H = core.composite_inertia(s["R"], s["q"])
        h = np.array([H[5, 1], H[3, 2], H[4, 0]])      # lower-left block [h]
        com = core.center_of_mass(s["r"], s["R"], s["q"])
        assert _same(com, s["r"] + h / H[0, 0])


def test_outputs_leave_no_state_behind(core):
    """Nothing is cached between calls: a change of any input changes the result as a fresh call does."""
    s0 = next(_states(1, 14))
    base = core.outputs(s0["r"], s0["R"], s0["v"], s0["w"], s0["q"], s0["qd"], s0["hw"])
    for key in ("r", "R", "v", "w", "q", "qd", "hw"):
        s = dict(s0)
        s[key] = s0[key] * (1 + 1e-6) + 1e-9
        got = core.outputs(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        pose = core.target_pose(s["r"], s["R"], s["q"])
        P, L = core.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        com = core.center_of_mass(s["r"], s["R"], s["q"])
        assert _same(got[0].p, pose.p) and _same(got[0].R, pose.R)
        assert _same(got[1], P) and _same(got[2], L) and _same(got[3], com)
        assert not (_same(got[1], base[1]) and _same(got[2], base[2]))   # the change reached the momentum
