"""The linear analysis of `satfmu analyze`: linearisation, margins, sensitivity, error bound, reference checks.

:func:`run_analysis` does the work and returns the results (with the live
python-control objects); :func:`to_json` turns them into the analysis.json
document; :func:`write_report` writes ``analysis.json``, ``figures/*.png``
(:mod:`.report_figures`) and ``analysis.html`` (:mod:`.report_html`, figures
embedded as base64 PNG) into a folder and returns the HTML's path
(``satfmu paper`` links it). The command line is :mod:`.report_cli`.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from . import channels as ch
from ..errors import FMUError
from .channels import CHANNELS, LoopAssumptions
from .error_bound import eq44, error_bound_check
from .plant_fmu import (base_plant, fmu_path, initial_operating_point, linearize_plant, mission_plan,
                        plan_operating_point, pulse_check)
from .report_figures import make_figures
from .report_html import write_html
from .sensitivity import analyse_sensitivity, json_ready
from satfmu.plant import newton_euler as ne
from satfmu.plant.model import build_model
from satfmu.plant.parameters import Parameters, load_parameters
from satfmu.plant.rotations import euler_xyz_to_matrix

DEFAULT_OUT = Path("build") / "analysis"
#: mission times at which the margins are recomputed (start, quintic acceleration peak, middle, end)
MISSION_TIMES = (0.0, 12.68, 30.0, 60.0)

# the reference model's §8.2 / §9.5 numbers (docs/reference-model.md) this analysis reproduces where its
# assumptions hold
REFERENCE = {
    "gm_position_base_only_delay_10ms_db": 35.6, "gm_yaw_base_only_delay_10ms_db": 30.3,
    "gm_position_composite_delay_10ms_db": 37.7, "gm_yaw_composite_delay_10ms_db": 49.5,
    "gm_position_base_only_delay_20ms_db": 29.6, "gm_yaw_base_only_delay_20ms_db": 24.3,
    "slowest_pole_rad_s": 0.138, "fastest_pole_rad_s": 4.05, "min_zeta_complex": 0.88,
    "plus10pct_change": -0.0465, "lambda_min_Kp_p": 3380.0, "lambda_min_Kp_o": 690.7,
    "static_bound_FF_PD_pos_mm": 0.0695, "static_bound_FF_PD_att_deg": 0.0674,
}


# --------------------------------------------------------------------------
# the analysis
# --------------------------------------------------------------------------

def run_analysis(params: Parameters | None = None, fmu_dir: str | Path | None = None, fmi_version: int = 2,
                 asm: LoopAssumptions | None = None, mission_times=MISSION_TIMES, settle_s: float = 90.0,
                 progress=None) -> dict:
    """Every number of the report, plus the objects the figures need.

    Parameters
    ----------
    params : Parameters, optional
        The parameter set analysed (default: the reference set).
    fmu_dir : str or Path, optional
        Folder of the plant FMUs (default: the build folder's).
    fmi_version : int
        2 or 3: the plant FMU linearised and run (the other one, if present, is compared with it).
    asm : LoopAssumptions, optional
        Actuator lags and delay (default: :meth:`LoopAssumptions.from_parameters`).
    mission_times : sequence of float
        Mission times (s) at which the margins are recomputed; empty: none.
    settle_s : float
        Length of the closed-loop run of the Eq. 44 check, s.
    progress : callable, optional
        Called with a line of text as each stage starts.

    Returns
    -------
    dict
        The results: JSON-ready parts (see :func:`to_json`) and the live objects (``lin``, ``plant``, ``mimo``,
        the runs of ``error_bound`` and ``pulse``).

    Raises
    ------
    FMUError
        If the plant FMU of ``fmi_version`` is not in ``fmu_dir``.
    """
    params = load_parameters() if params is None else params
    asm = LoopAssumptions.from_parameters(params) if asm is None else asm
    say = progress or (lambda msg: None)
    paths = {v: fmu_path(v, fmu_dir) for v in (2, 3)}
    if not paths[fmi_version].is_file():
        raise FMUError(f"{paths[fmi_version]}: plant FMU not found; build it first with `satfmu build`")
    t0 = time.perf_counter()
    res: dict = {"params": params, "asm": asm, "fmi_version": fmi_version, "fmu": str(paths[fmi_version])}

    say("linearising the plant FMU (Model Exchange)")
    op = initial_operating_point(params)
    lin = linearize_plant(params, op, paths[fmi_version])
    plant = base_plant(lin)
    res["lin"], res["plant"], res["op"] = lin, plant, op
    model = build_model(params)
    H_numpy = ne.composite_inertia(model, euler_xyz_to_matrix(params.base.initial_euler_xyz), op.q)
    other = 5 - fmi_version
    lin_other = linearize_plant(params, op, paths[other]) if paths[other].is_file() else None
    res["linearization"] = _linearization_summary(lin, plant, H_numpy, lin_other)

    say("channels: margins, poles (python-control)")
    chan = ch.analyse_channels(plant, params, asm)
    res["mimo"] = chan.pop("mimo")
    res["channels"], res["closed_loop"] = chan["channels"], chan["closed_loop"]
    res["decoupling"] = ch.decoupling(plant, *ch.gain_matrices(params))
    res["reference_checks"] = _reference_checks(params, plant, asm, res["closed_loop"])

    say("sensitivity to mass and inertia uncertainty")
    res["sensitivity"] = analyse_sensitivity(params, asm, plant.inertia)

    say(f"error bound (Eq. 44): {settle_s:g} s closed loop on the plant FMU")
    res["error_bound"] = error_bound_check(params, paths[fmi_version], duration=settle_s)
    res["reference_checks"] += _bound_checks(params)

    say("linear model against the FMU: thrust pulse")
    res["pulse"] = pulse_check(params, paths[fmi_version], lin)

    if mission_times:
        say("margins along the mission (replaying the planned joint motion)")
        res["mission"] = _mission_margins(params, paths[fmi_version], asm, mission_times)
    res["wall_time_s"] = time.perf_counter() - t0
    return res


def _linearization_summary(lin, plant, H_numpy, lin_other) -> dict:
    H = plant.inertia
    out = {
        "method": lin.method,
        "step_rule": "central differences, h_j = eps^(1/3) max(|x0_j|, nominal_j) (optimal balance of the "
                     "h^2 truncation and eps/h rounding errors)" if lin.method == "central" else
                     "the FMU's directional derivatives",
        "fmi_version": lin.fmi_version, "states": lin.states, "inputs": lin.inputs, "outputs": lin.outputs,
        "steps": lin.steps,
        "reduced_states": ["base.r[1..3]", "theta[1..3] (rotation vector of base.quat, inertial)",
                           "base.v[1..3]", "base.w[1..3]"],
        "dropped_states": lin.notes.get("reduction", {}).get("dropped", ["wheel.speed[1..4]"]),
        "inertia_from_fmu": H.tolist(),
        "composite_inertia_numpy": H_numpy.tolist(),
        "inertia_rel_error_vs_numpy": float(np.max(np.abs(H - H_numpy)) / np.max(np.abs(H_numpy))),
        "inverse_inertia_rel_error_vs_numpy": float(np.max(np.abs(plant.inverse_inertia - np.linalg.inv(H_numpy)))
                                                    / np.max(np.abs(np.linalg.inv(H_numpy)))),
    }
    if lin_other is not None:
        scale = max(np.abs(lin.A).max(), np.abs(lin.B).max())
        out["other_fmi_version"] = lin_other.fmi_version
        out["max_abs_diff_other_fmi_version"] = float(max(np.abs(lin.A - lin_other.A).max(),
                                                          np.abs(lin.B - lin_other.B).max(),
                                                          np.abs(lin.C - lin_other.C).max(),
                                                          np.abs(lin.D - lin_other.D).max()))
        out["max_rel_diff_other_fmi_version"] = out["max_abs_diff_other_fmi_version"] / scale
    return out


def _check(name, expected, got, tol, unit="", note=""):
    ok = got is not None and math.isfinite(got) and abs(got - expected) <= tol
    return {"check": name, "expected": expected, "got": got, "tolerance": tol, "unit": unit, "ok": bool(ok),
            "note": note}


def _reference_checks(params, plant, asm, closed) -> list:
    """The reference model's §8.2 numbers, each under its own assumptions (stated in the note)."""
    Kp, Kd = ch.gain_matrices(params)
    mb, J = params.base.mass, params.base.inertia
    H = plant.inertia
    checks = []
    for delay, tag in ((0.01, "10ms"), (0.02, "20ms")):
        a = LoopAssumptions(thruster_lag_s=0.0, wheel_lag_s=0.0, delay_s=delay, pade_order=asm.pade_order)
        gx = ch.loop_margins(ch.decoupled_loop(Kp[0, 0], Kd[0, 0], mb, 0.0, a))["gain_margin_db"]
        gz = ch.loop_margins(ch.decoupled_loop(Kp[5, 5], Kd[5, 5], J[2, 2], 0.0, a))["gain_margin_db"]
        note = f"decoupled channel, base-only inertia, pure delay {delay * 1e3:g} ms (Pade {asm.pade_order}), no lag"
        checks += [_check(f"gain margin x, base only, {tag}", REFERENCE[f"gm_position_base_only_delay_{tag}_db"], gx,
                          0.05, "dB", note),
                   _check(f"gain margin yaw, base only, {tag}", REFERENCE[f"gm_yaw_base_only_delay_{tag}_db"], gz,
                          0.05, "dB", note)]
        if tag == "10ms":
            gxc = ch.loop_margins(ch.decoupled_loop(Kp[0, 0], Kd[0, 0], H[0, 0], 0.0, a))["gain_margin_db"]
            gzc = ch.loop_margins(ch.decoupled_loop(Kp[5, 5], Kd[5, 5], H[5, 5], 0.0, a))["gain_margin_db"]
            note_c = "decoupled channel, composite inertia diagonal H_ii from the FMU, pure delay 10 ms, no lag"
            checks += [_check("gain margin x, composite", REFERENCE["gm_position_composite_delay_10ms_db"], gxc, 0.05,
                              "dB", note_c),
                       _check("gain margin yaw, composite", REFERENCE["gm_yaw_composite_delay_10ms_db"], gzc, 0.05,
                              "dB", note_c)]
    pure = closed["pure_second_order"]
    note = "closed-loop poles of H e'' + Kd e' + Kp e = 0 (H from the FMU, no lag, no delay)"
    checks += [_check("slowest closed-loop pole", REFERENCE["slowest_pole_rad_s"], pure["slowest_rad_s"], 0.0005,
                      "rad/s", note),
               _check("fastest closed-loop pole", REFERENCE["fastest_pole_rad_s"], pure["fastest_rad_s"], 0.005,
                      "rad/s", note),
               _check("min zeta of complex pairs", REFERENCE["min_zeta_complex"], pure["min_zeta_complex"], 0.005,
                      "", note)]
    lam_p = float(np.linalg.eigvalsh(Kp[:3, :3]).min())
    lam_o = float(np.linalg.eigvalsh(Kp[3:, 3:]).min())
    checks += [_check("lambda_min(Kp_p)", REFERENCE["lambda_min_Kp_p"], lam_p, 0.05, "N/m"),
               _check("lambda_min(Kp_o)", REFERENCE["lambda_min_Kp_o"], lam_o, 0.05, "N.m/rad")]
    z1, z0 = (ch.pair_zeta_wn(*ch.closed_loop_poles(ch.decoupled_loop(Kp[0, 0], Kd[0, 0], m, 0.0, None)))[0]
              for m in (1.1 * mb, mb))
    checks.append(_check("zeta change for +10 % mass", REFERENCE["plus10pct_change"], z1 / z0 - 1.0, 0.00005, "",
                         "pure second-order channel"))
    return checks


def _bound_checks(params) -> list:
    d = params.disturbance
    peak = np.concatenate([d.force_d0 + d.force_d1, d.torque_d0 + d.torque_d1])
    b = eq44(params, peak)
    note = ("Eq. 44 with the peak external disturbance d0 + d1 (the FF+PD static bound of "
            "docs/reference-model.md §9.5)")
    return [_check("Eq. 44 bound, position", REFERENCE["static_bound_FF_PD_pos_mm"], b["position"]["bound"] * 1e3,
                   0.00005, "mm", note),
            _check("Eq. 44 bound, attitude", REFERENCE["static_bound_FF_PD_att_deg"],
                   math.degrees(b["attitude"]["bound"]), 0.00005, "deg", note)]


def _mission_margins(params, path, asm, times) -> dict:
    plan = mission_plan(params)
    Kp, Kd = ch.gain_matrices(params)
    rows = []
    for t in times:
        op = plan_operating_point(plan, t)
        plant = base_plant(linearize_plant(params, op, path))
        mimo = ch.mimo_loops(plant, Kp, Kd, asm)
        dec = ch.decoupling(plant, Kp, Kd)
        row = {"time_s": t, "inertia_diagonal": np.diag(plant.inertia).tolist(),
               "stiffness_rel": dec["stiffness_rel"], "damping_rel": dec["damping_rel"],
               "closed_loop_stable": bool(np.all(mimo.closed_loop_poles.real < 0.0)), "channels": {}}
        for i, name in enumerate(CHANNELS):
            m = ch.loop_margins(mimo.loops[i])
            row["channels"][name] = {k: m[k] for k in ("gain_margin_db", "phase_margin_deg", "delay_margin_s")}
        rows.append(row)
    return {"times_s": list(times), "rows": rows,
            "note": "base at its desired pose and at rest; joints at the planned position, rate and acceleration"}


# --------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------

def _clean(x):
    """Plain JSON: numpy to Python, non-finite floats to null."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, complex):
        return [x.real, x.imag]
    return x


def to_json(res: dict) -> dict:
    """The JSON document of the analysis (analysis.json).

    Parameters
    ----------
    res : dict
        The result of :func:`run_analysis`.

    Returns
    -------
    dict
        Plain JSON (numpy converted, non-finite floats as null; the pure second-order channel's infinite gain
        margin as ``gain_margin_infinite``).
    """
    params, asm, op = res["params"], res["asm"], res["op"]
    chans = {}
    for name, c in res["channels"].items():
        entry = dict(c)
        pure = dict(entry["variants"]["pure_second_order"])
        pure["gain_margin"] = None
        pure["gain_margin_db"] = None
        pure["gain_margin_infinite"] = True
        entry["variants"] = {**entry["variants"], "pure_second_order": pure}
        chans[name] = entry
    eb = {k: v for k, v in res["error_bound"].items() if k not in ("run", "error")}
    pulse = {k: v for k, v in res["pulse"].items() if k not in ("run", "linear")}
    doc = {
        "tool": "satfmu analyze",
        "assumptions": {
            **asm.as_dict(),
            "actuator_lags": {"thrusters_s": asm.thruster_lag_s, "wheels_s": asm.wheel_lag_s},
            "delay": {"seconds": asm.delay_s, "model": asm.delay_model,
                      "pade_order": asm.pade_order if asm.delay_model == "pade" else None},
            "operating_point": op.describe(params),
            "plant": res["plant"].source,
            "fmu": res["fmu"],
            "actuators": "ideal wrench at the base CoM through the lags: the allocation (thruster pairs, wheels "
                         "cancelling the thruster torques, Eq. 23-29) reproduces the commanded wrench exactly "
                         "when unsaturated; the residual thruster torque during the lag mismatch is not modelled",
            "controller": "PD part of Eq. 21-22 with the reference gains (feedforward does not change the loop); "
                          "e_o = X-Y-Z Euler angles, de_o = base angular velocity (small angles)",
            "channel_model": "top level: loop-at-a-time margins of the linear plant (loop i broken at its actuator "
                             "input, the other five closed); zeta and wn: decoupled channel H_ii e'' + Kd_ii e' + "
                             "Kp_ii e = 0 (Eq. 36-37) with H_ii the plant's locked inertia, and its slowest second-order "
                             "mode with lag and delay (where there is one)",
        },
        "linearization": res["linearization"],
        "decoupling": res["decoupling"],
        "channels": chans,
        "closed_loop": res["closed_loop"],
        "sensitivity": json_ready(res["sensitivity"]),
        "error_bound": eb,
        "linear_vs_fmu": pulse,
        "reference_checks": res["reference_checks"],
        "wall_time_s": res.get("wall_time_s"),
    }
    if "mission" in res:
        doc["mission"] = res["mission"]
    return _clean(doc)


def write_report(out_dir: str | Path = DEFAULT_OUT, record: dict | None = None, **kwargs) -> Path:
    """Run the analysis and write analysis.json, figures/*.png and analysis.html into a folder.

    Parameters
    ----------
    out_dir : str or Path
        The folder (created if missing).
    record : dict, optional
        What analysis.json (and the page) says of the parameters given
        (:func:`.parameter_settings.analysis_parameters`).
    **kwargs
        Passed to :func:`run_analysis`.

    Returns
    -------
    Path
        The path of analysis.html.

    Raises
    ------
    FMUError, AnalysisError
        As :func:`run_analysis`.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    res = run_analysis(**kwargs)
    doc = to_json(res)
    doc.update(record or {})
    figures = make_figures(res, out_dir / "figures")
    doc["figures"] = {k: str(p.relative_to(out_dir)) for k, p in figures.items()}
    (out_dir / "analysis.json").write_text(json.dumps(doc, indent=1, allow_nan=False), encoding="utf-8")
    html_path = out_dir / "analysis.html"
    write_html(doc, figures, html_path)
    return html_path
