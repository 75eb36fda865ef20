"""Run one study case of the transposition SSP in one call: what ``satfmu run`` and ``satfmu paper`` use.

>>> from satfmu.ssp import run_case
>>> result = run_case("pd", stop=60.0)              # Jacobi, h = 10 ms, FMI 2, native controller
>>> result.metrics()["base_pos_absmax_mm"]          # [x, y, z], max |r - r(0)| per axis (docs/metrics.md)
>>> result["plant.base.r[1]"], result.time          # arrays
>>> run_case("pd", controller="python", fmi=3)      # the pythonfmu controller, FMI 3 FMUs

The case's variant of the package is used (``pd_c.ssd``, ``ffpd_u05_fmi3.ssd``, ...); a model
uncertainty that has no variant of its own runs the method's nominal variant with the controller
parameter ``model.uncertainty`` overridden.
"""
from __future__ import annotations

import atexit
import contextlib
import dataclasses
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

from .author import PACKAGE_NAME
from .cases import CONTROLLER, DEFAULT_CONTROLLER, PLANT, Case, case_by_name, check_controller, check_fmi
from .interface import check_components
from .master import Master, MasterError, _HeldInterrupts, private_tmp
from .reader import list_variants, read_ssp
from .results import OutputLock, Result, output_units
from .system import SystemDescription


def default_build_dir() -> Path:
    """``$SATFMU_BUILD_DIR`` if set, else ``build`` in the current directory (:func:`satfmu.fmu_src.build_dir`:
    one rule for the FMUs, the package, the compiled libraries and the runs).

    Returns
    -------
    Path
        The build folder.
    """
    from ..fmu_src import build_dir

    return build_dir()


def default_ssp(build_dir: str | Path | None = None) -> Path:
    """The study's package in ``build_dir`` (default :func:`default_build_dir`).

    Parameters
    ----------
    build_dir : str, Path or None
        The build folder; None: :func:`default_build_dir`.

    Returns
    -------
    Path
        ``<build_dir>/ssp/Transposition.ssp`` (whether it exists or not).
    """
    return Path(build_dir if build_dir is not None else default_build_dir()) / "ssp" / PACKAGE_NAME


def as_case(case: Case | str, uncertainty: float | None = None) -> Case:
    """A Case from a Case, a case name (``ffpd_u05``) or a method name, with an optional uncertainty."""
    if isinstance(case, Case):
        base = case
    elif case in ("ffpd", "pd", "backstepping"):
        base = Case(case)
    else:
        base = case_by_name(case)
    if uncertainty is not None:
        base = dataclasses.replace(base, uncertainty=float(uncertainty))
    return base


def load_case(case: Case | str, fmi: int = 2, ssp: str | Path | None = None,
              uncertainty: float | None = None, controller: str = DEFAULT_CONTROLLER) -> SystemDescription:
    """The system description of a case (its variant, or the method's variant plus an override)
    with the controller FMU ``controller`` ("c" native, "python" pythonfmu).

    Parameters
    ----------
    case : Case or str
        A case, a case name (``ffpd_u05``) or a method name.
    fmi : int
        The FMI version of the FMUs, 2 or 3.
    ssp : str, Path or None
        The package; None: :func:`default_ssp`.
    uncertainty : float or None
        Replaces the case's model uncertainty (a fraction).
    controller : str
        ``"c"`` (the native controller FMU) or ``"python"`` (pythonfmu).

    Returns
    -------
    SystemDescription
        The case's variant, or the method's variant with the case's values set as overrides (its
        ``variant`` then names them).

    Raises
    ------
    ValueError
        An unknown case, FMI version or controller, or an uncertainty outside (-1, 1).
    FileNotFoundError
        No package at ``ssp``, or neither the case's variant nor its method's in it.
    """
    c = as_case(case, uncertainty)
    check_fmi(fmi)
    check_controller(controller)
    ssp = Path(ssp) if ssp is not None else default_ssp()
    if not ssp.exists():
        raise FileNotFoundError(f"{ssp}: no SSP package (run `satfmu build` first)")
    variants = list_variants(ssp)
    wanted = c.variant(fmi, controller)
    if wanted in variants:
        return _read_private(ssp, wanted)
    nominal = Case(c.method).variant(fmi, controller)
    if nominal not in variants:
        raise FileNotFoundError(f"{ssp}: no variant {wanted} nor {nominal} "
                                f"(variants: {', '.join(variants)}); a package from before the native controller "
                                f"FMU? run `satfmu build`")
    system = _read_private(ssp, nominal)
    changed = []
    for component, values in ((CONTROLLER, c.controller_values()), (PLANT, c.plant_values())):
        for name, (kind, value) in values.items():
            system.set_parameter(component, name, value, kind, origin=f"case {c.name}")
            if (component, name) != (CONTROLLER, "method"):
                changed.append(f"{name} = {value!r}")
    system.variant = f"{nominal} + " + ", ".join(changed)
    return system


