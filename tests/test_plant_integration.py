"""Co-Simulation integration of the plant FMU (solver.method, solver.rtol, solver.atol): the
error-controlled methods against a tight reference on smooth arm motion and on the same motion 20x
faster, the order of the fixed-step RK4, the 1e-9 goal on the 60 s FF+PD mission at the default, FMU
state and reset carrying the step-size controller, Model Exchange untouched, parameter checks.
Timings are in bench/bench_work_precision.py, never here."""
from __future__ import annotations

import math

import numpy as np
import pytest

from plant_fmu_harness import FMICallException, Plant, names
from satfmu.fmu_src.plant_fmu.variables import (SOLVER_ATOL_DEFAULT, SOLVER_BS32, SOLVER_DP54,
                                                SOLVER_METHOD_DEFAULT, SOLVER_RK4, SOLVER_RK43,
                                                SOLVER_RTOL_DEFAULT)
from test_plant_fmu_cosim import AMPLITUDE, OMEGA, Q0, QD, QDD, Q

H = 0.01
POSE = names("base.r", 3) + names("base.quat", 4)
COUNTERS = ["solver.steps", "solver.rejected", "solver.evaluations"]
RK4_REF = {"solver.method": SOLVER_RK4, "solver.h": 1e-4}


class Motion:
    """The smooth joint motion of test_plant_fmu_cosim (periods 5-12 s), `speed` times faster: qdd sampled
    at each step's start, q and qd continued as the plant extrapolates them."""

    def __init__(self, speed: float = 1.0):
        self.omega = OMEGA * speed
        self.q, self.qd = Q0.copy(), np.zeros(17)

    def inputs(self, t: float) -> dict:
        self.qdd = AMPLITUDE * self.omega ** 2 * np.cos(self.omega * t)
        return dict(zip(Q + QD + QDD, np.concatenate([self.q, self.qd, self.qdd])))

    def advance(self, h: float):
        self.q, self.qd = self.q + self.qd * h + 0.5 * self.qdd * h * h, self.qd + self.qdd * h


def run(fmu, solver: dict, seconds: float, speed: float = 1.0, counters: bool = False):
    """Base position and quaternion after every 10 ms step of the arm motion (thrusters off); with
    ``counters``, also the integrator's counters at the end (steps, rejected, evaluations)."""
    p = Plant(fmu, start={"dist.builtin": False, **solver})
    motion, rows = Motion(speed), []
    for n in range(round(seconds / H)):
        p.set(motion.inputs(n * H))
        p.step(H)
        motion.advance(H)
        rows.append(p.get(POSE))
    done = p.get(COUNTERS) if counters else None
    p.free()
    return (np.array(rows), done) if counters else np.array(rows)


def tolerance_bound(x: np.ndarray, steps: float, rtol: float, atol: float) -> np.ndarray:
    """What n accepted steps may add up to if every local error is within the error test
    (atol nominal + rtol |x|, nominal 1 for base.r in m and for base.quat): n times that scale. A bound of
    the global error while the error does not grow between steps (a free-floating body over a few seconds)."""
    return steps * (atol + rtol * np.abs(x).max(axis=0))


@pytest.mark.parametrize("method", [SOLVER_BS32, SOLVER_RK43, SOLVER_DP54])
@pytest.mark.parametrize("seconds, speed", [(10.0, 1.0), (3.0, 20.0)], ids=["mission motion", "20x faster"])
def test_adaptive_error_within_its_tolerance(plant_fmus, method, seconds, speed):
    """At rtol = atol = 1e-8 every method's base pose stays within the sum of its accepted steps' error
    scales of the RK4 run at 0.1 ms (itself 1e-13 from the exact solution on this motion: the fourth-order
    error at 1 ms is below 1e-14, so 0.1 ms is 1e4 times smaller still); and it is not trivially so: the
    faster motion makes Bogacki-Shampine take more than one step per communication step."""
    tol = 1e-8
    ref = run(plant_fmus[2], RK4_REF, seconds, speed)
    rows, (steps, rejected, evaluations) = run(plant_fmus[2], {"solver.method": method, "solver.rtol": tol,
                                                               "solver.atol": tol}, seconds, speed, counters=True)
    err = np.abs(rows - ref).max(axis=0)
    assert np.all(err <= tolerance_bound(ref, steps, tol, tol)), err
    assert steps >= round(seconds / H)                         # never across a communication point
    if method == SOLVER_BS32 and speed > 1:
        assert steps > 1.5 * round(seconds / H)


