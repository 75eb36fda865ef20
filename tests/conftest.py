import pytest


def built_fmus(build, tmp_path_factory) -> dict:
    """{2: FMI 2.0 path, 3: FMI 3.0 path} of the FMUs an FMU builder's ``build`` writes into a new folder."""
    return dict(zip((2, 3), (path for path, _ in build(tmp_path_factory.mktemp("build")))))


@pytest.fixture(scope="session")
def plant_fmus(tmp_path_factory):
    """The CombinedSystem plant FMUs, built once per test session: {2: FMI 2.0 path, 3: FMI 3.0 path}."""
    from satfmu.fmu_src.plant_fmu.build import build

    return built_fmus(build, tmp_path_factory)


@pytest.fixture(scope="session")
def controller_fmus(tmp_path_factory):
    """The BaseController (pythonfmu) FMUs, built once per test session: {2: FMI 2.0 path, 3: FMI 3.0 path}."""
    from satfmu.fmu_src.controller_fmu.build import build

    return built_fmus(build, tmp_path_factory)


@pytest.fixture(scope="session")
def ssp(plant_fmus):
    """The study's SSP package on the session's plant FMUs (tests/ssp_helpers.py transposition_package), built once."""
    from ssp_helpers import transposition_package

    return transposition_package(plant_fmus)


@pytest.fixture(scope="session")
def params():
    """The reference parameter set (plant/reference_model.json), loaded once."""
    from satfmu.plant import load_parameters

    return load_parameters()


@pytest.fixture(scope="session")
def model(params):
    """The reference model's kinematic tree (plant.model.build_model on the reference parameter set)."""
    from satfmu.plant import build_model

    return build_model(params)


@pytest.fixture(scope="session")
def q0(model):
    """The initial active joint angles of the mission (17, rad)."""
    import numpy as np

    m = model.params.mission
    return np.concatenate([m.arm_a_initial, m.arm_b_initial])
