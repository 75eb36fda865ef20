"""``satfmu paper``: the paper's simulation study, end to end.

1. builds the FMUs and the .ssp if needed (``satfmu build`` is idempotent);
2. runs the study cases of :mod:`satfmu.ssp.cases`: the three controllers on the nominal model,
   FF+PD with model uncertainty 2, 5, 10, 15 %, the three controllers with compensated arm
   tracking, FF+PD with the estimated base acceleration, FF+PD with wheel 1 failing at 20 s;
3. runs the communication-step study (FF+PD and PD at h = 40, 20, 10, 5, 2 ms);
4. runs Table 4's three cases again with the other controller FMU (native C / Python) and
   compares the tables digit for digit (``controller_check.json``);
5. writes ``metrics.json`` (object ``cases`` keyed by case name), ``table4.md``,
   ``table4b.md`` (compensated arm tracking, the feedforward with the estimated base acceleration,
   the wheel failure), ``table5.md``, ``step_study.md``, the figures of the paper (Figs. 13-23), the
   target error split into its parts (``target_error_parts.png``, ``target_error_parts_comp.png``),
   the wheel failure's transient (``wheel_failure.png``), and
   the linear-analysis report (``analysis/analysis.html``), all indexed in
   ``index.md``.

Every number in the tables is computed from the runs of this invocation; the
paper's values and the reference model's linearised predictions
(``paper_reference.json``) are printed beside them for comparison only.

It is one module because the tables and the driver share one vocabulary: the
driver runs the cases the tables name and the tables read the metrics the driver collects, with
the paper's reference values beside them; the table functions (``table4`` .. ``step_table``,
``controller_check``) are the seam should it grow.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from satfmu.ssp.cases import ACCEL_CASE, CONTROLLER_LABELS, CONTROLLERS, DEFAULT_CONTROLLER, METHOD_LABELS, \
    STUDY_CASES, UNCERTAINTIES, WHEEL_FAILURE_CASE, Case
from satfmu.ssp.master import MasterError
from satfmu.ssp.results import TARGET_ERROR_PART_LABELS, TARGET_ERROR_PARTS

from ..errors import AnalysisError

REFERENCE_FILE = Path(__file__).with_name("paper_reference.json")
STEP_STUDY_STEPS = (0.04, 0.02, 0.01, 0.005, 0.002)
STEP_STUDY_METHODS = ("ffpd", "pd")
TABLE4_CASES = ("ffpd", "pd", "backstepping")
#: the signals stored of each study case by default (runs/<case>.npz; --full-series: every recorded output of
#: every run, the step study's and the controller check's too): what the tables and figures are made of
SERIES_CHANNELS = ("plant.base.r", "plant.base.euler", "plant.target.r", "plant.target.euler",
                   "controller.target_des.r", "controller.target_des.euler", "plant.thruster.F_applied",
                   "plant.wheel.tau_applied", "plant.wheel.speed", "plant.wheel.ok")
QUANTITIES = (("base_pos_extreme_mm", "base position (mm)"), ("base_att_extreme_deg", "base attitude (deg)"),
              ("target_pos_extreme_mm", "target position error (mm)"),
              ("target_att_extreme_deg", "target attitude error (deg; Z-Y-X Euler phi, theta, psi)"))
BASE_QUANTITIES, TARGET_QUANTITIES = QUANTITIES[:2], QUANTITIES[2:]
#: Every table lists x, y, z. The metrics keep the recorded order of each vector: the base's X-Y-Z
#: Euler angles are about x, y, z already, the target's Z-Y-X Euler angles are (psi, theta, phi),
#: about z, y, x, so the tables print them reversed, (phi, theta, psi). The paper's Table 4 and its
#: improvement percentages (paper_reference.json "paper"; docs/reference-model.md §10: "maximum
#: deviations/errors along xI, yI, zI") give every quantity, the target attitude included, in x, y, z
#: order: in this order ours and the paper's compare axis by axis.
TABLE_AXIS_ORDER = {"target_att_extreme_deg": (2, 1, 0)}
PAPER_KEYS = {"base_pos_extreme_mm": "base_pos_mm", "base_att_extreme_deg": "base_att_deg",
              "target_pos_extreme_mm": "target_pos_mm", "target_att_extreme_deg": "target_att_deg"}


def reference_values() -> dict:
    return json.loads(REFERENCE_FILE.read_text())


def improvement_pct(ours: list, other: list) -> list:
    """Per axis, 100 (|other| - |ours|) / |other|: how much smaller `ours` is (the paper's definition)."""
    return [100.0 * (abs(b) - abs(a)) / abs(b) if b else float("nan") for a, b in zip(ours, other)]


def in_table_order(key: str, values):
    """A metric's per-axis values in the tables' x, y, z order (:data:`TABLE_AXIS_ORDER`)."""
    order = TABLE_AXIS_ORDER.get(key)
    if values is None or order is None:
        return values
    return [values[i] for i in order]


def _fmt(values, digits=4) -> str:
    if values is None:
        return "-"
    return ", ".join(f"{v:.{digits}g}" if v is not None else "-" for v in values)


def run_span(metrics: dict, mission_s: float) -> tuple[str, bool]:
    """What the tables say the maxima are taken over, and whether that is the whole mission: the first
    part of it for runs shortened by ``--stop`` (whose values are then not compared with the paper's
    whole-mission ones)."""
    end = max((m.get("end_time_s", mission_s) for m in metrics.values()), default=mission_s)
    if end >= mission_s * (1 - 1e-9):
        return f"the {mission_s:g} s mission", True
    return f"the first {end:g} s of the {mission_s:g} s mission", False


def withheld(ref: dict) -> dict:
    """The comparison values of ``ref`` withheld (shown as "-"): a shortened run's maxima are not the
    mission's, so neither the paper's nor the prediction's numbers compare with them."""
    if isinstance(ref, dict):
        return {k: withheld(v) for k, v in ref.items()}
    return None


SHORT_NOTE = ("**A shortened run** (`--stop`): the paper's values and the prediction are for the whole mission and "
              "are not shown beside these.")


def improvement_table(title: str, by_method: dict, ref: dict) -> list[str]:
    """Markdown lines: FF+PD's improvement over PD and Backstepping per quantity and axis, ours beside the
    paper's; ``by_method``: metrics of "ffpd", "pd" and "backstepping"."""
    lines = ["", title, "", "| vs | quantity | ours | paper |", "|---|---|---|---|"]
    paper_key = {"base_pos_extreme_mm": "base_pos", "base_att_extreme_deg": "base_att",
                 "target_pos_extreme_mm": "target_pos", "target_att_extreme_deg": "target_att"}
    for other, pkey in (("pd", "improvement_vs_pd_pct"), ("backstepping", "improvement_vs_backstepping_pct")):
        for key, label in QUANTITIES:
            ours = improvement_pct(in_table_order(key, by_method["ffpd"][key]),
                                   in_table_order(key, by_method[other][key]))
            lines.append(f"| {METHOD_LABELS[other]} | {label} | {_fmt(ours, 3)} | "
                         f"{_fmt(ref['paper'][pkey][paper_key[key]], 4)} |")
    return lines


def table4(metrics: dict, ref: dict, span: str = "the 60 s mission") -> str:
    paper, pred = ref["paper"]["table4"], ref["prediction"]["table4"]
    lines = ["# Table 4: maximum base deviations and target tracking errors (x, y, z)", "",
             f"Signed extremes over {span}. *ours*: this co-simulation; *prediction*: the reference "
             "parameter set's linearised simulation, made when the set was designed (docs/reference-model.md §9.5); "
             "*paper*: Hu et al., Table 4 (docs/reference-model.md §10). "
             "Compare magnitudes: signs follow the disturbance's sign, which the paper does not give.", ""]
    lines += ["| method | quantity | ours | prediction | paper |", "|---|---|---|---|---|"]
    for method in TABLE4_CASES:
        m = metrics[method]
        for key, label in BASE_QUANTITIES:
            p = pred[method].get(PAPER_KEYS[key])
            lines.append(f"| {METHOD_LABELS[method]} | {label} | {_fmt(m.get(key))} | {_fmt(p)} | "
                         f"{_fmt(paper[method][PAPER_KEYS[key]])} |")
    parts = " | ".join(f"{TARGET_ERROR_PART_LABELS[k]} (mm)" for k in TARGET_ERROR_PARTS)
    lines += ["", "## Target tracking errors", "",
              "The plant's target centroid p_t against the plan p_d its joints follow at the same instant "
              "(under the Jacobi master the plan of one step earlier: the plant applies the controller's outputs "
              "one step late; ssp/results.py `plan_rows`), the plan made for the desired (initial) base pose. "
              "The position error p_t - p_d is the sum of three parts (`target_error_parts`), with (r_b, R_b) "
              "and (r_d, R_d) the base's actual and desired pose and rho = R_b^T (p_t - r_b), "
              "rho_d = R_d^T (p_d - r_d) the target's actual and planned position relative to the base, in base "
              "axes: base translation r_b - r_d, base rotation x lever arm (R_b - R_d) rho_d and arm tracking "
              "R_b (rho - rho_d), round-off when the joints follow the plan. Each part's column is its own "
              "signed extreme per axis, reached at its own instant, so the columns do not add up to *ours*.", "",
              f"| method | quantity | ours | {parts} | paper |",
              "|---|---|---|" + "---|" * len(TARGET_ERROR_PARTS) + "---|"]
    for method in TABLE4_CASES:
        m = metrics[method]
        for key, label in TARGET_QUANTITIES:
            cells = [_fmt(m.get("target_error_parts", {}).get(f"{k}_extreme_mm"))
                     if key == "target_pos_extreme_mm" else "-" for k in TARGET_ERROR_PARTS]
            lines.append(f"| {METHOD_LABELS[method]} | {label} | {_fmt(in_table_order(key, m.get(key)))} | "
                         f"{' | '.join(cells)} | {_fmt(paper[method][PAPER_KEYS[key]])} |")
    lines += improvement_table("## Improvement of FF+PD (%, per axis x, y, z: (|other| - |FF+PD|) / |other|)",
                               {m: metrics[m] for m in TABLE4_CASES}, ref)
    lines += ["", "The base's small rotation moves the target through a ~4.6 m lever arm, so our target errors "
              "are mm-sized, larger than the paper's, whose target errors (1.6x its base errors on every axis) cannot "
              "be this quantity; table4b.md shows the compensated arm tracking that removes it. The base columns are "
              "the reproducible ones.", ""]
    return "\n".join(lines)


def table5(metrics: dict, ref: dict, span: str = "the 60 s mission") -> str:
    pred = ref["prediction"]["table5"]
    bounds = ref["paper"]["uncertainty_15pct_upper_bounds"]
    lines = ["# Table 5: FF+PD with model uncertainty of the controller's internal model", "",
             f"Signed extremes over {span}. Masses and inertias of the controller's model scaled by (1 + u); the "
             "plant keeps the true values. "
             "*prediction*: the parameter set's linearised simulation (all parameters off by ±u, worst sign; "
             "docs/reference-model.md §9.5).", "",
             "| u | base position (mm) | prediction | base attitude (deg) | prediction | target position (mm) | "
             "target attitude (deg; Z-Y-X Euler phi, theta, psi) |", "|---|---|---|---|---|---|---|"]
    for u in (0.0,) + tuple(UNCERTAINTIES):
        name = Case("ffpd", u).name
        m = metrics[name]
        p = pred.get(f"{u:.2f}", ref["prediction"]["table4"]["ffpd"] if u == 0.0 else {})
        lines.append(f"| {u * 100:g} % | {_fmt(m['base_pos_extreme_mm'])} | {_fmt(p.get('base_pos_mm'))} | "
                     f"{_fmt(m['base_att_extreme_deg'])} | {_fmt(p.get('base_att_deg'))} | "
                     f"{_fmt(m['target_pos_extreme_mm'])} | "
                     f"{_fmt(in_table_order('target_att_extreme_deg', m['target_att_extreme_deg']))} |")
    m15 = metrics[Case("ffpd", 0.15).name]
    if bounds["base_pos_mm_lt"] is not None:
        lines += ["", f"Paper, at 15 %: base position < {bounds['base_pos_mm_lt']} mm (ours: "
                  f"{max(abs(v) for v in m15['base_pos_extreme_mm']):.4g}), base attitude < {bounds['base_att_deg_lt']} "
                  f"deg (ours: {max(abs(v) for v in m15['base_att_extreme_deg']):.4g}).", ""]
    return "\n".join(lines)


def _largest(values) -> float:
    return max(abs(v) for v in values)


def _change_pct(a: list, b: list) -> str:
    """Per axis, 100 (|a| - |b|) / |b|: how much a differs from b."""
    return ", ".join(f"{100.0 * (abs(x) - abs(y)) / abs(y):+.2f}" if y else "-" for x, y in zip(a, b))


def table4b(metrics: dict, ref: dict, span: str = "the 60 s mission") -> str:
    """Table 4b: the controllers with compensated arm tracking beside Table 4's planned mode; the FF+PD
    feedforward with the estimated base acceleration; FF+PD with a reaction wheel failing in the plant."""
    paper = ref["paper"]["table4"]
    lines = ["# Table 4b: compensated arm tracking (x, y, z)", "",
             f"Signed extremes over {span}. *planned*: Table 4, the joints follow the plan made for the desired "
             "base pose (the paper's "
             "mechanism). *compensated* (`arm.tracking = 1`): the controller solves both arms' joints again every "
             "control step for the measured base pose carried one step forward (`arm.lead = 1`, the Jacobi "
             "master's delay), so that the target follows its planned inertial path whatever the base does. "
             "Target errors against the plan the joints follow at the same instant (ssp/results.py `plan_rows`); "
             "target attitude as Z-Y-X Euler angles printed in x, y, z order (phi, theta, psi). "
             "*paper*: Hu et al., Table 4.", "",
             "| method | quantity | planned | compensated | change (%) | paper |", "|---|---|---|---|---|---|"]
    for method in TABLE4_CASES:
        plan, comp = metrics[method], metrics.get(Case(method, compensated=True).name)
        if comp is None:
            continue
        for key, label in QUANTITIES:
            a, b = in_table_order(key, plan.get(key)), in_table_order(key, comp.get(key))
            change = _change_pct(b, a) if key in dict(BASE_QUANTITIES) and a and b else "-"
            lines.append(f"| {METHOD_LABELS[method]} | {label} | {_fmt(a)} | {_fmt(b)} | {change} | "
                         f"{_fmt(paper[method][PAPER_KEYS[key]])} |")
    comp = {m: metrics.get(Case(m, compensated=True).name) for m in TABLE4_CASES}
    if all(comp.values()):
        lines += improvement_table("## Improvement of FF+PD, compensated (%, per axis x, y, z)", comp, ref)
        lines += ["", "Compensation takes the base rotation out of the target error (the lever arm), so the "
                  "target errors become those of the arms' tracking of their own command: nanometres here, "
                  "where the plant's joints follow the command exactly. The paper's target errors (1.6x its base "
                  "errors on every axis) are neither this nor the planned mode's lever-arm error; the base columns "
                  "stay the comparable ones, and compensation leaves them as they were."]
    accel = metrics.get(ACCEL_CASE.name)
    if accel is not None:
        m = metrics["ffpd"]
        lines += ["", "## FF+PD with the estimated base acceleration in the feedforward", "",
                  "`ff.base_accel = 1`: the Newton-Euler feedforward gets the base acceleration estimated from the "
                  "measured velocities (differences over one period, low-pass filtered with `ff.accel_tau`) instead "
                  "of zero, so it cancels the arms' inertial reaction to the base's own motion as well: the loop the "
                  "PD closes is the base alone (m_b, J_b), its design model, instead of the base carrying the arms "
                  "and the target (up to ~9 J_b about y and z).", "",
                  "| quantity | zero acceleration (Table 4) | estimated acceleration | change (%) |", "|---|---|---|---|"]
        for key, label in BASE_QUANTITIES:
            lines.append(f"| {label} | {_fmt(m[key])} | {_fmt(accel[key])} | {_change_pct(accel[key], m[key])} |")
    fail = metrics.get(WHEEL_FAILURE_CASE.name)
    if fail is not None:
        m = metrics["ffpd"]
        wheel, t = WHEEL_FAILURE_CASE.wheel_failure
        ratio = max(_largest(fail[k]) / _largest(m[k]) for k, _ in BASE_QUANTITIES)
        lines += ["", f"## FF+PD with reaction wheel {wheel} failing at {t:g} s", "",
                  f"The plant's `wheel.fail_time[{wheel}] = {t:g}`: from then on the wheel gets no motor torque and "
                  f"spins on freely; the plant's `wheel.ok[{wheel}]` goes to 0, the controller sees it at its next "
                  f"step and allocates the torque to the two healthy axis wheels and the oblique backup wheel 4.",
                  "", "| quantity | nominal | wheel failure | change (%) |", "|---|---|---|---|"]
        for key, label in BASE_QUANTITIES + (("peak_wheel_torque_Nm", "peak wheel torque (N m)"),):
            a, b = m.get(key), fail.get(key)
            a, b = (a if isinstance(a, list) else [a]), (b if isinstance(b, list) else [b])
            lines.append(f"| {label} | {_fmt(a)} | {_fmt(b)} | {_change_pct(b, a)} |")
        lines += ["", f"Largest base error of the failed run: {ratio:.3g}x the nominal run's."]
    return "\n".join(lines) + "\n"


def step_table(study: dict) -> str:
    lines = ["# Communication-step study", "",
             "Largest base deviation over the mission (vector of per-axis extremes) for each communication "
             "step h; the change from the next larger step shows convergence.", "",
             "| method | h (ms) | base position (mm) | base attitude (deg) | change pos (mm) | change att (deg) | "
             "wall (s) |", "|---|---|---|---|---|---|---|"]
    for method, rows in study.items():
        prev = None
        for h, m in rows:
            pos, att = np.array(m["base_pos_extreme_mm"]), np.array(m["base_att_extreme_deg"])
            dpos = "-" if prev is None else f"{np.max(np.abs(pos - prev[0])):.3g}"
            datt = "-" if prev is None else f"{np.max(np.abs(att - prev[1])):.3g}"
            lines.append(f"| {METHOD_LABELS[method]} | {h * 1e3:g} | {_fmt(pos)} | {_fmt(att)} | {dpos} | {datt} | "
                         f"{m['wall_time_s']:.2f} |")
            prev = (pos, att)
    return "\n".join(lines) + "\n"



def controller_check(metrics: dict, other: dict, controller: str, other_controller: str) -> dict:
    """Table 4 of two controller FMUs side by side: per case and quantity the largest difference of the
    per-axis maxima, and whether every value prints the same (the tables' 4 significant digits)."""
    cases = {}
    for name in TABLE4_CASES:
        rows = {}
        for key, _ in QUANTITIES:
            a, b = np.asarray(metrics[name][key], dtype=float), np.asarray(other[name][key], dtype=float)
            rows[key] = {"max_abs_difference": float(np.max(np.abs(a - b))), "same_printed": _fmt(a) == _fmt(b)}
        cases[name] = rows
    same = all(r["same_printed"] for rows in cases.values() for r in rows.values())
    worst = max(r["max_abs_difference"] for rows in cases.values() for r in rows.values())
    return {"controller": controller, "other_controller": other_controller, "same_table4": same,
            "max_abs_difference": worst, "cases": cases}


def run_paper(out: Path, fmi: int = 2, master: str = "jacobi", step: float = 0.01, stop: float | None = None,
              step_study: bool = True, analysis: bool = True, build_dir: Path | None = None,
              progress: bool = True, study_steps=STEP_STUDY_STEPS, study_methods=STEP_STUDY_METHODS,
              controller: str = DEFAULT_CONTROLLER, check_controllers: bool = True,
              full_series: bool = False, series_format: str = "npz",
              parameters: dict | None = None) -> dict:
    from tqdm import tqdm

    from satfmu.build import ensure_built
    from satfmu.ssp.run import default_ssp, run_case

    from . import paper_figures as figs
    from .snapshots import snapshot_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    build_dir = ensure_built(build_dir)
    ssp = default_ssp(build_dir)
    t0 = time.perf_counter()
    if analysis:       # the parameters expressed in the parameter set the analysis uses: refused before any run
        from .parameter_settings import analysis_parameters
        analysis_params, analysis_record = analysis_parameters(None, list((parameters or {}).items()))

    other_controller = next(c for c in CONTROLLERS if c != controller)
    jobs = [(c, step, controller) for c in STUDY_CASES]
    if step_study:
        jobs += [(Case(m), h, controller) for m in study_methods for h in study_steps if h != step]
    if check_controllers:
        jobs += [(Case(m), step, other_controller) for m in TABLE4_CASES]
    results, metrics, study, other = {}, {}, {m: [] for m in study_methods}, {}
    bar = tqdm(jobs, desc="paper study", unit="run", disable=not progress)
    for case, h, impl in bar:
        bar.set_postfix_str(f"{case.name}, h = {h * 1e3:g} ms, {impl} controller")
        stem = case.name if h == step else f"{case.name}_h{h * 1e3:g}ms"
        if impl != controller:
            stem += f"_{impl}"
        res = run_case(case, fmi=fmi, controller=impl, master=master, step=h, stop=stop, ssp=ssp,
                       format=series_format, channels=None if full_series else
                       SERIES_CHANNELS if (impl, h) == (controller, step) else (),
                       out=out / "runs", stem=stem, progress=False, parameters=parameters)
        m = res.metrics()
        if impl != controller:
            other[case.name] = m
            continue
        if h == step:
            results[case.name], metrics[case.name] = res, m
        if step_study and case.method in study and case == Case(case.method):
            study[case.method].append((h, m))
    for rows in study.values():
        rows.sort(key=lambda r: -r[0])

    from satfmu.plant import load_parameters

    mission_s = load_parameters().mission.tf
    span, whole = run_span(metrics, mission_s)
    ref = reference_values() if whole else withheld(reference_values())   # shortened: nothing compared
    files = {"metrics": out / "metrics.json", "table4": out / "table4.md", "table5": out / "table5.md"}
    check = controller_check(metrics, other, controller, other_controller) if check_controllers else None
    if check is not None:
        files["controller_check"] = out / "controller_check.json"
        files["controller_check"].write_text(json.dumps(check, indent=2) + "\n")
    files["metrics"].write_text(json.dumps({"cases": metrics, "fmi_version": fmi, "master": master, "step_s": step,
                                            "controller": controller,
                                            "step_study": {k: [{"step_s": h, **m} for h, m in v]
                                                           for k, v in study.items()}}, indent=2) + "\n")
    short = [] if whole else ["", SHORT_NOTE]
    for key, table in (("table4", table4), ("table4b", table4b), ("table5", table5)):
        files[key] = out / f"{key}.md"
        text = table(metrics, ref, span)
        head, _, rest = text.partition("\n")
        files[key].write_text("\n".join([head] + short) + "\n" + rest if short else text)
    if step_study:
        files["step_study"] = out / "step_study.md"
        files["step_study"].write_text(step_table(study))

    fig = out / "figures"
    nominal = {m: results[m] for m in ("ffpd", "pd", "backstepping")}
    labels = {m: METHOD_LABELS[m] for m in nominal}
    files["fig13"] = figs.fig_target_trajectory(results["ffpd"], fig / "fig13_target_trajectory.png",
                                                METHOD_LABELS["ffpd"])
    files["fig14_15"] = figs.fig_joint_angles(results["ffpd"], fig / "fig14_15_joint_angles.png", METHOD_LABELS["ffpd"])
    files["fig16_20_22"] = figs.fig_base_deviation(nominal, labels, fig / "fig16_20_22_base_deviation.png")
    files["fig17_21_23"] = figs.fig_target_error(nominal, labels, fig / "fig17_21_23_target_error.png")
    files["fig18"] = figs.fig_control(results["ffpd"], fig / "fig18_control.png", METHOD_LABELS["ffpd"])
    files["target_error_parts"] = figs.fig_target_error_parts(results["ffpd"], fig / "target_error_parts.png",
                                                              title=METHOD_LABELS["ffpd"])
    comp = Case("ffpd", compensated=True).name
    files["target_error_parts_comp"] = figs.fig_target_error_parts(results[comp], fig / "target_error_parts_comp.png",
                                                                   title=Case("ffpd", compensated=True).label)
    wheel, t_fail = WHEEL_FAILURE_CASE.wheel_failure
    files["wheel_failure"] = figs.fig_wheel_failure(results[WHEEL_FAILURE_CASE.name], results["ffpd"], wheel, t_fail,
                                                    fig / "wheel_failure.png")
    sweep = {Case("ffpd", u).name: results[Case("ffpd", u).name] for u in (0.0,) + tuple(UNCERTAINTIES)}
    sweep_labels = {Case("ffpd", u).name: f"FF+PD, u = {u * 100:g} %" for u in (0.0,) + tuple(UNCERTAINTIES)}
    files["table5_fig"] = figs.fig_base_deviation(sweep, sweep_labels, fig / "table5_uncertainty_base_deviation.png")
    from satfmu.plant import build_model
    files["fig19"] = snapshot_figure(build_model(), figs.snapshot_samples(results["ffpd"]),
                                     fig / "fig19_snapshots.png",
                                     title=f"FF+PD: the combined system over {span}")
    if analysis:
        from .report import write_report
        files["analysis"] = write_report(out / "analysis", record=analysis_record, params=analysis_params,
                                         fmu_dir=build_dir / "fmus")
    files["index"] = out / "index.md"
    index = _index(out, files, metrics, time.perf_counter() - t0, controller, check, len(jobs), span)
    if parameters:       # not the study on the default parameters: say so where the reader starts
        index += ("\nEvery run had these parameters set (`--set` or `--params`), on top of each case's own values: "
                  + ", ".join(f"`{k} = {v}`" for k, v in parameters.items()) + ".\n")
    files["index"].write_text(index)
    return {"metrics": metrics, "files": files, "controller_check": check}


def _index(out: Path, files: dict, metrics: dict, wall: float, controller: str, check: dict | None,
           runs: int, span: str) -> str:
    rel = {k: Path(v).relative_to(out).as_posix() for k, v in files.items() if k != "index"}
    lines = ["# satfmu: the paper's study", "",
             f"Co-simulation of the transposition with the CombinedSystem plant FMU (C) and the "
             f"{CONTROLLER_LABELS[controller]} through the SSP package over {span}: {len(metrics)} study cases"
             + (f" in {runs} runs (with the communication-step study and the other controller's check)"
                if runs > len(metrics) else "") + f", {wall:.0f} s wall time.", "",
             "| FF+PD vs PD | base position max (mm) | base attitude max (deg) |", "|---|---|---|"]
    for m in TABLE4_CASES:
        lines.append(f"| {METHOD_LABELS[m]} | {_fmt(metrics[m]['base_pos_extreme_mm'])} | "
                     f"{_fmt(metrics[m]['base_att_extreme_deg'])} |")
    if check is not None:
        other = CONTROLLER_LABELS[check["other_controller"]]
        if check["same_table4"]:
            verdict = (f"Both controller FMUs gave the same Table 4: the {other} reproduces every value to the "
                       f"printed digits")
        else:
            verdict = (f"**The controller FMUs disagree**: the {other} changes Table 4 (see controller_check.json)")
        lines += ["", f"{verdict} (largest difference of a maximum: {check['max_abs_difference']:.3g} in the "
                      f"table's units)."]
    lines += ["", "Files:", ""] + [f"- [{k}]({v})" for k, v in rel.items()]
    return "\n".join(lines) + "\n"


def register(sub) -> None:
    from satfmu.ssp.cli import add_controller_option, add_parameter_options, add_run_options

    p = sub.add_parser("paper", help="run the paper's study: three controllers, uncertainty sweep, tables, figures",
                       description="Build the FMUs and the .ssp if needed, run FF+PD, PD and Backstepping on the "
                                   "nominal model, FF+PD with 2/5/10/15 % model uncertainty, the three controllers "
                                   "with compensated arm tracking, FF+PD with the estimated base acceleration and "
                                   "FF+PD with a wheel failing at 20 s, then the communication-step study and "
                                   "Table 4 again with the other controller FMU; write metrics.json, table4.md, "
                                   "table4b.md, table5.md, step_study.md, controller_check.json, index.md, the "
                                   "paper's figures and the linear-analysis report.")
    p.add_argument("--out", type=Path, default=Path("build/paper"), help="output folder (default build/paper)")
    add_run_options(p, step=0.01)
    add_controller_option(p)
    add_parameter_options(p, "every run of the study (on top of each case's own values)")
    from satfmu.ssp.cli import add_format_option
    add_format_option(p, "npz")
    p.add_argument("--full-series", action="store_true",
                   help="store every recorded output of every run in runs/ (about 160 MB in npz, 370 MB in csv); "
                        "by default only the study cases' base and target pose, planned target pose, applied "
                        "thrust and wheel torque, wheel speeds and wheel.ok are stored (the step study's and the "
                        "controller check's runs: their metrics), which keeps the folder below 30 MB. The tables "
                        "and figures are the same either way")
    p.add_argument("--no-controller-check", action="store_true",
                   help="skip the re-run of Table 4 with the other controller FMU")
    p.add_argument("--no-step-study", action="store_true", help="skip the communication-step study")
    p.add_argument("--no-analysis", action="store_true", help="skip the linear-analysis report")
    p.set_defaults(func=_cmd_paper)


def _cmd_paper(args: argparse.Namespace) -> int:
    from satfmu.ssp.cli import parameter_values
    from satfmu.ssp.overrides import ParameterFileError

    try:
        parameters = parameter_values(args) or None
    except ParameterFileError as exc:
        print(f"satfmu paper: {exc}", file=sys.stderr)
        return 2
    try:
        res = run_paper(args.out, fmi=args.fmi, master=args.master, step=args.step, stop=args.stop,
                        step_study=not args.no_step_study, analysis=not args.no_analysis,
                        full_series=args.full_series, series_format=args.format,
                        controller=args.controller, check_controllers=not args.no_controller_check,
                        parameters=parameters)
    except AnalysisError as exc:         # a --set value the analysis cannot take
        print(f"satfmu paper: {exc}", file=sys.stderr)
        return 2
    except MasterError as exc:
        print(f"satfmu paper: a run stopped: {exc}", file=sys.stderr)
        return 1
    print((args.out / "table4.md").read_text())
    print(f"written: {res['files']['index']}")
    return 0
