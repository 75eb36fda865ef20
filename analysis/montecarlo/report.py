"""Statistics, figures and the Markdown summary of a Monte Carlo campaign.

Everything is computed from ``runs.csv`` alone, so a resumed or extended campaign is summarised
over all its rows (those with an index below the campaign's ``runs``):

* ``summary.json``: per method and metric the mean, standard deviation (ddof 1), 95th and 99th
  percentiles (linear interpolation), maximum, the number of runs with a value and the failures
  (runs of that method without a finite value: failed runs, or a metric the run did not reach);
  Spearman rank correlations (rho, p) of the base errors with every drawn parameter;
* ``figures/``: histograms and empirical CDFs of the maximum base position and attitude errors per
  method, and per error a scatter against the SCATTER_PANELS drawn parameters most correlated with it
  (largest Spearman |rho| of any method), their units from the FMUs' model descriptions;
* ``summary.md``: the campaign, the statistics table, the drawn parameters, the strongest
  correlations, the failures and the figures.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from satfmu.ssp.cases import METHOD_LABELS

from ..plotting import pyplot, save
from .campaign import SENSOR_SEED
from .runs import Prepared, read_runs

#: the metrics summarised (scalars of runs.csv) with their labels
SUMMARY_METRICS = {
    "base_pos_err_mm": "max base position error (mm)",
    "base_att_err_deg": "max base attitude error (deg)",
    "target_pos_err_mm": "max target position error (mm)",
    "target_att_err_deg": "max target attitude error (deg)",
    "peak_thrust_N": "peak applied thrust (N)",
    "peak_thrust_cmd_N": "peak commanded thrust (N)",
    "thrust_saturation_share": "share of steps with saturated thrusters",
    "peak_wheel_torque_Nm": "peak applied wheel torque (N m)",
    "peak_wheel_torque_cmd_Nm": "peak commanded wheel torque (N m)",
    "wheel_saturation_share": "share of steps with saturated wheels",
    "thruster_impulse_Ns": "thruster impulse (N s)",
}
#: the errors the figures show
FIGURE_METRICS = ("base_pos_err_mm", "base_att_err_deg")
#: panels of a scatter figure: the drawn parameters most correlated with the error
SCATTER_PANELS = 6


def _float(text: str) -> float:
    try:
        return float(text) if text != "" else math.nan
    except ValueError:
        return math.nan


def _shown(drawn: list[str]) -> list[str]:
    """The drawn parameters correlated and plotted against the errors (not the noise seed: not a quantity)."""
    return [p for p in drawn if p != SENSOR_SEED]


def statistics(values: np.ndarray) -> dict:
    """mean, std (ddof 1), p95, p99, max and n of the finite values (None when there are none).

    Parameters
    ----------
    values : array_like
        The values; NaN and infinities are left out.

    Returns
    -------
    dict
        ``n``, ``mean``, ``std`` (0 for one value), ``p95``, ``p99`` (linear interpolation), ``max``.
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return {"n": 0, "mean": None, "std": None, "p95": None, "p99": None, "max": None}
    return {"n": int(x.size), "mean": float(x.mean()), "std": float(x.std(ddof=1)) if x.size > 1 else 0.0,
            "p95": float(np.percentile(x, 95)), "p99": float(np.percentile(x, 99)), "max": float(x.max())}


def _rank_correlation(x: np.ndarray, y: np.ndarray) -> dict | None:
    """Spearman's rho and its two-sided p-value (None with fewer than 3 pairs or a constant side)."""
    from scipy.stats import spearmanr

    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return None
    res = spearmanr(x[ok], y[ok])
    if not math.isfinite(res.statistic):
        return None
    return {"rho": float(res.statistic), "p": float(res.pvalue)}


def _correlations(ok: list[dict], metric: str, params: list[str]) -> dict:
    """Spearman's rho and p (or None) of ``metric`` with each parameter over the rows ``ok``."""
    y = np.array([_float(r[metric]) for r in ok])
    return {p: _rank_correlation(np.array([_float(r[p]) for r in ok]), y) for p in params}


