"""Figures of the paper's study (Figs. 13-23), drawn from co-simulation results.

Every function takes :class:`satfmu.ssp.Result` objects (arrays by ``component.variable``)
and writes one PNG; nothing here runs a simulation.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from satfmu.plant.rotations import euler_xyz_to_matrix
from satfmu.ssp.results import (TARGET_ERROR_PART_LABELS, TARGET_ERROR_PARTS, plan_rows, target_error_parts,
                                tracking_error, wrap_angle)

from ..docstrings import parameters_from
from .plotting import legend_right, pyplot, save

AXES = ("x", "y", "z")
#: the arguments the figure functions share, described once
FIGURE_PARAMETERS = {
    "result": ("satfmu.ssp.Result", "The run."),
    "results": ("dict", "Name -> :class:`satfmu.ssp.Result`, one line each."),
    "labels": ("dict", "Name -> the legend label of its line."),
    "path": ("str or Path", "The PNG to write."),
    "title": ("str or None", "The run named in the suptitle (none when None)."),
}
figure_parameters = parameters_from(FIGURE_PARAMETERS, returns=("Path", "The PNG written."))


def _panels(nrows: int, ncols: int, figsize, title: str | None = None, **kwargs):
    """A figure of panels laid out by matplotlib's constrained layout (room for legends beside the
    panels), the run it shows named in its suptitle when ``title`` is given."""
    fig, axes = pyplot().subplots(nrows, ncols, figsize=figsize, layout="constrained", **kwargs)
    if title:
        fig.suptitle(title)
    return fig, axes


def _finish(fig, axes, path, labels, ncols=(1, 1, 1)) -> Path:
    """Label each panel of a row against time, ``labels``: its (ylabel, title); put its legend
    (``ncols`` columns) on its right; write the PNG."""
    for ax, (ylabel, title), ncol in zip(axes, labels, ncols):
        ax.set(xlabel="t (s)", ylabel=ylabel, title=title)
        legend_right(ax, ncol=ncol)
    return save(fig, path)


def base_deviation(result) -> tuple[np.ndarray, np.ndarray]:
    """Base position deviation (mm) and X-Y-Z Euler deviation (deg) from the initial pose."""
    r = result.vector("plant.base.r")
    e = result.vector("plant.base.euler")
    return (r - r[0]) * 1e3, np.degrees(wrap_angle(e - e[0]))


def target_error(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time, target centroid position error (mm) and Z-Y-X Euler error (deg, psi, theta, phi) against
    the plan the plant's joints follow at each instant (:func:`satfmu.ssp.results.plan_rows`)."""
    dp = tracking_error(result, "plant.target.r", "controller.target_des.r")
    de = tracking_error(result, "plant.target.euler", "controller.target_des.euler")
    return result.time[:len(dp)], dp * 1e3, np.degrees(wrap_angle(de))


@figure_parameters
def fig_target_trajectory(result, path, title: str | None = None) -> Path:
    """Fig. 13: the target centroid's planned and simulated pose; ``title``: the run (its controller)."""
    fig, axes = _panels(1, 2, (11, 3.8), title)
    t = result.time
    rows = plan_rows(result)               # the plan the plant's joints follow at each instant
    des_r, des_e = result.vector("controller.target_des.r")[rows], result.vector("controller.target_des.euler")[rows]
    for i, name in enumerate(AXES):
        axes[0].plot(t, result.vector("plant.target.r")[:, i], label=f"{name} (plant)")
        axes[0].plot(t[:len(rows)], des_r[:, i], "k:", lw=1)
    for i, name in enumerate(("psi (z)", "theta (y)", "phi (x)")):
        axes[1].plot(t, np.degrees(result.vector("plant.target.euler")[:, i]), label=name)
        axes[1].plot(t[:len(rows)], np.degrees(des_e[:, i]), "k:", lw=1)
    return _finish(fig, axes, path, [("position (m)", "target centroid position (dotted: plan)"),
                                     ("Z-Y-X Euler (deg)", "target attitude (dotted: plan)")])


