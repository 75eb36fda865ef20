"""Co-Simulation of the CombinedSystem plant FMU: conservation laws over the
60 s mission length, FMU state (get/set, serialization), independent instances."""
from __future__ import annotations

import numpy as np
import pytest

from plant_fmu_harness import Plant, names
from satfmu.plant import build_model, load_parameters
from satfmu.plant.newton_euler import center_of_mass, momentum
from satfmu.plant.rotations import quat_to_matrix

PARAMS = load_parameters()
MODEL = build_model(PARAMS)
Q = names("armA.q", 7) + names("armB.q", 10)
QD = names("armA.qd", 7) + names("armB.qd", 10)
QDD = names("armA.qdd", 7) + names("armB.qdd", 10)
Q0 = np.concatenate([PARAMS.mission.arm_a_initial, PARAMS.mission.arm_b_initial])

# smooth joint motion of both arms: q = q0 + a (1 - cos w t), a few degrees, periods of seconds
AMPLITUDE = np.radians(np.r_[3, 4, 2, 5, 3, 4, 2, [2.0] * 10])
OMEGA = 2 * np.pi / np.r_[6, 7, 8, 9, 10, 11, 12, 5, 5.5, 6, 6.5, 7, 7.5, 8, 8.5, 9, 9.5]


class JointMotion:
    """The joint inputs step by step: qdd sampled from the smooth motion at each step's start, q and qd
    continued exactly as the plant extrapolates them (q + qd h + qdd h^2/2, qd + qdd h), so the joint
    motion is continuously differentiable and no impulse enters at the step boundaries."""

    def __init__(self):
        self.q, self.qd = Q0.copy(), np.zeros(17)

    def inputs(self, t: float) -> np.ndarray:
        self.qdd = AMPLITUDE * OMEGA ** 2 * np.cos(OMEGA * t)
        return np.concatenate([self.q, self.qd, self.qdd])

    def advance(self, h: float):
        self.q = self.q + self.qd * h + 0.5 * self.qdd * h * h
        self.qd = self.qd + self.qdd * h


def test_momentum_conserved_and_com_fixed_over_60_s(plant_fmus):
    """Zero thrust and disturbance, internal wheel torques on spinning wheels, 60 s of arm motion at
    h = 10 ms, solver.h = 1 ms: total momentum stays constant (drift < 1e-8 of the momentum the base
    exchanges with the arms and wheels) and the system CoM does not move (< 1e-8 of the base's travel)."""
    start = {"dist.builtin": False, "wheel.speed0[1]": 60.0, "wheel.speed0[2]": -40.0, "wheel.speed0[3]": 50.0,
             "wheel.tau[1]": 0.3, "wheel.tau[2]": -0.2, "wheel.tau[3]": 0.1}
    p = Plant(plant_fmus[2], start=start)
    fmu = p.fmu
    vr_in = p.vr(Q + QD + QDD)
    out = (names("momentum.P", 3) + names("momentum.L", 3) + names("system.com", 3) + names("base.r", 3)
           + names("base.v", 3) + names("base.w", 3))
    vr_out = p.vr(out)
    motion = JointMotion()
    h, n_steps = 0.01, 6000
    rec = []
    for n in range(n_steps):
        if n % 10 == 0:
            rec.append(fmu.getReal(vr_out))
        fmu.setReal(vr_in, list(motion.inputs(n * h)))
        fmu.doStep(n * h, h)
        motion.advance(h)
    rec.append(fmu.getReal(vr_out))
    rec = np.array(rec)
    P, L, com, r, v, w = (rec[:, 3 * k:3 * k + 3] for k in range(6))

    m_b = PARAMS.base.mass
    J_max = np.linalg.eigvalsh(PARAMS.base.inertia)[-1]
    P_scale = m_b * np.abs(v).max()                       # linear momentum the base trades with the arms
    L_scale = max(np.linalg.norm(L[0]), J_max * np.abs(w).max())
    assert P_scale > 1.0 and L_scale > 10.0               # the exchange is real, not a system at rest
    assert np.abs(P - P[0]).max() < 1e-8 * P_scale
    assert np.abs(L - L[0]).max() < 1e-8 * L_scale
    travel = np.abs(r - r[0]).max()
    assert travel > 1e-2                                  # the base moves centimetres ...
    assert np.abs(com - com[0]).max() < 1e-8 * travel     # ... the system CoM does not

    # the outputs are the physics of the numpy reference at the final state
    x = p.get(names("base.r", 3) + names("base.quat", 4) + names("base.v", 3) + names("base.w", 3)
              + names("wheel.speed", 4))
    R = quat_to_matrix(x[3:7])
    hw = sum(wh.inertia * x[13 + k] * wh.axis for k, wh in enumerate(PARAMS.wheels))
    P_ref, L_ref = momentum(MODEL, x[:3], R, x[7:10], x[10:13], motion.q, motion.qd, hw)
    np.testing.assert_allclose(P[-1], P_ref, rtol=0, atol=1e-9 * P_scale)
    np.testing.assert_allclose(L[-1], L_ref, rtol=0, atol=1e-9 * L_scale)
    np.testing.assert_allclose(com[-1], center_of_mass(MODEL, x[:3], R, motion.q), rtol=0, atol=1e-12)
    p.free()