def test_fast_motion_within_1e7_relative_at_the_default(plant_fmus):
    """The arm motion 20x faster (accelerations 400x): at the default integration the base pose is within
    1e-7 of its excursion from the RK4 run at 0.1 ms (the goal of issue 12; measured: ~1e-11)."""
    ref = run(plant_fmus[2], RK4_REF, 3.0, 20.0)
    x = run(plant_fmus[2], {}, 3.0, 20.0)
    excursion = np.abs(ref - ref[0]).max(axis=0)
    assert excursion[:3].min() > 1e-6 and excursion[3:].max() > 1e-4   # the base does move
    assert np.abs(x - ref).max() <= 1e-7 * excursion.max()
    for k in range(7):
        assert np.abs(x[:, k] - ref[:, k]).max() <= 1e-7 * excursion[k], k


def test_fixed_step_rk4_converges_with_order_4(plant_fmus):
    """Fixed-step RK4 (solver.method 0) halving solver.h: the error against a 32x finer run falls 16x, the
    observed order log2(e(h) / e(h/2)) is 4 within 0.2 (the asymptotic range: the errors, 1e-6 .. 1e-9,
    are far above round-off; at 8 substeps the order is still 4.2). One communication step of 0.4 s with
    the joint accelerations of a motion 10x faster than the mission's held over it."""
    T = 0.4

    def final(n):
        p = Plant(plant_fmus[2], start={"dist.builtin": False, "solver.method": SOLVER_RK4, "solver.h": T / n,
                                        "base.w0[1]": 0.02, "base.v0[2]": 0.01})
        p.set(Motion(10.0).inputs(0.0))
        p.step(T)
        x = p.get(POSE)
        p.free()
        return x

    ref = final(2048)
    errs = [np.abs(final(n) - ref).max() for n in (16, 32, 64)]
    assert errs[-1] > 1e-10
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    assert all(abs(o - 4.0) < 0.2 for o in orders), (errs, orders)


@pytest.mark.parametrize("method, order", [(SOLVER_BS32, 3), (SOLVER_RK43, 4), (SOLVER_DP54, 5)])
def test_each_error_controlled_method_propagates_with_its_order(plant_fmus, method, order):
    """Each tableau's propagated solution has its order: with tolerances so loose (0.5) that every step is
    accepted at the largest size, each communication step of T/n is one step of the method, so halving it
    divides the error against a fine RK4 run (h = T/4096: ~3e-16 from the exact answer) by 2^order
    (observed at 16, 32, 64 steps: 3.03, 2.98 / 4.04, 4.01 / 4.89, 4.93; errors 5e-6 .. 5e-12). The error control cannot hide a wrong stage here, as it can at the default
    tolerances (a stage built from the wrong slope still meets 1e-10 with smaller steps)."""
    T = 0.4

    def final(n, solver):
        p = Plant(plant_fmus[2], start={"dist.builtin": False, **solver, "base.w0[1]": 0.02, "base.v0[2]": 0.01})
        p.set(Motion(10.0).inputs(0.0))              # once: the plant extrapolates the joints from t = 0
        for _ in range(n):
            p.step(T / n)
        x = p.get(POSE)
        p.free()
        return x

    ref = final(1, {"solver.method": SOLVER_RK4, "solver.h": T / 4096})
    loose = {"solver.method": method, "solver.rtol": 0.5, "solver.atol": 0.5}
    errs = [np.abs(final(n, loose) - ref).max() for n in (16, 32, 64)]
    assert errs[-1] > 1e-12
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    assert all(abs(o - order) < 0.3 for o in orders), (errs, orders)


def test_default_meets_the_1e9_goal_on_the_mission(plant_fmus):
    """The 60 s FF+PD mission (native controller, Jacobi, 10 ms): base position within 1e-9 m and attitude
    within 1e-9 rad of the tight reference (Dormand-Prince at rtol = atol = 1e-13, which is 5e-16 from the
    RK4 run at 0.1 ms: bench/bench_work_precision.py) at every communication point."""
    from satfmu.ssp import run_case

    from ssp_helpers import transposition_package

    ssp = transposition_package(plant_fmus)      # the session's FMUs, not whatever build/ holds
    default = run_case("ffpd", ssp=ssp, progress=False)
    tight = run_case("ffpd", ssp=ssp, progress=False, parameters={"plant.solver.method": SOLVER_DP54,
                                                                  "plant.solver.rtol": 1e-13, "plant.solver.atol": 1e-13})
    r, e = names("plant.base.r", 3), names("plant.base.euler", 3)
    assert len(default.time) == 6001
    assert max(np.abs(default[n] - tight[n]).max() for n in r) <= 1e-9
    assert max(np.abs(default[n] - tight[n]).max() for n in e) <= 1e-9
    assert max(np.abs(tight[n]).max() for n in e) > 1e-4      # the base does rotate (0.056 deg)


