"""The plant FMU's outputs reuse the last evaluation of the dynamics (model.c, `evaluation`): every
Float64 variable, read after every doStep, after sets at the same time, after FMU state set and
restore, serialization and reset, is bit for bit what a build that always evaluates again reads
(the same sources compiled with PLANT_NO_EVAL_REUSE, through the same build functions); Co-Simulation
with every solver.method, FMI 2 and 3, and Model Exchange."""
from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from plant_fmu_harness import Plant, names
from satfmu.fmu_src.fmu_build import build_c_fmu
from satfmu.fmu_src.plant_fmu import build as plant_build
from satfmu.fmu_src.plant_fmu import generate
from satfmu.plant import load_parameters

PARAMS = load_parameters()
Q = names("armA.q", 7) + names("armB.q", 10)
QD = names("armA.qd", 7) + names("armB.qd", 10)
QDD = names("armA.qdd", 7) + names("armB.qdd", 10)
THRUST, TAU, DIST = names("thruster.F", 12), names("wheel.tau", 4), names("dist.F", 3) + names("dist.T", 3)
INPUTS = THRUST + TAU + Q + QD + QDD + DIST
Q0 = np.concatenate([PARAMS.mission.arm_a_initial, PARAMS.mission.arm_b_initial])
H = 0.01
# wheel 2 fails inside a communication step, wheel 3 on a communication point
START = {"wheel.fail_time[2]": 0.437, "wheel.fail_time[3]": 0.7, "wheel.speed0[1]": 30.0}


@pytest.fixture(scope="module")
def reference_fmus(tmp_path_factory):
    """The plant FMUs that evaluate the dynamics at every get: {2: path, 3: path}."""
    out = tmp_path_factory.mktemp("no_reuse")
    salt = plant_build.source_salt()
    fmus = {}
    for v in (2, 3):
        sources = plant_build.plant_sources(PARAMS, v, salt)
        sources.preamble.append("#define PLANT_NO_EVAL_REUSE")
        describe = partial(generate.model_description, PARAMS, v, salt=salt)
        fmus[v], _ = build_c_fmu(out / plant_build.FMU_NAMES[v], model_identifier=plant_build.MODEL_NAME,
                                 fmi_version=v, model_description=describe, sources=sources, force=True)
    return fmus


def all_reals(p: Plant) -> list[str]:
    return [n for n, v in p.vars.items() if v.type in ("Real", "Float64")]


def same(a: Plant, b: Plant, reals: list[str], where: str):
    """Every Float64 variable of a and b, bit for bit."""
    x, y = a.get(reals), b.get(reals)
    bad = np.flatnonzero(x.view(np.uint64) != y.view(np.uint64))
    assert bad.size == 0, f"{where}: " + ", ".join(f"{reals[i]} {x[i]!r} != {y[i]!r}" for i in bad[:8])


def inputs(rng, t: float, q, qd) -> dict:
    """Changing inputs: thrusts (some below 0 or above Fmax: clamped), wheel torques, joint motion,
    disturbance."""
    qdd = 0.05 * np.sin(0.7 * t + np.arange(17)) + 0.01 * rng.standard_normal(17)
    values = np.concatenate([rng.uniform(-2.0, 30.0, 12), rng.uniform(-0.3, 0.3, 4), q, qd, qdd,
                             rng.uniform(-0.01, 0.01, 6)])
    return dict(zip(INPUTS, values)), qdd


class Pair:
    """The reuse build and the reference build side by side, driven with the same calls."""

    def __init__(self, fmus, reference_fmus, version, method, interface="CS"):
        start = {**START, "solver.method": method}
        self.a = Plant(fmus[version], interface, name="reuse", start=start)
        self.b = Plant(reference_fmus[version], interface, name="reference", start=start)
        self.reals = all_reals(self.a)
        self.q, self.qd = Q0.copy(), np.zeros(17)

    def both(self, f):
        return f(self.a), f(self.b)

    def same(self, where):
        same(self.a, self.b, self.reals, where)

    def run(self, rng, n: int, label: str):
        """n communication steps as the master does them (set the inputs, doStep, get everything); now and
        then a get before the step (after the set, at the same time and state) and an input set again at
        the new time followed by a get."""
        for k in range(n):
            t = self.a.time
            values, qdd = inputs(rng, t, self.q, self.qd)
            self.both(lambda p: p.set(values))
            if k % 7 == 3:
                self.same(f"{label} step {k}: get after the set, before the step")
            self.both(lambda p: p.step(H))
            self.same(f"{label} step {k}: after the step to t = {self.a.time:.3f}")
            self.q = self.q + self.qd * H + 0.5 * qdd * H * H
            self.qd = self.qd + qdd * H
            if k % 5 == 2:
                self.both(lambda p: p.set({"thruster.F[3]": 7.5 + k, "wheel.tau[1]": -0.1}))
                self.same(f"{label} step {k}: inputs set after the step")

    def free(self):
        self.both(lambda p: p.free())