def _read_private(ssp: Path, variant: str) -> SystemDescription:
    """read_ssp with the package extracted inside this process's private folder (:func:`_ssp_tmp`).
    (The reader's own folder carries no pid: the temp dir is redirected while it reads; one
    process-wide folder, since the reader shares one extraction between descriptions.)"""
    saved = tempfile.tempdir
    tempfile.tempdir = _ssp_tmp()
    try:
        return read_ssp(ssp, variant)
    finally:
        tempfile.tempdir = saved


_SSP_TMP: list = []


def _ssp_tmp() -> str:
    """``satfmu_ssp_pid<pid>-*`` (:func:`~satfmu.ssp.master.private_tmp`: a killed process's is swept by
    the next), made on first use and removed at exit - normal, error, Ctrl-C or SIGTERM under ``satfmu``."""
    if not _SSP_TMP or not os.path.isdir(_SSP_TMP[0]):
        path = str(private_tmp("ssp"))
        atexit.register(shutil.rmtree, path, True)
        _SSP_TMP[:] = [path]
    return _SSP_TMP[0]


def run_case(case: Case | str = "ffpd", *, uncertainty: float | None = None, fmi: int = 2,
             controller: str = DEFAULT_CONTROLLER, master: str = "jacobi", step: float | None = None, stop: float | None = None,
             ssp: str | Path | None = None, out: str | Path | None = None, stem: str | None = None,
             format: str = "csv", channels=None,
             parameters: dict | None = None, progress: bool | None = None, fmus: dict | None = None,
             report: Callable[[str], None] | None = None) -> Result:
    """Run one case and return its Result (arrays + ``metrics()``); with ``out``, also write
    ``<stem>.<format>`` and ``<stem>_metrics.json`` there (stem default: the case name; ``format`` and
    ``channels`` as in :func:`run_system`).

    ``fmus``: component -> FMU file to run in place of the package's (``{"controller": "my.fmu"}``),
    checked against the component's connector interface (:mod:`satfmu.ssp.interface`) before the run,
    as every component of the package is; ``report`` gets the check's warnings (default: none shown).
    The run is labelled by what ran (``label``, ``controller_model``, ``plant_model`` in the metrics):
    the case's method only when the controller FMU has the parameter ``method`` and took the case's value.

    If the run stops early, the partial result is written all the same and the
    :class:`MasterError` is raised with it (``err.result``).

    Parameters
    ----------
    case : Case or str
        A case, a case name (``ffpd_u05``) or a method name.
    uncertainty : float or None
        Replaces the case's model uncertainty (a fraction).
    fmi : int
        The FMI version of the FMUs, 2 or 3.
    controller : str
        ``"c"`` (the native controller FMU) or ``"python"`` (pythonfmu).
    master : str
        ``"jacobi"`` or ``"gauss-seidel"``.
    step, stop : float or None
        The communication step and stop time (s); None: the package's.
    ssp : str, Path or None
        The package; None: :func:`default_ssp`.
    out : str, Path or None
        The folder the series and metrics are written to; None writes nothing.
    stem : str or None
        The files' stem; None: the case name.
    format : str
        The series' file format, one of :data:`~.results.FORMATS`.
    channels : optional
        The columns stored, as :meth:`Result.write` takes them; None: every one.
    parameters : dict or None
        ``component.variable`` -> value, set for this run.
    progress : bool or None
        False hides the progress bar (shown for runs of over a second otherwise).
    fmus : dict or None
        Component -> FMU file run in place of the package's.
    report : callable or None
        Called with each warning line of the components' interface check.

    Returns
    -------
    Result
        The run's series, ``info`` naming what ran.

    Raises
    ------
    MasterError
        The run stopped early (the partial result in ``err.result``).
    """
    c = as_case(case, uncertainty)
    system = load_case(c, fmi, ssp, controller=controller)
    checks = check_components(system, fmus)
    for check in checks.values():
        for line in check.warnings():
            (report or (lambda _: None))(line)
    labels = run_labels(c, system, checks, controller)
    info = {"case": c.name, **labels, "variant": system.variant, "ssp": str(system.source)}
    return run_system(system, master=master, step=step, stop=stop, out=out, stem=stem or c.name,
                      parameters=parameters, progress=progress, info=info, format=format, channels=channels,
                      description=f"{labels['label']} ({master}, FMI {fmi})")


#: the modelName of the study's own FMUs (a foreign FMU in a hand-edited package is labelled by its own)
STUDY_MODELS = {CONTROLLER: ("BaseController", "BaseControllerC"), PLANT: ("CombinedSystem",)}


