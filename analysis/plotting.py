"""The matplotlib set-up every figure of the toolchain shares.

:func:`pyplot` selects the non-interactive Agg backend (figures are only ever written to files, also on
a machine without a display) and returns ``matplotlib.pyplot``; :func:`save` writes a figure with the
project's layout and closes it; :func:`legend_right` puts a panel's legend beside it, off the data.
analysis/paper_figures.py, analysis/report_figures.py, analysis/snapshots.py and
analysis/montecarlo/report.py draw through them.
"""
from __future__ import annotations

from pathlib import Path

#: resolution of every PNG the toolchain writes
DPI = 110


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend.

    Returns
    -------
    module
        ``matplotlib.pyplot``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path, grid: bool = True, dpi: int = DPI, rect=(0, 0, 1, 1)) -> Path:
    """Lay the figure out, write it as a PNG (parent folders created) and close it; returns the path.

    ``grid``: a light grid on every 2-D panel (panels that set their own grid, e.g. a log axis with
    minor lines, pass False). The layout is the figure's own engine when it was created with one
    (``layout="constrained"``, which makes room for legends beside the panels), otherwise
    tight_layout within ``rect`` (figure fractions left, bottom, right, top: room for a figure legend).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; closed afterwards.
    path : str or Path
        The PNG file.
    grid : bool, optional
        A light grid on every 2-D panel (default True).
    dpi : int, optional
        Resolution (default :data:`DPI`).
    rect : tuple of float, optional
        The tight_layout rectangle (default the whole figure).

    Returns
    -------
    Path
        `path`.
    """
    if grid:
        for ax in fig.axes:
            if ax.name == "rectilinear":
                ax.grid(alpha=0.3)
    if fig.get_layout_engine() is None:
        fig.tight_layout(rect=rect)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


def legend_right(ax, fontsize: float = 8, **kwargs):
    """The panel's legend beside it, outside the data (a figure made with ``layout="constrained"``
    makes room for it).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    fontsize : float, optional
        The legend's font size (default 8).
    **kwargs
        Passed to ``ax.legend``.

    Returns
    -------
    matplotlib.legend.Legend
        The legend.
    """
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=fontsize, **kwargs)
