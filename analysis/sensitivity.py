"""Sensitivity of damping ratio and natural frequency to mass and inertia uncertainty (paper Eq. 50-55).

A channel M e'' + Kd e' + Kp e = 0 (Eq. 36-37) has wn = sqrt(Kp/M) and
zeta = Kd / (2 sqrt(Kp M)). With the gains fixed and the true mass (inertia)
M0 (1 + delta), both scale as (1 + delta)^-1/2: the normalised sensitivities
(M/zeta) dzeta/dM and (M/wn) dwn/dM are -1/2, and +10 % mass lowers both by
about 5 % (4.65 %), the paper's statement.

Here zeta and wn come from the closed-loop poles computed by python-control,
not from the closed form: for the pure channel they must reproduce it; with
the actuator lag and the delay they are those of the dominant pole pair, and
the sensitivities move away from -1/2 by as much as the actuators matter.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import AnalysisError
from .channels import (CHANNELS, LoopAssumptions, closed_loop_poles,
                       decoupled_loop, dominant_mode, gain_matrices)
from satfmu.plant.parameters import Parameters

#: the paper's closed form of both normalised sensitivities (Eq. 50-55)
PAPER_SENSITIVITY = -0.5
#: default uncertainty range of the sweep (-30 % .. +30 %)
DELTAS = np.round(np.linspace(-0.30, 0.30, 61), 12)
#: relative step of the central difference in ln M: truncation ~h^2 / 6 of the log-derivative
LOG_STEP = 1e-4


def channel_modes(kp: float, kd: float, inertia: float, tau: float, asm: LoopAssumptions | None):
    """(zeta, wn, poles) of one decoupled channel: zeta and wn of its dominant second-order mode
    (NaN where the closed loop has none, see channels.dominant_mode)."""
    poles = closed_loop_poles(decoupled_loop(kp, kd, inertia, tau, asm))
    zeta, wn, _ = dominant_mode(poles)
    return (math.nan, math.nan, poles) if zeta is None else (zeta, wn, poles)


def normalised_sensitivity(kp: float, kd: float, inertia: float, tau: float,
                           asm: LoopAssumptions | None, h: float = LOG_STEP) -> tuple[float, float]:
    """(M/zeta dzeta/dM, M/wn dwn/dM) at M = inertia, by a central difference in ln M (NaN: no mode)."""
    if not 0.0 < h < 0.1:
        raise AnalysisError(f"h: relative step must be in (0, 0.1), got {h!r}")
    zp, wp, _ = channel_modes(kp, kd, inertia * (1.0 + h), tau, asm)
    zm, wm, _ = channel_modes(kp, kd, inertia * (1.0 - h), tau, asm)
    dl = math.log1p(h) - math.log1p(-h)
    return (math.log(zp / zm) / dl, math.log(wp / wm) / dl)


def sweep(kp: float, kd: float, inertia: float, tau: float, asm: LoopAssumptions | None,
          deltas=DELTAS) -> dict:
    """zeta, wn and the closed-loop poles for M = inertia (1 + delta), delta over `deltas`."""
    deltas = np.asarray(deltas, dtype=float)
    if np.any(deltas <= -1.0):
        raise AnalysisError(f"deltas: an uncertainty must be > -100 %, got min {deltas.min()!r}")
    z, w, poles = [], [], []
    for d in deltas:
        zi, wi, pi = channel_modes(kp, kd, inertia * (1.0 + d), tau, asm)
        z.append(zi)
        w.append(wi)
        poles.append(pi)
    return {"delta": deltas, "zeta": np.array(z), "wn": np.array(w), "poles": poles}


def _group(kp, kd, inertia, tau, asm, label) -> dict:
    pure = sweep(kp, kd, inertia, tau, None)
    real = sweep(kp, kd, inertia, tau, asm)
    dz, dw = normalised_sensitivity(kp, kd, inertia, tau, None)
    dz_a, dw_a = normalised_sensitivity(kp, kd, inertia, tau, asm)
    z0, w0, _ = channel_modes(kp, kd, inertia, tau, None)
    z10, w10, _ = channel_modes(kp, kd, 1.1 * inertia, tau, None)
    return {
        "uncertain_quantity": label, "nominal_inertia": inertia, "Kp": kp, "Kd": kd,
        "zeta0": z0, "wn0_rad_s": w0,
        "dzeta_rel": dz, "dwn_rel": dw, "paper_closed_form": PAPER_SENSITIVITY,
        "dzeta_rel_with_actuators": dz_a, "dwn_rel_with_actuators": dw_a,
        "plus10pct_change_zeta": z10 / z0 - 1.0, "plus10pct_change_wn": w10 / w0 - 1.0,
        "curves": {"pure_second_order": pure, "with_actuators": real},
    }


def analyse_sensitivity(params: Parameters, asm: LoopAssumptions, plant_inertia: np.ndarray | None = None) -> dict:
    """Sensitivity of the base channels: the paper's nominal (base-only) design, and per channel of the plant.

    position: mass uncertainty of channel x with M = m_b; attitude: inertia
    uncertainty of channel yaw with M = J_b,zz (the base-only channels are
    identical within each group, since Kp = M kp_bar). With `plant_inertia`
    (the 6x6 locked inertia of the linear plant) each channel is also
    evaluated around its own M_ii.

    Parameters
    ----------
    params : Parameters
        The parameter set (gains, base mass and inertia).
    asm : LoopAssumptions
        The actuator lags and the delay.
    plant_inertia : numpy.ndarray, optional
        The linear plant's 6x6 locked inertia.

    Returns
    -------
    dict
        ``position`` and ``attitude`` groups (with their ``curves``), and per channel when
        `plant_inertia` is given.
    """
    Kp, Kd = gain_matrices(params)
    J = params.base.inertia
    out = {
        "position": _group(Kp[0, 0], Kd[0, 0], params.base.mass, asm.lag(0), asm, "mass m_b (channel x)"),
        "attitude": _group(Kp[5, 5], Kd[5, 5], float(J[2, 2]), asm.lag(5), asm, "inertia J_b,zz (channel yaw)"),
    }
    if plant_inertia is not None:
        per = {}
        for i, name in enumerate(CHANNELS):
            dz, dw = normalised_sensitivity(Kp[i, i], Kd[i, i], float(plant_inertia[i, i]), asm.lag(i), None)
            dz_a, dw_a = normalised_sensitivity(Kp[i, i], Kd[i, i], float(plant_inertia[i, i]), asm.lag(i), asm)
            per[name] = {"inertia": float(plant_inertia[i, i]), "dzeta_rel": dz, "dwn_rel": dw,
                         "dzeta_rel_with_actuators": dz_a, "dwn_rel_with_actuators": dw_a}
        out["per_channel_plant"] = per
    return out


def json_ready(sens: dict) -> dict:
    """The sensitivity result without the bulky pole lists (curves as plain lists).

    Parameters
    ----------
    sens : dict
        :func:`analyse_sensitivity`'s result.

    Returns
    -------
    dict
        The same with the curves as lists.
    """
    out = {}
    for key, group in sens.items():
        if key not in ("position", "attitude"):
            out[key] = group
            continue
        g = {k: v for k, v in group.items() if k != "curves"}
        g["curves"] = {name: {"delta": c["delta"].tolist(), "zeta": c["zeta"].tolist(), "wn_rad_s": c["wn"].tolist()}
                       for name, c in group["curves"].items()}
        out[key] = g
    return out


__all__ = ["PAPER_SENSITIVITY", "DELTAS", "channel_modes", "normalised_sensitivity", "sweep",
           "analyse_sensitivity", "json_ready"]
