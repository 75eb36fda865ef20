"""Build the native BaseControllerC FMUs (FMI 2.0 and FMI 3.0 Co-Simulation) from the C sources
(the controller core satctl on the dynamics core satdyn, the generic FMI layer, this folder's
model file), the controller's variable table and a parameter set. Source-code FMUs like the
plant: libc and libm only, the sources inside (FMI 2 ``<SourceFiles>``, FMI 3
``buildDescription.xml``), rebuildable by an importer.

``build(build_dir)`` writes ``<build_dir>/fmus/BaseControllerC.fmu`` (FMI 2.0) and
``<build_dir>/fmus/BaseControllerC_fmi3.fmu`` (FMI 3.0); it is their entry of ``satfmu build``
(see :mod:`satfmu.build`). Deterministic and idempotent (:func:`..fmu_build.build_c_fmu`).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from functools import partial
from pathlib import Path

from ...plant.cdynamics import CORE_HEADERS, CORE_SOURCES
from .. import fmu_generate as fg
from ..fmu_build import (FMI_LAYER_HEADERS, FMI_LAYER_SOURCES, MODEL_VALUES_HEADER, CSources, build_c_fmu,
                         fmi_front_end)
from . import generate

FMU_SRC = Path(__file__).resolve().parent.parent

#: output names per FMI version, under <build_dir>/fmus/
FMU_NAMES = {2: f"{generate.MODEL_NAME}.fmu", 3: f"{generate.MODEL_NAME}_fmi3.fmu"}

#: the C files both FMI versions share (they define the FMU state's layout), in unity-build order
SHARED_SOURCES = [*CORE_SOURCES, *FMI_LAYER_SOURCES, FMU_SRC / "controller_c_fmu" / "model.c"]
HEADERS = [*CORE_HEADERS, *FMI_LAYER_HEADERS, MODEL_VALUES_HEADER, FMU_SRC / "controller_c_fmu" / "config.h"]


def source_salt() -> bytes:
    """Hash of the shared C sources: part of the instantiation token (a new core is a new FMU)."""
    return fg.source_salt([*SHARED_SOURCES, *HEADERS])


def build_controller_c_fmu(output: str | Path, fmi_version: int, params=None,
                           force: bool = False) -> tuple[Path, bool]:
    """Build one native controller FMU; returns (path, rebuilt)."""
    from satfmu.plant import load_parameters

    params = load_parameters() if params is None else params
    salt = source_salt()
    sources = CSources(files=[*SHARED_SOURCES, fmi_front_end(fmi_version)],
                       headers=list(HEADERS), generated={generate.HEADER_NAME: generate.c_header(params, salt)},
                       # both cores' functions become static in the FMU's one translation unit
                       preamble=["#define SATDYN_STATIC", "#define SATCTL_STATIC"])

    return build_c_fmu(output, model_identifier=generate.MODEL_NAME, fmi_version=fmi_version,
                       model_description=partial(generate.model_description, params, fmi_version, salt=salt),
                       sources=sources, force=force)


def build(build_dir: str | Path, force: bool = False, params=None) -> list[tuple[Path, bool]]:
    """Both native controller FMUs into ``<build_dir>/fmus/``; returns [(path, rebuilt), ...]."""
    from satfmu.plant import load_parameters

    params = load_parameters() if params is None else params
    out = Path(build_dir) / "fmus"
    with ThreadPoolExecutor(max_workers=2) as pool:   # the two compilations run side by side
        jobs = [pool.submit(build_controller_c_fmu, out / FMU_NAMES[v], v, params, force) for v in (2, 3)]
        return [job.result() for job in jobs]
