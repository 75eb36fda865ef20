"""The master on the study's own package (plant + controller FMUs): a short run works and its metrics
are sound, Jacobi and Gauss-Seidel agree to O(h), FMI 2 and FMI 3 FMUs give the same run, libcosim
runs the same package to the same trace, an FMU error stops the run with a partial CSV, and the
run/validate commands work. Short stop times keep this file quick; the 60 s mission is the
benchmark's and the paper study's."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from satfmu.plant import load_parameters
from satfmu.ssp import Master, MasterError, load_case, read_csv, run_case

from reference_data import load_snapshot

METRIC_KEYS = ("base_pos_absmax_mm", "base_pos_extreme_mm", "base_att_absmax_deg", "base_att_extreme_deg",
               "target_pos_absmax_mm", "target_pos_extreme_mm", "target_att_absmax_deg", "target_att_extreme_deg",
               "peak_thrust_N", "peak_thrust_cmd_N", "thrust_saturation_share", "peak_wheel_torque_Nm",
               "peak_wheel_torque_cmd_Nm", "wheel_saturation_share", "thruster_impulse_Ns", "warnings",
               "wall_time_s", "step_s", "master", "fmi_version")


@pytest.fixture(scope="module")
def ffpd_run(ssp):
    return run_case("ffpd", ssp=ssp, stop=2.0, progress=False)


def test_a_short_ffpd_run_completes_with_sound_metrics(ffpd_run):
    r = ffpd_run
    assert r.completed and len(r) == 201 and np.all(np.isfinite(r.data))
    m = r.metrics()
    for key in METRIC_KEYS:
        assert key in m, key
    assert (m["master"], m["fmi_version"], m["step_s"]) == ("jacobi", 2, 0.01)
    # the base starts at the desired pose; FF+PD keeps it within the whole mission's maxima
    # (docs/reference-model.md §9.5: <= 0.06 mm, 0.06 deg; Table 4, tests/data/table4_snapshot.json: 0.052 mm,
    # 0.056 deg), and the first 2 s (measured 0.026 mm, 0.0048 deg) are already a measurable part of them
    mission = load_snapshot("table4")[0]["ffpd"]
    assert np.all(r.vector("plant.base.r")[0] == 0.0)
    assert 0.005 < max(map(abs, m["base_pos_extreme_mm"])) < max(map(abs, mission["base_pos_extreme_mm"]))
    assert 0.001 < max(map(abs, m["base_att_extreme_deg"])) < max(map(abs, mission["base_att_extreme_deg"]))
    # thrusters push only and stay far below their 5 N; wheels below their 4 N m
    assert 0 < m["peak_thrust_N"] < 5.0 and 0 < m["peak_wheel_torque_Nm"] < 4.0
    F = np.column_stack([r[f"controller.thruster.F[{i}]"] for i in range(1, 13)])
    assert F.min() >= 0.0
    # the impulse of the applied thrust, held over each step and recorded at its end
    applied = np.column_stack([r[f"plant.thruster.F_applied[{i}]"] for i in range(1, 13)])
    assert m["thruster_impulse_Ns"] == pytest.approx(np.sum(applied[1:].sum(axis=1) * np.diff(r.time)), rel=1e-12)


def test_target_error_compares_plant_and_plan_at_the_same_instant(ffpd_run):
    """The controller's planned target pose read after the step from t_k holds the plan at t_k
    (CONTROLLER_OUTPUT_LAG = 1 row). Under Jacobi the plant gets the outputs read at t_k, the plan of
    t_(k-1), and extrapolates them over the step: its joints at t_j follow the plan of t_(j-1) (of t_1
    at row 1, after the plan of t_0 it got in initialisation, and of t_0 at row 0). The metric must
    pair the plant's target with that plan (tests/test_target_error.py covers Gauss-Seidel)."""
    from satfmu.controller.base_controller import ControllerSettings
    from satfmu.controller.planning import target_trajectory

    r = ffpd_run
    assert r.info["master"] == "jacobi"
    mission = ControllerSettings.from_parameters(load_parameters()).mission()
    plan = np.array([target_trajectory(mission, t)[0] for t in r.time])
    des = np.column_stack([r.vector("controller.target_des.r"), r.vector("controller.target_des.euler")])
    # equal to round-off (the FMU gets its mission from the .ssv, 16 significant digits); one row
    # off, the plan moves by up to v h ~ 4e-6 m over these 2 s
    np.testing.assert_allclose(des[1:], plan[:-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(des[0], plan[0], rtol=0, atol=1e-12)
    assert np.max(np.abs(des[1:, :3] - plan[1:, :3])) > 1e-6
    followed = np.concatenate([[0, 1], np.arange(1, len(r) - 1)])   # index of the plan instant per row
    err = (r.vector("plant.target.r") - plan[followed, :3]) * 1e3
    expected = [err[np.argmax(np.abs(err[:, i])), i] for i in range(3)]
    np.testing.assert_allclose(r.metrics()["target_pos_extreme_mm"], expected, rtol=0, atol=1e-9)
    # the former pairing (the plan of t_j) differs from this by v h: the check above can tell them apart
    former = (r.vector("plant.target.r") - plan[:, :3]) * 1e3
    assert np.max(np.abs(former - err)) > 1e-3


def test_jacobi_and_gauss_seidel_agree_to_first_order_in_h(ssp):
    """Gauss-Seidel feeds the plant the controller's command computed at t_k, Jacobi the one from
    t_(k-1): the runs differ by one step of delay, so their difference is O(h) and halves with h."""
    diffs = []
    with Master(load_case("ffpd", ssp=ssp)) as m:
        for h in (0.02, 0.01):
            j = m.run(stop_time=4.0, step=h, algorithm="jacobi", progress=False)
            g = m.run(stop_time=4.0, step=h, algorithm="gauss-seidel", progress=False)
            diffs.append(np.max(np.abs(j.vector("plant.base.r") - g.vector("plant.base.r"))))
            scale = np.max(np.abs(j.vector("plant.base.r")))
    assert diffs[1] < 0.02 * scale                     # small beside the deviation itself
    assert 0.4 < diffs[1] / diffs[0] < 0.6


def test_fmi2_and_fmi3_fmus_give_the_same_run(ssp, ffpd_run):
    r3 = run_case("ffpd", fmi=3, ssp=ssp, stop=2.0, progress=False)
    assert r3.metrics()["fmi_version"] == 3 and r3.columns == ffpd_run.columns
    # the same C core and controller code behind both interfaces: identical to round-off
    np.testing.assert_allclose(r3.data, ffpd_run.data, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_c_and_the_python_loop_give_the_same_run_bit_for_bit(ssp, fmi):
    """The hot loop in C (master_loop.c) and in Python call the same FMU functions with the same
    values in the same order: every recorded output of 1 s of the mission is the same double, with
    Jacobi and Gauss-Seidel, FMI 2 and 3, the native and the Python controller FMU."""
    for controller in ("c", "python"):
        system = load_case("ffpd_comp", fmi=fmi, ssp=ssp, controller=controller)
        runs = {}
        for loop in ("c", "python"):
            with Master(system, loop=loop) as m:
                runs[loop] = [m.run(stop_time=1.0, algorithm=a, progress=False) for a in ("jacobi", "gauss-seidel")]
        for a, b in zip(runs["c"], runs["python"]):
            assert a.columns == b.columns and np.array_equal(a.time, b.time)
            assert np.array_equal(a.data, b.data), (controller, fmi)


_LIBCOSIM_SCRIPT = """
import sys, numpy as np
from satfmu.ssp.libcosim import run_libcosim
r = run_libcosim(sys.argv[1], sys.argv[4], step=0.01, stop=float(sys.argv[2]), record=sys.argv[5:])
np.savez(sys.argv[3], time=r.time, data=r.data)
"""


def _libcosim(ssp, variant: str, stop: float, names: list, tmp_path):
    out = tmp_path / "libcosim.npz"
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM_SCRIPT, str(ssp), str(stop), str(out), variant, *names],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"libcosim failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}"
    return np.load(out)


def test_libcosim_runs_the_same_package_to_the_same_base_trace(ssp, ffpd_run, tmp_path):
    """libcosim (its own SSD parser, FMI Library, fixed-step Jacobi) applies the .ssv bindings and the
    connections itself. Same scheme, same FMUs, same step: the traces may differ only by round-off.
    Tolerance 1e-9 of the deviation's size: six orders above the round-off seen (~1e-14), four below
    the one-step-delay difference between Jacobi and Gauss-Seidel (~4e-3), so a different coupling
    would fail it. Run in a subprocess: libcosim aborts the process on a fatal FMU error."""
    names = [f"plant.base.r[{i}]" for i in (1, 2, 3)] + [f"plant.base.euler[{i}]" for i in (1, 2, 3)]
    lc = _libcosim(ssp, "SystemStructure.ssd", 2.0, names, tmp_path)
    np.testing.assert_allclose(lc["time"], ffpd_run.time, rtol=0, atol=1e-12)
    ours = np.column_stack([ffpd_run[n] for n in names])
    scale = np.max(np.abs(ours), axis=0)
    assert np.all(np.max(np.abs(lc["data"] - ours), axis=0) <= 1e-9 * scale)


@pytest.mark.parametrize("case, stop", [("ffpd_wheelfail", 21.0), ("ffpd_comp", 2.0)])
def test_libcosim_runs_the_wheel_failure_and_compensated_variants_as_we_do(ssp, tmp_path, case, stop):
    """The native controller's variants as libcosim reads them: the wheel failure (the plant's own
    parameter set, wheel.ok connected to the controller: wheel 1 off and the backup wheel 4 on from
    20 s) and compensated tracking (the target on its plan) give our master's traces: base and target
    to the tolerance of the test above; the wheel torques to 1e-7 of their size, since compensated
    tracking takes qdd as second differences of IK solutions over h^2 = 1e-4 s^2, which turns the
    round-off of the inputs into ~1e-8 of the feedforward (measured 7e-9)."""
    names = [f"plant.base.r[{i}]" for i in (1, 2, 3)] + [f"plant.base.euler[{i}]" for i in (1, 2, 3)] \
        + [f"plant.wheel.tau_applied[{k}]" for k in (1, 4)] + [f"plant.target.r[{i}]" for i in (1, 2, 3)]
    ours = run_case(case, ssp=ssp, stop=stop, progress=False)
    lc = _libcosim(ssp, f"{case}_c.ssd", stop, names, tmp_path)
    np.testing.assert_allclose(lc["time"], ours.time, rtol=0, atol=1e-12)
    mine = np.column_stack([ours[n] for n in names])
    scale = np.maximum(np.max(np.abs(mine), axis=0), 1e-300)
    rtol = np.array([1e-7 if "wheel" in n else 1e-9 for n in names])
    assert np.all(np.max(np.abs(lc["data"] - mine), axis=0) <= rtol * scale)
    if case == "ffpd_wheelfail":
        after = ours.time >= 20.0
        assert np.all(ours["plant.wheel.tau_applied[1]"][after] == 0.0)
        assert np.any(ours["plant.wheel.tau_applied[4]"][after] != 0.0)


def test_an_fmu_error_stops_the_run_with_message_and_partial_csv(ssp, tmp_path):
    # a disturbance no plant survives: the plant FMU reports its non-finite base acceleration
    with pytest.raises(MasterError) as info:
        run_case("pd", ssp=ssp, stop=1.0, out=tmp_path, stem="broken", progress=False,
                 parameters={"plant.dist.F0[1]": 1e300})
    err = info.value
    assert (err.component, err.status, err.time) == ("plant", "fmi2Error", 0.0)
    assert "fmi2DoStep(t = 0 s, h = 0.01 s)" in str(err) and "not finite" in str(err)
    partial = read_csv(tmp_path / "broken.csv")
    assert len(partial) == 1 and "plant.base.r[1]" in partial
    metrics = json.loads((tmp_path / "broken_metrics.json").read_text())
    assert metrics["completed"] is False and metrics["case"] == "pd"


def test_run_and_validate_commands(ssp, tmp_path):
    from satfmu.cli import main

    assert main(["run", "--method", "backstepping", "--stop", "0.5", "--master", "gauss-seidel",
                 "--ssp", str(ssp), "--out", str(tmp_path), "--name", "bs", "--no-progress"]) == 0
    m = json.loads((tmp_path / "bs_metrics.json").read_text())
    assert (m["case"], m["master"], m["end_time_s"], m["completed"]) == ("backstepping", "gauss-seidel", 0.5, True)
    header = (tmp_path / "bs.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and "plant.base.r[1]" in header and "controller.thruster.F[12]" in header
    # an uncertainty without a variant of its own: the ffpd variant plus an override
    assert main(["run", "--uncertainty", "0.07", "--stop", "0.2", "--ssp", str(ssp), "--out", str(tmp_path),
                 "--name", "u07", "--no-progress"]) == 0
    assert json.loads((tmp_path / "u07_metrics.json").read_text())["uncertainty"] == 0.07
    assert main(["validate", str(ssp), "--stop", "0.2"]) == 0
    assert main(["run", "--ssp", str(tmp_path / "none.ssp"), "--stop", "0.1"]) == 2
