"""Our FMUs and our SSP package in a second third-party importer, Ecos (ecospy; ssp/ecos.py): the
plant FMUs (FMI 2 and 3) alone give fmpy's outputs; Ecos's own SSP loader runs the package's
SystemStructure.ssd (native controller), its FMI 3 variant, the Python-controller variants ffpd.ssd
and ffpd_fmi3.ssd, and pd_c.ssd to our master's traces, applying the .ssv files itself; an FMU error, which Ecos itself
ignores, stops the runner with the FMU's message; and every run's process exits 0.

Every Ecos run is a subprocess: an exception inside an Ecos step aborts the process, and a crash
when the FMUs are unloaded at exit must show as such rather than take pytest down."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from plant_fmu_harness import Plant, names
from satfmu.ssp import run_case
from satfmu.ssp.author import PARAMETER_SET
from satfmu.ssp.ecos import EcosError, ecos_version, run_ecos


try:
    ecos_version()
except EcosError as _err:
    pytest.skip(str(_err), allow_module_level=True)

H = 0.01
STOP = 2.0
BASE = names("plant.base.r", 3) + names("plant.base.euler", 3)

_SCRIPT = """
import json, sys
import numpy as np
from satfmu.ssp.ecos import EcosError, run_ecos, run_ecos_fmu
a = json.loads(sys.argv[1])
try:
    if "fmu" in a:
        r = run_ecos_fmu(a["fmu"], a["record"], a["step"], a["stop"], start=a["start"], instance="plant")
    else:
        r = run_ecos(a["ssp"], a["variant"], step=a["step"], stop=a["stop"], record=a["record"],
                     parameter_set=a.get("parameter_set"))
except EcosError as err:
    print(f"EcosError: {err}", file=sys.stderr)
    sys.exit(3)
np.savez(a["out"], time=r.time, data=r.data)
# a pythonfmu controller runs in this interpreter: its slave module shows which FMU Ecos loaded
r.info["python_controllers"] = sorted(m for m in sys.modules if m.startswith("satfmu_base_controller_fmi")
                                      and not m.endswith("_pkg") and "." not in m)
with open(a["out"] + ".json", "w") as f:
    json.dump(r.info, f)
