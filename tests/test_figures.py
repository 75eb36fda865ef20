"""Every figure the toolchain writes, drawn and looked at by code: the paper's figures (from a
synthetic Result on the controller's real plan of the mission), the analysis report's figures (from
`run_analysis` on the plant FMU), the Fig. 19 snapshots and the Monte Carlo figures (from a small
synthetic runs table).

Each figure is drawn and checked where it would be saved (matplotlib's ``Figure.savefig`` is
replaced), with every warning an error (a tight/constrained layout that could not be applied fails):

* the window extents of its visible texts (titles, axis labels, tick labels, offset texts, legend
  texts, suptitle) do not intersect each other and lie inside the figure;
* a legend hides at most LEGEND_COVER of the drawn length of any line (or of the points of a
  scatter) it could lie over, measured in display coordinates;
* the entries of one legend are distinct;
* titles, axis labels and legends say subscripts with mathtext or words, not "x_I" ("a.b_c", a
  recorded variable's name, is allowed).
"""
from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text

#: the largest fraction of a line's drawn length (or of a scatter's points) a legend may cover
LEGEND_COVER = 0.01
#: texts may touch: boxes are shrunk by this many pixels before intersecting them
TOUCH_PX = 0.5


# --------------------------------------------------------------------------
# what is checked
# --------------------------------------------------------------------------

