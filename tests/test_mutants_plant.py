"""The plant FMU's actuator limits at both ends, against the C mutants of bench/mutants.py (bench/mutation.md)."""
import numpy as np

from plant_fmu_harness import Plant, names
from satfmu.plant import load_parameters

PARAMS = load_parameters()


def test_wheel_torques_are_clipped_to_their_limit_on_both_sides(plant_fmus):
    tmax = np.array([w.max_torque for w in PARAMS.wheels])
    p = Plant(plant_fmus[2], "ME")
    tau = np.array([2.0, -2.0, 0.5, -0.5]) * tmax       # beyond the limit up and down, within it
    p.set(dict(zip(names("wheel.tau", 4), tau)))
    np.testing.assert_array_equal(p.get(names("wheel.tau_applied", 4)), np.clip(tau, -tmax, tmax))
    p.free()


def test_thrusts_are_clipped_to_zero_and_their_limit(plant_fmus):
    fmax = np.array([t.max_thrust for t in PARAMS.thrusters])
    f = np.tile([1.5, -1.0, 0.5], 4)[:12] * fmax     # beyond Fmax, negative, within
    p = Plant(plant_fmus[2], "ME")
    p.set(dict(zip(names("thruster.F", 12), f)))
    np.testing.assert_array_equal(p.get(names("thruster.F_applied", 12)), np.clip(f, 0.0, fmax))
    p.free()