@pytest.mark.parametrize("method", [0, 1, 2, 3])
@pytest.mark.parametrize("version", [2, 3])
def test_cosimulation_outputs_bit_identical_to_reevaluation(plant_fmus, reference_fmus, version, method):
    """A mission segment over both wheel failures with changing inputs, then FMU state restored (at once
    and after a different continuation), a serialized state in a fresh instance, and a reset."""
    rng = np.random.default_rng(100 * version + method)
    pair = Pair(plant_fmus, reference_fmus, version, method)
    pair.same("after initialization")
    pair.run(rng, 40, "segment 1")
    state = pair.both(lambda p: p.get_state())
    saved = pair.a.time, pair.q.copy(), pair.qd.copy()
    pair.run(rng, 45, "segment 2")                       # past both failures
    pair.a.set_state(state[0])
    pair.b.set_state(state[1])
    pair.a.time = pair.b.time = saved[0]
    pair.same("FMU state set")
    pair.q, pair.qd = saved[1].copy(), saved[2].copy()
    pair.run(rng, 40, "after the restore")

    data = pair.both(lambda p: p.serialize(p.get_state()))
    fresh = Pair(plant_fmus, reference_fmus, version, method)
    restored = (fresh.a.deserialize(data[0]), fresh.b.deserialize(data[1]))
    fresh.a.set_state(restored[0])
    fresh.b.set_state(restored[1])
    fresh.a.time = fresh.b.time = pair.a.time
    fresh.q, fresh.qd = pair.q.copy(), pair.qd.copy()
    fresh.same("deserialized state in a fresh instance")
    fresh.run(rng, 10, "fresh instance")

    for p in (pair.a, pair.b):
        p.fmu.reset()
        if not p.fmi3:
            p.fmu.setupExperiment(startTime=0.0)
        p.time = 0.0
        p.set({**START, "solver.method": method})
        p.initialize()
    pair.q, pair.qd = Q0.copy(), np.zeros(17)
    pair.same("after reset and initialization")
    pair.run(rng, 15, "after reset")
    for p, s in zip((pair.a, pair.b), state):
        p.free_state(s)
    for p, s in zip((fresh.a, fresh.b), restored):
        p.free_state(s)
    pair.free()
    fresh.free()


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_unchanged(plant_fmus, reference_fmus, version):
    """Model Exchange driven by the importer: derivatives and every Float64 variable bit for bit, whether
    the derivatives or the variables are read first, with the time set again to itself or moved on with
    the same states, inputs set between reads, and the events of the wheel failures."""
    rng = np.random.default_rng(7 + version)
    pair = Pair(plant_fmus, reference_fmus, version, 2, interface="ME")
    h = 2e-3
    x = pair.a.states()
    for k in range(400):
        t = k * h
        if pair.a.next_event is not None and t >= pair.a.next_event:
            for p in (pair.a, pair.b):
                p.fmu.enterEventMode()
                p.next_event = p.update_discrete_states()
                p.fmu.enterContinuousTimeMode()
            pair.same(f"ME event at t = {t}")
        pair.both(lambda p: p.set_time(t))
        pair.both(lambda p: p.set_states(x))
        if k % 3 == 0:
            values, _ = inputs(rng, t, Q0, np.zeros(17))
            pair.both(lambda p: p.set(values))
        if k % 2:
            dx, dy = pair.both(lambda p: p.derivatives())
            pair.same(f"ME step {k}: variables after the derivatives")
        else:
            pair.same(f"ME step {k}: variables first")
            dx, dy = pair.both(lambda p: p.derivatives())
        np.testing.assert_array_equal(dx.view(np.uint64), dy.view(np.uint64))
        if k % 4 == 1:
            pair.both(lambda p: p.set_time(t))
            pair.same(f"ME step {k}: time set again")
            pair.both(lambda p: p.set({"thruster.F[1]": 3.0 + k}))
            dx2, dy2 = pair.both(lambda p: p.derivatives())
            np.testing.assert_array_equal(dx2.view(np.uint64), dy2.view(np.uint64))
            pair.same(f"ME step {k}: after a set at the same point")
            pair.both(lambda p: p.set_time(t + 0.5 * h))      # a new time, the same states
            pair.same(f"ME step {k}: time moved on, states unchanged")
            dx2, dy2 = pair.both(lambda p: p.derivatives())
            np.testing.assert_array_equal(dx2.view(np.uint64), dy2.view(np.uint64))
        x = x + h * dx
    np.testing.assert_array_equal(pair.a.get(["wheel.ok[2]", "wheel.ok[3]"]), [0.0, 0.0])   # both failed
    pair.free()
