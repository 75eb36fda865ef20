"""satfmu.fmu_src: the sources of the FMUs, and where they and their builds live.

:data:`CORE_DIR` is the folder of the C dynamics core and the controller numerics (``satdyn``,
``satctl``): the ctypes binding :mod:`satfmu.plant.cdynamics` compiles its source lists from it, the
FMU builders pack them. :func:`build_dir` is where compiled libraries (``lib/``) and, by default, the
FMUs go. (This module is bundled inside the pythonfmu controller FMUs, so it imports nothing of
satfmu.)
"""
from __future__ import annotations

import os
from pathlib import Path

#: the C core's folder: satdyn.c/.h (dynamics), satctl.c/.h (controller numerics)
CORE_DIR = Path(__file__).resolve().parent / "core"


def build_dir() -> Path:
    """The build folder of every command: the FMUs (``fmus/``), the package (``ssp/``), compiled
    libraries (``lib/``), the results of ``satfmu run`` (``runs/``) by default.

    Returns
    -------
    pathlib.Path
        ``$SATFMU_BUILD_DIR`` if set, else ``build`` in the current directory (the one rule the README
        states; ``satfmu.ssp.run.default_build_dir`` is this function).
    """
    env = os.environ.get("SATFMU_BUILD_DIR")
    return Path(env) if env else Path("build")
