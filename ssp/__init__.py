"""satfmu.ssp: the SSP package of the study (author, reader) and the co-simulation master.

One call for a paper driver: ``run_case("pd", stop=60.0)`` returns a :class:`Result` (arrays
by ``component.variable`` and ``metrics()``). Lower level: :func:`read_ssp` gives a plain
:class:`SystemDescription` of any SSP 1.0 package, :class:`Master` runs one (Jacobi or
Gauss-Seidel, FMI 2 or 3), :func:`build_ssp` writes ``build/ssp/Transposition.ssp``.
"""
from .cases import CONTROLLER, METHODS, NOMINAL, PLANT, STUDY_CASES, UNCERTAINTIES, Case, case_by_name
from .master import ALGORITHMS, Master, MasterError
from .reader import SSPError, list_variants, read_ssp
from .results import Result, compute_metrics, read_csv
from .run import default_build_dir, default_ssp, load_case, run_case, run_system
from .system import Component, Connection, Connector, Parameter, SystemDescription

__all__ = [
    "ALGORITHMS", "CONTROLLER", "METHODS", "NOMINAL", "PLANT", "STUDY_CASES", "UNCERTAINTIES", "Case",
    "Component", "Connection", "Connector", "Master", "MasterError", "Parameter", "Result", "SSPError",
    "SystemDescription", "build_ssp", "case_by_name", "compute_metrics", "default_build_dir", "default_ssp",
    "list_variants", "load_case", "read_csv", "read_ssp", "run_case", "run_system",
]


def build_ssp(build_dir="build", **kwargs):
    """Write ``<build_dir>/ssp/Transposition.ssp`` (see :func:`satfmu.ssp.author.build_ssp`); returns its path.

    Parameters
    ----------
    build_dir : str or Path
        The build folder holding ``fmus/``.
    **kwargs
        ``fmu_dir``, ``out``, ``force``, as :func:`satfmu.ssp.author.build_ssp` takes them.

    Returns
    -------
    Path
        The package written (or left alone, when identical).

    Raises
    ------
    AuthoringError
        An FMU is missing, lacks Co-Simulation or is of another FMI version than its name says, the
        FMUs' connectors do not match, or the package written violates the SSP 1.0 schema.
    """
    from .author import build_ssp as _build

    return _build(build_dir, **kwargs)[0]