OUTPUTS = (names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
           + names("target.r", 3) + names("target.euler", 3) + names("reaction.F", 3) + names("reaction.T", 3)
           + names("momentum.P", 3) + names("momentum.L", 3) + names("wheel.speed", 4))


def drive(p: Plant, seconds: float, h: float = 0.01) -> np.ndarray:
    """Steps with time-varying inputs (thrust, wheel torque, joint accelerations); returns the outputs."""
    rows = []
    for _ in range(round(seconds / h)):
        t = p.time
        p.set({"thruster.F[1]": 1.0 + np.sin(t), "wheel.tau[3]": 0.5 * np.cos(2 * t),
               "armA.qdd[2]": 0.01 * np.sin(0.7 * t), "armB.qdd[5]": -0.02 * np.cos(0.3 * t)})
        p.step(h)
        rows.append(p.get(OUTPUTS))
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_state_get_set_and_serialize_are_bit_identical(plant_fmus, version):
    p = Plant(plant_fmus[version])
    drive(p, 1.0)
    t1 = p.time
    state = p.get_state()
    first = drive(p, 1.0)
    p.set_state(state)
    p.time = t1
    again = drive(p, 1.0)
    np.testing.assert_array_equal(first, again)

    blob = p.serialize(state)
    q = Plant(plant_fmus[version], name="restored")
    restored = q.deserialize(blob)
    q.set_state(restored)
    q.time = t1
    np.testing.assert_array_equal(drive(q, 1.0), first)
    for inst, s in ((p, state), (q, restored)):
        inst.free_state(s)
        inst.free()


def test_serialized_state_of_another_build_is_rejected(plant_fmus):
    p = Plant(plant_fmus[2])
    blob = bytearray(p.serialize(p.get_state()))
    blob[20] ^= 0xFF                       # inside the header's build token
    from plant_fmu_harness import FMICallException
    with pytest.raises(FMICallException):
        p.deserialize(bytes(blob))
    assert "not a state of this FMU build" in p.last_message
    p.free()


@pytest.mark.parametrize("version", [2, 3])
def test_instances_with_different_parameters_are_independent(plant_fmus, version):
    """Two instances stepped in turn in one process give exactly what each gives alone."""
    heavy = {"base.mass": 2500.0, "base.inertia.zz": 1500.0, "thruster.F[1]": 2.0}
    light = {"dist.builtin": False, "wheel.tau[2]": 1.0, "armA.qd[1]": 0.01}

    def alone(start):
        p = Plant(plant_fmus[version], start=start)
        out = drive(p, 0.5)
        p.free()
        return out

    a, b = Plant(plant_fmus[version], "CS", "a", heavy), Plant(plant_fmus[version], "CS", "b", light)
    rows_a, rows_b = [], []
    for _ in range(5):
        rows_a.append(drive(a, 0.1))
        rows_b.append(drive(b, 0.1))
    together_a, together_b = np.vstack(rows_a), np.vstack(rows_b)
    np.testing.assert_array_equal(together_a, alone(heavy))
    np.testing.assert_array_equal(together_b, alone(light))
    assert np.abs(together_a - together_b).max() > 1e-3   # and the two runs really differ
    a.free()
    b.free()
