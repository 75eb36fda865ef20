"""The SI units of the FMUs' variables: one table for every modelDescription generator.

:data:`UNITS` defines each unit a variable of the plant FMUs (``fmu_src/plant_fmu/variables.py``)
or of the controller FMUs (``fmu_src/controller_fmu/variables.py``) names, by its exponents of the
SI base units (kg, m, s and rad, the FMI ``BaseUnit`` attributes, in that order of writing) and its
display units. The plant's modelDescriptions list the units their variables use, display units
included; the controller's list theirs without display units (:func:`unit_exponents`).

The table's order is the order in which the pythonfmu3 controller FMU (which registers the units
one by one) lists the controller's units; the other generators sort them by name.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

from ..errors import BuildError


@dataclass(frozen=True)
class Unit:
    """An SI unit.

    Parameters
    ----------
    name : str
        The unit's name in the modelDescriptions (``"N.m"``, ``"rad/s2"``, ``"1"`` for a ratio).
    base : dict
        Exponents of the SI base units, e.g. ``{"kg": 1, "m": 2, "s": -2}``.
    display : dict
        Display units: name -> factor, display value = factor * value.
    """
    name: str
    base: dict
    display: dict = field(default_factory=dict)


UNITS: dict[str, Unit] = {u.name: u for u in (
    Unit("m", {"m": 1}, {"mm": 1000.0}),
    Unit("m/s", {"m": 1, "s": -1}, {"mm/s": 1000.0}),
    Unit("rad", {"rad": 1}, {"deg": 180.0 / math.pi}),
    Unit("rad/s", {"rad": 1, "s": -1}, {"deg/s": 180.0 / math.pi, "rpm": 30.0 / math.pi}),
    Unit("rad/s2", {"rad": 1, "s": -2}, {"deg/s2": 180.0 / math.pi}),
    Unit("N", {"kg": 1, "m": 1, "s": -2}),
    Unit("N.m", {"kg": 1, "m": 2, "s": -2}),
    Unit("s", {"s": 1}),
    Unit("1/s", {"s": -1}),
    Unit("1/s2", {"s": -2}),
    Unit("1", {}),
    Unit("kg", {"kg": 1}),
    Unit("kg.m2", {"kg": 1, "m": 2}),
    Unit("m/s2", {"m": 1, "s": -2}),
    Unit("N.s", {"kg": 1, "m": 1, "s": -1}),
    Unit("N.m.s", {"kg": 1, "m": 2, "s": -1}),
)}


def unit_exponents(names: Iterable[str | None]) -> dict[str, dict]:
    """The base-unit exponents of the units named (empty names skipped), in the table's order.

    Parameters
    ----------
    names : iterable of str or None
        Unit names, e.g. every variable's unit (repetitions, ``""`` and None allowed).

    Returns
    -------
    dict
        Unit name -> its :attr:`Unit.base` exponents, for each distinct unit named.

    Raises
    ------
    BuildError
        For a name the table does not define.
    """
    wanted = {n for n in names if n}
    unknown = sorted(wanted - UNITS.keys())
    if unknown:
        raise BuildError(f"unit {unknown[0]!r} is not defined in fmu_src/units.py UNITS "
                         f"(defined: {', '.join(UNITS)})")
    return {name: dict(u.base) for name, u in UNITS.items() if name in wanted}


__all__ = ["UNITS", "Unit", "unit_exponents"]
