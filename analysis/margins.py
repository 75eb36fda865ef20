"""Stability margins of one SISO loop: gain and phase margins, delay margin, Ms, Mt, bandwidth.

Generic: nothing here knows the robot. A loop is a python-control SISO system
(transfer function or state space, continuous or discrete) or a
:class:`LoopResponse` (any callable giving L(jw), or L(e^{jwT}) for a sampled
loop); the channel models of :mod:`.channels` build the loops and call
:func:`loop_margins`.

Definitions (paper Eq. 47-49): the phase crossover w_pc solves
arg L(j w_pc) = -180 deg, the gain margin is 1/|L(j w_pc)|; the gain crossover
w_gc solves |L(j w_gc)| = 1, the phase margin is 180 deg + arg L(j w_gc) and
the delay margin is phase margin / w_gc. Ms = max |1/(1+L)|, Mt = max |L/(1+L)|,
bandwidth = first frequency where |L/(1+L)| falls 3 dB below its DC value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq, minimize_scalar

#: the closed-loop bandwidth is where |T| falls 3 dB below its DC value (python-control's `bandwidth` convention)
BANDWIDTH_DROP = 10.0 ** (-3.0 / 20.0)


@dataclass
class LoopResponse:
    """A SISO loop given by its frequency response.

    Parameters
    ----------
    fn : callable
        ``fn(w)`` returns L(jw) (or L(e^{jwT}) if ``dt`` is set) for an array of frequencies w in rad/s.
    dt : float or None
        Sample period of a discrete loop in s; None for a continuous one.
    """
    fn: object
    dt: float | None = None

    def __call__(self, w) -> np.ndarray:
        """The complex response at the frequencies ``w`` (rad/s) as a 1-D array."""
        return np.asarray(self.fn(np.atleast_1d(np.asarray(w, dtype=float))), dtype=complex).reshape(-1)


def as_response(L) -> LoopResponse:
    """A python-control SISO system (or a LoopResponse) as a LoopResponse.

    Parameters
    ----------
    L : control.LTI or LoopResponse
        The loop; a discrete system keeps its sample period.

    Returns
    -------
    LoopResponse
        ``L`` itself if it is one already.
    """
    if isinstance(L, LoopResponse):
        return L
    dt = L.dt if L.isdtime(strict=True) else None
    return LoopResponse(lambda w: ct.frequency_response(L, w).complex, dt)


def _grid(L: LoopResponse) -> np.ndarray:
    """The logarithmic frequency grid the crossovers and peaks are first located on (rad/s)."""
    if L.dt is not None:
        return np.logspace(-4, math.log10(math.pi / L.dt) - 1e-9, 2000)
    return np.logspace(-4, 5, 3000)


def _refine(f, w_lo: float, w_hi: float) -> float:
    """The root of f between two grid frequencies, by Brent's method on log w."""
    return math.exp(brentq(lambda lw: f(math.exp(lw)), math.log(w_lo), math.log(w_hi), xtol=1e-14, rtol=1e-14))