print("ecos run done", flush=True)
"""


def ecos(tmp_path, expect_error: bool = False, **args):
    """Run Ecos in a subprocess; (time, data, info), or the CompletedProcess if ``expect_error``."""
    out = str(tmp_path / f"ecos_{len(list(tmp_path.iterdir()))}.npz")
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps({**args, "out": out})],
                          capture_output=True, text=True, timeout=300)
    if expect_error:
        return proc
    done = "ecos run done" in proc.stdout
    assert proc.returncode == 0, (
        f"the Ecos process {'crashed at exit, after the run had completed' if done else 'failed'} "
        f"(exit {proc.returncode}):\n{proc.stderr[-4000:]}")
    assert done
    saved = np.load(out)
    with open(out + ".json") as f:
        return saved["time"], saved["data"], json.load(f)


# --------------------------------------------------------------------------
# the plant FMU alone
# --------------------------------------------------------------------------

START = {"thruster.F[1]": 1.2, "thruster.F[9]": 0.7, "wheel.tau[3]": 0.4, "armA.qd[2]": 0.01,
         "armA.qdd[4]": 0.003, "armB.qdd[3]": -0.002, "base.w0[1]": 0.001}
OUTPUTS = (names("base.r", 3) + names("base.euler", 3) + names("base.v", 3) + names("base.w", 3)
           + names("target.r", 3) + names("reaction.T", 3) + names("momentum.L", 3) + names("wheel.speed", 4))


@pytest.mark.parametrize("version", [2, 3])
def test_the_plant_fmu_in_ecos_gives_fmpys_outputs(plant_fmus, version, tmp_path):
    """Constant inputs and an initial base rate, applied by Ecos as a parameter set in initialisation
    mode (fmpy sets them before it), then 200 steps. The same binary gets the same calls with the same
    communication points (both add h to t), so the outputs agree to round-off; they are in fact
    bit-identical here. 1e-12 of each output's range, as for libcosim (test_plant_fmu_importers.py):
    a start value not applied changes the outputs at 1e-3 of their range or more."""
    p = Plant(plant_fmus[version], start=START)
    rows, times = [p.get(OUTPUTS)], [0.0]
    for _ in range(200):
        p.step(H)
        rows.append(p.get(OUTPUTS))
        times.append(p.time)
    p.free()
    reference = np.array(rows)
    t, data, info = ecos(tmp_path, fmu=str(plant_fmus[version]), record=OUTPUTS, step=H, stop=STOP, start=START)
    assert info["completed"] and info["ecos_warnings"] == []
    np.testing.assert_allclose(t, times, rtol=0, atol=1e-12)
    scale = np.maximum(np.abs(reference).max(axis=0), 1e-300)
    print(f"FMI {version}: largest relative difference Ecos - fmpy:", np.max(np.abs(data - reference) / scale))
    assert np.max(np.abs(data - reference) / scale) <= 1e-12
    assert np.abs(reference[-1, :3]).max() > 1e-5              # the base did move
    w = OUTPUTS.index("base.w[1]")
    assert abs(data[0, w] - START["base.w0[1]"]) < 1e-12       # the initial rate was applied


@pytest.mark.parametrize("version", [2, 3])
def test_an_fmu_error_stops_the_ecos_runner_with_the_fmus_message(plant_fmus, version, tmp_path):
    """Ecos ignores the status of doStep and would run on; the runner reads the FMU's message from
    Ecos's log and stops at the step it came from."""
    proc = ecos(tmp_path, expect_error=True, fmu=str(plant_fmus[version]), record=["base.r[1]"], step=H, stop=0.1,
                start={"dist.F0[1]": 1e300})
    assert proc.returncode == 3, proc.stderr[-3000:]
    status = "fmi2Error" if version == 2 else "Error"
    assert f"EcosError: plant reported {status} in the step from t = 0.0 s (step 1 of 10" in proc.stderr
    assert "not finite" in proc.stderr


# --------------------------------------------------------------------------
# the SSP package in Ecos's own loader
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ffpd_run(ssp):
    return run_case("ffpd", ssp=ssp, stop=STOP, progress=False)


def same_base_trace(t, data, ours):
    """Ecos's trace against our master's. Same Jacobi scheme, same FMUs, same step: they may differ
    only by round-off (~4e-16 of the deviation seen). Tolerance 1e-9 of the deviation's size, as for
    libcosim (test_master_system.py): six orders above that round-off, four below the one-step-delay
    difference between Jacobi and Gauss-Seidel (~4e-3), so another coupling would fail it."""
    np.testing.assert_allclose(t, ours.time, rtol=0, atol=1e-12)
    reference = np.column_stack([ours[n] for n in BASE])
    scale = np.max(np.abs(reference), axis=0)
    assert np.all(scale > 0)
    assert np.all(np.max(np.abs(data - reference), axis=0) <= 1e-9 * scale)


def test_ecos_runs_the_packages_system_structure_to_our_masters_base_trace(ssp, ffpd_run, tmp_path):
    """SystemStructure.ssd (FF+PD, native controller FMU) as Ecos reads it; Ecos applies both .ssv files
    (one set name for the whole configuration), and every parameter in them names a variable of its FMU
    (else it warns)."""
    t, data, info = ecos(tmp_path, ssp=str(ssp), variant="SystemStructure.ssd", step=H, stop=STOP, record=BASE)
    assert (info["parameter_set"], info["parameter_sets_not_applied"]) == (PARAMETER_SET, [])
    assert info["ecos_warnings"] == [] and info["completed"] and info["fmi_version"] == 2
    assert info["python_controllers"] == []                    # the native controller FMU
    assert "Loading FMI version 3..." not in info["ecos_output"]
    same_base_trace(t, data, ffpd_run)


