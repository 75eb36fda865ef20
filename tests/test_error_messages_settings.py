"""The messages of the parameter set's and the controller settings' errors (issue 17).

Each test gives one bad value of the kind a user writes in a parameter file or a ``--set`` and
checks the words that tell the user what is wrong, and that the message is one line (a command
prints it after its name). bench/raise_sites.py lists the raise sites these cover.
"""
from __future__ import annotations


import numpy as np
import pytest

from satfmu.controller.allocation import AllocationError, Allocator
from satfmu.controller.ik import IKError
from satfmu.controller.internal_model import ModelError, UncertaintyError
from satfmu.controller.planning import PlanningError
from satfmu.controller.sensor import Sensor, SensorError, Xoshiro256pp
from satfmu.controller.settings import ControllerSettings, SettingsError
from satfmu.plant.parameters import ParameterError, load_parameters, reference_dict

from test_error_messages_helpers import raises_one_line


def _load(mutate):
    d = reference_dict()
    mutate(d)
    return load_parameters(d)


# -- the parameter set (plant/parameters.py) --------------------------------------------------

def test_a_vector_of_the_wrong_length_names_the_shape():
    msg = raises_one_line(ParameterError, "base.initial_position: expected shape (3,), got 2 where 3 entries "
                          "were expected", _load, lambda d: d["base"].__setitem__("initial_position", [0.0, 1.0]))
    assert msg.startswith("base.initial_position")


def test_an_impossible_inertia_names_the_triangle_inequality():
    raises_one_line(ParameterError, "break the triangle inequality", _load,
                    lambda d: d["base"].__setitem__("inertia", [[100.0, 0, 0], [0, 100.0, 0], [0, 0, 1000.0]]))
    raises_one_line(ParameterError, "no rigid body has this inertia", _load,
                    lambda d: d["base"].__setitem__("inertia", [[100.0, 0, 0], [0, 100.0, 0], [0, 0, 1000.0]]))


def test_thruster_pairs_name_the_axis_key_and_the_ids():
    raises_one_line(ParameterError, "thruster_pairs.w: unknown key (expected x, y, z)", _load,
                    lambda d: d["thruster_pairs"].__setitem__("w", [1, 2]))
    raises_one_line(ParameterError, "thruster_pairs.z: missing key (expected x, y, z)", _load,
                    lambda d: d["thruster_pairs"].pop("z"))
    raises_one_line(ParameterError, "thruster_pairs.y: expected two thruster ids, got [5]", _load,
                    lambda d: d["thruster_pairs"].__setitem__("y", [5]))


def test_an_empty_angle_list_and_a_short_direction_are_named():
    raises_one_line(ParameterError, "mission.arm_a_initial_deg: expected a non-empty list of angles, got []",
                    _load, lambda d: d["mission"].__setitem__("arm_a_initial_deg", []))
    raises_one_line(ParameterError, "thrusters[0].direction: expected a unit direction, got [0.1, 0.0, 0.0] "
                    "(norm 0.1)", _load, lambda d: d["thrusters"][0].__setitem__("direction", [0.1, 0.0, 0.0]))


def test_text_and_object_fields_name_what_they_expected():
    raises_one_line(ParameterError, "description: expected text, got 3", _load,
                    lambda d: d.__setitem__("description", 3))
    raises_one_line(ParameterError, "base: expected an object, got list", _load,
                    lambda d: d.__setitem__("base", [1, 2]))
    raises_one_line(ParameterError, "parameters: expected an object, got list", load_parameters, [1, 2])
    raises_one_line(ParameterError, "base.colour: unknown key (expected one of ['box_size', ", _load,
                    lambda d: d["base"].__setitem__("colour", "gold"))


def test_three_wheels_are_refused_by_the_parameter_set():
    raises_one_line(ParameterError, "wheels: expected 4 reaction wheels (3 orthogonal + 1 backup), got 3",
                    _load, lambda d: d["wheels"].pop())


def test_a_json_type_error_in_a_file_names_the_file(tmp_path):
    """parse_json's check_tree message is prefixed by the file (the '{where}: {exc}' site)."""
    path = tmp_path / "p.json"
    path.write_text('{"description": "x", "base": {"mass": 1e999}}')
    msg = raises_one_line(ParameterError, f"{path}: ", load_parameters, path)
    assert "base.mass" in msg


# -- the C core's fixed sizes (plant/cdynamics.py, fmu_src/plant_fmu/variables.py) ------------