def _tick_labels(axis) -> list[Text]:
    """The tick labels matplotlib draws: visible, non-empty, at a tick inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    span = (hi - lo) or 1.0
    out = []
    for tick in axis.get_major_ticks() + axis.get_minor_ticks():
        loc = tick.get_loc()
        if loc is None or not lo - 1e-9 * span <= loc <= hi + 1e-9 * span:
            continue
        out += [t for t in (tick.label1, tick.label2) if t.get_visible()]
    return out


def _axes_of(fig) -> list:
    return [ax for ax in fig.axes if ax.get_visible()]


def _legends(fig) -> list:
    legends = [ax.get_legend() for ax in _axes_of(fig)] + list(fig.legends)
    return [leg for leg in legends if leg is not None and leg.get_visible()]


def _owned_texts(fig) -> list[tuple[Text, object]]:
    """Every text of the figure a reader sees, with the axes it belongs to (None: the figure's)."""
    pairs = [(t, None) for t in fig.texts]
    if fig._suptitle is not None:
        pairs.append((fig._suptitle, None))
    for ax in _axes_of(fig):
        own = [ax.title, ax._left_title, ax._right_title] + list(ax.texts)
        for axis in [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else []):
            own += [axis.label, axis.get_offset_text()] + _tick_labels(axis)
        pairs += [(t, ax) for t in own]
    for leg in _legends(fig):
        pairs += [(t, leg.axes) for t in list(leg.get_texts()) + [leg.get_title()]]
    seen, out = set(), []
    for t, ax in pairs:
        if id(t) not in seen and t.get_visible() and t.get_text().strip():
            seen.add(id(t))
            out.append((t, ax))
    return out


def figure_texts(fig) -> list[Text]:
    """Every text of the figure a reader sees."""
    return [t for t, _ in _owned_texts(fig)]


def _intersect(a, b) -> bool:
    return min(a[2], b[2]) - max(a[0], b[0]) > 2 * TOUCH_PX and min(a[3], b[3]) - max(a[1], b[1]) > 2 * TOUCH_PX


def overlapping_texts(fig, renderer) -> list[str]:
    """Pairs of texts whose boxes intersect, texts that leave the figure, and a panel's texts or legend
    drawn over another (2-D) panel."""
    owned = _owned_texts(fig)
    texts = [t for t, _ in owned]
    boxes = np.array([t.get_window_extent(renderer).extents for t in texts]).reshape(-1, 4)
    W, H = fig.bbox.width, fig.bbox.height
    problems = [f"{t.get_text()!r} leaves the figure" for t, (x0, y0, x1, y1) in zip(texts, boxes)
                if x0 < -1 or y0 < -1 or x1 > W + 1 or y1 > H + 1]
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            if _intersect(boxes[i], boxes[j]):
                problems.append(f"{texts[i].get_text()!r} overlaps {texts[j].get_text()!r}")
    panels = [ax for ax in _axes_of(fig) if ax.name in ("rectilinear", "polar")]
    items = [(t.get_text(), ax, box) for (t, ax), box in zip(owned, boxes)]
    items += [("legend", leg.axes, leg.get_window_extent(renderer).extents) for leg in _legends(fig)]
    for name, owner, box in items:
        for ax in panels:
            if owner is not None and ax is not owner and _intersect(box, ax.bbox.extents):
                problems.append(f"{name!r} of {owner.get_title()!r} is drawn over the panel {ax.get_title()!r}")
    return problems


def _densified(xy: np.ndarray, step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` pixels along a polyline (display coordinates) and the length each stands for."""
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy, np.ones(len(xy))
    seg = np.diff(xy, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    n = np.maximum(np.ceil(length / step).astype(int), 1)
    frac = np.concatenate([(np.arange(k) + 0.5) / k for k in n])
    start = np.repeat(np.arange(len(seg)), n)
    return xy[start] + frac[:, None] * seg[start], np.repeat(length / n, n)


def _drawn_data(ax) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, display points, weights) of every line, patch outline and scatter of an axes, clipped to
    the axes."""
    out = []
    for line in ax.lines:
        if not line.get_visible() or len(line.get_xydata()) == 0:
            continue
        pts, w = _densified(line.get_transform().transform(line.get_xydata()))
        out.append((line.get_label(), pts, w))
    for patch in ax.patches:                                # histogram outlines, bars
        if patch.get_visible():
            pts, w = _densified(patch.get_transform().transform(patch.get_path().vertices))
            out.append((patch.get_label() or type(patch).__name__, pts, w))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if hasattr(coll, "get_segments"):                  # LineCollection (vlines, ...)
            for k, seg in enumerate(coll.get_segments()):
                pts, w = _densified(coll.get_transform().transform(seg))
                out.append((f"{coll.get_label()}[{k}]", pts, w))
        else:
            offs = coll.get_offsets()
            if len(offs):
                pts = coll.get_offset_transform().transform(offs)
                out.append((coll.get_label(), pts, np.ones(len(pts))))
    box = ax.bbox
    clipped = []
    for name, pts, w in out:
        inside = ((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1))
        if inside.any():
            clipped.append((name, pts[inside], w[inside]))
    return clipped


def hidden_by_legends(fig, renderer) -> list[str]:
    problems = []
    for leg in _legends(fig):
        lb = leg.get_window_extent(renderer)
        axes = [leg.axes] if leg.axes is not None else _axes_of(fig)
        for ax in axes:
            for name, pts, w in _drawn_data(ax):
                under = ((pts[:, 0] > lb.x0) & (pts[:, 0] < lb.x1) & (pts[:, 1] > lb.y0) & (pts[:, 1] < lb.y1))
                share = w[under].sum() / w.sum()
                if share > LEGEND_COVER:
                    problems.append(f"a legend hides {100 * share:.1f} % of {name!r} in {ax.get_title()!r}")
    return problems


def repeated_legend_entries(fig) -> list[str]:
    problems = []
    for leg in _legends(fig):
        labels = [t.get_text() for t in leg.get_texts()]
        problems += [f"legend entry {s!r} appears {labels.count(s)} times" for s in sorted(set(labels))
                     if labels.count(s) > 1]
    return problems


_LITERAL_SUBSCRIPT = re.compile(r"[A-Za-z]_[A-Za-z0-9{]")


def literal_subscripts(fig) -> list[str]:
    """Titles, axis labels and legend texts with a raw "x_I" outside mathtext (words with a '.' are
    recorded variable names and keep their underscores)."""
    texts = [fig._suptitle] if fig._suptitle is not None else []
    for ax in _axes_of(fig):
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label]
    for leg in _legends(fig):
        texts += list(leg.get_texts())
    problems = []
    for t in texts:
        plain = re.sub(r"\$[^$]*\$", " ", t.get_text())
        words = [w for w in plain.split() if "." not in w and _LITERAL_SUBSCRIPT.search(w)]
        if words:
            problems.append(f"{t.get_text()!r} shows {words} literally")
    return problems


def figure_problems(fig) -> list[str]:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return (overlapping_texts(fig, renderer) + hidden_by_legends(fig, renderer) + repeated_legend_entries(fig)
            + literal_subscripts(fig))


@pytest.fixture
def checked(monkeypatch):
    """Every figure the code under test saves is drawn (its layout engine runs) and checked instead of
    written (``checked`` maps the file name to its problems); warnings are errors meanwhile."""
    found: dict[str, list[str]] = {}

    def savefig(self, fname, *args, **kwargs):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            found[Path(fname).name] = figure_problems(self)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return found


def assert_clean(found: dict, expected: set[str]) -> None:
    assert set(found) == expected
    bad = {name: p for name, p in found.items() if p}
    assert not bad, "\n".join(f"{name}: {msg}" for name, p in bad.items() for msg in p)


# --------------------------------------------------------------------------
# the checks check: a figure with each defect is found out
# --------------------------------------------------------------------------

def test_the_checks_find_each_defect():
    from satfmu.analysis.plotting import pyplot
    plt = pyplot()
    t = np.linspace(0, 10, 200)

    fig, axes = plt.subplots(1, 2, figsize=(4, 2))          # long titles over each other, no layout
    axes[0].set_title("a long title that runs into the other panel's title")
    axes[1].set_title("the other panel's title")
    fig.canvas.draw()
    assert any("overlaps" in p for p in overlapping_texts(fig, fig.canvas.get_renderer()))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4, 3))                   # a legend on the only curve
    ax.plot(t, np.zeros_like(t), label="flat")
    ax.plot(t, 0.1 * np.sin(t), label="flat")
    ax.legend(loc="center")
    ax.set_title("x_I")
    problems = figure_problems(fig)
    assert any("hides" in p for p in problems)
    assert any("appears 2 times" in p for p in problems)
    assert any("literally" in p for p in problems)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4, 3))                   # a clean figure passes
    ax.plot(t, np.sin(t), label="sin")
    ax.plot(t, np.cos(t), label="cos")
    ax.set(title="$x_I$ and plant.base.r_x", xlabel="t (s)", ylabel="m")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    assert figure_problems(fig) == []
    plt.close(fig)


# --------------------------------------------------------------------------
# the toolchain's figures
# --------------------------------------------------------------------------

def synthetic_result(params, plan, method: int, failure: tuple[int, float] | None = None):
    """A Result with every column the paper's figures read, on the controller's plan of the mission
    (every 10th sample, 0.1 s): joints and target plan as planned, the plant's target a small error off
    it, the base deviating like the study's runs (sub-millimetre, sub-0.1 degree, growing with
    ``method`` 0, 1, 2), wrenches and wheel torques of the study's size."""
    from satfmu.ssp.results import Result

    k = np.arange(0, len(plan.t), 10)
    t = plan.t[k]
    s = t / t[-1]
    shape = np.column_stack([np.sin(2 * np.pi * s + ph) - np.sin(ph) for ph in (0.2, 0.5, 0.9)])
    amp = (1.0, 2.5, 1.7)[method]
    cols: dict[str, np.ndarray] = {}

    def vec(name, values):
        for i in range(values.shape[1]):
            cols[f"{name}[{i + 1}]"] = values[:, i]

    r0 = np.asarray(params.base.initial_position, dtype=float)
    e0 = np.asarray(params.base.initial_euler_xyz, dtype=float)
    vec("plant.base.r", r0 + 4e-5 * amp * shape)
    vec("plant.base.euler", e0 + 6e-4 * amp * shape[:, ::-1] * (1 - np.exp(-t / 3))[:, None])
    target = plan.target[k]
    vec("controller.target_des.r", target[:, :3])
    vec("controller.target_des.euler", target[:, 3:])
    vec("plant.target.r", target[:, :3] + 3e-3 * amp * shape)
    vec("plant.target.euler", target[:, 3:] + 1e-3 * amp * shape)
    vec("controller.armA.q", plan.q[k, :7])
    vec("controller.armB.q", plan.q[k, 7:])
    force = 0.4 * np.column_stack([np.sin(2 * np.pi * s) * g for g in (1.0, 1.2, 0.8)])
    vec("controller.cmd.F", force * (1 - np.exp(-t))[:, None])
    vec("controller.ff.F", -1.3 * force)
    vec("controller.cmd.T", 3 * force[:, ::-1])
    vec("controller.ff.T", -4 * force[:, ::-1])
    tau = np.column_stack([np.sin(2 * np.pi * s + ph) * a for ph, a in ((0.3, 0.4), (1.0, 1.3), (2.5, 2.7), (0, 0))])
    speed = np.cumsum(tau, axis=0) * 0.1 * 5
    if failure is not None:
        wheel, t_fail = failure
        off = t >= t_fail
        tau[off, wheel - 1] = 0.0
        speed[off, wheel - 1] = speed[np.argmax(off), wheel - 1]
        tau[off, 3] = 0.5 * np.sin(2 * np.pi * s[off])
    vec("controller.wheel.tau", tau)
    vec("plant.wheel.tau_applied", tau)
    vec("plant.wheel.speed", speed)
    names = list(cols)
    return Result(t, names, np.column_stack([cols[n] for n in names]), info={"master": "jacobi", "completed": True})


@pytest.fixture(scope="module")
def study_results(params):
    from satfmu.analysis.plant_fmu import mission_plan

    plan = mission_plan(params)
    return {m: synthetic_result(params, plan, i) for i, m in enumerate(("ffpd", "pd", "backstepping"))}, plan


def test_paper_figures(study_results, params, model, checked, tmp_path):
    from satfmu.analysis import paper_figures as figs
    from satfmu.analysis.snapshots import snapshot_figure
    from satfmu.ssp.cases import METHOD_LABELS

    results, plan = study_results
    ffpd = results["ffpd"]
    labels = {m: METHOD_LABELS[m] for m in results}
    figs.fig_target_trajectory(ffpd, tmp_path / "fig13.png", title="FF+PD")
    figs.fig_joint_angles(ffpd, tmp_path / "fig14_15.png", title="FF+PD")
    figs.fig_base_deviation(results, labels, tmp_path / "fig16.png")
    figs.fig_target_error(results, labels, tmp_path / "fig17.png")
    figs.fig_control(ffpd, tmp_path / "fig18.png", title="FF+PD")
    figs.fig_target_error_parts(ffpd, tmp_path / "parts.png", title="FF+PD")
    sweep = {f"u{u}": results["ffpd"] if u == 0 else results["backstepping"] for u in (0, 15)}
    figs.fig_base_deviation(sweep, {k: f"FF+PD, u = {k[1:]} %" for k in sweep}, tmp_path / "table5.png")
    failed = synthetic_result(params, plan, 0, failure=(1, 20.0))
    figs.fig_wheel_failure(failed, ffpd, 1, 20.0, tmp_path / "wheel_failure.png")
    snapshot_figure(model, figs.snapshot_samples(ffpd), tmp_path / "fig19.png", title="FF+PD")
    assert_clean(checked, {"fig13.png", "fig14_15.png", "fig16.png", "fig17.png", "fig18.png", "parts.png",
                           "table5.png", "wheel_failure.png", "fig19.png"})


def test_paper_figures_say_which_controller(study_results, monkeypatch, tmp_path):
    """fig13, fig14_15 and fig18 show one run: the label the caller gives is in the figure."""
    from satfmu.analysis import paper_figures as figs

    shown = {}
    monkeypatch.setattr(Figure, "savefig", lambda self, fname, *a, **k: shown.setdefault(
        Path(fname).name, [t.get_text() for t in figure_texts(self)]))
    results, _ = study_results
    for name, draw in (("fig13.png", figs.fig_target_trajectory), ("fig14_15.png", figs.fig_joint_angles),
                       ("fig18.png", figs.fig_control)):
        draw(results["pd"], tmp_path / name, title="PD, compensated tracking")
        assert any("PD, compensated tracking" in s for s in shown[name]), name


def test_snapshots_have_a_legend_of_the_parts(study_results, model, monkeypatch, tmp_path):
    from satfmu.analysis import paper_figures as figs
    from satfmu.analysis.snapshots import snapshot_figure

    entries = []
    monkeypatch.setattr(Figure, "savefig", lambda self, fname, *a, **k: entries.extend(
        t.get_text() for leg in _legends(self) for t in leg.get_texts()))
    snapshot_figure(model, figs.snapshot_samples(study_results[0]["ffpd"]), tmp_path / "fig19.png")
    for part in ("base", "Arm-a", "Arm-b", "target", "camera", "line of sight"):
        assert any(e.startswith(part) for e in entries), (part, entries)


def test_report_figures(plant_fmus, checked, tmp_path):
    from satfmu.analysis.report import run_analysis
    from satfmu.analysis.report_figures import make_figures

    res = run_analysis(fmu_dir=plant_fmus[2].parent, mission_times=(), settle_s=20.0)
    files = make_figures(res, tmp_path)
    assert_clean(checked, {f"{name}.png" for name in files})
    assert set(files) == {"bode_position", "bode_attitude", "nyquist", "sensitivity", "pole_migration",
                          "error_bound", "linear_vs_fmu"}


def synthetic_runs(drawn: list[str], methods, n: int = 40) -> list[dict]:
    """A runs.csv table (strings, as read_runs gives it): base errors rising with the first drawn
    parameter, one failed run per method."""
    rng = np.random.default_rng(1)
    rows = []
    for i in range(n):
        x = {p: rng.uniform(-0.1, 0.1) for p in drawn}
        for k, m in enumerate(methods):
            failed = i == k
            scale = (1.0, 3.0, 1.8)[k]
            pos = scale * (0.05 + 0.2 * (x[drawn[0]] + 0.1) + 0.005 * rng.standard_normal())
            att = scale * (0.03 + 0.1 * (x[drawn[1]] + 0.1) + 0.0025 * rng.standard_normal())
            rows.append({"index": str(i), "method": m, "status": "failed" if failed else "ok",
                         "error": "boom" if failed else "", **{p: repr(v) for p, v in x.items()},
                         "base_pos_err_mm": "" if failed else repr(pos),
                         "base_att_err_deg": "" if failed else repr(att)})
    return rows


def test_montecarlo_figures(checked, monkeypatch, tmp_path):
    from satfmu.analysis.montecarlo.report import figures

    drawn = ([f"controller.model.armA.mass_error[{i}]" for i in range(1, 8)]
             + [f"controller.sensor.r_bias[{i}]" for i in (1, 2, 3)]
             + [f"plant.dist.F0[{i}]" for i in (1, 2, 3)] + ["plant.dist.period", "controller.sensor.delay"])
    methods = ("ffpd", "pd", "backstepping")
    units = {p: "1" for p in drawn[:7]} | {p: "m" for p in drawn[7:10]} | {p: "N" for p in drawn[10:13]}
    units["plant.dist.period"] = "s"
    panels = {}
    original = figure_problems

    def look(fig):        # the scatter figures: few panels, each with a unit on both axes
        panels[len(panels)] = [(ax.get_title(), ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes if ax.axison]
        return original(fig)
    monkeypatch.setitem(globals(), "figure_problems", look)
    files = figures(synthetic_runs(drawn, methods), methods, drawn, tmp_path, units)
    assert_clean(checked, {Path(p).name for p in files.values()})
    for scatter in (panels[2], panels[3]):
        assert len(scatter) == 6
        assert all(re.search(r"\((m|N|s|relative|no unit)\)$", x) for _, x, _ in scatter), scatter
        assert all(y.endswith(("(mm)", "(deg)")) for _, _, y in scatter[::3]), scatter
    # the errors rise with the first two drawn parameters (synthetic_runs): they lead their panels
    assert panels[2][0][0].startswith(drawn[0]) and panels[3][0][0].startswith(drawn[1])
    assert {"errors_histogram.png", "errors_ecdf.png", "scatter_base_pos_err_mm.png",
            "scatter_base_att_err_deg.png"} == {Path(p).name for p in files.values()}