def summarize(rows: list[dict], methods, drawn: list[str]) -> dict:
    """The content of summary.json from the rows of runs.csv.

    Parameters
    ----------
    rows : list of dict
        The rows (``read_runs``).
    methods : sequence of str
        The campaign's methods, in its order.
    drawn : list of str
        The drawn parameters (``Prepared.drawn``).

    Returns
    -------
    dict
        ``methods``: per method the runs, ok, failures and per metric of :data:`SUMMARY_METRICS` its
        :func:`statistics` with ``failures``; ``correlations``: per method and error of
        :data:`FIGURE_METRICS` Spearman's rho and p (or None) with every drawn parameter but the
        noise seed.
    """
    out: dict = {"methods": {}, "correlations": {}}
    params = _shown(drawn)
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        ok = [r for r in mine if r["status"] == "ok"]
        entry = {"runs": len(mine), "ok": len(ok), "failures": len(mine) - len(ok), "metrics": {}}
        for metric in SUMMARY_METRICS:
            values = np.array([_float(r[metric]) for r in ok])
            s = statistics(values)
            s["failures"] = len(mine) - s["n"]
            entry["metrics"][metric] = s
        out["methods"][method] = entry
        out["correlations"][method] = {metric: _correlations(ok, metric, params) for metric in FIGURE_METRICS}
    return out


def _values(rows, method, column):
    return np.array([_float(r[column]) for r in rows if r["method"] == method and r["status"] == "ok"])


def parameter_units(prepared: Prepared) -> dict[str, str | None]:
    """The unit of every drawn parameter as its FMU's model description declares it.

    Parameters
    ----------
    prepared : Prepared
        The campaign resolved against its package.

    Returns
    -------
    dict
        ``component.variable`` -> unit (None where the FMU declares none).
    """
    from fmpy import read_model_description

    from satfmu.ssp.run import load_case

    c = prepared.campaign
    wanted = set(prepared.drawn)
    system = load_case("ffpd", fmi=c.fmi, ssp=prepared.ssp, controller=c.controller)
    units = {}
    for comp in system.components:
        for v in read_model_description(str(comp.path), validate=False).modelVariables:
            name = f"{comp.name}.{v.name}"
            if name in wanted:
                units[name] = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
    return units


def _unit_label(unit: str | None) -> str:
    return {None: "no unit", "": "no unit", "1": "relative"}.get(unit, unit)


def _ranked(rows, methods, metric: str, params: list[str]) -> list[tuple[str, dict]]:
    """The parameters by their largest |rho| with ``metric`` over the methods, with rho per method."""
    corr = {m: _correlations([r for r in rows if r["method"] == m and r["status"] == "ok"], metric, params)
            for m in methods}
    ranked = []
    for p in params:
        rho = {m: None if corr[m][p] is None else corr[m][p]["rho"] for m in methods}
        ranked.append((max((abs(v) for v in rho.values() if v is not None), default=-1.0), p, rho))
    ranked.sort(key=lambda x: -x[0])
    return [(p, rho) for _, p, rho in ranked]


