"""The controller's settings as declared once (controller/settings.py), the method ids and the units.

* The C header's enums and limits (fmu_src/core/satctl.h) have the Python values: the method ids
  of controller/laws.py (and so of ssp/cases.py METHODS), arm.tracking and ff.base_accel, the
  largest sensor.delay and arm.lead.
* Every declaration names a field of satctl_settings of its type and size, and the binding fills
  every field of the struct from exactly one setting element.
* validate checks in satctl_init's order: with two bad settings both name the same one first.
* Every unit an FMU variable names is in fmu_src/units.py, with the exponents its name spells.
"""
from __future__ import annotations

import ctypes
import re
import subprocess

import numpy as np
import pytest

from satfmu.controller import laws
from satfmu.controller.ccontroller import NativeController, SatctlSettings
from satfmu.controller.settings import (ACCEL_ESTIMATED, ACCEL_ZERO, MAX_ARM_LEAD, MAX_SENSOR_DELAY, SETTINGS,
                                        TRACK_COMPENSATED, TRACK_PLANNED, ControllerSettings, SettingsError)
from satfmu.errors import BuildError
from satfmu.ssp.cases import METHOD_LABELS, METHODS

#: satctl.h name -> the Python value it must equal
C_CONSTANTS = {
    "SATCTL_FF_PD": laws.FF_PD, "SATCTL_PD": laws.PD, "SATCTL_BACKSTEPPING": laws.BACKSTEPPING,
    "SATCTL_TRACK_PLANNED": TRACK_PLANNED, "SATCTL_TRACK_COMPENSATED": TRACK_COMPENSATED,
    "SATCTL_ACCEL_ZERO": ACCEL_ZERO, "SATCTL_ACCEL_ESTIMATED": ACCEL_ESTIMATED,
    "SATCTL_MAX_DELAY": MAX_SENSOR_DELAY, "SATCTL_MAX_LEAD": MAX_ARM_LEAD,
}


def test_c_enums_are_the_python_values(tmp_path):
    """A program compiled against satctl.h prints its constants: they are the Python ones, and the
    command-line names of ssp/cases.py map to the same method ids."""
    from satfmu.fmu_src.cc import CompilerError, compile_program, find_compiler
    from satfmu.plant.cdynamics import CORE_DIR

    try:
        find_compiler()
    except CompilerError as exc:
        pytest.skip(str(exc))
    src = tmp_path / "constants.c"
    src.write_text('#include <stdio.h>\n#include "satctl.h"\nint main(void) {\n'
                   + "".join(f'    printf("%d\\n", (int){name});\n' for name in C_CONSTANTS)
                   + "    return 0;\n}\n")
    exe = compile_program([src], tmp_path / "constants", include_dirs=[CORE_DIR])
    out = [int(x) for x in subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()]
    assert dict(zip(C_CONSTANTS, out)) == C_CONSTANTS
    assert METHODS == {"ffpd": out[0], "pd": out[1], "backstepping": out[2]}
    assert METHOD_LABELS == {"ffpd": "FF+PD", "pd": "PD", "backstepping": "Backstepping"}


def test_declarations_name_satctl_settings_fields():
    """Each setting's C field exists with the setting's type and holds its elements; together they fill
    the struct: every double and int32 of satctl_settings belongs to exactly one setting element."""
    members = dict(SatctlSettings._fields_)
    owner: dict[tuple[str, int], str] = {}
    for s in SETTINGS:
        ctype = members[s.c]
        scalar = ctypes.c_int32 if s.type == "Integer" else ctypes.c_double
        if s.size is None:
            assert ctype is scalar, s.name
            slots = [(s.c, 0)]
        else:
            assert issubclass(ctype, ctypes.Array) and ctype._type_ is scalar, s.name
            assert s.c_offset + s.size <= ctype._length_, s.name
            slots = [(s.c, s.c_offset + i) for i in range(s.size)]
        for slot in slots:
            assert slot not in owner, f"{s.name} and {owner.get(slot)} share {slot}"
            owner[slot] = s.name
    every = {(name, i) for name, ctype in members.items()
             for i in range(ctype._length_ if issubclass(ctype, ctypes.Array) else 1)}
    assert set(owner) == every


