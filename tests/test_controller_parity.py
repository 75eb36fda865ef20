"""The two controller FMUs are interchangeable: the native C FMU (BaseControllerC*.fmu) and the
pythonfmu FMU (BaseController*.fmu) run the same C numerics, so over the whole 60 s mission of every
study case, with measurement noise, bias and delay on, every recorded signal of the co-simulation
(plant and controller outputs) must agree, for FMI 2 and FMI 3.

Tolerance: 1e-12 relative to each signal's largest magnitude. Both FMUs call the same compiled
functions with the same inputs, so the runs are expected to be identical bit for bit; 1e-12 leaves
room only for a last-digit difference in how a parameter reaches each FMU (the .ssv is shared), and
is eight orders of magnitude below any change of the law, the plan or the noise stream (a different
noise draw moves the base by ~1e-5 m against ~1e-4 m of deviation)."""
from __future__ import annotations

import numpy as np
import pytest

from satfmu.ssp import Master, load_case
from satfmu.ssp.cases import STUDY_CASES


pytestmark = pytest.mark.slow

#: measurement noise, bias and delay of a realistic sensor (the Monte Carlo campaign's defaults)
SENSOR = {
    **{f"controller.sensor.r_std[{i}]": 2e-5 for i in (1, 2, 3)},
    **{f"controller.sensor.euler_std[{i}]": 2e-5 for i in (1, 2, 3)},
    **{f"controller.sensor.v_std[{i}]": 2e-6 for i in (1, 2, 3)},
    **{f"controller.sensor.w_std[{i}]": 2e-6 for i in (1, 2, 3)},
    "controller.sensor.r_bias[2]": 5e-6, "controller.sensor.euler_bias[3]": -4e-6,
    "controller.sensor.delay": 2, "controller.sensor.seed": 20261216,
}


def _runs(ssp, fmi: int, controller: str) -> dict:
    out = {}
    with Master(load_case("ffpd", fmi=fmi, ssp=ssp, controller=controller)) as m:
        for case in STUDY_CASES:
            parameters = {**{f"controller.{k}": v for k, (_, v) in case.controller_values().items()},
                          **{f"plant.{k}": v for k, (_, v) in case.plant_values().items()}, **SENSOR}
            out[case.name] = m.run(parameters=parameters, progress=False)
    return out


@pytest.mark.parametrize("fmi", [2, 3])
def test_native_and_python_controller_fmus_give_the_same_mission(ssp, fmi):
    native, python = _runs(ssp, fmi, "c"), _runs(ssp, fmi, "python")
    for name, a in native.items():
        b = python[name]
        assert a.completed and b.completed and a.columns == b.columns, name
        assert a.time[-1] == pytest.approx(60.0) and np.array_equal(a.time, b.time), name
        scale = np.maximum(np.max(np.abs(b.data), axis=0), 1e-300)
        worst = np.max(np.abs(a.data - b.data), axis=0) / scale
        j = int(np.argmax(worst))
        assert worst[j] <= 1e-12, f"{name}, FMI {fmi}: {a.columns[j]} differs by {worst[j]:.3g} (relative)"
    # the sensor really is on: 20 um of position noise times Kp_p = 3380 N/m is ~0.07 N of thrust
    with Master(load_case("ffpd", fmi=fmi, ssp=ssp, controller="c")) as m:
        clean = m.run(stop_time=5.0, progress=False)
    noisy = native["ffpd"].vector("controller.thruster.F", 12)[:len(clean)]
    assert np.max(np.abs(noisy - clean.vector("controller.thruster.F", 12))) > 0.01