def figures(rows: list[dict], methods, drawn: list[str], fig_dir: Path,
            units: dict[str, str | None] | None = None) -> dict[str, Path]:
    """The campaign's figures in ``fig_dir``: histograms, empirical CDFs and the scatter plots.

    Parameters
    ----------
    rows : list of dict
        The rows of runs.csv.
    methods : sequence of str
        The campaign's methods.
    drawn : list of str
        The drawn parameters.
    fig_dir : Path
        The folder of the PNG files (created).
    units : dict, optional
        The drawn parameters' units (:func:`parameter_units`), for the scatter plots' axes.

    Returns
    -------
    dict
        Figure name (``histograms``, ``ecdf``, ``scatter_<error>``) -> its file.
    """
    from matplotlib.ticker import MaxNLocator

    plt = pyplot()
    units = units or {}
    files = {}
    labels = {m: METHOD_LABELS.get(m, m) for m in methods}
    fig, axes = plt.subplots(1, len(FIGURE_METRICS), figsize=(11, 4))
    for ax, metric in zip(axes, FIGURE_METRICS):
        data = {m: _values(rows, m, metric) for m in methods}
        allv = np.concatenate([v[np.isfinite(v)] for v in data.values()] + [np.zeros(0)])
        bins = np.linspace(allv.min(), allv.max(), 31) if allv.size and np.ptp(allv) > 0 else 10
        for m, v in data.items():
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=bins, histtype="step", linewidth=1.5, label=f"{labels[m]} (n = {v.size})")
        ax.set_xlabel(SUMMARY_METRICS[metric])
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(fontsize=8)
    fig.suptitle("Monte Carlo: distribution of the maximum base errors")
    files["histograms"] = save(fig, fig_dir / "errors_histogram.png")

    fig, axes = plt.subplots(1, len(FIGURE_METRICS), figsize=(11, 4))
    for ax, metric in zip(axes, FIGURE_METRICS):
        for m in methods:
            v = np.sort(_values(rows, m, metric))
            v = v[np.isfinite(v)]
            if v.size:
                ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=labels[m])
        ax.set_xlabel(SUMMARY_METRICS[metric])
        ax.set_ylabel("fraction of runs <= x")
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=8)
    fig.suptitle("Monte Carlo: empirical CDF of the maximum base errors")
    files["ecdf"] = save(fig, fig_dir / "errors_ecdf.png")

    params = _shown(drawn)
    if params:
        for metric in FIGURE_METRICS:
            shown = _ranked(rows, methods, metric, params)[:SCATTER_PANELS]
            ncol = min(3, len(shown))
            nrow = math.ceil(len(shown) / ncol)
            fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.3 * nrow + 0.9), squeeze=False,
                                     sharey=True, layout="constrained")
            for k, (ax, (p, rho)) in enumerate(zip(axes.flat, shown)):
                for m in methods:
                    ax.scatter(_values(rows, m, p), _values(rows, m, metric), s=10, alpha=0.7, label=labels[m])
                ax.set_title(p + "\nSpearman rho " + ", ".join("-" if rho[m] is None else f"{rho[m]:+.2f}"
                                                                 for m in methods), fontsize=8)
                ax.set_xlabel(f"value ({_unit_label(units.get(p))})", fontsize=8)
                if k % ncol == 0:       # the rows share their y axis
                    ax.set_ylabel(SUMMARY_METRICS[metric], fontsize=8)
                ax.tick_params(labelsize=7)
                ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
            for ax in list(axes.flat)[len(shown):]:
                ax.axis("off")
            fig.legend(*axes.flat[0].get_legend_handles_labels(), loc="outside lower center", ncol=len(methods),
                       fontsize=8, title="Spearman rho in the titles in this order", title_fontsize=8)
            fig.suptitle(f"{SUMMARY_METRICS[metric]} against the {len(shown)} of {len(params)} drawn parameters "
                         "most correlated with it", fontsize=10)
            files[f"scatter_{metric}"] = save(fig, fig_dir / f"scatter_{metric}.png")
    return files


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.4g}"


def statistics_table(summary: dict) -> str:
    """The statistics of :func:`summarize` as a Markdown table, one row per method and metric.

    Parameters
    ----------
    summary : dict
        :func:`summarize`'s summary.

    Returns
    -------
    str
    """
    lines = ["| method | metric | n | mean | std | p95 | p99 | max | failures |", "|---|---|---|---|---|---|---|---|---|"]
    for method, entry in summary["methods"].items():
        for metric, s in entry["metrics"].items():
            lines.append(f"| {METHOD_LABELS.get(method, method)} | {SUMMARY_METRICS[metric]} | {s['n']} | "
                         f"{_fmt(s['mean'])} | {_fmt(s['std'])} | {_fmt(s['p95'])} | {_fmt(s['p99'])} | "
                         f"{_fmt(s['max'])} | {s['failures']} |")
    return "\n".join(lines)


