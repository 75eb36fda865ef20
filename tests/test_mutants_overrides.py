"""--set items and parameter files (ssp/overrides.py), against mutmut's survivors (bench/mutation.md)."""
import json
import re

import pytest

from satfmu.plant.parameters import reference_dict
from satfmu.ssp.overrides import ParameterFileError, parameter_values, read_parameter_file

NAME_HELP = "is not COMPONENT.VARIABLE (e.g. controller.gain.pos.kp_bar)"


def test_set_items_are_typed_and_win_over_the_file(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"plant": {"base.mass": 2100.0}, "controller.gain.pos.kp_bar": 2.0}))
    got = parameter_values(f, [("controller.gain.pos.kp_bar", "2.5"), ("controller.method", "3"),
                               ("controller.label", "x"), ("plant.dist.builtin", True)])
    assert got == {"plant.base.mass": 2100.0, "controller.gain.pos.kp_bar": 2.5, "controller.method": 3,
                   "controller.label": "x", "plant.dist.builtin": True}
    assert type(got["controller.method"]) is int
    assert parameter_values() == {}


@pytest.mark.parametrize("name", ["mass", "plant.", ".base.mass", ""])
def test_a_name_that_is_not_component_dot_variable_is_refused(name):
    with pytest.raises(ParameterFileError, match=re.escape(f"--set: {name!r} {NAME_HELP}")):
        parameter_values(None, [(name, "1")])


def test_a_file_entry_names_the_file_and_the_entry(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"plant": {"base": 1.0, "gains": [1, 2]}}))
    with pytest.raises(ParameterFileError, match=re.escape(f"{f}: plant.gains: expected a number, a boolean or a "
                                                           "string, got list [1, 2]")):
        read_parameter_file(f)
    f.write_text(json.dumps({"plant.x": 1.0, "plant": {"x": 2.0}}))
    with pytest.raises(ParameterFileError, match=re.escape(f"{f}: plant.x: given twice")):
        read_parameter_file(f)
    f.write_text(json.dumps({".x": 1.0}))
    with pytest.raises(ParameterFileError, match=re.escape(f"{f}: .x: '.x' {NAME_HELP}")):
        read_parameter_file(f)


def test_a_full_parameter_set_gives_the_fmu_values_it_changes(tmp_path):
    f = tmp_path / "set.json"
    f.write_text(json.dumps(reference_dict()))
    assert read_parameter_file(f) == {}
    d = reference_dict()
    d["base"]["mass"] = 2100.0
    f.write_text(json.dumps(d))
    got = read_parameter_file(f)
    assert 2100.0 in got.values()
    assert got and all(k.split(".", 1)[0] in ("plant", "controller") for k in got)


def test_a_missing_or_malformed_file_is_named_as_a_parameter_file(tmp_path):
    for name in ("none.json", "none.toml"):
        with pytest.raises(ParameterFileError, match=re.escape(f"{tmp_path / name}: no such parameter file")):
            read_parameter_file(tmp_path / name)
    f = tmp_path / "list.json"
    f.write_text("[1, 2]")
    with pytest.raises(ParameterFileError, match=re.escape(f"{f}: expected an object of COMPONENT.VARIABLE = "
                                                           "value entries, or a parameter set, got list")):
        read_parameter_file(f)
    f.write_text(json.dumps({"plant.base": {"mass": 1.0}}))    # a dotted key is an entry, not a component
    with pytest.raises(ParameterFileError, match=re.escape(f"{f}: plant.base: expected a number, a boolean or "
                                                           "a string, got dict")):
        read_parameter_file(f)


def test_set_values_that_are_not_text_are_kept_as_given():
    got = parameter_values(None, [("plant.dist.builtin", True), ("plant.base.mass", 2)])
    assert type(got["plant.dist.builtin"]) is bool and type(got["plant.base.mass"]) is int


def test_a_parameter_set_with_other_controller_gains_changes_controller_parameters(tmp_path):
    d = reference_dict()
    d["controller"]["position"]["wn"] = 1.5
    f = tmp_path / "set.json"
    f.write_text(json.dumps(d))
    got = read_parameter_file(f)
    assert got and all(k.startswith("controller.") for k in got)
    assert all(v is not None for v in got.values())


def test_the_known_variable_names_are_the_plants_and_the_controllers():
    from satfmu.ssp.overrides import fmu_variable_names
    names = fmu_variable_names()
    assert {"plant.base.mass", "plant.wheel.tau[1]", "controller.method", "controller.gain.pos.kp_bar"} <= names
    assert all(n.split(".", 1)[0] in ("plant", "controller") for n in names)