@figure_parameters
def fig_joint_angles(result, path, title: str | None = None) -> Path:
    """Figs. 14-15: planned joint angles of Arm-a (7) and Arm-b (10 active); ``title``: the run."""
    fig, axes = _panels(1, 2, (12, 3.9), title)
    t = result.time
    for i in range(7):
        axes[0].plot(t, np.degrees(result[f"controller.armA.q[{i + 1}]"]), label=f"q{i + 1}")
    for i in range(10):
        seg, kind = divmod(i, 2)
        axes[1].plot(t, np.degrees(result[f"controller.armB.q[{i + 1}]"]), label=f"{'py'[kind]}{seg + 1}")
    return _finish(fig, axes, path, [("deg", "Arm-a joint angles"), ("deg", "Arm-b active joint angles (pitch p, yaw y)")],
                   ncols=(1, 2))


def _pose_grid(results: dict, labels: dict, series, titles, path) -> Path:
    """2 x 3 panels, position (mm) on top and attitude (deg) below, one line per result.

    series(result) -> (t, position (n, 3), attitude (n, 3)); titles: three (top, bottom) title pairs."""
    fig, axes = _panels(2, 3, (13, 5.8), sharex=True)
    for name, res in results.items():
        t, dp, de = series(res)
        for i in range(3):
            axes[0, i].plot(t, dp[:, i], label=labels[name])
            axes[1, i].plot(t, de[:, i], label=labels[name])
    for i, (top, bottom) in enumerate(titles):
        axes[0, i].set(title=top, ylabel="mm")
        axes[1, i].set(title=bottom, ylabel="deg", xlabel="t (s)")
    legend_right(axes[0, 2])
    return save(fig, path)


@figure_parameters
def fig_base_deviation(results: dict, labels: dict, path) -> Path:
    """Figs. 16, 20, 22: base position and attitude deviations, one line style per controller."""
    return _pose_grid(results, labels, lambda res: (res.time, *base_deviation(res)),
                      [(f"base position, inertial {a}", f"base attitude about {a} (X-Y-Z Euler)") for a in AXES], path)


@figure_parameters
def fig_target_error(results: dict, labels: dict, path) -> Path:
    """Figs. 17, 21, 23: target centroid tracking errors against the plan the joints follow; one
    column per axis x, y, z: the Z-Y-X Euler errors (psi, theta, phi) are drawn reversed, phi (about
    x) under x, as in the tables."""
    def series(res):
        t, dp, de = target_error(res)
        return t, dp, de[:, ::-1]
    return _pose_grid(results, labels, series,
                      [(f"target position error, inertial {a}", f"target attitude error, {e}")
                       for a, e in zip(AXES, ("phi (x)", "theta (y)", "psi (z)"))], path)


#: each part of the target position error as ssp.results.target_error_parts defines it
PART_FORMULAS = {"base_translation": r"$r_b - r_d$", "base_rotation": r"$(R_b - R_d)\,\rho_d$",
                 "arm_tracking": r"$R_b\,(\rho - \rho_d)$"}


@figure_parameters
def fig_target_error_parts(result, path, title: str | None = None) -> Path:
    """The target centroid position error p_t - p_d and its three parts
    (:func:`satfmu.ssp.results.target_error_parts`), one panel per inertial axis; ``title``: the case."""
    parts = target_error_parts(result)
    fig, axes = _panels(1, 3, (13, 4.2), f"{title}: target position error" if title else None, sharex=True)
    for i, a in enumerate(AXES):
        ax = axes[i]
        ax.plot(parts["time"], parts["total"][:, i] * 1e3, "k", lw=2.2, alpha=0.45, label=r"total $p_t - p_d$")
        for k in TARGET_ERROR_PARTS:
            ax.plot(parts["time"], parts[k][:, i] * 1e3, lw=1,
                    label=f"{TARGET_ERROR_PART_LABELS[k]} {PART_FORMULAS[k]}")
        ax.set(title=f"inertial {a}", xlabel="t (s)", ylabel="mm")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8)
    return save(fig, path)