def markdown(prepared: Prepared, summary: dict, rows: list[dict], files: dict, out: Path) -> str:
    """summary.md: the campaign, the statistics, the parameters, the strongest correlations, the
    failures, the figures and how to replay a run.

    Parameters
    ----------
    prepared : Prepared
        The campaign resolved against its package.
    summary : dict
        :func:`summarize`'s summary.
    rows : list of dict
        The rows summarised.
    files : dict
        :func:`figures`' files.
    out : Path
        The campaign's folder (the figures are linked relative to it).

    Returns
    -------
    str
    """
    c = prepared.campaign
    n_ok = sum(r["status"] == "ok" for r in rows)
    lines = ["# Monte Carlo campaign", "",
             f"{c.runs} draws x {len(c.methods)} controller(s) ({', '.join(METHOD_LABELS.get(m, m) for m in c.methods)}), "
             f"seed {c.seed}; runs to {c.stop if c.stop is not None else 'the mission end (package default)'} s, "
             f"step {c.step if c.step is not None else 'the package default'}, {c.master} master, FMI {c.fmi}; "
             f"package `{prepared.ssp.name}` (SHA-256 {prepared.sha[:12]}). "
             f"{len(rows)} runs in runs.csv: {n_ok} ok, {len(rows) - n_ok} failed.", "",
             "## Statistics", "",
             "Over the runs that completed; errors are the largest magnitude over the three axes of the "
             "signed per-axis extremes of `satfmu run` (base: deviation from the initial pose; target: plant "
             "minus plan).", "", statistics_table(summary), "",
             "## Parameters", "", "| parameter | value |", "|---|---|"]
    lines += [f"| `{v.name}` | {v.spec.describe()} |" for v in prepared.variables]
    params = _shown(prepared.drawn)
    if params:
        level = 0.01 / len(params)
        lines += ["", "## Strongest rank correlations (Spearman) with the base errors", "",
                  f"With {len(params)} parameters some correlations are large by chance: **significant** marks "
                  f"p < 0.01 / {len(params)} (Bonferroni). PD and Backstepping do not use the internal model, "
                  f"so its errors cannot matter to them.", "",
                  "| method | error | parameter | rho | p |", "|---|---|---|---|---|"]
        for method, corr in summary["correlations"].items():
            for metric, by_param in corr.items():
                ranked = sorted(((abs(c["rho"]), p, c) for p, c in by_param.items() if c is not None),
                                reverse=True)[:5]
                lines += [f"| {METHOD_LABELS.get(method, method)} | {metric} | `{p}` | {c['rho']:+.3f} | "
                          f"{c['p']:.2g}{' **significant**' if c['p'] < level else ''} |" for _, p, c in ranked]
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", f"## Failures ({len(failed)})", "", "| index | method | error |", "|---|---|---|"]
        for r in failed[:20]:
            err = r["error"].replace("|", "/")
            lines.append(f"| {r['index']} | {r['method']} | {err[:300]}{'...' if len(err) > 300 else ''} |")
        if len(failed) > 20:
            lines.append(f"| ... | | {len(failed) - 20} more in runs.csv |")
    lines += ["", "## Figures", ""]
    lines += [f"![{k}]({Path(p).relative_to(out).as_posix()})" for k, p in files.items()]
    lines += ["", "## Replay", "", "Any run replays alone, bit for bit: `satfmu montecarlo <the same options> "
              "--replay INDEX --methods METHOD` prints its row and compares it with runs.csv."]
    return "\n".join(lines) + "\n"


def write_report(out: str | Path, prepared: Prepared) -> dict:
    """summary.json, summary.md and figures/ from out/runs.csv (the rows below the campaign's ``runs``).

    Parameters
    ----------
    out : str or Path
        The campaign's folder.
    prepared : Prepared
        The campaign resolved against its package.

    Returns
    -------
    dict
        The summary written to summary.json.

    Raises
    ------
    CampaignError
        When runs.csv cannot be read or is not a runs file.
    """
    out = Path(out)
    c = prepared.campaign
    rows = [r for r in read_runs(out / "runs.csv") if int(r["index"]) < c.runs and r["method"] in c.methods]
    rows.sort(key=lambda r: (int(r["index"]), c.methods.index(r["method"])))
    summary = summarize(rows, c.methods, prepared.drawn)
    summary["campaign"] = c.to_dict()
    summary["ssp_sha256"] = prepared.sha
    files = figures(rows, c.methods, prepared.drawn, out / "figures", parameter_units(prepared))
    summary["figures"] = {k: Path(p).relative_to(out).as_posix() for k, p in files.items()}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    (out / "summary.md").write_text(markdown(prepared, summary, rows, files, out))
    return summary