@pytest.mark.parametrize("version", [2, 3])
def test_step_size_carried_across_fmu_state_and_reset(plant_fmus, version):
    """Bogacki-Shampine at 1e-10 on the 20x faster motion changes its step size from one communication
    step to the next; an FMU state got in between, set again (and serialized into another instance), gives
    the same continuation bit for bit, the counters included. A reset starts the controller afresh:
    the run after it equals a new instance's."""
    start = {"dist.builtin": False, "solver.method": SOLVER_BS32, "solver.rtol": 1e-10, "solver.atol": 1e-10}
    out = POSE + COUNTERS

    def drive(p, motion, n0, n):
        rows = []
        for k in range(n0, n0 + n):
            p.set(motion.inputs(k * H))
            p.step(H)
            motion.advance(H)
            rows.append(p.get(out))
        return np.array(rows)

    p = Plant(plant_fmus[version], start=start)
    motion = Motion(20.0)
    first = drive(p, motion, 0, 30)
    state, t1, saved = p.get_state(), p.time, (motion.q.copy(), motion.qd.copy())
    cont = drive(p, motion, 30, 30)
    steps = np.diff(np.r_[first[-1, 7], cont[:, 7]])
    assert len(set(steps)) > 1                                 # the step size does change
    p.set_state(state)
    p.time = t1
    motion.q, motion.qd = (a.copy() for a in saved)
    np.testing.assert_array_equal(drive(p, motion, 30, 30), cont)

    q = Plant(plant_fmus[version], name="restored", start=start)
    restored = q.deserialize(p.serialize(state))
    q.set_state(restored)
    q.time = t1
    motion.q, motion.qd = (a.copy() for a in saved)
    np.testing.assert_array_equal(drive(q, motion, 30, 30), cont)

    p.fmu.reset()
    if not p.fmi3:
        p.fmu.setupExperiment(startTime=0.0)
    p.time = 0.0
    p.set(start)
    p.initialize()
    np.testing.assert_array_equal(drive(p, Motion(20.0), 0, 30), first)
    for inst, s in ((p, state), (q, restored)):
        inst.free_state(s)
        inst.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_does_not_depend_on_the_solver(plant_fmus, version):
    """Model Exchange: the importer integrates; the derivatives and outputs are the same bits whatever
    solver.method says, and the Co-Simulation counters stay 0."""
    start = {"base.w0[3]": 0.01, "armA.qd[2]": 0.02, "armA.qdd[4]": 0.01, "thruster.F[5]": 1.0}
    got = []
    for method in (SOLVER_RK4, SOLVER_METHOD_DEFAULT, SOLVER_DP54):
        p = Plant(plant_fmus[version], "ME", start={**start, "solver.method": method})
        p.set_time(0.3)
        got.append(np.r_[p.derivatives(), p.get(names("reaction.T", 3) + COUNTERS)])
        p.free()
    np.testing.assert_array_equal(got[0], got[1])
    np.testing.assert_array_equal(got[0], got[2])
    assert np.all(got[0][-3:] == 0.0)


def test_defaults_in_the_model_description(plant_fmus):
    p = Plant(plant_fmus[2], initialize=False)
    assert p.vars["solver.method"].type == "Integer" and p.vars["solver.method"].variability == "fixed"
    assert int(p.vars["solver.method"].start) == SOLVER_METHOD_DEFAULT == SOLVER_RK43
    assert float(p.vars["solver.rtol"].start) == SOLVER_RTOL_DEFAULT
    assert float(p.vars["solver.atol"].start) == SOLVER_ATOL_DEFAULT
    p.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value, text", [
    ("solver.method", 4, "solver.method = 4: must be 0 (RK4, fixed substeps of solver.h)"),
    ("solver.method", -1, "solver.method = -1: must be 0"),
    ("solver.rtol", 0.0, "solver.rtol = 0: must be >= 1e-14 (the states' round-off) and < 1"),
    ("solver.rtol", 1e-15, "solver.rtol = 1e-15: must be >= 1e-14"),
    ("solver.rtol", 1.0, "solver.rtol = 1: must be >= 1e-14"),
    ("solver.atol", -1e-9, "solver.atol = -1e-09: must be > 0"),
])
def test_invalid_solver_parameter_fails_initialization(plant_fmus, version, name, value, text):
    p = Plant(plant_fmus[version], start={name: value}, initialize=False)
    with pytest.raises(FMICallException):
        p.initialize()
    assert text in p.last_message, p.last_message
    p.free()
