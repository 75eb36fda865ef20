"""Parameter values for a run given by the user: ``--set COMPONENT.VARIABLE=VALUE`` and ``--params FILE``.

A parameter file (JSON, or TOML by its ``.toml`` suffix) is one of three shapes:

* flat: ``{"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2100}``;
* by component: ``{"plant": {"base.mass": 2100}, "controller": {"gain.pos.kp_bar": 2.0}}``;
* a full parameter set in the shape of ``plant/reference_model.json`` (recognised by its sections
  ``base``, ``arm_a``, ...): validated as ``satfmu model --params`` does, then expressed in the FMUs'
  variables as the FMU builders do (the plant's parameters; the controller's gains, limits, mission,
  sensor and model-error parameters); only the values that differ from the reference set are kept, so
  a case's own values (method, uncertainty, ...) still select the case. The controller FMU's internal
  model of the robot (its geometry and mass properties) is compiled in when it is built: a changed
  mass or length of the robot changes the plant, and the controller meets it as model error, as it
  would meet a robot that differs from its model.

:func:`parameter_values` merges a file and ``--set`` items (``--set`` wins) into one flat mapping
``{"component.variable": value}``; the master converts each value to its variable's type and checks it
against the FMU's range (:class:`~satfmu.ssp.master.Master`), with did-you-mean for a misspelt name.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from satfmu.plant.parameters import Parameters, read_data_file

from ..errors import ParameterError
from .cases import CONTROLLER, PLANT

class ParameterFileError(ParameterError):
    """A parameter file or a --set item that cannot be used: the message names the file and the entry."""


def _scalar(value, where: str):
    if isinstance(value, bool) or isinstance(value, (int, float, str)):
        return value
    raise ParameterFileError(f"{where}: expected a number, a boolean or a string, got {type(value).__name__} "
                             f"{value!r:.60}")


def _check_name(name: str, where: str) -> str:
    """COMPONENT.VARIABLE in form; whether the system has that component and the FMU that variable, the
    master checks against the system it runs (with the near names)."""
    component, dot, variable = name.partition(".")
    if not dot or not component or not variable:
        raise ParameterFileError(f"{where}: {name!r} is not COMPONENT.VARIABLE (e.g. controller.gain.pos.kp_bar)")
    return name


def is_parameter_set(data) -> bool:
    """A mapping with a section of the parameter set besides ``controller`` (which a by-component
    mapping also has)."""
    sections = {f.name for f in dataclasses.fields(Parameters)} - {CONTROLLER}
    return isinstance(data, dict) and bool(sections & set(data))


def read_parameter_source(path: str | Path) -> tuple[dict | None, dict]:
    """A parameter file as (the full parameter set's dict, validated, or None; the
    ``{"component.variable": value}`` entries of a settings file, else {}).

    Parameters
    ----------
    path : str or Path
        A JSON or TOML file (``.toml`` by its suffix).

    Returns
    -------
    tuple
        (the parameter set's dict or None, the settings' dict or {}).

    Raises
    ------
    ParameterFileError
        When the file does not read or parse, is not an object, is an invalid parameter set, or
        names an entry badly or twice.
    """
    where = str(path)
    data = read_data_file(path, "parameter file", ParameterFileError)
    if not isinstance(data, dict):
        raise ParameterFileError(f"{where}: expected an object of COMPONENT.VARIABLE = value entries, or a "
                                 f"parameter set, got {type(data).__name__}")
    if is_parameter_set(data):
        from satfmu.plant import load_parameters

        try:
            load_parameters(data)
        except ParameterError as exc:
            raise ParameterFileError(f"{where}: {exc}") from None
        return data, {}
    out: dict = {}
    for key, value in data.items():
        if isinstance(value, dict) and "." not in key:      # by component: {"plant": {"base.mass": ...}}
            items = [(f"{key}.{k}", v, f"{where}: {key}.{k}") for k, v in value.items()]
        else:
            items = [(key, value, f"{where}: {key}")]
        for name, v, at in items:
            name = _check_name(name, at)
            if name in out:
                raise ParameterFileError(f"{at}: given twice")
            out[name] = _scalar(v, at)
    return None, out


def read_parameter_file(path: str | Path) -> dict:
    """The flat ``{"component.variable": value}`` of a parameter file (see the module docstring).
    Every problem raises :class:`ParameterFileError` naming the file and the entry."""
    full, settings = read_parameter_source(path)
    if full is None:
        return settings
    from satfmu.plant import load_parameters

    return parameter_set_values(load_parameters(full))


def fmu_values(params) -> dict:
    """Every parameter value of the plant and the controller FMU for a parameter set, by
    ``component.variable``, as the FMU builders generate the start values.

    Parameters
    ----------
    params : Parameters
        The parameter set both FMUs would be built for.

    Returns
    -------
    dict
        ``component.variable`` -> start value of every parameter of both FMUs.
    """
    from satfmu.fmu_src.controller_c_fmu.generate import start_values
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES
    from satfmu.fmu_src.plant_fmu.generate import scalars

    out = {f"{PLANT}.{s.name}": s.start for s in scalars(params)
           if s.group is not None and s.group.causality == "parameter"}
    for v, start in zip(VARIABLES, start_values(params)):
        if v.causality == "parameter":
            out[f"{CONTROLLER}.{v.name}"] = start
    return out


def fmu_variable_names() -> set[str]:
    """Every variable of the plant and the controller FMU, ``component.variable``, of any causality.

    Returns
    -------
    set of str
        The ``component.variable`` names.
    """
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES
    from satfmu.fmu_src.plant_fmu.variables import TABLE

    return {f"{PLANT}.{n}" for g in TABLE for n in g.element_names()} | {f"{CONTROLLER}.{v.name}" for v in VARIABLES}


def parameter_set_values(params) -> dict:
    """The FMU variable values in which the parameter set ``params`` differs from the reference set."""
    from satfmu.plant import load_parameters

    reference = fmu_values(load_parameters())
    return {k: v for k, v in fmu_values(params).items() if reference.get(k) != v}


def _typed(text: str):
    """A --set value as the number it spells (the master converts it to the variable's type), else the text."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parameter_values(params_file: str | Path | None = None, settings=()) -> dict:
    """``--params FILE`` then ``--set`` items ((name, text) pairs; they win), one flat mapping.

    Parameters
    ----------
    params_file : str or Path, optional
        The ``--params`` file, if any.
    settings : iterable of tuple, optional
        The ``--set`` (name, value) pairs; a text value is typed as the command line's.

    Returns
    -------
    dict
        ``component.variable`` -> value.

    Raises
    ------
    ParameterFileError
        When the file is bad or a name is not ``COMPONENT.VARIABLE``.
    """
    out = read_parameter_file(params_file) if params_file is not None else {}
    for name, value in settings:
        out[_check_name(name, "--set")] = _typed(value) if isinstance(value, str) else value
    return out