def test_ecos_applies_a_changed_plant_value_with_the_controllers(ssp, tmp_path):
    """A package whose plant_nominal.ssv gives the base 2100 kg: Ecos applies it together with the
    controller's set (both carry the one name of the configuration), so its trace is our master's with
    --set plant.base.mass=2100, not the nominal one (5 % more mass moves the deviation by ~5 %)."""
    from ssp_helpers import with_parameter_value

    edited = with_parameter_value(ssp, "resources/plant_nominal.ssv", "base.mass", 2100.0, tmp_path / "m.ssp")
    t, data, info = ecos(tmp_path, ssp=str(edited), variant="SystemStructure.ssd", step=H, stop=STOP, record=BASE)
    assert info["parameter_sets_not_applied"] == [] and info["ecos_warnings"] == []
    heavy = run_case("ffpd", ssp=ssp, stop=STOP, progress=False, parameters={"plant.base.mass": 2100})
    same_base_trace(t, data, heavy)
    nominal = run_case("ffpd", ssp=ssp, stop=STOP, progress=False)
    ref = np.column_stack([nominal[n] for n in BASE])
    assert np.max(np.abs(data - ref) / np.max(np.abs(ref), axis=0)) > 1e-3


def test_ecos_applies_the_cases_parameter_set(ssp, ffpd_run, tmp_path):
    """pd_c.ssd differs from ffpd_c.ssd only by controller_pd.ssv (method = 2): Ecos's run follows our
    PD run, far from the FF+PD one, so Ecos did apply the .ssv it read."""
    pd_run = run_case("pd", ssp=ssp, stop=STOP, progress=False)
    t, data, info = ecos(tmp_path, ssp=str(ssp), variant="pd_c.ssd", step=H, stop=STOP, record=BASE)
    assert info["parameter_set"] == PARAMETER_SET and info["ecos_warnings"] == []
    same_base_trace(t, data, pd_run)
    ffpd = np.column_stack([ffpd_run[n] for n in BASE])
    assert np.max(np.abs(data - ffpd) / np.max(np.abs(ffpd), axis=0)) > 0.1


def test_ecos_runs_the_fmi3_variant_to_our_masters_fmi3_trace(ssp, tmp_path):
    ours = run_case("ffpd", fmi=3, ssp=ssp, stop=STOP, progress=False)
    t, data, info = ecos(tmp_path, ssp=str(ssp), variant="ffpd_c_fmi3.ssd", step=H, stop=STOP, record=BASE)
    assert info["fmi_version"] == 3 and info["ecos_warnings"] == [] and info["python_controllers"] == []
    assert "Loading FMI version 3..." in info["ecos_output"]     # fmi4c's word that Ecos loaded FMI 3 FMUs
    same_base_trace(t, data, ours)


@pytest.mark.parametrize("variant, fmi", [("ffpd.ssd", 2), ("ffpd_fmi3.ssd", 3)])
def test_ecos_runs_the_python_controller_variant_and_exits_cleanly(ssp, variant, fmi, tmp_path):
    """The pythonfmu controller in Ecos's process (the subprocess's own interpreter), to our master's
    trace of the same variant; the process must exit 0 after Ecos unloads the FMUs."""
    ours = run_case("ffpd", fmi=fmi, controller="python", ssp=ssp, stop=STOP, progress=False)
    t, data, info = ecos(tmp_path, ssp=str(ssp), variant=variant, step=H, stop=STOP, record=BASE)
    assert info["parameter_set"] == PARAMETER_SET and info["ecos_warnings"] == [] and info["fmi_version"] == fmi
    # Ecos loaded the pythonfmu FMU of this variant (both controllers give the same trace)
    assert [m.rsplit("_", 1)[0] for m in info["python_controllers"]] == [f"satfmu_base_controller_fmi{fmi}"]
    same_base_trace(t, data, ours)


def test_the_runner_rejects_a_parameter_set_no_binding_carries(ssp):
    """Ecos would quietly apply nothing for an unknown set name; the runner refuses before Ecos loads."""
    with pytest.raises(EcosError, match=r"no component binding carries a parameter set named 'controller_typo' "
                                        r"\(sets: Transposition\)"):
        run_ecos(ssp, "SystemStructure.ssd", step=H, stop=0.1, record=BASE, parameter_set="controller_typo")
