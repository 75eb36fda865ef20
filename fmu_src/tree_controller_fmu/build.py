"""Build the tree controller FMUs of a robot (FMI 2.0 and FMI 3.0 Co-Simulation) from the C sources (the
controller numerics treectl on the tree core sattree, the generic FMI layer, this folder's model file) and
the generated ``variables.h`` (:mod:`.generate`). Source-code FMUs like the plant's: libc and libm only,
rebuildable by an importer. ``satfmu build --urdf R --actuators A --trajectory T.csv | --quintic Q.json``
builds them beside the robot's plant FMUs (docs/urdf-plant.md).
"""
from __future__ import annotations

from pathlib import Path

from ...controller.tree_controller import TREECTL_HEADERS, TREECTL_SOURCES, default_settings
from .. import fmu_generate as fg
from ..fmu_build import (FMI_LAYER_HEADERS, FMI_LAYER_SOURCES, MODEL_VALUES_HEADER, CSources, build_c_fmu,
                         fmi_front_end)
from . import generate

FOLDER = Path(__file__).resolve().parent
#: the C files both FMI versions share, in unity-build order
SHARED_SOURCES = [*TREECTL_SOURCES, *FMI_LAYER_SOURCES, FOLDER / "model.c"]
HEADERS = [*TREECTL_HEADERS, *FMI_LAYER_HEADERS, MODEL_VALUES_HEADER, FOLDER / "config.h"]


def source_salt() -> bytes:
    """Hash of the shared C sources: part of the instantiation token.

    Returns
    -------
    bytes
        The SHA-256 digest.
    """
    return fg.source_salt([*SHARED_SOURCES, *HEADERS])


def build_tree_controller(robot, actuators, trajectory, out: str | Path, settings=None,
                          force: bool = False) -> list[tuple[Path, bool]]:
    """Both controller FMUs of a robot: ``<out>/<robot>_controller.fmu`` and ``<out>/<robot>_controller_fmi3.fmu``.

    Parameters
    ----------
    robot : Robot
        The robot (its joint modes: which joints the controller servos).
    actuators : Actuators
        Its thrusters and wheels.
    trajectory : Trajectory
        The joint command (:mod:`satfmu.controller.tree_trajectory`).
    out : str or Path
        The output folder.
    settings : TreeControllerSettings, optional
        The parameters' start values (default :func:`satfmu.controller.tree_controller.default_settings`).
    force : bool
        Build even when up to date.

    Returns
    -------
    list of tuple
        [(path, rebuilt), ...].
    """
    settings = default_settings(robot, actuators, trajectory) if settings is None else settings
    salt = source_salt()
    name = generate.model_name(robot)
    header = generate.c_header(robot, actuators, trajectory, settings, salt)
    results = []
    for version, file in ((2, f"{name}.fmu"), (3, f"{name}_fmi3.fmu")):
        sources = CSources(files=[*SHARED_SOURCES, fmi_front_end(version)], headers=list(HEADERS),
                           generated={generate.HEADER_NAME: header},
                           preamble=generate.preamble(robot, actuators, trajectory))

        def describe(files: list[str], version=version) -> str:
            return generate.model_description(robot, actuators, trajectory, settings, version, files, salt)

        results.append(build_c_fmu(Path(out) / file, model_identifier=name, fmi_version=version,
                                   model_description=describe, sources=sources, force=force))
    return results
