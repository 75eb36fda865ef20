"""The plant FMU in third-party hands: libcosim (via libcosimpy, parsing with
the FMI Library) gives fmpy's outputs; valgrind finds no leak or invalid
access in a plain C importer; fmpy rebuilds the binary from the FMU's sources."""
from __future__ import annotations

import numpy as np
import pytest

from importer_checks import libcosim_run, rebuilt_from_sources, relative_differences, valgrind_c_host
from plant_fmu_harness import Plant, cs_rows, names

START = {"thruster.F[1]": 1.2, "thruster.F[9]": 0.7, "wheel.tau[3]": 0.4, "armA.qd[2]": 0.01,
         "armA.qdd[4]": 0.003, "armB.qdd[3]": -0.002, "base.w0[1]": 0.001}
#: wheel 3 (driven) fails inside a solver substep, wheel 1 (idle) on a communication point
FAILURE = {**START, "wheel.tau[1]": -0.3, "wheel.fail_time[3]": 0.7345678, "wheel.fail_time[1]": 1.5}
OUTPUTS = (names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
           + names("target.r", 3) + names("reaction.T", 3) + names("momentum.L", 3) + names("wheel.speed", 4)
           + names("wheel.ok", 4) + names("wheel.tau_applied", 4))
H = 0.01
STEPS = 200


@pytest.mark.parametrize("start", [START, FAILURE], ids=["nominal", "wheel failures"])
def test_libcosim_runs_the_fmi2_fmu_like_fmpy(plant_fmus, start):
    libcosim = libcosim_run(plant_fmus[2], "plant", start, OUTPUTS, STEPS, H)
    reference = cs_rows(plant_fmus[2], start, OUTPUTS, STEPS, H)
    worst = relative_differences(libcosim, reference).max()
    print("largest relative difference libcosim - fmpy:", worst)
    assert worst <= 1e-12
    assert np.abs(reference[-1, :3]).max() > 1e-5          # the base did move
    ok = reference[:, [OUTPUTS.index(n) for n in names("wheel.ok", 4)]]
    t = H * np.arange(1, STEPS + 1)
    fail = np.array([start.get(f"wheel.fail_time[{k}]", np.inf) for k in range(1, 5)])
    # the failures happened (where t >= fail_time within round-off of the accumulated time) in both importers
    assert np.array_equal(ok == 0.0, t[:, None] >= fail - 1e-12)
    np.testing.assert_array_equal(libcosim[:, -8:], reference[:, -8:])


def test_valgrind_finds_no_leak_or_invalid_access(plant_fmus, tmp_path):
    p = Plant(plant_fmus[2], initialize=False)
    vr = {n: str(p.vars[n].valueReference)
          for n in ("thruster.F[1]", "armA.qdd[1]", "base.r[1]", "solver.h", "wheel.fail_time[1]")}
    n_states = p.md.numberOfContinuousStates
    p.free()
    stderr = valgrind_c_host("plant_fmu_driver.c", plant_fmus[2], tmp_path,
                             [vr["thruster.F[1]"], vr["armA.qdd[1]"], vr["base.r[1]"], vr["solver.h"], "1000",
                              vr["wheel.fail_time[1]"], str(n_states)], timeout=300)
    # the driver's one deliberate NaN input was rejected with a message naming it
    assert 'input "thruster.F[1]" = nan is not a finite number' in stderr


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_rebuilds_the_binary_from_the_sources(plant_fmus, version, tmp_path):
    unzipped = rebuilt_from_sources(plant_fmus[version], tmp_path, "CombinedSystem")
    rebuilt = cs_rows(unzipped, START, OUTPUTS, 50, H)
    original = cs_rows(plant_fmus[version], START, OUTPUTS, 50, H)
    assert relative_differences(rebuilt, original).max() <= 1e-12