@figure_parameters
def fig_control(result, path, title: str | None = None) -> Path:
    """Fig. 18: commanded force and torque, the feedforward part, and the wheels' torques; ``title``: the run."""
    fig, axes = _panels(1, 3, (14, 3.9), title)
    t = result.time
    for i, a in enumerate(AXES):
        axes[0].plot(t, result[f"controller.cmd.F[{i + 1}]"], label=f"$F_{a}$")
        axes[0].plot(t, -result[f"controller.ff.F[{i + 1}]"], ":", color=f"C{i}", lw=1)
        axes[1].plot(t, result[f"controller.cmd.T[{i + 1}]"], label=f"$T_{a}$")
        axes[1].plot(t, -result[f"controller.ff.T[{i + 1}]"], ":", color=f"C{i}", lw=1)
    for k in range(4):
        axes[2].plot(t, result[f"controller.wheel.tau[{k + 1}]"], label=f"wheel {k + 1}")
    return _finish(fig, axes, path, [("N", "control force (dotted: -feedforward)"),
                                     ("N m", "control torque (dotted: -feedforward)"),
                                     ("N m", "reaction-wheel motor torques")])


def fig_wheel_failure(failed, nominal, wheel: int, t_fail: float, path, window: float = 10.0) -> Path:
    """The wheel failure's transient: the plant's applied wheel torques and wheel speeds over the mission,
    and the base attitude of the failed run minus the nominal one around the failure (``window`` s each
    side), the failure marked.

    Parameters
    ----------
    failed, nominal : satfmu.ssp.Result
        The run with the failing wheel and the one without.
    wheel : int
        The failing wheel's number.
    t_fail : float
        When it fails (s).
    path : str or Path
        The PNG to write.
    window : float
        The seconds shown each side of the failure.

    Returns
    -------
    Path
        The PNG written.
    """
    fig, axes = _panels(1, 3, (14, 3.9))
    t = failed.time
    for k in range(4):
        axes[0].plot(t, failed[f"plant.wheel.tau_applied[{k + 1}]"], lw=1, label=f"wheel {k + 1}")
        axes[1].plot(t, failed[f"plant.wheel.speed[{k + 1}]"], lw=1, label=f"wheel {k + 1}")
    n = min(len(failed), len(nominal))
    e_f, e_n = base_deviation(failed)[1][:n], base_deviation(nominal)[1][:n]
    near = np.abs(t[:n] - t_fail) <= window
    for i, a in enumerate(AXES):
        axes[2].plot(t[:n][near], (e_f - e_n)[near, i] * 3600.0, lw=1, label=f"about inertial {a}")
    for ax in axes:
        ax.axvline(t_fail, color="k", lw=0.8, ls="--")
    return _finish(fig, axes, path, [("N m", f"applied wheel motor torques (wheel {wheel} fails)"),
                                     ("rad/s", "wheel speeds relative to the base"),
                                     ("arcsec", "base attitude: failed minus nominal run")])


def snapshot_samples(result, times=(0, 12, 24, 36, 48, 60)):
    """(t, r_base, R_base, q) at the given times from a result (base from the plant, joints from the plan).

    Parameters
    ----------
    result : satfmu.ssp.Result
        The run.
    times : sequence of float
        The sample times (s); a time no sample of the result falls on (within half a step) is left out.

    Returns
    -------
    list of tuple
        (t, r_base (3,), R_base (3, 3), q (17,)) per time kept.
    """
    out = []
    rows = plan_rows(result)
    for t in times:
        k = int(np.argmin(np.abs(result.time - t)))
        if abs(result.time[k] - t) > 0.5 * (result.time[1] - result.time[0]) + 1e-9:
            continue
        j = rows[min(k, len(rows) - 1)]    # the plan the plant's joints follow at t (its last one at the end)
        q = np.concatenate([[result[f"controller.armA.q[{i}]"][j] for i in range(1, 8)],
                            [result[f"controller.armB.q[{i}]"][j] for i in range(1, 11)]])
        r = result.vector("plant.base.r")[k]
        R = euler_xyz_to_matrix(result.vector("plant.base.euler")[k])
        out.append((float(t), r, R, q))
    return out
