"""The self-contained HTML page of `satfmu analyze` (``analysis.html``).

:func:`write_html` renders ``templates/analysis.html.j2`` with jinja2, autoescaped: every value the
page shows (numbers, notes, file paths, the user's settings) is text, escaped by jinja2, never
markup. This module only prepares those values (numbers formatted, table rows, the figures as
base64 ``data:`` URIs, so the page needs no other file); the prose and the layout are the template's.
"""
from __future__ import annotations

import base64
import math
from pathlib import Path

import numpy as np
from jinja2 import Environment, FileSystemLoader, StrictUndefined

from .channels import CHANNELS

TEMPLATES = Path(__file__).with_name("templates")
TEMPLATE = "analysis.html.j2"
#: the channel table's columns, as named in analysis.json
CHANNEL_KEYS = ["gain_margin_db", "phase_crossover_rad_s", "phase_margin_deg", "gain_crossover_rad_s",
                "delay_margin_s", "Ms", "Mt", "bandwidth_rad_s", "zeta", "wn_rad_s"]


def fmt(x, digits: int = 4) -> str:
    """A value as the page shows it.

    Parameters
    ----------
    x : object
        None, a bool, a number or anything else (shown as ``str(x)``).
    digits : int
        Significant digits of a finite number.

    Returns
    -------
    str
        "n/a" for None, "yes"/"NO" for a bool, "∞" for a non-finite number (JSON's null is None).
    """
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return "\u221e"
        return f"{x:.{digits}g}"
    return str(x)


def _image(path: Path, alt: str) -> dict:
    return {"alt": alt, "src": "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")}


def _dominant(c: dict) -> str:
    d = c["dominant_mode_with_actuators"]
    return f"{fmt(d['zeta'])} / {fmt(d['wn_rad_s'])}" if d["zeta"] is not None else d["kind"]


def _parameter_set(doc: dict) -> str:
    """Which parameter set the analysis is about: the file, the settings applied, the ones not used."""
    text = doc["parameter_file"] or "the reference set (plant/reference_model.json)"
    if doc.get("parameters"):
        text += "; settings: " + ", ".join(f"{k} = {v}" for k, v in doc["parameters"].items())
    if doc.get("ignored_parameters"):
        text += "; not used by the linear analysis: " + ", ".join(doc["ignored_parameters"])
    return text


def _assumption_rows(doc: dict) -> list:
    a = doc["assumptions"]
    op = a["operating_point"]
    delay = a["delay"]
    rows = [["actuator lags", f"thrusters {a['thruster_lag_s']} s, wheels {a['wheel_lag_s']} s"],
            ["delay", f"{delay['seconds']} s, {delay['model']}"
                      + (f", Pade order {delay['pade_order']}" if delay["pade_order"] else "")],
            ["operating point", f"{op['source']}; base at its desired pose, at rest; built-in disturbance off; "
                                f"thrusters at a bias of {op['thrust_bias_N'][0]} N each (net wrench "
                                f"{fmt(float(np.linalg.norm(op['thrust_bias_net_wrench'])))})"],
            ["plant", a["plant"]], ["actuators", a["actuators"]], ["controller", a["controller"]],
            ["channel model", a["channel_model"]]]
    if "parameter_file" in doc:           # what write_report's record adds (satfmu analyze, satfmu paper)
        rows.insert(0, ["parameter set", _parameter_set(doc)])
    return rows


def _channel_rows(doc: dict) -> list:
    return [[n] + [fmt(c.get(k)) for k in CHANNEL_KEYS] + [_dominant(c), fmt(c["inertia"], 6),
                                                          fmt(c["inertia_at_crossover"], 6)]
            for n, c in doc["channels"].items()]


def _variant_rows(doc: dict) -> list:
    return [[n, vn, fmt(v["inertia"], 6), "\u221e" if v.get("gain_margin_infinite") else fmt(v["gain_margin_db"]),
             fmt(v["phase_crossover_rad_s"]), fmt(v["phase_margin_deg"]), fmt(v["delay_margin_s"]), fmt(v["Ms"]),
             fmt(v["zeta"]), fmt(v["wn_rad_s"]), _dominant(v)]
            for n, c in doc["channels"].items() for vn, v in c["variants"].items()]


