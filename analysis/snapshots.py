"""3-D snapshots of the combined system (the paper's Fig. 19).

Draws the base box, Arm-a (a polyline through its D-H frame origins, the
target box on its tip), Arm-b (polyline through its 60 frames, camera and
line of sight to the capture point) for a list of (time, base pose, joints).
"""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from satfmu.plant import kinematics as kin
from satfmu.plant.model import CombinedSystem

from .plotting import pyplot, save

#: how draw_system draws each part (matplotlib line properties), also the legend's entries
STYLES = {
    "base": {"color": "0.35", "lw": 0.8},
    "Arm-a (D-H frame origins)": {"color": "tab:blue", "lw": 2.0, "marker": "o", "ms": 2.5},
    "Arm-b": {"color": "tab:green", "lw": 1.5},
    "target": {"color": "tab:red", "lw": 0.8},
    "camera": {"color": "tab:orange", "ls": "none", "marker": "o", "ms": 3},
    "line of sight": {"color": "tab:orange", "lw": 0.7, "ls": "--"},
}


def box_edges(size, R: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
    """The 12 edges of a box of the given size centred at p with rotation R, as 2x3 point arrays."""
    half = np.asarray(size) / 2.0
    corners = {c: p + R @ (half * np.array(c)) for c in itertools.product((-1, 1), repeat=3)}
    edges = []
    for a, b in itertools.combinations(corners, 2):
        if sum(x != y for x, y in zip(a, b)) == 1:
            edges.append(np.array([corners[a], corners[b]]))
    return edges


def draw_system(ax, model: CombinedSystem, r_base, R_base, q, color_alpha: float = 1.0) -> None:
    p = model.params
    for e in box_edges(p.base.box_size, R_base, r_base):
        ax.plot(*e.T, **STYLES["base"], alpha=color_alpha)
    frames = kin.body_poses(model, r_base, R_base, q)
    a, b = frames["arm_a"], frames["arm_b"]
    ax.plot(*a.p.T, **STYLES["Arm-a (D-H frame origins)"], alpha=color_alpha)
    ax.plot(*b.p.T, **STYLES["Arm-b"], alpha=color_alpha)
    target = kin.target_pose(model, r_base, R_base, q)
    for e in box_edges(p.target.box_size, target.R, target.p):
        ax.plot(*e.T, **STYLES["target"], alpha=color_alpha)
    cam = kin.monitoring_pose(model, r_base, R_base, q)
    ax.plot(*np.array([cam.p, a.p[-1]]).T, **STYLES["line of sight"], alpha=color_alpha)
    ax.plot(*np.array([cam.p]).T, **STYLES["camera"], alpha=color_alpha)


def snapshot_figure(model: CombinedSystem, samples, path: Path, title: str | None = None) -> Path:
    """samples: iterable of (t, r_base, R_base, q). One 3-D panel per sample, same axes limits, and a
    legend of the parts (base, arms, target, camera, line of sight from the camera to the capture point).

    Parameters
    ----------
    model : CombinedSystem
        The kinematic model drawn.
    samples : iterable of tuple
        (t, r_base, R_base, q) of each panel.
    path : Path
        The PNG file.
    title : str, optional
        The figure's title.

    Returns
    -------
    Path
        The file written (:func:`save`).
    """
    from matplotlib.lines import Line2D

    samples = list(samples)
    cols = 3
    rows = (len(samples) + cols - 1) // cols
    fig = pyplot().figure(figsize=(4.2 * cols, 3.8 * rows + 0.4))
    lo, hi = np.array([-1.2, -1.4, -1.4]), np.array([5.6, 1.6, 1.8])
    for k, (t, r_b, R_b, q) in enumerate(samples):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        draw_system(ax, model, np.asarray(r_b), np.asarray(R_b), np.asarray(q))
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(hi - lo)
        ax.set_title(f"t = {t:g} s", fontsize=9)
        ax.set_xlabel("x (m)", fontsize=7)
        ax.set_ylabel("y (m)", fontsize=7)
        ax.set_zlabel("z (m)", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=22, azim=-58)
    if title:
        fig.suptitle(title)
    fig.legend([Line2D([], [], **style) for style in STYLES.values()], list(STYLES), loc="lower center",
               ncol=len(STYLES), fontsize=8, frameon=False)
    return save(fig, path, grid=False, rect=(0, 0.4 / fig.get_figheight(), 1, 1))
