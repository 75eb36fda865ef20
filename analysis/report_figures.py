"""The figures of the linear-analysis report (`satfmu analyze`): Bode and Nyquist plots of the six
loop-at-a-time channels with their margins, the sensitivity to mass and inertia uncertainty and the pole
migration, the Eq. 44 error bound against the co-simulation, and the linear model against the FMU.
"""
from __future__ import annotations

import math
from pathlib import Path

import control as ct
import numpy as np

from . import channels as ch
from .channels import CHANNELS
from .plotting import pyplot, save


def make_figures(res: dict, fig_dir: Path) -> dict:
    """Write the report's PNG figures.

    Parameters
    ----------
    res : dict
        The result of :func:`.report.run_analysis` (with its live objects: the loops, the runs).
    fig_dir : Path
        Folder the PNG files are written into (created if missing).

    Returns
    -------
    dict
        {name: path} of the figures: bode_position, bode_attitude, nyquist, sensitivity, pole_migration,
        error_bound, linear_vs_fmu.
    """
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
    from matplotlib.lines import Line2D         # matplotlib only when drawing (the CLI imports this module)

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