def run_labels(case: Case, system: SystemDescription, checks: dict, controller: str) -> dict:
    """What ran, for a run's info: ``label``, ``controller_model`` / ``plant_model`` (modelName, FMI version,
    generation tool, file); ``method`` and ``uncertainty`` only when the controller FMU took the case's
    values, ``controller`` (c / python) only when the study's controller FMU ran."""
    out: dict = {}
    own = {}
    for name, key in ((CONTROLLER, "controller_model"), (PLANT, "plant_model")):
        if name in checks:
            out[key] = {**checks[name].model.as_dict(), "fmu": system.component(name).source}
            own[name] = checks[name].model.name not in STUDY_MODELS[name]
    applied = system.component(CONTROLLER).parameters if CONTROLLER in checks else {}
    took_method = applied.get("method") is not None and applied["method"].value == case.method_id
    parts = [checks[CONTROLLER].model.name] if own.get(CONTROLLER) else []
    if took_method:
        parts.append(case.label)
        out["method"] = case.method
        if "model.uncertainty" in applied:
            out["uncertainty"] = case.uncertainty
    if not own.get(CONTROLLER):
        out["controller"] = controller
    if own.get(PLANT):
        parts.append(f"plant {checks[PLANT].model.name}")
    out["label"] = ", ".join(parts) or case.name
    return out


def run_system(system: SystemDescription, *, master: str = "jacobi", step: float | None = None,
               stop: float | None = None, out: str | Path | None = None, stem: str = "run",
               parameters: dict | None = None, progress: bool | None = None, info: dict | None = None,
               description: str = "co-simulation", format: str = "csv", channels=None) -> Result:
    """Run any system description once; with ``out``, write ``<stem>.<format>`` (csv, mat, npz; csv with
    ``<stem>.units.json``; ``channels``: the columns stored, :meth:`Result.write`) and ``<stem>_metrics.json``,
    also (partially) when the run stops early, before the MasterError is re-raised. An interrupted run
    (Ctrl-C, SIGTERM under ``satfmu``) writes what it has as ``<stem>.partial.<format>`` and
    ``<stem>.partial_metrics.json`` before the KeyboardInterrupt goes on. The result's ``units`` are the
    outputs' units in the FMUs' modelDescriptions.

    With ``out``, the run holds ``<out>/<stem>.lock`` (:class:`~satfmu.ssp.results.OutputLock`): the
    directory is checked writable before anything runs, a second run of the same name meanwhile is
    refused (OutputError), and the earlier files of that name are removed once the run has started
    (initialised, about to step): a run refused before that - a bad parameter, an FMU that does not
    instantiate - leaves them as they were.

    Parameters
    ----------
    system : SystemDescription
        The system to run.
    master : str
        ``"jacobi"`` or ``"gauss-seidel"``.
    step, stop : float or None
        The communication step and stop time (s); None: the system's default experiment.
    out : str, Path or None
        The folder the series and metrics are written to; None writes nothing.
    stem : str
        The files' stem.
    parameters : dict or None
        ``component.variable`` -> value, set for this run.
    progress : bool or None
        False hides the progress bar (shown for runs of over a second otherwise).
    info : dict or None
        Added to the result's ``info`` (and so to the metrics file).
    description : str
        The progress bar's label.
    format : str
        The series' file format, one of :data:`~.results.FORMATS`.
    channels : optional
        The columns stored, as :meth:`Result.write` takes them; None: every one.

    Returns
    -------
    Result
        The run's series with the outputs' units and ``info``.

    Raises
    ------
    MasterError
        The run stopped early (the partial result, written with ``out``, in ``err.result``).
    OutputError
        ``out`` is not writable, or another run of the same stem holds its lock.
    """
    info = info or {}
    units = output_units(system)
    save = dict(format=format, channels=channels)
    with OutputLock(out, stem) if out is not None else contextlib.nullcontext() as lock:
        with Master(system) as m:
            try:
                result = m.run(stop_time=stop, step=step, algorithm=master, parameters=parameters,
                               progress=progress, description=description,
                               on_start=lock.clear_earlier if lock is not None else None)
            except MasterError as err:
                if err.result is not None:
                    err.result.info.update(info)
                    err.result.units = units
                    if out is not None:
                        err.result.write(out, stem, **save)
                raise
            except KeyboardInterrupt as exc:
                partial = getattr(exc, "result", None)
                if partial is not None and out is not None:
                    partial.info.update(info)
                    partial.units = units
                    with _HeldInterrupts():       # a second signal waits until they are written
                        partial.write(out, stem, partial=True, **save)
                raise
        result.info.update(info)
        result.units = units
        if out is not None:
            with _HeldInterrupts():               # the run is complete: its results are written first
                result.write(out, stem, **save)
    return result
