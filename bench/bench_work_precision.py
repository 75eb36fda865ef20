"""Work-precision study of the plant FMU's Co-Simulation integration (solver.method, solver.rtol/atol).

For each method and tolerance (or RK4 substep), runs
* the 60 s FF+PD mission (the study's package, native controller, Jacobi master, h = 10 ms) and
* the same mission 20x faster (controller mission.tf = 3 s, run for 3 s: the joints move 20x faster,
  their accelerations 400x larger),
and prints the largest base position error (m) and attitude error (rad, X-Y-Z Euler angles) over the
run against a tight reference (RK4 with 0.1 ms substeps; the Dormand-Prince run at rtol = atol = 1e-13
is a second reference, and the two are compared), the error relative to the base's largest excursion
from its start, the plant's doStep time per 10 ms communication step (best of --repeat) and the
derivative evaluations, accepted steps and rejected steps per communication step (the plant's
solver.evaluations, solver.steps, solver.rejected). Writes a PNG (error vs cost, one line per method)
to --out.

    .venv/bin/python bench/bench_work_precision.py [--ssp build/ssp/Transposition.ssp]
                                                   [--out build/bench/work_precision.png] [--repeat 3]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from satfmu.fmu_src.plant_fmu.variables import (SOLVER_ATOL_DEFAULT, SOLVER_BS32, SOLVER_DP54,
                                                SOLVER_H_DEFAULT, SOLVER_METHOD_DEFAULT, SOLVER_RK4,
                                                SOLVER_RK43, SOLVER_RTOL_DEFAULT)
from satfmu.ssp import Master, load_case
from satfmu.ssp.run import default_ssp

H = 0.01
METHODS = {SOLVER_RK4: "RK4 (fixed)", SOLVER_BS32: "BS3(2)", SOLVER_RK43: "RK4(3)", SOLVER_DP54: "DP5(4)"}
#: the two cases: (name, stop time, controller parameters)
CASES = (("mission 60 s", 60.0, {}), ("20x faster, 3 s", 3.0, {"controller.mission.tf": 3.0}))
POSITION = [f"plant.base.r[{i}]" for i in (1, 2, 3)]
ATTITUDE = [f"plant.base.euler[{i}]" for i in (1, 2, 3)]
COUNTERS = ("solver.evaluations", "solver.steps", "solver.rejected")
TOLERANCES = (1e-6, 1e-8, 1e-10, 1e-12)
RK4_STEPS = (1e-2, 5e-3, 2e-3, 1e-3)


def settings() -> list[dict]:
    """Every setting of the study: RK4 substeps, then each adaptive method at each tolerance."""
    out = [{"solver.method": SOLVER_RK4, "solver.h": h} for h in RK4_STEPS]
    for method in (SOLVER_BS32, SOLVER_RK43, SOLVER_DP54):
        out += [{"solver.method": method, "solver.rtol": tol, "solver.atol": tol} for tol in TOLERANCES]
    return out


def label(s: dict) -> tuple[str, str]:
    if s["solver.method"] == SOLVER_RK4:
        return METHODS[SOLVER_RK4], f"h = {s['solver.h'] * 1e3:g} ms"
    return METHODS[s["solver.method"]], f"tol = {s['solver.rtol']:g}"


def run(master: Master, stop: float, case: dict, solver: dict, repeat: int) -> dict:
    """Pose traces, plant doStep time per step (best of `repeat`) and solver counters per step."""
    parameters = {**case, **{f"plant.{k}": v for k, v in solver.items()}}
    best = None
    for _ in range(repeat):
        r = master.run(stop_time=stop, step=H, parameters=parameters, progress=False)
        t = r.info["fmu_step_time_s"]["plant"]
        if best is None or t < best[0]:
            best = (t, r)
    t, r = best
    plant = next(s for s in master._slots if s.name == "plant")
    vr = [v.valueReference for n in COUNTERS for v in plant.md.modelVariables if v.name == n]
    steps = r.info["steps"]
    counts = np.array(plant.fmu.getReal(vr)) / steps
    return {"r": np.column_stack([r[n] for n in POSITION]), "e": np.column_stack([r[n] for n in ATTITUDE]),
            "us": t / steps * 1e6, "evaluations": counts[0], "steps": counts[1], "rejected": counts[2]}


def errors(x: dict, ref: dict) -> tuple[float, float, float]:
    """Largest position and attitude errors, and the larger of both relative to the base's excursion."""
    dr, de = np.abs(x["r"] - ref["r"]).max(), np.abs(x["e"] - ref["e"]).max()
    excursion_r = np.abs(ref["r"] - ref["r"][0]).max()
    excursion_e = np.abs(ref["e"] - ref["e"][0]).max()
    return dr, de, max(dr / excursion_r, de / excursion_e)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ssp", type=Path, default=default_ssp())
    ap.add_argument("--out", type=Path, default=Path("build/bench/work_precision.png"))
    ap.add_argument("--repeat", type=int, default=3, help="timing: best of this many runs")
    args = ap.parse_args()
    if not args.ssp.is_file():
        print(f"{args.ssp}: no package; run `satfmu build` first", file=sys.stderr)
        return 2
    default = {"solver.method": SOLVER_METHOD_DEFAULT, "solver.h": SOLVER_H_DEFAULT,
               "solver.rtol": SOLVER_RTOL_DEFAULT, "solver.atol": SOLVER_ATOL_DEFAULT}
    print(f"default: {METHODS[SOLVER_METHOD_DEFAULT]}, rtol = {SOLVER_RTOL_DEFAULT:g}, "
          f"atol = {SOLVER_ATOL_DEFAULT:g}; FF+PD, native controller, Jacobi, h = {H * 1e3:g} ms")
    plots = []
    with Master(load_case("ffpd", ssp=args.ssp)) as m:
        for name, stop, case in CASES:
            ref = run(m, stop, case, {"solver.method": SOLVER_RK4, "solver.h": 1e-4}, 1)
            tight = run(m, stop, case, {"solver.method": SOLVER_DP54, "solver.rtol": 1e-13, "solver.atol": 1e-13}, 1)
            dr, de, rel = errors(tight, ref)
            print(f"\n{name}: reference RK4 h = 0.1 ms; DP5(4) at tol 1e-13 differs from it by {dr:.1e} m, "
                  f"{de:.1e} rad ({rel:.1e} relative)")
            print("| method | setting | max base position error (m) | max attitude error (rad) | relative | "
                  "plant us / 10 ms step | evaluations / step | steps / step | rejected / step |")
            print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
            rows = []
            for s in [*settings(), {**default, "default": True}]:
                x = run(m, stop, case, {k: v for k, v in s.items() if k != "default"}, args.repeat)
                dr, de, rel = errors(x, ref)
                method, setting = label(s)
                if s.get("default"):
                    setting += " (default)"
                rows.append((s["solver.method"], x["us"], max(dr, de)))
                print(f"| {method} | {setting} | {dr:.1e} | {de:.1e} | {rel:.1e} | {x['us']:.1f} | "
                      f"{x['evaluations']:.2f} | {x['steps']:.2f} | {x['rejected']:.3f} |", flush=True)
            plots.append((name, rows))
    plot(plots, args.out)
    print(f"\nplot: {args.out}")
    return 0


def plot(plots: list, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(plots), figsize=(6 * len(plots), 4.5))
    for ax, (name, rows) in zip(np.atleast_1d(axes), plots):
        for method, text in METHODS.items():
            pts = sorted((us, err) for m, us, err in rows[:-1] if m == method)
            if pts:
                ax.loglog([p[0] for p in pts], [max(p[1], 1e-17) for p in pts], "o-", label=text)
        _, us, err = rows[-1]
        ax.loglog([us], [max(err, 1e-17)], "k*", markersize=12, label="default")
        ax.axhline(1e-9, color="grey", linestyle=":", label="1e-9 goal")
        ax.set_xlabel("plant doStep time per 10 ms step (us)")
        ax.set_ylabel("max base pose error vs reference (m, rad)")
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
