"""`satfmu analyze`: linearisation, margins, sensitivity, error bound, JSON and a self-contained HTML report.

:func:`run_analysis` does the work and returns the results (with the live
python-control objects); :func:`write_report` writes ``analysis.json``,
``figures/*.png`` and ``analysis.html`` (figures embedded as base64 PNG) into
a folder and returns the HTML's path (``satfmu paper`` links it).
"""
from __future__ import annotations

import argparse
import base64
import dataclasses
import html
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import channels as ch
from ..errors import AnalysisError, FMUError
from .channels import CHANNELS, LoopAssumptions
from .error_bound import eq44, error_bound_check
from .plotting import pyplot, save
from .plant_fmu import (base_plant, fmu_path, initial_operating_point, linearize_plant, mission_plan,
                        plan_operating_point, pulse_check)
from .sensitivity import analyse_sensitivity, json_ready
from satfmu.plant import newton_euler as ne
from satfmu.plant.model import build_model
from satfmu.plant.parameters import ParameterError, Parameters, load_parameters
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
    """Every number of the report, plus the objects the figures need."""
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
    """The JSON document of the analysis (analysis.json)."""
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


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------

def make_figures(res: dict, fig_dir: Path) -> dict:
    """Write the report's PNG figures; returns {name: path}."""
    import control as ct

    plt = pyplot()
    out = {}

    def write(fig, name):
        out[name] = save(fig, fig_dir / f"{name}.png", grid=False)

    loops = res["mimo"].loops
    w = np.logspace(-2, 3.5, 1500)
    colors = ["C0", "C1", "C2"]
    # Bode, margins marked
    for group, idx in (("position", (0, 1, 2)), ("attitude", (3, 4, 5))):
        fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        for c, i in zip(colors, idx):
            name = CHANNELS[i]
            L = loops[i](w)
            m = res["channels"][name]
            ax_m.semilogx(w, 20 * np.log10(np.abs(L)), c, label=f"{name}: GM {m['gain_margin_db']:.1f} dB, "
                                                                f"PM {m['phase_margin_deg']:.1f} deg")
            ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(L))), c)
            wpc, wgc = m["phase_crossover_rad_s"], m["gain_crossover_rad_s"]
            ax_m.vlines(wpc, -m["gain_margin_db"], 0.0, colors=c, linestyles=":", lw=2)
            ax_m.plot([wpc], [-m["gain_margin_db"]], "o", color=c)
            ax_p.vlines(wgc, -180.0, -180.0 + m["phase_margin_deg"], colors=c, linestyles=":", lw=2)
            ax_p.plot([wgc], [-180.0 + m["phase_margin_deg"]], "o", color=c)
            base = m["variants"]["pure_second_order"]
            Lp = ch.decoupled_loop(m["Kp"], m["Kd"], base["inertia"], 0.0, None)
            ax_m.semilogx(w, 20 * np.log10(np.abs(np.asarray(ct.frequency_response(Lp, w).complex).reshape(-1))),
                          c, ls="--", lw=0.8)
        ax_m.axhline(0.0, color="k", lw=0.6)
        ax_p.axhline(-180.0, color="k", lw=0.6)
        ax_m.set_ylabel("|L| (dB)")
        ax_p.set_ylabel("arg L (deg)")
        ax_p.set_xlabel("frequency (rad/s)")
        ax_p.set_ylim(-400, -60)
        ax_m.set_ylim(-80, 80)
        ax_m.legend(fontsize=8)
        ax_m.set_title(f"Bode, {group} channels (loop-at-a-time; dashed: pure second order, GM infinite; "
                       f"dotted: margins)", fontsize=9)
        ax_m.grid(True, which="both", alpha=0.3)
        ax_p.grid(True, which="both", alpha=0.3)
        write(fig, f"bode_{group}")
    # Nyquist (zoom around -1)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    wn_ = np.logspace(-1, 4, 4000)
    for ax, (group, idx) in zip(axes, (("position", (0, 1, 2)), ("attitude", (3, 4, 5)))):
        for c, i in zip(colors, idx):
            L = loops[i](wn_)
            ax.plot(L.real, L.imag, c, label=CHANNELS[i])
            ax.plot(L.real, -L.imag, c, ls="--", lw=0.6)
            gm = res["channels"][CHANNELS[i]]["gain_margin"]
            ax.plot([-1.0 / gm], [0.0], "o", color=c)
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(np.cos(th), np.sin(th), "k:", lw=0.6)
        ax.plot([-1], [0], "k+", ms=12)
        ax.set_xlim(-2.0, 1.0)
        ax.set_ylim(-2.0, 1.0)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"Nyquist, {group} (dots: -1/GM)", fontsize=9)
        ax.set_xlabel("Re L")
        ax.set_ylabel("Im L")
    write(fig, "nyquist")
    # sensitivity curves
    sens = res["sensitivity"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
    for ax, group in zip(axes, ("position", "attitude")):
        g = sens[group]
        pure, real = g["curves"]["pure_second_order"], g["curves"]["with_actuators"]
        d = pure["delta"]
        ax.plot(100 * d, (1 + d) ** -0.5, "k-", lw=2.5, alpha=0.3, label=r"closed form $(1+\delta)^{-1/2}$")
        ax.plot(100 * d, pure["zeta"] / g["zeta0"], "C0o", ms=3, label=r"$\zeta/\zeta_0$ (poles)")
        ax.plot(100 * d, pure["wn"] / g["wn0_rad_s"], "C1x", ms=4, label=r"$\omega_n/\omega_{n0}$ (poles)")
        ax.plot(100 * d, real["zeta"] / g["zeta0"], "C0--",
                label=r"$\zeta$ with lag and delay (gaps: no second-order mode)")
        ax.plot(100 * d, real["wn"] / g["wn0_rad_s"], "C1--", label=r"$\omega_n$ with lag and delay")
        ax.set_xlabel(f"{'mass' if group == 'position' else 'inertia'} uncertainty (%)")
        ax.set_ylabel("relative to the pure channel's nominal")
        ax.set_title(f"{group}: $S_\\zeta$ = {g['dzeta_rel']:.4f}, $S_{{\\omega_n}}$ = {g['dwn_rel']:.4f} "
                     "(paper: -1/2)", fontsize=9)
        ax.grid(alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8)
    write(fig, "sensitivity")
    # pole migration
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
    for ax, group in zip(axes, ("position", "attitude")):
        g = sens[group]
        for key, marker, label in (("pure_second_order", "o", "pure second order"),
                                   ("with_actuators", ".", "with lag and delay")):
            c = g["curves"][key]
            pts = [(p, d) for poles, d in zip(c["poles"], c["delta"]) for p in poles if abs(p) < 30.0]
            p = np.array([x[0] for x in pts])
            dots = ax.scatter(p.real, p.imag, c=[100 * x[1] for x in pts], cmap="coolwarm", vmin=-30, vmax=30,
                              marker=marker, s=14 if marker == "o" else 6, label=label)
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.set_title(f"{group} channels: closed-loop poles", fontsize=9)
        ax.grid(alpha=0.3)
        fig.colorbar(dots, ax=ax, label=f"{'mass' if group == 'position' else 'inertia'} uncertainty (%)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8)
    write(fig, "pole_migration")
    # error bound
    eb = res["error_bound"]
    run, e = eb["run"], eb["error"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for ax, (group, s, scale, unit) in zip(axes, (("position", slice(0, 3), 1e3, "mm"),
                                                  ("attitude", slice(3, 6), 180 / math.pi, "deg"))):
        ax.plot(run.t, scale * np.linalg.norm(e[:, s], axis=1), label="|e| co-simulation")
        ax.axhline(scale * eb["bound"][group]["bound"], color="C3", ls="--",
                   label=r"Eq. 44 bound $|d|/\lambda_{min}(K_p)$")
        ax.axhline(scale * eb["bound"][group]["predicted_error_norm"], color="k", ls=":", label=r"$|K_p^{-1} d|$")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"|e| ({unit})")
        ax.set_title(f"{group}: settled {scale * eb[group]['settled_error_norm']:.5f} {unit}, "
                     f"bound {scale * eb[group]['bound']:.5f} {unit}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    write(fig, "error_bound")
    # linear vs FMU
    pl = res["pulse"]
    run, yl = pl["run"], pl["linear"]
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, layout="constrained")
    for col, (group, s, scale, unit) in enumerate((("position", slice(0, 3), 1e3, "mm"),
                                                   ("attitude", slice(3, 6), 180 / math.pi, "deg"))):
        for k, c in zip(range(s.start, s.stop), colors):
            axes[0, col].plot(run.t, scale * run.y[:, k], c, label=run.outputs[k])
            axes[0, col].plot(run.t, scale * yl[:, k], c, ls="--", lw=1)
            axes[1, col].plot(run.t, scale * (run.y[:, k] - yl[:, k]), c)
        axes[0, col].set_ylabel(f"{group} ({unit})")
        axes[1, col].set_ylabel(f"FMU - linear ({unit})")
        axes[1, col].set_xlabel("time (s)")
        handles, labels = axes[0, col].get_legend_handles_labels()
        axes[0, col].legend(handles + [Line2D([], [], color="k"), Line2D([], [], color="k", ls="--", lw=1)],
                            labels + ["FMU", "linear model"], fontsize=7, ncol=2, loc="upper left")
        axes[0, col].set_title(f"{group}: largest deviation {100 * pl['max_rel_error'][group]:.3f} % of the response",
                               fontsize=9)
        for a in axes[:, col]:
            a.grid(alpha=0.3)
    fig.suptitle(f"thrust pulse {pl['amplitude_N']} N x {pl['width_s']} s on thrusters {pl['thrusters']}, "
                 "open loop: FMU against the linear model", fontsize=10)
    write(fig, "linear_vs_fmu")
    return out


# --------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------

def _fmt(x, digits=4):
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return "&infin;"
        return f"{x:.{digits}g}"
    return html.escape(str(x))


def _table(headers, rows) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"/>' \
           f"<figcaption>{html.escape(alt)}</figcaption></figure>"


def write_html(doc: dict, figures: dict, path: Path) -> None:
    a = doc["assumptions"]
    lz = doc["linearization"]
    keys = ["gain_margin_db", "phase_crossover_rad_s", "phase_margin_deg", "gain_crossover_rad_s", "delay_margin_s",
            "Ms", "Mt", "bandwidth_rad_s", "zeta", "wn_rad_s"]

    def dom(c):
        d = c["dominant_mode_with_actuators"]
        return f"{_fmt(d['zeta'])} / {_fmt(d['wn_rad_s'])}" if d["zeta"] is not None else html.escape(d["kind"])

    chan_rows = [[n] + [_fmt(c.get(k)) for k in keys] + [dom(c), _fmt(c["inertia"], 6),
                                                         _fmt(c["inertia_at_crossover"], 6)]
                 for n, c in doc["channels"].items()]
    var_rows = []
    for n, c in doc["channels"].items():
        for vn, v in c["variants"].items():
            gm = "&infin;" if v.get("gain_margin_infinite") else _fmt(v["gain_margin_db"])
            var_rows.append([n, vn, _fmt(v["inertia"], 6), gm, _fmt(v["phase_crossover_rad_s"]),
                             _fmt(v["phase_margin_deg"]), _fmt(v["delay_margin_s"]), _fmt(v["Ms"]), _fmt(v["zeta"]),
                             _fmt(v["wn_rad_s"]), dom(v)])
    sens = doc["sensitivity"]
    sens_rows = [[g, sens[g]["uncertain_quantity"], _fmt(sens[g]["dzeta_rel"], 8), _fmt(sens[g]["dwn_rel"], 8),
                  _fmt(sens[g]["dzeta_rel_with_actuators"]), _fmt(sens[g]["dwn_rel_with_actuators"]),
                  _fmt(100 * sens[g]["plus10pct_change_zeta"]), _fmt(100 * sens[g]["plus10pct_change_wn"])]
                 for g in ("position", "attitude")]
    eb = doc["error_bound"]
    eb_rows = []
    for g, scale, unit in (("position", 1e3, "mm"), ("attitude", 180 / math.pi, "deg")):
        e = eb[g]
        eb_rows.append([g, _fmt(eb["bound"][g]["disturbance_norm"]) + (" N" if g == "position" else " N.m"),
                        _fmt(eb["bound"][g]["lambda_min_Kp"]), f"{_fmt(scale * e['bound'])} {unit}",
                        f"{_fmt(scale * np.linalg.norm(e['predicted_error']))} {unit}",
                        f"{_fmt(scale * e['settled_error_norm'])} {unit}", _fmt(e["rel_deviation_from_prediction"]),
                        _fmt(e["within_bound"])])
    pl = doc["linear_vs_fmu"]
    ref_rows = [[html.escape(c["check"]), _fmt(c["expected"]), _fmt(c["got"], 6), _fmt(c["tolerance"]),
                 html.escape(c["unit"]), _fmt(c["ok"]), html.escape(c["note"])] for c in doc["reference_checks"]]
    dec = doc["decoupling"]
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>satfmu linear analysis</title><style>",
        "body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
        "td,th{border:1px solid #bbb;padding:3px 6px;text-align:right}th{background:#eee}"
        "td:first-child{text-align:left}img{max-width:100%}figcaption{font-size:0.85em;color:#555}"
        "code{background:#f4f4f4}",
        "</style></head><body>",
        "<h1>Linear analysis of the base channels</h1>",
        "<p>The plant FMU is linearised through its Model Exchange interface; python-control then analyses the six "
        "base channels with the PD law of the reference model (docs/reference-model.md §8.1, §8.2), first-order "
        "actuator lags and the control-period delay (the paper's Eq. 36-37, 44-55). Numbers are in "
        "<code>analysis.json</code>.</p>",
        "<h2>Assumptions</h2>",
        _table(["item", "value"], [
            ["actuator lags", f"thrusters {a['thruster_lag_s']} s, wheels {a['wheel_lag_s']} s"],
            ["delay", f"{a['delay']['seconds']} s, {a['delay']['model']}"
                      + (f", Pade order {a['delay']['pade_order']}" if a['delay']['pade_order'] else "")],
            ["operating point", html.escape(a["operating_point"]["source"]) + "; base at its desired pose, at rest; "
                                "built-in disturbance off; thrusters at a bias of "
                                f"{a['operating_point']['thrust_bias_N'][0]} N each (net wrench "
                                f"{_fmt(float(np.linalg.norm(a['operating_point']['thrust_bias_net_wrench'])))})"],
            ["plant", html.escape(a["plant"])], ["actuators", html.escape(a["actuators"])],
            ["controller", html.escape(a["controller"])], ["channel model", html.escape(a["channel_model"])]]),
        "<h2>Linearisation</h2>",
        f"<p>Method: {html.escape(lz['method'])} ({html.escape(lz['step_rule'])}). The quaternion states are reduced "
        "to a rotation vector in their tangent space; the wheel speeds do not act on the base at zero base rate and "
        "are dropped. The locked inertia the channels see, inv(d(rate)/d(wrench)), agrees with the numpy composite "
        f"inertia (plant/newton_euler.py) to {_fmt(lz['inertia_rel_error_vs_numpy'])} relative",
        (f"; the FMI {lz['other_fmi_version']} FMU gives the same linear model to "
         f"{_fmt(lz['max_rel_diff_other_fmi_version'])} relative.</p>" if "other_fmi_version" in lz else ".</p>"),
        f"<p>Distance from six decoupled channels: the normalised inverse inertia has off-diagonal norm "
        f"{_fmt(dec['offdiag_rel_frobenius'])} relative to its diagonal (largest entries: position-position "
        f"{_fmt(dec['max_abs_offdiag']['position_position'])}, attitude-attitude "
        f"{_fmt(dec['max_abs_offdiag']['attitude_attitude'])}, position-attitude "
        f"{_fmt(dec['max_abs_offdiag']['position_attitude'])}); stiffness and damping terms "
        f"{_fmt(dec['stiffness_rel'])}, {_fmt(dec['damping_rel'])} relative to the PD law's. The arms and the target put the system "
        f"CoM at [{', '.join(_fmt(x, 3) for x in dec['com_offset_m'])}] m from the base CoM (base axes), which couples "
        "the forces with the attitude; this is why the margins below are computed loop-at-a-time on the full "
        "plant.</p>",
        "<h2>Channels (loop-at-a-time on the linear plant, lags and delay)</h2>",
        _table(["channel"] + keys + ["zeta / wn with lag+delay", "H_ii", "1/(H^-1)_ii"], chan_rows),
        "<p>Gain margin and phase crossover after the paper's Eq. 47-49: arg L(j w_pc) = -180 deg, GM = 1/|L(j w_pc)|. "
        "zeta, wn: the decoupled channel H_ii s^2 + Kd_ii s + Kp_ii (Eq. 36-37); 'with lag+delay': the slowest "
        "second-order mode of that channel with the lag and the delay (a complex pair, or two real poles); with the "
        "wheel lag the overdamped attitude channel has none: its fast real pole and the lag pole merge into a complex "
        "pair near -9 rad/s, beside the slow real pole -Kp/Kd. 1/(H^-1)_ii is the inertia the loop sees near its phase "
        "crossover, where the other loops have no gain left.</p>",
        "<h3>Decoupled variants</h3>",
        "<p>base_only: the paper's model, inertia m_b or J_b,ii; plant_diagonal: the plant's H_ii; "
        "*_delay_only: without the lag; pure_second_order: no lag and no delay. <b>The pure second-order channel "
        "(Kd s + Kp)/(M s^2) has an infinite gain margin</b>: its phase, -180 deg + atan(Kd w / Kp), never reaches "
        "-180 deg. Only the lag and the delay make it finite.</p>",
        _table(["channel", "variant", "M", "GM (dB)", "w_pc", "PM (deg)", "DM (s)", "Ms", "zeta", "wn",
                "zeta / wn with lag+delay"], var_rows),
        _img(figures["bode_position"], "Bode plots of the position channels with the margins marked"),
        _img(figures["bode_attitude"], "Bode plots of the attitude channels with the margins marked"),
        _img(figures["nyquist"], "Nyquist plots (zoom around -1)"),
        "<h2>Closed loop (all six channels)</h2>",
        f"<p>Pure second order: poles from {_fmt(doc['closed_loop']['pure_second_order']['slowest_rad_s'])} to "
        f"{_fmt(doc['closed_loop']['pure_second_order']['fastest_rad_s'])} rad/s, smallest zeta of a complex pair "
        f"{_fmt(doc['closed_loop']['pure_second_order']['min_zeta_complex'])}. With lags and delay (modes below "
        f"{_fmt(doc['closed_loop']['rigid_body_modes_below_rad_s'])} rad/s): "
        f"{_fmt(doc['closed_loop']['with_actuators']['slowest_rad_s'])} to "
        f"{_fmt(doc['closed_loop']['with_actuators']['fastest_rad_s'])} rad/s, smallest zeta "
        f"{_fmt(doc['closed_loop']['with_actuators']['min_zeta_complex'])}; stable: "
        f"{_fmt(doc['closed_loop']['stable'])}.</p>",
        "<h2>Sensitivity to mass and inertia uncertainty (Eq. 50-55)</h2>",
        _table(["group", "uncertain", "S_zeta", "S_wn", "S_zeta (lag+delay)", "S_wn (lag+delay)",
                "+10 %: zeta (%)", "+10 %: wn (%)"], sens_rows),
        "<p>Paper: both normalised sensitivities are -1/2, so 10 % more mass (inertia) lowers zeta and wn by about "
        "5 %. With the actuators the dominant pair is no longer a pure second-order mode; for the overdamped attitude "
        "channel its slow pole -Kp/Kd does not depend on the inertia at all and its fast pole interacts with the "
        "wheel lag, so the sensitivities leave -1/2.</p>",
        _img(figures["sensitivity"], "damping ratio and natural frequency versus uncertainty"),
        _img(figures["pole_migration"], "pole migration with uncertainty"),
        "<h2>Error bound (Eq. 44) against the co-simulation</h2>",
        "<p>Constant disturbance d0 of the reference model (docs/reference-model.md §8.4) on the plant FMU, PD law "
        "with the controller's "
        f"allocation, {eb['duration_s']} s, control period {a['delay']['seconds']} s. The bound is a steady-state "
        "statement: the transient may exceed it (the position error overshoots before it settles).</p>",
        _table(["group", "|d|", "lambda_min(Kp)", "bound |d|/lambda_min", "|Kp^-1 d|", "settled |e|",
                "rel. dev. from Kp^-1 d", "within bound"], eb_rows),
        _img(figures["error_bound"], "error norm of the co-simulation against the Eq. 44 bound"),
        "<h2>Linear model against the nonlinear FMU</h2>",
        f"<p>Thrust pulse {pl['amplitude_N']} N for {pl['width_s']} s on thrusters {pl['thrusters']}, open loop, "
        f"{pl['duration_s']} s: largest deviation {_fmt(100 * pl['max_rel_error']['position'])} % (position) and "
        f"{_fmt(100 * pl['max_rel_error']['attitude'])} % (attitude) of the response.</p>",
        _img(figures["linear_vs_fmu"], "thrust pulse: FMU against the linear model"),
    ]
    if "mission" in doc:
        rows = []
        for r in doc["mission"]["rows"]:
            rows.append([_fmt(r["time_s"])] + [f"{_fmt(r['channels'][n]['gain_margin_db'])} / "
                                               f"{_fmt(r['channels'][n]['phase_margin_deg'])}" for n in CHANNELS]
                        + [_fmt(r["stiffness_rel"]), _fmt(r["damping_rel"]), _fmt(r["closed_loop_stable"])])
        parts += ["<h2>Margins along the mission</h2>",
                  f"<p>{html.escape(doc['mission']['note'])}. GM (dB) / PM (deg), loop-at-a-time; the plant's own "
                  "stiffness and damping (from the joint motion) relative to the PD law's.</p>",
                  _table(["t (s)"] + list(CHANNELS) + ["stiffness", "damping", "stable"], rows)]
    parts += ["<h2>Checks against the reference model (docs/reference-model.md §8.2, §9.5)</h2>",
              _table(["check", "expected", "got", "tolerance", "unit", "ok", "assumptions"], ref_rows),
              "</body></html>"]
    path.write_text("\n".join(parts), encoding="utf-8")


def write_report(out_dir: str | Path = DEFAULT_OUT, record: dict | None = None, **kwargs) -> Path:
    """Run the analysis and write analysis.json, figures/*.png and analysis.html; returns the HTML path.
    ``record``: what analysis.json says of the parameters given (:func:`.parameter_settings.analysis_parameters`)."""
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


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------

def _cmd_analyze(args: argparse.Namespace) -> int:
    from satfmu.ssp.overrides import ParameterFileError

    from .parameter_settings import analysis_parameters

    try:
        params, record = analysis_parameters(args.params, args.set)
        if record["ignored_parameters"]:
            print(f"satfmu analyze: not part of the linear analysis, not used: "
                  f"{', '.join(record['ignored_parameters'])}", file=sys.stderr)
        given = {"thruster_lag_s": args.thruster_lag, "wheel_lag_s": args.wheel_lag, "delay_s": args.delay,
                 "delay_model": args.delay_model, "pade_order": args.pade_order}
        asm = LoopAssumptions.from_parameters(params, **{k: v for k, v in given.items() if v is not None})
        times = () if args.no_mission else tuple(args.mission_times)
        if args.fmu_dir is None:        # the study's FMUs: built first when needed, as every command does
            from satfmu.build import ensure_built
            ensure_built()
        path = write_report(args.out, params=params, fmu_dir=args.fmu_dir, fmi_version=args.fmi, asm=asm,
                            mission_times=times, settle_s=args.settle, record=record,
                            progress=lambda m: print(f"satfmu analyze: {m}", file=sys.stderr))
    except (ParameterError, ParameterFileError, AnalysisError, FMUError) as exc:
        print(f"satfmu analyze: {exc}", file=sys.stderr)
        return 2
    doc = json.loads((path.parent / "analysis.json").read_text())
    print(f"{'channel':8s} {'GM dB':>8s} {'w_pc':>8s} {'PM deg':>8s} {'w_gc':>8s} {'DM s':>8s} {'Ms':>6s} "
          f"{'zeta':>6s} {'wn':>6s}")
    for n, c in doc["channels"].items():
        print(f"{n:8s} {c['gain_margin_db']:8.2f} {c['phase_crossover_rad_s']:8.2f} {c['phase_margin_deg']:8.2f} "
              f"{c['gain_crossover_rad_s']:8.3f} {c['delay_margin_s']:8.3f} {c['Ms']:6.3f} {c['zeta']:6.3f} "
              f"{c['wn_rad_s']:6.3f}")
    bad = [c["check"] for c in doc["reference_checks"] if not c["ok"]]
    print(f"reference checks: {len(doc['reference_checks']) - len(bad)}/{len(doc['reference_checks'])} ok"
          + (f" (failed: {', '.join(bad)})" if bad else ""))
    print(f"report: {path}")
    return 0


def register(sub) -> None:
    """The `analyze` sub-command (registered in satfmu/cli.py COMMANDS)."""
    p = sub.add_parser("analyze", help="linearise the plant FMU; margins, sensitivity, error bound; JSON + HTML report",
                       description="Linearise the CombinedSystem plant FMU through its Model Exchange interface, "
                                   "analyse the six base channels with python-control (gain and phase margins, "
                                   "delay margin, Ms, Mt, bandwidth, poles, damping), the sensitivity to mass and "
                                   "inertia uncertainty, the Eq. 44 error bound against a closed-loop run of the "
                                   "FMU, and the linear model against the FMU; writes analysis.json and a "
                                   "self-contained analysis.html.")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of the plant FMUs (default: fmus in the build folder, built "
                                                                  "first if needed)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version of the plant FMU to analyse")
    d = {f.name: f.default for f in dataclasses.fields(LoopAssumptions)}     # one place for these defaults
    p.add_argument("--thruster-lag", type=float, default=None,
                   help=f"thruster time constant in s (default {d['thruster_lag_s']:g})")
    p.add_argument("--wheel-lag", type=float, default=None,
                   help=f"reaction-wheel time constant in s (default {d['wheel_lag_s']:g})")
    p.add_argument("--delay", type=float, default=None, help="loop delay in s (default: the control period)")
    p.add_argument("--delay-model", choices=ch.DELAY_MODELS, default=None,
                   help=f"pade: Pade approximant of e^-sT; zoh: the sampled-data loop with a zero-order hold "
                        f"(default {d['delay_model']})")
    p.add_argument("--pade-order", type=int, default=None,
                   help=f"order of the Pade approximant (default {d['pade_order']})")
    p.add_argument("--settle", type=float, default=90.0,
                   help="length of the closed-loop run for the error bound, s (default 90: the slowest "
                        "closed-loop mode, 0.138 rad/s, decays by e^-12)")
    p.add_argument("--mission-times", type=float, nargs="+", default=list(MISSION_TIMES),
                   help="mission times at which the margins are recomputed (default 0 12.68 30 60)")
    p.add_argument("--no-mission", action="store_true", help="skip the margins along the mission (no planning)")
    from satfmu.ssp.cli import add_parameter_options
    add_parameter_options(p, "the analysis (expressed in the parameter set: plant values are the analysed model, "
                             "controller gains the PD law; the rest is reported as not used)")
    p.set_defaults(func=_cmd_analyze)