def test_the_c_core_names_the_sizes_it_is_built_for():
    from satfmu.fmu_src.plant_fmu.variables import check_parameters
    from satfmu.plant.cdynamics import check_core_shape

    def drop_segment(d):
        d["arm_b"]["segments"] = 4
        d["mission"]["arm_b_initial_deg"] = d["mission"]["arm_b_initial_deg"][:8]
    raises_one_line(ParameterError, "arm_b: the C core is built for 5 segments x 6 universal joints, got 4 x 6",
                    check_core_shape, _load(drop_segment))

    # the parameter set itself asks for 7 Arm-a joints; a set built in code can have others
    import dataclasses
    p = load_parameters()
    six = dataclasses.replace(p, arm_a=dataclasses.replace(p.arm_a, joints=p.arm_a.joints[:6]))
    raises_one_line(ParameterError, "arm_a.joints: the C core is built for 7 joints, got 6", check_core_shape, six)

    def drop_thruster(d):
        d["thrusters"].pop()
        d["thruster_pairs"]["z"] = [9, 11]
    eleven = _load(drop_thruster)
    raises_one_line(ParameterError, "thrusters: the plant FMU is built for 12 thrusters, got 11", check_parameters,
                    eleven)
    from satfmu.controller.ccontroller import robot_struct
    raises_one_line(SettingsError, "thrusters: the C controller is built for 12 thrusters, got 11", robot_struct,
                    eleven)


# -- the controller's settings (controller/settings.py) -------------------------------------

@pytest.fixture(scope="module")
def params():
    return load_parameters()


def _validate(params, **bad):
    ControllerSettings.from_parameters(params, **bad).validate()


def test_a_choice_setting_names_the_choices(params):
    msg = raises_one_line(SettingsError, "method = 7: unknown control law; choose 1 (FF+PD), 2 (PD), 3 (Backstepping)", _validate, params,
                          method=7)
    assert msg.startswith("method = 7")


def test_a_control_period_longer_than_the_mission_is_named(params):
    raises_one_line(SettingsError, "plan.dt = 5.0: longer than mission.tf = 2.0", _validate, params,
                    tf=2.0, control_period=5.0)


def test_an_arm_a_error_vector_needs_one_error_per_link(params):
    raises_one_line(SettingsError, ": expected one error per Arm-a link (7)", _validate, params,
                    arm_a_mass_error=np.zeros(3))


def test_a_bad_uncertainty_keeps_the_internal_models_message(params):
    msg = raises_one_line(SettingsError, "model.uncertainty", _validate, params, uncertainty=-2.0)
    with pytest.raises(UncertaintyError) as info:
        from satfmu.controller.internal_model import check_uncertainty
        check_uncertainty(-2.0)
    assert msg == str(info.value)


def test_a_model_error_of_an_unknown_body_lists_the_bodies(params):
    msg = raises_one_line(UncertaintyError, "mass error of 'wing': no such body (bodies: base, ", ModelError(
        mass={"wing": 0.1}).check, params)
    assert "target" in msg


def test_the_allocator_names_the_wheels_and_a_degenerate_set(params):
    d = reference_dict()
    d["wheels"].append(dict(d["wheels"][3]))
    with pytest.raises(ParameterError):      # the parameter set already refuses five wheels ...
        load_parameters(d)
    import dataclasses
    five = dataclasses.replace(params, wheels=params.wheels + (params.wheels[3],))
    raises_one_line(AllocationError, "wheels: expected 4 reaction wheels (3 on the axes + 1 backup), got 5",
                    Allocator, five)         # ... and so does the allocator, for a set built in code
    raises_one_line(SettingsError, "wheels: expected 4 reaction wheels (3 on the axes + 1 backup), got 5",
                    __import__("satfmu.controller.ccontroller", fromlist=["robot_struct"]).robot_struct, five)
    # a backup wheel on the x axis: with wheel 1 failed, the working axes are x, y ... and x again
    d = reference_dict()
    d["wheels"][3]["axis"] = [1.0, 0.0, 0.0]
    raises_one_line(AllocationError, "wheel.failed = 3: the working wheels' axes do not span 3-D", Allocator,
                    load_parameters(d), 3)


def test_the_planners_settings_are_named():
    from satfmu.controller.planning import Mission, sample_times
    raises_one_line(PlanningError, "mission.tf = -1.0: the transposition time must be finite and > 0 s",
                    Mission, -1.0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    raises_one_line(PlanningError, "control period = 0.0: must be finite and > 0 s", sample_times, 1.0, 0.0)


def test_the_ik_names_a_wrong_rest_posture(params):
    from satfmu.controller.ik import DualArmIK
    from satfmu.plant.model import build_model
    model = build_model(params)
    raises_one_line(IKError, f"rest posture: expected {model.n_q} joint angles, got (3,)", DualArmIK, model,
                    None, np.zeros(3))


def test_the_sensors_state_is_checked():
    raises_one_line(SensorError, "sensor state: the random generator's state must be 4 integers in 0..2^64-1, "
                    "not all zero, got [0, 0, 0, 0]", Xoshiro256pp().set_state, [0, 0, 0, 0])
    sensor = Sensor(np.full(12, 1e-3), np.zeros(12), 2, 1)
    state = sensor.get_state()
    state["history"] = [[0.0] * 12] * 3
    raises_one_line(SensorError, "sensor state does not fit this sensor (delay 2): 3 delayed samples, noise of "
                    "shape (12,)", sensor.set_state, state)