def loop_margins(L) -> dict:
    """Gain and phase margins, crossovers, delay margin, Ms, Mt and bandwidth of a SISO loop.

    The crossovers are located on python-control's frequency response (a dense
    logarithmic grid) and refined with Brent's method on the exact response at
    single frequencies. Works for any proper SISO loop (transfer function, state
    space or :class:`LoopResponse`, continuous or discrete).

    python-control's ``stability_margins`` gives the same numbers where it can
    take the loop: on a low-order transfer function or state space, and on
    ``ct.frd(L(w), w)`` of any of these loops (the six loop-at-a-time channels of
    the composite-inertia plant agree to 1.6e-9 on a 2000-point grid, 2e-13 on
    20000 points: it interpolates the sampled response, we refine on the exact one;
    tests/test_analysis_channels.py). What it does not give is the margins of a
    loop-at-a-time channel passed as a ``StateSpace``: its default method
    ("best") then takes the crossovers from the roots of the transfer-function
    polynomials of the realisation, of order ~54 for the linearised plant with
    lags and Pade delays, where those roots are not accurate.

    Parameters
    ----------
    L : control.LTI or LoopResponse
        The open loop (negative feedback closes it as L/(1+L)).

    Returns
    -------
    dict
        ``gain_margin`` (inf if the phase never crosses -180 deg), ``gain_margin_db``,
        ``phase_crossover_rad_s`` (NaN without a crossover), ``phase_margin_deg`` (inf if |L| never
        crosses 1), ``gain_crossover_rad_s``, ``delay_margin_s``, ``Ms`` and ``Ms_rad_s``, ``Mt`` and
        ``Mt_rad_s``, ``bandwidth_rad_s`` (NaN if |T| never falls 3 dB below its DC value on the grid).
    """
    L = as_response(L)
    w = _grid(L)
    resp = L(w)
    phase = np.unwrap(np.angle(resp))
    mag = np.abs(resp)

    def phase_at(x, ref):  # phase at x on the branch of the grid's unwrapped phase near ref
        p = float(np.angle(L(x)[0]))
        return p + 2.0 * math.pi * round((ref - p) / (2.0 * math.pi))

    # phase crossovers: arg L = -180 deg + k 360 deg (Eq. 47-48)
    gm, wpc = math.inf, math.nan
    ks = range(math.floor((phase.min() + math.pi) / (2 * math.pi)) - 1,
               math.ceil((phase.max() + math.pi) / (2 * math.pi)) + 1)
    for k in ks:
        target = -math.pi + 2.0 * math.pi * k
        s = np.sign(phase - target)
        for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
            wc = _refine(lambda x, i=i: phase_at(x, phase[i]) - target, w[i], w[i + 1])
            g = 1.0 / abs(L(wc)[0])  # Eq. 49
            if g < gm:
                gm, wpc = g, wc
    if L.dt is not None:
        # a sampled loop is real at the Nyquist frequency (z = -1): a negative value is a phase crossover there
        w_ny = math.pi / L.dt
        l_ny = L(w_ny)[0]
        if l_ny.real < 0.0 and abs(l_ny.imag) <= 1e-9 * abs(l_ny) and 1.0 / abs(l_ny) < gm:
            gm, wpc = 1.0 / abs(l_ny), w_ny
    # gain crossovers: |L| = 1; phase margin and delay margin
    pm, wgc, dm = math.inf, math.nan, math.inf
    s = np.sign(mag - 1.0)
    for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
        wc = _refine(lambda x: abs(L(x)[0]) - 1.0, w[i], w[i + 1])
        p = math.degrees(phase_at(wc, phase[i])) + 180.0
        p = (p + 180.0) % 360.0 - 180.0
        if p < pm:
            pm, wgc = p, wc
        dm = min(dm, math.radians(p) / wc)
    # peaks of |S| and |T|
    S = 1.0 / np.abs(1.0 + resp)
    T = mag * S

    def peak(values, fn):
        i = int(np.argmax(values))
        lo, hi = w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]
        res = minimize_scalar(lambda lw: -fn(math.exp(lw)), bounds=(math.log(lo), math.log(hi)), method="bounded",
                              options={"xatol": 1e-12})
        return max(float(values[i]), -float(res.fun)), math.exp(res.x)

    Ms, w_ms = peak(S, lambda x: 1.0 / abs(1.0 + L(x)[0]))
    Mt, w_mt = peak(T, lambda x: abs(L(x)[0]) / abs(1.0 + L(x)[0]))
    t_dc = T[0]
    below = np.nonzero(T < t_dc * BANDWIDTH_DROP)[0]
    bw = math.nan
    if len(below):
        i = int(below[0])
        bw = _refine(lambda x: abs(L(x)[0]) / abs(1.0 + L(x)[0]) - t_dc * BANDWIDTH_DROP,
                     w[i - 1], w[i])
    return {
        "gain_margin": gm, "gain_margin_db": 20.0 * math.log10(gm) if math.isfinite(gm) else math.inf,
        "phase_crossover_rad_s": wpc, "phase_margin_deg": pm, "gain_crossover_rad_s": wgc,
        "delay_margin_s": dm, "Ms": Ms, "Ms_rad_s": w_ms, "Mt": Mt, "Mt_rad_s": w_mt, "bandwidth_rad_s": bw,
    }


__all__ = ["BANDWIDTH_DROP", "LoopResponse", "as_response", "loop_margins"]
