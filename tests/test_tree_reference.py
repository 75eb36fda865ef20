"""The reference robot converted to the tree core's description in C (``st_params_from_reference``,
fmu_src/core/sattree_reference.c) against the Python route (plant/robot.py from_parameters, then
plant/ctree.py to_st_params), field by field, on the reference parameter set and on a perturbed one."""
from __future__ import annotations

import ctypes

import pytest

from satfmu.plant import ParameterError, load_parameters
from satfmu.plant.cdynamics import to_sat_params
from satfmu.plant.ctree import reference_st_params, to_st_params
from satfmu.plant.parameters import reference_dict
from satfmu.plant.robot import from_parameters

#: Both routes compute every field with the same operations but the bodies' inertias carried into the
#: link frames, R I R^T: numpy's matrix products and C's sp_congruence round differently, which shows
#: only where a rotation's entry is cos(+-pi/2) ~ 6e-17 instead of 0 (a product such as 6e-17 I_yy
#: survives in one route and cancels in the other). Those entries differ by less than one unit of the
#: last place of the tensor's largest entry, so 1e-15 of that entry bounds the difference with room for a
#: few roundings; any slip (a wrong frame, a missing lumped body) changes a field at order 1.
RTOL = 1e-15


def perturbed_params():
    """A parameter set off the reference everywhere the conversion computes something: D-H offsets and
    lengths on both arms, twists off +-90 deg, other mounts, a tilted target, offset CoMs and products of
    inertia on Arm-b's bodies and the camera."""
    d = reference_dict()
    a, b, t = d["arm_a"], d["arm_b"], d["target"]
    a["joints"][1].update(a=0.02, theta_offset_deg=12.0)
    a["joints"][4].update(alpha_deg=-85.0, d=1.48)
    a["mount_euler_xyz_deg"] = [3.0, 88.0, -2.0]
    a["links"][6]["com"] = [0.01, -0.02, -0.15]
    b["mount_position"] = [0.92, 0.50, 0.33]
    b["mount_euler_xyz_deg"] = [-88.0, 2.5, 1.0]
    b["pitch_row"].update(a=0.004, d=0.003, theta_offset_deg=7.0, alpha_deg=80.0)
    b["yaw_row"].update(d=-0.002, theta_offset_deg=-5.0)
    b["cross"] = {"mass": 0.05, "com": [0.004, -0.003, 0.002],
                  "inertia": [[2e-5, 1e-6, -2e-6], [1e-6, 3e-5, 5e-7], [-2e-6, 5e-7, 2.5e-5]]}
    b["link"]["inertia"] = [[2.8e-4, -1e-5, 2e-5], [-1e-5, 2.3e-4, 1e-5], [2e-5, 1e-5, 2.2e-4]]
    b["camera"]["com"] = [0.05, 0.01, -0.02]
    b["monitoring_point"] = [0.11, 0.005, -0.004]
    t["mass"] = 460.0
    t["centroid_in_frame7"] = [0.02, -0.01, 0.93]
    t["euler_xyz_in_frame7_deg"] = [4.0, -87.0, 3.0]
    return load_parameters(d)


def leaves(c, py, path=""):
    """(path, C value, Python value, scale) of every number of two ctypes structs; the scale of an array
    element is the array's largest magnitude (a matrix is compared as a whole)."""
    if isinstance(c, ctypes.Structure):
        for name, _ in c._fields_:
            yield from leaves(getattr(c, name), getattr(py, name), f"{path}.{name}")
    elif isinstance(c, ctypes.Array) and not isinstance(c[0], (ctypes.Structure, ctypes.Array)):
        scale = max(max(abs(x) for x in py), 1e-300)
        for i, (x, y) in enumerate(zip(c, py)):
            yield f"{path}[{i}]", x, y, scale
    elif isinstance(c, ctypes.Array):
        for i in range(len(c)):
            yield from leaves(c[i], py[i], f"{path}[{i}]")
    else:
        yield path, c, py, max(abs(py), 1e-300)


@pytest.mark.parametrize("which", ["reference", "perturbed"])
def test_c_conversion_equals_the_python_route(which):
    params = load_parameters() if which == "reference" else perturbed_params()
    c, py = reference_st_params(params), to_st_params(from_parameters(params))
    assert (c.n_joints, c.n_frames) == (py.n_joints, py.n_frames) == (67, 4)
    worst, differing = 0.0, []
    for path, x, y, scale in leaves(c, py):
        if isinstance(x, int):
            assert x == y, path   # parents, types, modes, mimic sources, frame links: exactly
            continue
        if x != y:
            differing.append(path)
        worst = max(worst, abs(x - y) / scale)
    assert worst <= RTOL, worst
    # only the link inertias differ at all (see RTOL)
    assert all(".child.inertia[" in path for path in differing), differing[:5]


def test_bad_parameter_is_named_by_its_field():
    """The C checks (sat_model_init's) run first and name the sat_params field, as the FMU reports them."""
    sat = to_sat_params(load_parameters())
    sat.arm_b_camera.mass = -2.0
    with pytest.raises(ParameterError, match=r"arm_b_camera\.mass = -2: must be > 0"):
        reference_st_params(sat)
    sat = to_sat_params(load_parameters())
    sat.arm_a_dh[3].alpha = float("nan")
    with pytest.raises(ParameterError, match=r"arm_a_dh\[3\]\.alpha"):
        reference_st_params(sat)
