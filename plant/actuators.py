"""The actuators file of a plant FMU built for a URDF robot (``satfmu build --urdf R --actuators A``).

A JSON object with two optional lists (a missing list: no such actuator; a robot without actuators
is allowed). Every vector is in the base frame, i.e. the frame of the URDF's root link; SI units:

.. code-block:: json

    {"thrusters": [{"r": [-0.9, 0.0, 0.6], "u": [1.0, 0.0, 0.0], "Fmax": 5.0}],
     "wheels": [{"axis": [1, 0, 0], "J": 0.25, "tau_max": 4.0, "speed_max": 630.0, "speed0": 0.0}]}

* thruster: ``r`` its position (m), ``u`` the direction of the force it exerts on the base
  (normalised on load), ``Fmax`` its maximum thrust (N, > 0);
* wheel: ``axis`` its spin axis (normalised on load), ``J`` its spin inertia (kg m^2), ``tau_max``
  its motor torque limit (N m, > 0), ``speed_max`` its speed limit (rad/s, > 0), ``speed0`` its
  initial spin rate relative to the base (rad/s, optional, default 0).

These are the start values of the FMU's ``thruster.*`` and ``wheel.*`` parameters (their count
fixes the number of ``thruster.F[i]`` and ``wheel.tau[k]`` inputs). The values are checked as the
reference parameter set's actuators are (:mod:`satfmu.plant.parameters`), and into the same
:class:`~satfmu.plant.parameters.Thruster` and :class:`~satfmu.plant.parameters.Wheel` records.
:func:`actuators_dict` writes the reference set's actuators in this form (``satfmu model --actuators``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path

from .parameters import Parameters, ParameterError, Thruster, Wheel, _build, _param, read_json_file

@dataclass(frozen=True)
class _ThrusterEntry:
    position: object = _param("vec3", "r")
    direction: object = _param("unit3", "u")
    max_thrust: float = _param("positive", "Fmax")


@dataclass(frozen=True)
class _WheelEntry:
    axis: object = _param("unit3")
    inertia: float = _param("moment", "J")
    max_torque: float = _param("positive", "tau_max")
    max_speed: float = _param("positive", "speed_max")
    initial_speed: float = _param("number", "speed0")


def _keys(entry_cls: type) -> dict[str, str]:
    """The file's keys of an entry -> the fields of the record (Thruster, Wheel)."""
    return {f.metadata["key"] or f.name: f.name for f in fields(entry_cls)}


@dataclass(frozen=True)
class Actuators:
    """The thrusters and reaction wheels of a plant FMU.

    Parameters
    ----------
    thrusters : tuple of Thruster
        The thrusters (may be empty).
    wheels : tuple of Wheel
        The reaction wheels (may be empty).
    """
    thrusters: tuple[Thruster, ...] = ()
    wheels: tuple[Wheel, ...] = ()


def _entries(data: dict, key: str, entry_cls: type, record_cls: type, defaults: dict) -> tuple:
    items = data.get(key, [])
    if not isinstance(items, list):
        raise ParameterError(f"{key}: expected a list, got {type(items).__name__}")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, dict):
            item = {**defaults, **item}
        entry = _build(entry_cls, item, f"{key}[{i}]")
        out.append(record_cls(**vars(entry)))
    return tuple(out)


def actuators_from_dict(data) -> Actuators:
    """Check an actuators description (the parsed file) and return its records.

    Parameters
    ----------
    data : dict
        ``{"thrusters": [...], "wheels": [...]}`` (both optional), as the module docstring says.

    Returns
    -------
    Actuators
        The thrusters and wheels, directions and axes normalised.

    Raises
    ------
    ParameterError
        For an unknown key or a bad value, naming it (``wheels[1].J: must be > 0, got -1.0``).
    """
    if not isinstance(data, dict):
        raise ParameterError(f"actuators: expected an object, got {type(data).__name__}")
    unknown = sorted(set(data) - {"thrusters", "wheels"})
    if unknown:
        raise ParameterError(f"{unknown[0]}: unknown key (expected thrusters, wheels)")
    return Actuators(_entries(data, "thrusters", _ThrusterEntry, Thruster, {}),
                     _entries(data, "wheels", _WheelEntry, Wheel, {"speed0": 0.0}))


def load_actuators(path: str | Path | None) -> Actuators:
    """Read an actuators file (JSON); None: no actuators.

    Parameters
    ----------
    path : str, Path or None
        The file.

    Returns
    -------
    Actuators
        Its thrusters and wheels.

    Raises
    ------
    ParameterError
        For an unreadable file, bad JSON or a bad value, as ``"<file>: <key>: <problem>"``.
    """
    if path is None:
        return Actuators()
    data = read_json_file(Path(path), "actuators file")
    try:
        return actuators_from_dict(data)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


def actuators_dict(params: Parameters) -> dict:
    """A parameter set's thrusters and wheels in the actuators file's form.

    Parameters
    ----------
    params : Parameters
        The parameter set (e.g. the reference set).

    Returns
    -------
    dict
        ``{"thrusters": [...], "wheels": [...]}``; :func:`actuators_from_dict` reads it back to the same records.
    """
    def record(obj, keys):
        return {key: (getattr(obj, name).tolist() if hasattr(getattr(obj, name), "tolist") else getattr(obj, name))
                for key, name in keys.items()}

    return {"thrusters": [record(t, _keys(_ThrusterEntry)) for t in params.thrusters],
            "wheels": [record(w, _keys(_WheelEntry)) for w in params.wheels]}


def write_actuators(params: Parameters, path: str | Path) -> Path:
    """Write a parameter set's thrusters and wheels as an actuators file.

    Parameters
    ----------
    params : Parameters
        The parameter set.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    path.write_text(json.dumps(actuators_dict(params), indent=2) + "\n")
    return path
