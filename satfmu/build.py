"""``satfmu build``: build every artefact (FMUs, the .ssp) into the build folder.

One build-folder rule for every command: ``$SATFMU_BUILD_DIR`` if set, else ``build`` in the current
directory (:func:`satfmu.ssp.run.default_build_dir`). Every command that needs the FMUs or the
package builds them first when they are missing or out of date (:func:`ensure_built`); `satfmu build`
does it on its own.

The builders run in the order of :data:`BUILDERS` (the FMUs before the .ssp
that packs them). To add one, append one line: a ``"module:function"``
string. The function is called as ``function(build_dir, force=force)`` with
``build_dir`` the root build folder (a :class:`pathlib.Path`), writes its
files below it (FMUs under ``build_dir / "fmus"``) and returns a list of
``(path, rebuilt)`` pairs, ``rebuilt`` False when the file was already up to
date. Builders must be idempotent: calling them twice changes nothing the
second time (and should be fast then).
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

#: the builders of `satfmu build`, in order (one line each; see the module docstring)
BUILDERS: list[str] = [
    "satfmu.fmu_src.plant_fmu.build:build",   # CombinedSystem.fmu, CombinedSystem_fmi3.fmu
    "satfmu.fmu_src.controller_fmu.build:build",  # BaseController.fmu, BaseController_fmi3.fmu
    "satfmu.fmu_src.controller_c_fmu.build:build",  # BaseControllerC.fmu, BaseControllerC_fmi3.fmu
    "satfmu.ssp.author:build",                 # ssp/Transposition.ssp (packs the FMUs: keep it last)
]


def resolve(entry: str):
    """The builder function an entry of :data:`BUILDERS` names (``module:function``).

    Parameters
    ----------
    entry : str
        ``"module:function"``.

    Returns
    -------
    callable
        The function, its module imported.
    """
    module, func = entry.split(":")
    return getattr(importlib.import_module(module), func)


def build_all(build_dir: str | Path = "build", force: bool = False, only: list[str] | None = None,
              report=print) -> list[tuple[Path, bool]]:
    """Run every builder (or those whose entry contains one of `only`); returns all (path, rebuilt) pairs."""
    build_dir = Path(build_dir)
    results = []
    for entry in BUILDERS:
        if only and not any(o in entry for o in only):
            continue
        t0 = time.perf_counter()
        out = list(resolve(entry)(build_dir, force=force))
        dt = time.perf_counter() - t0
        for path, rebuilt in out:
            report(f"{'built     ' if rebuilt else 'up to date'}  {path}")
        report(f"            ({entry}: {dt:.1f} s)")
        results += out
    return results


def ensure_built(build_dir: str | Path | None = None) -> Path:
    """Build what is missing or out of date in ``build_dir`` (default: the build-folder rule), quietly;
    returns the folder. The commands call it before they use the FMUs or the package.

    Parameters
    ----------
    build_dir : str or Path, optional
        The build folder; default :func:`satfmu.ssp.run.default_build_dir`.

    Returns
    -------
    Path
        The build folder.
    """
    from satfmu.ssp.run import default_build_dir

    build_dir = Path(build_dir) if build_dir is not None else default_build_dir()
    build_all(build_dir, report=lambda s: None)
    return build_dir


def _cmd_build(args: argparse.Namespace) -> int:
    from satfmu.fmu_src.cc import CompilerError
    from satfmu.fmu_src.controller_c_fmu.generate import GenerateError
    from satfmu.fmu_src.controller_fmu.build import ControllerBuildError
    from satfmu.errors import BuildError
    from satfmu.plant import ParameterError
    from satfmu.ssp.author import AuthoringError

    try:
        from satfmu.ssp.run import default_build_dir

        if args.urdf is not None:
            return _build_urdf(args, default_build_dir)
        if args.actuators is not None or args.mode or args.default_mode is not None:
            raise ParameterError("--actuators, --mode and --default-mode go with --urdf")
        if args.trajectory is not None or args.quintic is not None:
            raise ParameterError("--trajectory and --quintic go with --urdf")
        build_all(args.out if args.out is not None else default_build_dir(), force=args.force, only=args.only)
    except (CompilerError, ParameterError, ControllerBuildError, GenerateError, AuthoringError, BuildError) as exc:
        print(f"satfmu build: {exc}", file=sys.stderr)
        return 1
    return 0


def _build_urdf(args: argparse.Namespace, default_build_dir) -> int:
    """``satfmu build --urdf``: the plant FMUs of a URDF robot (fmu_src/plant_fmu/tree.py)."""
    from satfmu.fmu_src.plant_fmu.build import build_tree
    from satfmu.plant import ParameterError
    from satfmu.plant.actuators import load_actuators
    from satfmu.plant.urdf import load_urdf

    modes = {}
    for item in args.mode or []:
        joint, sep, mode = item.rpartition("=")
        if not sep or not joint:
            raise ParameterError(f"--mode {item!r}: expected JOINT=MODE (MODE prescribed or torque)")
        modes[joint] = mode
    robot = load_urdf(args.urdf, modes, args.default_mode or "prescribed")
    out = args.out if args.out is not None else default_build_dir() / "fmus"
    actuators = load_actuators(args.actuators)
    trajectory = None
    if args.trajectory is not None or args.quintic is not None:   # the robot's controller FMUs too
        from satfmu.controller.tree_trajectory import load_trajectory

        if args.trajectory is not None and args.quintic is not None:
            raise ParameterError("--trajectory and --quintic: give one joint trajectory")
        trajectory = load_trajectory(robot, args.trajectory if args.trajectory is not None else args.quintic)
    results = build_tree(robot, actuators, out, force=args.force)
    if trajectory is not None:
        from satfmu.fmu_src.tree_controller_fmu.build import build_tree_controller
        from satfmu.fmu_src.tree_controller_fmu.generate import stop_time

        from satfmu.fmu_src.plant_fmu.tree import fmi_name
        from satfmu.ssp.tree_package import build_tree_ssp

        results += build_tree_controller(robot, actuators, trajectory, out, force=args.force)
        # the pair as an SSP package, which `satfmu run --ssp` runs
        results.append(build_tree_ssp(fmi_name(robot.name), out, stop_time(trajectory)))
    for path, rebuilt in results:
        print(f"{'built     ' if rebuilt else 'up to date'}  {path}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("build", help="build every FMU and the .ssp into build/",
                       description="Build the CombinedSystem plant FMUs (FMI 2.0 and 3.0, Co-Simulation and "
                                   "Model Exchange) and every other registered artefact into the build folder. "
                                   "Up-to-date artefacts are left alone; builds are deterministic.")
    p.add_argument("--out", type=Path, default=None,
                   help="build folder (default: $SATFMU_BUILD_DIR if set, else ./build)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--only", action="append", metavar="TEXT",
                   help="run only the builders whose entry contains TEXT (repeatable), e.g. --only plant_fmu")
    urdf = p.add_argument_group(
        "a URDF robot", "With --urdf, build only the plant FMUs of that robot (FMI 2.0 and 3.0, Co-Simulation and "
        "Model Exchange; variables named after its joints and frames, docs/urdf-plant.md) and, with --trajectory "
        "or --quintic, its FF+PD controller FMUs into --out (default: the build folder's fmus/).")
    urdf.add_argument("--urdf", type=Path, default=None, metavar="ROBOT.urdf", help="the robot's URDF file")
    urdf.add_argument("--actuators", type=Path, default=None, metavar="ACTUATORS.json",
                      help="its thrusters and reaction wheels (JSON; default: none; `satfmu model --actuators` "
                           "writes the reference robot's)")
    urdf.add_argument("--mode", action="append", metavar="JOINT=MODE",
                      help="drive joint JOINT by MODE, prescribed (q, qd, qdd inputs) or torque (tau input; q, qd "
                           "states); repeatable")
    urdf.add_argument("--default-mode", default=None, choices=("prescribed", "torque"),
                      help="the mode of every joint no --mode names (default: prescribed)")
    urdf.add_argument("--trajectory", type=Path, default=None, metavar="T.csv",
                      help="also build the robot's FF+PD controller FMUs following this joint table (CSV: t and every "
                           "joint; docs/urdf-plant.md)")
    urdf.add_argument("--quintic", type=Path, default=None, metavar="Q.json",
                      help="also build the controller FMUs following a joint-space quintic (JSON: t0, T, q0, qf)")
    p.set_defaults(func=_cmd_build)