def test_binding_sets_each_setting_where_declared(params):
    """settings_targets (the native FMU's generator) passes a marker through every parameter and finds
    it in one struct field: the field and element the declaration names."""
    from satfmu.fmu_src.controller_c_fmu.generate import settings_targets
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES

    by_name = {s.name: s for s in SETTINGS}
    for pos, path in settings_targets(params):
        v = VARIABLES[pos]
        s = by_name[v.field]
        assert path == (s.c if v.index is None else f"{s.c}[{s.c_offset + v.index}]"), v.name


#: two bad settings at once -> the FMU variable satctl_init and validate name (the first in its order)
TWO_BAD = [
    (dict(uncertainty=2.0, ff_limit_force=-1.0), "ff.limit_F"),           # positive numbers before uncertainty
    (dict(wheel_failed=9, tf=-1.0), "mission.tf"),
    (dict(control_period=100.0, base_desired_position=[np.nan, 0.0, 0.0]), "base_des.r"),   # vectors, then plan.dt
    (dict(control_period=100.0, base_mass_error=-2.0), "plan.dt"),          # plan.dt <= tf before the model errors
    (dict(sensor_euler_std=[-1.0, 0.0, 0.0], sensor_r_bias=[np.inf, 0.0, 0.0]), "sensor.r_bias"),  # quantity order
    (dict(arm_lead=-1, sensor_seed=-1), "sensor.seed"),
    (dict(ff_accel_tau=-1.0, arm_tracking=5), "arm.tracking"),
]


@pytest.mark.parametrize("bad, first", TWO_BAD, ids=[f for _, f in TWO_BAD])
def test_validation_order_is_satctl_init_order(params, bad, first):
    s = ControllerSettings.from_parameters(params, **bad)
    with pytest.raises(SettingsError) as py_err:
        s.validate()
    with pytest.raises(SettingsError) as c_err:
        NativeController(s, params)
    assert str(py_err.value).startswith(f"{first}")
    assert str(c_err.value) == str(py_err.value)


def test_reference_values_come_from_the_parameter_set(params):
    """from_parameters reads each declared source; the others keep their defaults."""
    s = ControllerSettings.from_parameters(params)
    assert s.kp_bar_o == params.controller.attitude.kp_bar and s.tf == params.mission.tf
    assert np.array_equal(s.base_desired_euler_xyz, params.base.initial_euler_xyz)
    assert s.base_desired_euler_xyz is not params.base.initial_euler_xyz      # a copy the FMU may set
    assert s.method == laws.FF_PD and s.arm_lead == 1 and s.ff_accel_tau == 0.05
    assert s.arm_a_mass_error.shape == (len(params.arm_a.links),)


# ------------------------------------------------------------------ the unit table

_BASE = {"kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1}, "N": {"kg": 1, "m": 1, "s": -2}}


def _spelt(name: str) -> dict:
    """The base-unit exponents a unit name spells: factors joined by '.', an optional '/' denominator,
    a trailing integer power (kg.m2, rad/s2, N.m.s, 1/s)."""
    out: dict[str, int] = {}
    for sign, part in zip((1, -1), name.split("/")):
        for factor in part.split("."):
            if factor == "1":
                continue
            symbol, power = re.fullmatch(r"([a-zA-Z]+)(\d*)", factor).groups()
            for base, e in _BASE[symbol].items():
                out[base] = out.get(base, 0) + sign * e * int(power or 1)
    return {k: v for k, v in out.items() if v}


def test_every_unit_is_defined_once_with_the_exponents_its_name_spells():
    from satfmu.fmu_src.controller_fmu.variables import UNITS as CONTROLLER_UNITS
    from satfmu.fmu_src.controller_fmu.variables import VARIABLES
    from satfmu.fmu_src.plant_fmu.variables import TABLE
    from satfmu.fmu_src.units import UNITS

    for name, unit in UNITS.items():
        assert unit.name == name and unit.base == _spelt(name), name
    used = {g.unit for g in TABLE if g.unit} | {v.unit for v in VARIABLES if v.unit}
    assert used <= set(UNITS)
    assert CONTROLLER_UNITS == {n: UNITS[n].base for n in UNITS if n in {v.unit for v in VARIABLES}}


def test_unknown_unit_is_a_build_error():
    from satfmu.fmu_src.units import unit_exponents

    assert unit_exponents(["N.m", "", None, "m", "N.m"]) == {"m": {"m": 1}, "N.m": {"kg": 1, "m": 2, "s": -2}}
    with pytest.raises(BuildError, match=r"^unit 'furlong' is not defined in fmu_src/units.py UNITS"):
        unit_exponents(["m", "furlong"])