def _sensitivity_rows(doc: dict) -> list:
    sens = doc["sensitivity"]
    return [[g, sens[g]["uncertain_quantity"], fmt(sens[g]["dzeta_rel"], 8), fmt(sens[g]["dwn_rel"], 8),
             fmt(sens[g]["dzeta_rel_with_actuators"]), fmt(sens[g]["dwn_rel_with_actuators"]),
             fmt(100 * sens[g]["plus10pct_change_zeta"]), fmt(100 * sens[g]["plus10pct_change_wn"])]
            for g in ("position", "attitude")]


def _error_bound_rows(doc: dict) -> list:
    eb = doc["error_bound"]
    rows = []
    for g, scale, unit, force in (("position", 1e3, "mm", "N"), ("attitude", 180 / math.pi, "deg", "N.m")):
        e, b = eb[g], eb["bound"][g]
        rows.append([g, f"{fmt(b['disturbance_norm'])} {force}", fmt(b["lambda_min_Kp"]),
                     f"{fmt(scale * e['bound'])} {unit}", f"{fmt(scale * np.linalg.norm(e['predicted_error']))} {unit}",
                     f"{fmt(scale * e['settled_error_norm'])} {unit}", fmt(e["rel_deviation_from_prediction"]),
                     fmt(e["within_bound"])])
    return rows


def _mission_rows(doc: dict) -> list | None:
    if "mission" not in doc:
        return None
    return [[fmt(r["time_s"])]
            + [f"{fmt(r['channels'][n]['gain_margin_db'])} / {fmt(r['channels'][n]['phase_margin_deg'])}"
               for n in CHANNELS]
            + [fmt(r["stiffness_rel"]), fmt(r["damping_rel"]), fmt(r["closed_loop_stable"])]
            for r in doc["mission"]["rows"]]


def _reference_rows(doc: dict) -> list:
    return [[c["check"], fmt(c["expected"]), fmt(c["got"], 6), fmt(c["tolerance"]), c["unit"], fmt(c["ok"]),
             c["note"]] for c in doc["reference_checks"]]


_CAPTIONS = {
    "bode_position": "Bode plots of the position channels with the margins marked",
    "bode_attitude": "Bode plots of the attitude channels with the margins marked",
    "nyquist": "Nyquist plots (zoom around -1)",
    "sensitivity": "damping ratio and natural frequency versus uncertainty",
    "pole_migration": "pole migration with uncertainty",
    "error_bound": "error norm of the co-simulation against the Eq. 44 bound",
    "linear_vs_fmu": "thrust pulse: FMU against the linear model",
}


def render_html(doc: dict, figures: dict) -> str:
    """The page as a string.

    Parameters
    ----------
    doc : dict
        The analysis.json document (:func:`.report.to_json`, with what write_report adds).
    figures : dict
        {name: PNG path} of :func:`.report_figures.make_figures`; every one is embedded.

    Returns
    -------
    str
        The HTML page, self-contained (no link to any other file).

    Raises
    ------
    jinja2.UndefinedError
        If ``doc`` lacks a value the page shows (StrictUndefined: never a silently empty cell).
    """
    env = Environment(loader=FileSystemLoader(TEMPLATES), autoescape=True, undefined=StrictUndefined)
    env.filters["fmt"] = fmt
    dec = doc["decoupling"]
    return env.get_template(TEMPLATE).render(
        doc=doc, lz=doc["linearization"], dec=dec, channels=list(CHANNELS),
        com_offset=", ".join(fmt(x, 3) for x in dec["com_offset_m"]),
        assumptions=_assumption_rows(doc),
        channel_headers=["channel"] + CHANNEL_KEYS + ["zeta / wn with lag+delay", "H_ii", "1/(H^-1)_ii"],
        channel_rows=_channel_rows(doc), variant_rows=_variant_rows(doc), sensitivity_rows=_sensitivity_rows(doc),
        error_bound_rows=_error_bound_rows(doc), mission_rows=_mission_rows(doc), reference_rows=_reference_rows(doc),
        images={name: _image(path, _CAPTIONS[name]) for name, path in figures.items()})


def write_html(doc: dict, figures: dict, path: str | Path) -> Path:
    """Write :func:`render_html` of ``doc`` and ``figures`` to ``path`` (UTF-8); returns the path.

    Parameters
    ----------
    doc, figures
        As for :func:`render_html`.
    path : str or Path
        The HTML file to write.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.write_text(render_html(doc, figures), encoding="utf-8")
    return path
