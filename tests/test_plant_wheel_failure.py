"""A reaction wheel that fails in the plant FMU (wheel.fail_time[k], wheel.ok[k]; FMI 2 and 3):
the failed wheel's speed is the closed form of a torque that stops at the fail time wherever that
falls among the RK4 substeps, the total momentum keeps the failed wheel's spin, wheel.ok is 0 at a
communication point exactly when t >= fail_time, Model Exchange gets the fail time as a time event,
the default never fails, non-finite fail times are refused, and FMU states carry the failure."""
from __future__ import annotations

import math

import numpy as np
import pytest

from plant_fmu_harness import FMICallException, Plant, names
from satfmu.fmu_src.plant_fmu.variables import WHEEL_NEVER
from satfmu.plant import load_parameters
from test_plant_fmu_cosim import QD, QDD, Q, JointMotion

PARAMS = load_parameters()
J = np.array([w.inertia for w in PARAMS.wheels])
EPS = np.finfo(float).eps
OK, SPEED, TAU_APPLIED = names("wheel.ok", 4), names("wheel.speed", 4), names("wheel.tau_applied", 4)
QUIET = {"dist.builtin": False}          # no thrust is commanded either: only internal torques act


def run(p: Plant, h: float, steps: int, out: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(times, outputs) at the start and after every step of h."""
    times, rows = [p.time], [p.get(out)]
    for _ in range(steps):
        p.step(h)
        times.append(p.time)
        rows.append(p.get(out))
    return np.array(times), np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("solver_h, fail", [
    (1e-3, 0.0234567),        # inside the 24th substep of 1 ms
    (0.7e-3, 0.0234567),      # inside another substep, at another place in it
    (1e-3, 0.0009999),        # inside the first substep
    (1e-3, 0.04),             # on a communication point (no split)
])
def test_failed_wheel_speed_is_the_closed_form(plant_fmus, version, solver_h, fail):
    """Constant commanded torque tau on wheel 2 from t = 0, fail time T: J dOmega/dt = tau in this plant
    (relative to the base, whatever the base does), so Omega_2(t) = tau min(t, T) / J. With the substep
    split at T, each RK4 piece adds dt tau / J: the only error is round-off, at most a few ulp of Omega per
    piece (bound 4 n eps Omega for n pieces so far). A substep not split at T would give or withhold the
    torque over part of a substep, an error of up to tau h / J = 2e-3 rad/s, 1e10 times the bound. Wheel 1,
    commanded but working, follows tau_1 t / J the same way; after T wheel 2's speed is constant exactly."""
    tau = np.array([0.3, 0.5, 0.0, 0.0])
    start = {**QUIET, "solver.h": solver_h, "wheel.fail_time[2]": fail,
             **dict(zip(names("wheel.tau", 4), tau))}
    H, steps = 0.01, 8
    p = Plant(plant_fmus[version], start=start)
    t, out = run(p, H, steps, SPEED + TAU_APPLIED + OK)
    p.free()
    speed, applied, ok = out[:, :4], out[:, 4:8], out[:, 8:]
    pieces = np.arange(steps + 1) * math.ceil(H / solver_h - 1e-9) + (t > fail)   # RK4 steps up to t
    for k, horizon in ((1, np.minimum(t, fail)), (0, t)):
        want = tau[k] * horizon / J[k]
        assert np.all(np.abs(speed[:, k] - want) <= 4 * pieces * EPS * np.abs(want)), (k, speed[:, k] - want)
    after = t >= fail
    assert after.sum() >= 4 and (~after).sum() >= 1
    assert np.all(speed[after, 1] == speed[after][0, 1])        # spins on freely: no torque at all
    np.testing.assert_array_equal(applied[:, 1], np.where(after, 0.0, tau[1]))
    np.testing.assert_array_equal(applied[:, 0], tau[0])
    np.testing.assert_array_equal(ok[:, 1], np.where(after, 0.0, 1.0))
    np.testing.assert_array_equal(ok[:, [0, 2, 3]], 1.0)


def test_momentum_is_conserved_across_failures(plant_fmus):
    """Thrusters and disturbance off, spinning wheels driven by internal torques, both arms moving, two
    wheels failing at times inside substeps: the total momentum (plant outputs, wheels' spin included)
    stays constant to 1e-8 of the momentum the base exchanges, the bound of the 60 s conservation test
    (test_plant_fmu_cosim.py), here over 3 s. A failed wheel whose spin left the total would move L by
    J Omega = 15 N.m.s, 1e7 times the bound; and the failed wheels' speeds are constant from their fail
    times on while the others keep changing."""
    fail = {"wheel.fail_time[1]": 0.73456, "wheel.fail_time[3]": 1.23456}
    start = {**QUIET, **fail, "wheel.speed0[1]": 60.0, "wheel.speed0[2]": -40.0, "wheel.speed0[3]": 50.0,
             "wheel.speed0[4]": 30.0, "wheel.tau[1]": 0.3, "wheel.tau[2]": -0.2, "wheel.tau[3]": 0.1,
             "wheel.tau[4]": 0.4}
    p = Plant(plant_fmus[2], start=start)
    out = names("momentum.P", 3) + names("momentum.L", 3) + names("base.v", 3) + names("base.w", 3) + SPEED
    motion, h = JointMotion(), 0.01
    times, rows = [], []
    for n in range(300):
        times.append(p.time)
        rows.append(p.get(out))
        p.set(dict(zip(Q + QD + QDD, motion.inputs(n * h))))
        p.step(h)
        motion.advance(h)
    times.append(p.time)
    rows.append(p.get(out))
    p.free()
    t, rec = np.array(times), np.array(rows)
    P, L, v, w, speed = rec[:, :3], rec[:, 3:6], rec[:, 6:9], rec[:, 9:12], rec[:, 12:]
    P_scale = PARAMS.base.mass * np.abs(v).max()
    L_scale = max(np.linalg.norm(L[0]), np.linalg.eigvalsh(PARAMS.base.inertia)[-1] * np.abs(w).max())
    assert P_scale > 0.1 and L_scale > 10.0
    assert np.abs(P - P[0]).max() < 1e-8 * P_scale
    assert np.abs(L - L[0]).max() < 1e-8 * L_scale
    for k, name in ((0, "wheel.fail_time[1]"), (2, "wheel.fail_time[3]")):
        after = t >= fail[name]
        assert np.all(speed[after, k] == speed[after][0, k])
        assert np.abs(np.diff(speed[~after, k])).min() > 0        # it was accelerating until then
    assert np.abs(np.diff(speed[:, 1])).min() > 0 and np.abs(np.diff(speed[:, 3])).min() > 0


@pytest.mark.parametrize("version", [2, 3])
def test_wheel_ok_at_communication_points(plant_fmus, version):
    """wheel.ok[k] = 0 exactly when t >= wheel.fail_time[k] at every communication point, the fail time
    on a communication point (wheel 1), inside a step (wheel 2), before the start (wheel 3: failed from
    the start, no torque at t = 0 either) or never (wheel 4); wheel.tau_applied[k] is 0 exactly there."""
    H, steps = 0.01, 10
    on_point = sum([H] * 5)                     # the time the harness gives the 6th communication point
    fail = [on_point, 0.0234567, -1.0, WHEEL_NEVER]
    start = {**QUIET, **dict(zip(names("wheel.fail_time", 4), fail)),
             **dict(zip(names("wheel.tau", 4), [0.1, 0.2, 0.3, 0.4]))}
    p = Plant(plant_fmus[version], start=start)
    t, out = run(p, H, steps, OK + TAU_APPLIED)
    p.free()
    failed = t[:, None] >= np.array(fail)[None, :]
    np.testing.assert_array_equal(out[:, :4], np.where(failed, 0.0, 1.0))
    np.testing.assert_array_equal(out[:, 4:], np.where(failed, 0.0, [0.1, 0.2, 0.3, 0.4]))
    assert failed[5:, 0].all() and not failed[:5, 0].any()
    assert failed[:, 2].all() and not failed[:, 3].any()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_gets_the_fail_time_as_a_time_event(plant_fmus, version):
    """The event iteration reports the next fail time; up to it the derivatives are those of the working
    wheel (left limit, also at the event time in continuous-time mode), from the event on the failed one's;
    after the last failure the next event is the default fail time of the others (never, 1e300 s)."""
    T = 0.3
    start = {**QUIET, "wheel.fail_time[2]": T, "wheel.tau[2]": 0.5}
    p = Plant(plant_fmus[version], "ME", start=start)
    assert p.next_event == T
    assert p.get(["wheel.ok[2]"])[0] == 1.0
    i = 13 + 1                                    # wheel.speed[2] in the state vector
    p.set_time(T)
    assert p.derivatives()[i] == 0.5 / J[1] and p.get(["wheel.ok[2]"])[0] == 1.0
    p.fmu.enterEventMode()
    assert p.update_discrete_states() == WHEEL_NEVER
    assert p.derivatives()[i] == 0.0
    np.testing.assert_array_equal(p.get(OK + ["wheel.tau_applied[2]"]), [1.0, 0.0, 1.0, 1.0, 0.0])
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_default_never_fails_over_the_mission(plant_fmus, version):
    """Every fail time starts at 1e300 s (the modelDescription and the binary), and over the mission's
    length (60 s) every wheel works and gets the torque commanded (the sign alternates, so the speeds
    stay far from their limits)."""
    p = Plant(plant_fmus[version], start=QUIET)
    assert [float(p.vars[n].start) for n in names("wheel.fail_time", 4)] == [WHEEL_NEVER] * 4
    assert list(p.get(names("wheel.fail_time", 4))) == [WHEEL_NEVER] * 4
    H = 0.5
    tau = np.array([0.2, -0.3, 0.4, -0.1])
    for n in range(round(PARAMS.mission.tf / H)):
        p.set(dict(zip(names("wheel.tau", 4), tau * (-1) ** n)))
        p.step(H)
        np.testing.assert_array_equal(p.get(OK + TAU_APPLIED), np.r_[[1.0] * 4, tau * (-1) ** n])
    assert p.time == pytest.approx(PARAMS.mission.tf)
    p.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("value, text", [(math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf")])
def test_non_finite_fail_time_is_refused(plant_fmus, version, value, text):
    """NaN and +-inf are refused with a message naming the variable (never is 1e300, failed from the start
    any time up to the start time); the value is not stored, and a fail time is fixed once initialized."""
    p = Plant(plant_fmus[version], initialize=False)
    with pytest.raises(FMICallException) as info:
        p.set({"wheel.fail_time[2]": value})
    assert info.value.status == 3
    assert f'parameter "wheel.fail_time[2]" = {text} is not a finite number' in p.last_message
    p.initialize()
    assert p.get(["wheel.fail_time[2]"])[0] == WHEEL_NEVER
    with pytest.raises(FMICallException):
        p.set({"wheel.fail_time[2]": 1.0})
    assert 'parameter "wheel.fail_time[2]" (variability fixed) cannot be set in state StepMode' in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_state_from_before_the_failure_repeats_it(plant_fmus, version):
    """An FMU state got before the fail time, set again after the failure, gives the same run bit for bit
    (the failure follows from time and parameters; wheel.ok is part of the state)."""
    start = {**QUIET, "wheel.fail_time[4]": 0.0555, "wheel.tau[4]": 0.7, "wheel.tau[1]": -0.2}
    p = Plant(plant_fmus[version], start=start)
    run(p, 0.01, 3, OK)
    state, t0 = p.get_state(), p.time
    first = run(p, 0.01, 6, OK + SPEED + TAU_APPLIED)[1]
    assert first[-1, 3] == 0.0 and first[0, 3] == 1.0
    p.set_state(state)
    p.time = t0
    np.testing.assert_array_equal(run(p, 0.01, 6, OK + SPEED + TAU_APPLIED)[1], first)
    p.free_state(state)
    p.free()
