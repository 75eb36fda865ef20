"""Regenerate the regression snapshots of tests/data from the code and print what changed.

Each snapshot is a ``<name>_snapshot.json`` file the tests load (``tests/reference_data.py``); README.md
beside this script says what each one holds, what independent check backs it and why its tolerance is
what it is. Run it after a change that is meant to move the numbers, read the differences it prints,
and commit the files with the change::

    .venv/bin/python tests/data/make_snapshots.py            # rewrite the files, print the changes
    .venv/bin/python tests/data/make_snapshots.py --check    # print the changes only; exit 1 if any

The co-simulation snapshot builds the FMUs and the package first (``$SATFMU_BUILD_DIR``, else ./build).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

#: the plan's sample times of the snapshot (s): the samples docs/reference-model.md §6.3 prints, and tf
PLAN_TIMES = (12.0, 24.0, 30.0, 36.0, 48.0, 60.0)
#: how far a test lets the code drift from a snapshot, and why (README.md repeats the reasons)
TOLERANCES = {
    "plan": (1e-9, "deg: the numpy-kinematics IK solved cold from q(0) at each sample reproduces the C plan's "
                   "warm-started samples to 2.1e-10 deg (the IK stops at steps below 1e-11 rad; "
                   "tests/test_controller_planning.py); 1e-9 is 5 times that"),
    "table4": (1e-12, "relative: the co-simulation is deterministic and the Python controller FMU gives the C "
                      "one's maxima bit for bit (measured difference 0); 1e-12 is a few thousand ulp"),
}
METHODS = ("ffpd", "pd", "backstepping")


def plan_snapshot() -> dict:
    """The reference mission's planned joint angles at :data:`PLAN_TIMES`.

    Returns
    -------
    dict
        ``{"t_s": [...], "arm_a_deg": [[7 angles] per time], "arm_b_deg": [[10 angles] per time]}``.
    """
    from satfmu.controller.base_controller import BaseController, ControllerSettings

    plan = BaseController(ControllerSettings.from_parameters()).initialize()
    rows = [int(round(t / plan.dt)) for t in PLAN_TIMES]
    q = np.degrees(plan.q[rows])
    return {"t_s": list(PLAN_TIMES), "arm_a_deg": q[:, :7].tolist(), "arm_b_deg": q[:, 7:].tolist()}


def table4_snapshot() -> dict:
    """The signed extremes of the base deviation over the 60 s mission (Table 4's base columns).

    Returns
    -------
    dict
        ``{method: {"base_pos_extreme_mm": [x, y, z], "base_att_extreme_deg": [x, y, z]}}`` for FF+PD, PD and
        Backstepping (FMI 2, Jacobi master, h = 10 ms, the C controller FMU).
    """
    from satfmu.build import ensure_built
    from satfmu.ssp.run import default_ssp, run_case

    ssp = default_ssp(ensure_built())
    out = {}
    for method in METHODS:
        m = run_case(method, ssp=ssp, progress=False).metrics()
        out[method] = {k: [float(x) for x in m[k]] for k in ("base_pos_extreme_mm", "base_att_extreme_deg")}
    return out


MAKERS = {
    "plan": (plan_snapshot, "plan samples of the reference mission (controller planning + C IK), degrees"),
    "table4": (table4_snapshot, "base maxima of FF+PD, PD, Backstepping over the 60 s mission, mm and degrees"),
}


def snapshot_path(name: str) -> Path:
    """The file of snapshot ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`MAKERS`.

    Returns
    -------
    Path
        ``tests/data/<name>_snapshot.json``.
    """
    return HERE / f"{name}_snapshot.json"


def _differences(old, new, where: str = "") -> list[str]:
    if isinstance(new, dict):
        old = old if isinstance(old, dict) else {}
        return [line for k in new for line in _differences(old.get(k), new[k], f"{where}.{k}" if where else k)]
    if isinstance(new, list) and new and isinstance(new[0], list):
        old = old if isinstance(old, list) else []
        return [line for i, v in enumerate(new) for line in _differences(old[i] if i < len(old) else None, v,
                                                                         f"{where}[{i}]")]
    if old != new:
        if isinstance(new, list) and isinstance(old, list) and len(old) == len(new):
            worst = max(abs(a - b) for a, b in zip(old, new))
            return [f"  {where}: changed by up to {worst:.3g}"]
        return [f"  {where}: {old!r} -> {new!r}"]
    return []


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Snapshots: " + "; ".join(f"{k} ({v[1]})" for k, v in MAKERS.items()))
    ap.add_argument("names", nargs="*", choices=[[], *MAKERS], metavar="NAME",
                    help=f"the snapshots to make (default: all of {', '.join(MAKERS)})")
    ap.add_argument("--check", action="store_true", help="print the differences only; exit 1 if there are any")
    args = ap.parse_args(argv)
    changed = False
    for name in args.names or MAKERS:
        make, what = MAKERS[name]
        path = snapshot_path(name)
        old = json.loads(path.read_text())["SNAPSHOT"] if path.exists() else None
        new = make()
        diff = _differences(old, new)
        print(f"{path.name}: " + ("unchanged" if not diff else f"{len(diff)} changed entries"))
        print("\n".join(diff)) if diff else None
        changed |= bool(diff)
        if not args.check:
            tol, why = TOLERANCES[name]
            doc = {"description": f"{what}; regression snapshot made by tests/data/make_snapshots.py from the code "
                                  f"(see tests/data/README.md)", "tolerance": tol, "tolerance_why": why,
                   "SNAPSHOT": new}
            path.write_text(json.dumps(doc, indent=1) + "\n")
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
