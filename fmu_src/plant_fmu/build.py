"""Build the plant FMUs (FMI 2.0 and FMI 3.0, each Co-Simulation and Model Exchange) from the C sources,
a plant's variable table and its start values.

``build(build_dir)`` writes ``<build_dir>/fmus/CombinedSystem.fmu`` (FMI 2.0) and
``<build_dir>/fmus/CombinedSystem_fmi3.fmu`` (FMI 3.0) from a parameter set; it is the plant's entry of
``satfmu build`` (see :mod:`satfmu.build`). ``build_tree(robot, actuators, out)`` writes
``<out>/<robot>.fmu`` and ``<out>/<robot>_fmi3.fmu``, the same plant on the general tree core with the
robot compiled in (:mod:`.tree`; ``satfmu build --urdf``). Both use the one model file, ``model.c``, on
the general tree core ``sattree``: the CombinedSystem plant builds its tree from its parameter values
(``fmu_src/core/sattree_reference.h``), a tree plant has its robot compiled in.
"""
from __future__ import annotations

from functools import partial
from pathlib import Path

from ...plant.cdynamics import NA, NB_SEG, NB_UJ
from ...plant.ctree import REFERENCE_HEADERS, REFERENCE_SOURCES, TREE_HEADERS, TREE_SOURCES
from .. import fmu_generate as fg
from ..fmu_build import FMI_LAYER_HEADERS, FMI_LAYER_SOURCES, CSources, build_c_fmu, fmi_front_end
from . import generate
from .variables import MODEL_NAME

FMU_SRC = Path(__file__).resolve().parent.parent
PLANT_DIR = FMU_SRC / "plant_fmu"

#: output names per FMI version, under <build_dir>/fmus/
FMU_NAMES = {2: f"{MODEL_NAME}.fmu", 3: f"{MODEL_NAME}_fmi3.fmu"}

#: the C files both FMI versions of the CombinedSystem plant share: they define the FMU state's layout (the
#: tree core and the reference robot's conversion to it, on satdyn's model: sattree_reference.h)
SHARED_SOURCES = [*TREE_SOURCES, *REFERENCE_SOURCES, *FMI_LAYER_SOURCES, PLANT_DIR / "model.c"]
HEADERS = [*TREE_HEADERS, *REFERENCE_HEADERS, *FMI_LAYER_HEADERS, PLANT_DIR / "config.h",
           PLANT_DIR / "core_reference.h"]
#: the CombinedSystem plant's unity file starts with: satdyn's model functions plain (hidden by the FMU's
#: visibility; SATDYN_STATIC would leave its recursion's declarations static and undefined), the tree core's
#: static, sized exactly for the reference robot (67 joints, 4 frames; no torque joint)
REFERENCE_PREAMBLE = ["#define SATDYN_API", "#define SATTREE_STATIC",
                      f"#define ST_MAX_JOINTS {NA + 2 * NB_SEG * NB_UJ}", "#define ST_MAX_FRAMES 4",
                      "#define ST_MAX_TORQUE 1"]
#: the same for a tree plant
TREE_SHARED_SOURCES = [*TREE_SOURCES, *FMI_LAYER_SOURCES, PLANT_DIR / "model.c"]
TREE_SHARED_HEADERS = [*TREE_HEADERS, *FMI_LAYER_HEADERS, PLANT_DIR / "config.h", PLANT_DIR / "core_sattree.h"]


def _core_files(robot) -> tuple[list[Path], list[Path], list[str]]:
    """The shared sources, the headers and the unity file's preamble of a plant's core (robot None: the
    CombinedSystem plant's)."""
    if robot is None:
        return SHARED_SOURCES, HEADERS, REFERENCE_PREAMBLE
    from .tree import core_defines

    return TREE_SHARED_SOURCES, TREE_SHARED_HEADERS, core_defines(robot)


def source_salt(params=None) -> bytes:
    """Hash of the shared C sources: part of the instantiation token (a new core is a new FMU).

    Parameters
    ----------
    params : Parameters, PlantSpec or None
        The plant (None or a parameter set: the CombinedSystem plant).

    Returns
    -------
    bytes
        The SHA-256 digest of its core's, the FMI layer's and the model file's sources.
    """
    sources, headers, _ = _core_files(getattr(params, "robot", None))
    return fg.source_salt([*sources, *headers])


