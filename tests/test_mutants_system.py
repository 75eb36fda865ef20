"""The system description's lookups and typing (ssp/system.py), against mutmut's survivors (bench/mutation.md)."""
import re

import pytest

from satfmu.ssp.system import Component, Connection, Parameter, SystemDescription


def _system(*names):
    return SystemDescription("S", [Component(n, f"{n}.fmu", None) for n in names], [])


def test_a_name_splits_at_the_longest_component_that_prefixes_it():
    s = _system("sub", "sub.plant", "plant")
    assert s.split_name("sub.plant.base.mass") == ("sub.plant", "base.mass")
    assert s.split_name("sub.gain") == ("sub", "gain")
    assert s.split_name("plant.x") == ("plant", "x")
    assert s.split_name("plantx.y") is None          # a prefix of the name, not of a component's dot
    assert s.split_name("other.y") is None


def test_an_override_takes_the_bound_type_else_the_python_type():
    s = _system("c")
    s.component("c").parameters["k"] = Parameter("k", "Integer", 3, "p.ssv")
    s.set_parameter("c", "k", 4.0)
    assert s.component("c").parameters["k"] == Parameter("k", "Integer", 4.0, "override")
    for value, expected in ((True, "Boolean"), (2, "Integer"), ("x", "String"), (2.5, "Real")):
        s.set_parameter("c", f"v{expected}", value, origin="cli")
        assert s.component("c").parameters[f"v{expected}"] == Parameter(f"v{expected}", expected, value, "cli")
    s.set_parameter("c", "t", 1, type="Real")
    assert s.component("c").parameters["t"].type == "Real"


@pytest.mark.parametrize("factor, offset, identity", [(1.0, 0.0, True), (2.0, 0.0, False), (1.0, 0.5, False)])
def test_a_connection_is_the_identity_only_with_factor_one_and_no_offset(factor, offset, identity):
    con = Connection("a", "y", "b", "u", factor, offset)
    assert con.is_identity is identity
    assert (con.start, con.end) == ("a.y", "b.u")
    assert Connection("a", "y", "b", "u").is_identity


def test_duplicate_component_names_are_listed_once_each():
    from satfmu.ssp.system import SystemDescriptionError
    with pytest.raises(SystemDescriptionError, match=re.escape("component names are not unique: ['a']")):
        _system("a", "b", "a").check()
