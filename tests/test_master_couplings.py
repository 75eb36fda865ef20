"""The master's couplings held against an exact discrete recursion computed here, on a system where
every detail changes the numbers: the order of the components under Gauss-Seidel, the one-step
delay of Jacobi, a connection's factor and offset, and connections listed out of the order of their
variables.

The system (the synthetic FMUs of ssp_helpers): a free mass A (no force, x_A = x0 + v0 t exactly),
a spring-damper S reading A's position and velocity through the connection
S.x = factor_x * A.x + offset_x, and a mass B driven by S's force through B.F = factor_F * S.F.
B integrates exactly with its force held over a step, so its trajectory is a closed recursion of
which force it was given in each step:

* Gauss-Seidel in the SSD's order A, S, B: A steps first, S is read at t_(k+1) with A's fresh state,
  B steps from t_k with F(x_A(t_(k+1))); in the reverse order B would get F(x_A(t_k)) - one step of
  A's motion (v0 h = 0.01 m, 0.16 N through the spring) - away;
* Jacobi: B steps with the force read at t_k, which S computed from A at t_(k-1) (at t_0 the
  initialisation exchange gives F(x_A(0))).
"""
from __future__ import annotations

import numpy as np
import pytest

from satfmu.ssp import Master
from satfmu.ssp.master import LOOPS
from satfmu.ssp.system import Component, Connection, SystemDescription

from ssp_helpers import synthetic_fmus

H, N = 0.01, 300
K, C, M = 8.0, 0.4, 2.0
A0 = (0.0, 1.0)          # A: x0, v0 (free motion)
B0 = (1.0, 0.0)          # B: x0, v0
FACTOR_X, OFFSET_X, FACTOR_F = 2.0, 0.3, 0.5


def _system(listed_reversed: bool) -> SystemDescription:
    f = synthetic_fmus()
    cons = [Connection("A", "x", "S", "x", FACTOR_X, OFFSET_X), Connection("A", "v", "S", "v"),
            Connection("S", "F", "B", "F", FACTOR_F)]
    if listed_reversed:                   # the same connections, listed against the variables' order
        cons = cons[::-1]
    comps = [Component("A", "A", f["mass"]), Component("S", "S", f["spring"]), Component("B", "B", f["mass"])]
    return SystemDescription("chain", comps, cons, 0.0, N * H, H)


def _expected(algorithm: str) -> np.ndarray:
    """B's position at t_0 .. t_N from the recursion of the module docstring."""
    t = H * np.arange(N + 1)
    xa, va = A0[0] + A0[1] * t, np.full(N + 1, A0[1])

    def force(j):                         # what B receives when S reads A at t_j
        return FACTOR_F * (-K * (FACTOR_X * xa[j] + OFFSET_X) - C * va[j])

    x, v = np.empty(N + 1), np.empty(N + 1)
    x[0], v[0] = B0
    for k in range(N):
        F = force(k + 1) if algorithm == "gauss-seidel" else force(max(k - 1, 0))
        a = F / M
        x[k + 1] = x[k] + v[k] * H + 0.5 * a * H * H
        v[k + 1] = v[k] + a * H
    return x


@pytest.mark.parametrize("loop", LOOPS)
@pytest.mark.parametrize("listed_reversed", [False, True])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_coupling_is_the_exact_recursion(algorithm, listed_reversed, loop):
    """B's trajectory equals the recursion to 1e-12 m (round-off of 300 steps of O(1) numbers, ~1e-14
    seen); a reversed Gauss-Seidel order, a Jacobi without its delay, an offset of the wrong sign or a
    factor not applied move it by 1e-4 m or more within the 3 s."""
    params = {"A.x0": A0[0], "A.v0": A0[1], "B.x0": B0[0], "B.v0": B0[1], "S.k": K, "S.c": C,
              "A.m": M, "B.m": M}
    with Master(_system(listed_reversed), loop=loop) as m:
        r = m.run(algorithm=algorithm, parameters=params, progress=False)
    want = _expected(algorithm)
    np.testing.assert_allclose(r["B.x"], want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["A.x"], A0[0] + A0[1] * r.time, rtol=0, atol=1e-12)


def test_the_recursions_are_far_enough_apart_to_tell_the_couplings_apart():
    """The test above can fail: the other algorithm's recursion, and this one with the offset's sign
    flipped, are more than 1e-4 m from it (the tolerance is 1e-12)."""
    global OFFSET_X
    gs, jac = _expected("gauss-seidel"), _expected("jacobi")
    assert np.max(np.abs(gs - jac)) > 1e-4
    saved, OFFSET_X = OFFSET_X, -OFFSET_X
    try:
        flipped = _expected("gauss-seidel")
    finally:
        OFFSET_X = saved
    assert np.max(np.abs(gs - flipped)) > 1e-4


@pytest.mark.parametrize("loop", LOOPS)
def test_contiguous_sources_reach_the_fmu_as_one_slice_whatever_the_listing_order(loop):
    """The master orders a component's inputs by their sources, so that inputs fed by consecutive outputs
    (S's x and v from A's x and v) are set from the output vector in place, without a gather, also when
    the SSD lists those connections the other way round. (The values are the same either way - the
    recursion test above - but the gather costs a copy per step in the hot loop.)"""
    from satfmu.ssp.master_loop import IN_CONTIGUOUS

    f = synthetic_fmus()
    cons = [Connection("A", "v", "S", "v"), Connection("A", "x", "S", "x"), Connection("S", "F", "B", "F")]
    comps = [Component("A", "A", f["mass"]), Component("S", "S", f["spring"]), Component("B", "B", f["mass"])]
    with Master(SystemDescription("listed", comps, cons, 0.0, 10 * H, H), loop=loop) as m:
        m.run(progress=False)
        modes = {s.name: s.kernel.in_mode for s in m._slots}
    assert modes["S"] == IN_CONTIGUOUS and modes["B"] == IN_CONTIGUOUS