def plant_sources(params, fmi_version: int, salt: bytes) -> CSources:
    """The C sources of a plant FMU: the core, the generic layer, the model file, the generated table.

    Parameters
    ----------
    params : Parameters or PlantSpec
        The parameter set of the CombinedSystem plant, or a plant.
    fmi_version : int
        2 or 3.
    salt : bytes
        :func:`source_salt` of the plant.

    Returns
    -------
    CSources
        What :func:`satfmu.fmu_src.fmu_build.build_c_fmu` compiles.
    """
    spec = generate.as_spec(params)
    sources, headers, preamble = _core_files(spec.robot)
    return CSources(files=[*sources, fmi_front_end(fmi_version)], headers=list(headers),
                    generated={generate.HEADER_NAME: generate.c_header(spec, salt)}, preamble=preamble)


def build_plant_fmu(output: str | Path, fmi_version: int, params=None, force: bool = False) -> tuple[Path, bool]:
    """Build one plant FMU.

    Parameters
    ----------
    output : str or Path
        The .fmu to write.
    fmi_version : int
        2 or 3.
    params : Parameters, PlantSpec or None
        The plant (None: the CombinedSystem plant of the reference parameter set).
    force : bool
        Build even when the FMU is up to date.

    Returns
    -------
    tuple
        (path, rebuilt).
    """
    from satfmu.plant import load_parameters

    spec = generate.as_spec(load_parameters() if params is None else params)
    salt = source_salt(spec)
    describe = partial(generate.model_description, spec, fmi_version, salt=salt)
    return build_c_fmu(output, model_identifier=spec.name, fmi_version=fmi_version, model_description=describe,
                       sources=plant_sources(spec, fmi_version, salt), force=force)


def _build_both(spec, out: Path, names: dict[int, str], force: bool) -> list[tuple[Path, bool]]:
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=2) as pool:   # the two compilations run side by side
        jobs = [pool.submit(build_plant_fmu, out / names[v], v, spec, force) for v in (2, 3)]
        return [job.result() for job in jobs]


def build(build_dir: str | Path, force: bool = False, params=None) -> list[tuple[Path, bool]]:
    """Both CombinedSystem plant FMUs into ``<build_dir>/fmus/``.

    Parameters
    ----------
    build_dir : str or Path
        The build folder.
    force : bool
        Build even when up to date.
    params : Parameters or None
        The parameter set (None: the reference set).

    Returns
    -------
    list of tuple
        [(path, rebuilt), ...] for FMI 2.0 and 3.0.
    """
    from satfmu.plant import load_parameters

    spec = generate.reference_spec(load_parameters() if params is None else params)
    return _build_both(spec, Path(build_dir) / "fmus", FMU_NAMES, force)


def tree_fmu_names(robot) -> dict[int, str]:
    """The file names of a robot's plant FMUs per FMI version.

    Parameters
    ----------
    robot : Robot
        The robot, whose name they carry.

    Returns
    -------
    dict
        {2: ``<name>.fmu``, 3: ``<name>_fmi3.fmu``}, the name the robot's as an FMI identifier.
    """
    from .tree import fmi_name

    name = fmi_name(robot.name)
    return {2: f"{name}.fmu", 3: f"{name}_fmi3.fmu"}


def build_tree(robot, actuators, out: str | Path, force: bool = False) -> list[tuple[Path, bool]]:
    """Both plant FMUs of a tree robot into the folder `out`.

    Parameters
    ----------
    robot : Robot
        The robot (e.g. :func:`satfmu.plant.urdf.load_urdf`).
    actuators : Actuators
        Its thrusters and reaction wheels (:func:`satfmu.plant.actuators.load_actuators`).
    out : str or Path
        The folder the FMUs go to.
    force : bool
        Build even when up to date.

    Returns
    -------
    list of tuple
        [(path, rebuilt), ...] for FMI 2.0 and 3.0 (:func:`tree_fmu_names`).

    Raises
    ------
    TreeBuildError
        When the robot's names cannot become variable names.
    ParameterError
        When the tree core refuses the robot (naming the joint, link or frame).
    """
    from satfmu.plant.ctree import TreeDynamics

    from .tree import tree_spec

    spec = tree_spec(robot, actuators)
    TreeDynamics(robot)   # the core's own checks, naming the element, before the robot is compiled into an FMU
    return _build_both(spec, Path(out), tree_fmu_names(robot), force)
