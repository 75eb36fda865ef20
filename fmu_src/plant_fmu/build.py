"""Build the CombinedSystem plant FMUs (FMI 2.0 and FMI 3.0, each Co-Simulation
and Model Exchange) from the C sources, the variable table and a parameter set.

``build(build_dir)`` writes ``<build_dir>/fmus/CombinedSystem.fmu`` (FMI 2.0)
and ``<build_dir>/fmus/CombinedSystem_fmi3.fmu`` (FMI 3.0); it is the plant's
entry of ``satfmu build`` (see :mod:`satfmu.build`).
"""
from __future__ import annotations

import hashlib
from functools import partial
from pathlib import Path

from ...plant.cdynamics import DYNAMICS_HEADERS, DYNAMICS_SOURCES
from ..fmu_build import FMI_LAYER_HEADERS, FMI_LAYER_SOURCES, CSources, build_c_fmu, fmi_front_end
from . import generate
from .variables import MODEL_NAME

FMU_SRC = Path(__file__).resolve().parent.parent

#: output names per FMI version, under <build_dir>/fmus/
FMU_NAMES = {2: f"{MODEL_NAME}.fmu", 3: f"{MODEL_NAME}_fmi3.fmu"}


#: the C files both FMI versions share: they define the FMU state's layout
SHARED_SOURCES = [*DYNAMICS_SOURCES, *FMI_LAYER_SOURCES, FMU_SRC / "plant_fmu" / "model.c"]
HEADERS = [*DYNAMICS_HEADERS, *FMI_LAYER_HEADERS, FMU_SRC / "plant_fmu" / "config.h"]


def source_salt() -> bytes:
    """Hash of the shared C sources: part of the instantiation token (a new core is a new FMU)."""
    h = hashlib.sha256()
    for path in SHARED_SOURCES + HEADERS:
        h.update(path.read_bytes())
    return h.digest()


def plant_sources(params, fmi_version: int, salt: bytes) -> CSources:
    """The C sources of the plant FMU: the core, the generic layer, the model file, the generated table."""
    return CSources(
        files=[*SHARED_SOURCES, fmi_front_end(fmi_version)],
        headers=list(HEADERS),
        generated={generate.HEADER_NAME: generate.c_header(params, salt)},
        # the core's functions become static in the FMU's one translation unit
        preamble=["#define SATDYN_STATIC"],
    )


def build_plant_fmu(output: str | Path, fmi_version: int, params=None, force: bool = False) -> tuple[Path, bool]:
    """Build one plant FMU; returns (path, rebuilt)."""
    from satfmu.plant import load_parameters

    if params is None:
        params = load_parameters()
    salt = source_salt()
    if fmi_version == 2:
        describe = partial(generate.model_description_fmi2, params, salt=salt)
    else:
        describe = lambda _files: generate.model_description_fmi3(params, salt)  # noqa: E731
    return build_c_fmu(output, model_identifier=MODEL_NAME, fmi_version=fmi_version, model_description=describe,
                       sources=plant_sources(params, fmi_version, salt), force=force)


def build(build_dir: str | Path, force: bool = False, params=None) -> list[tuple[Path, bool]]:
    """Both plant FMUs into ``<build_dir>/fmus/``; returns [(path, rebuilt), ...]."""
    from concurrent.futures import ThreadPoolExecutor

    from satfmu.plant import load_parameters

    if params is None:
        params = load_parameters()
    out = Path(build_dir) / "fmus"
    with ThreadPoolExecutor(max_workers=2) as pool:   # the two compilations run side by side
        jobs = [pool.submit(build_plant_fmu, out / FMU_NAMES[v], v, params, force) for v in (2, 3)]
        return [job.result() for job in jobs]
