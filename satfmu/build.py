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
    from satfmu.plant import ParameterError
    from satfmu.ssp.author import AuthoringError

    try:
        from satfmu.ssp.run import default_build_dir

        build_all(args.out if args.out is not None else default_build_dir(), force=args.force, only=args.only)
    except (CompilerError, ParameterError, ControllerBuildError, GenerateError, AuthoringError) as exc:
        print(f"satfmu build: {exc}", file=sys.stderr)
        return 1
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
    p.set_defaults(func=_cmd_build)
