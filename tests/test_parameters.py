"""The parameter set: the reference file loads, and every kind of bad value is named."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from satfmu.plant import kinematics as kin
from satfmu.plant.parameters import REFERENCE_FILE, ParameterError, load_parameters, reference_dict

from reference_data import ARM_A_FINAL_DEG, ARM_B_FINAL_DEG


def test_reference_set_loads_with_radians_and_unit_axes():
    p = load_parameters()
    assert p.base.mass == 2000.0
    assert p.arm_a.joints[0].alpha == pytest.approx(-math.pi / 2, abs=1e-15)
    assert p.arm_b.mount_euler_xyz[0] == pytest.approx(-math.pi / 2, abs=1e-15)
    # the printed backup-wheel axis (0.57735, ...) has norm 0.9999995; it is normalised on load
    assert np.linalg.norm(p.wheels[3].axis) == pytest.approx(1.0, abs=1e-15)
    assert p.total_mass == pytest.approx(raw_total_mass(), abs=1e-9)
    assert p.arm_b.n_rows == 60 and p.arm_b.n_active == 10


def raw_total_mass() -> float:
    """The combined system's mass summed straight from the JSON file, not through the loader: base, Arm-a's
    links, the target, and Arm-b's universal joints (segments x joints per segment, each a cross on its
    pitch row and a link on its yaw row) plus the camera (2560.2 kg for the reference set)."""
    d = json.loads(REFERENCE_FILE.read_text())
    b = d["arm_b"]
    joints = b["segments"] * b["joints_per_segment"]
    return (d["base"]["mass"] + sum(link["mass"] for link in d["arm_a"]["links"]) + d["target"]["mass"]
            + joints * (b["cross"]["mass"] + b["link"]["mass"]) + b["camera"]["mass"])


def test_parameter_arrays_are_read_only():
    p = load_parameters()
    with pytest.raises(ValueError):
        p.base.inertia[0, 0] = 1.0


def _bad(mutate):
    d = reference_dict()
    mutate(d)
    with pytest.raises(ParameterError) as info:
        load_parameters(d)
    return str(info.value)


def test_missing_key_is_named():
    msg = _bad(lambda d: d["arm_a"]["links"][2].pop("mass"))
    assert msg == "arm_a.links[2].mass: missing key"


def test_unknown_key_is_named():
    msg = _bad(lambda d: d["base"].update(colour="gold"))
    assert msg.startswith("base.colour: unknown key")


def test_non_finite_number_is_named():
    msg = _bad(lambda d: d["target"]["centroid_in_frame7"].__setitem__(2, float("nan")))
    assert msg.startswith("target.centroid_in_frame7[2]: must be finite")


def test_non_positive_mass_is_named():
    msg = _bad(lambda d: d["arm_a"]["links"][2].__setitem__("mass", -1.0))
    assert msg == "arm_a.links[2].mass: must be > 0, got -1.0"
    msg = _bad(lambda d: d["target"].__setitem__("mass", 0))
    assert msg == "target.mass: must be > 0, got 0.0"


def test_inertia_not_positive_definite_is_named():
    msg = _bad(lambda d: d["base"].__setitem__("inertia", [[1210, 0, 0], [0, -5, 0], [0, 0, 1080]]))
    assert msg.startswith("base.inertia: inertia tensor must be positive definite")


def test_inertia_not_symmetric_is_named():
    msg = _bad(lambda d: d["base"]["inertia"][0].__setitem__(1, 12.0))  # [0][1] = 12, [1][0] = -12
    assert msg.startswith("base.inertia: inertia tensor must be symmetric")


def test_inertia_breaking_triangle_inequality_is_named():
    # principal moments 1, 1, 3: positive definite, but no body has Izz > Ixx + Iyy
    msg = _bad(lambda d: d["arm_b"]["link"].__setitem__("inertia", [[1, 0, 0], [0, 1, 0], [0, 0, 3]]))
    assert msg.startswith("arm_b.link.inertia: principal moments")
    assert "triangle inequality" in msg


def test_wrong_shape_is_named():
    msg = _bad(lambda d: d["arm_a"].__setitem__("mount_position", [0.9, -0.45]))
    assert msg.startswith("arm_a.mount_position: expected shape (3,)")
    msg = _bad(lambda d: d["arm_a"]["links"].pop())
    assert msg == "arm_a.links: expected 7 entries, got 6 entries"
    msg = _bad(lambda d: d["base"]["inertia"].__setitem__(1, [0, 1190]))
    assert msg.startswith("base.inertia[1]: expected shape (3, 3)")


def test_wrong_type_is_named():
    msg = _bad(lambda d: d["mission"].__setitem__("tf", "sixty"))
    assert msg == "mission.tf: expected a number, got 'sixty'"
    msg = _bad(lambda d: d["arm_b"].__setitem__("segments", 2.5))
    assert msg.startswith("arm_b.segments: expected a positive whole number")


def test_inconsistent_joint_count_is_named():
    msg = _bad(lambda d: d["mission"]["arm_b_initial_deg"].pop())
    assert msg.startswith("mission.arm_b_initial_deg: expected 10 angles")


def test_thruster_pair_id_out_of_range_is_named():
    msg = _bad(lambda d: d["thruster_pairs"].__setitem__("y", [5, 13]))
    assert msg == "thruster_pairs.y: thruster id 13 is not in 1..12"


def test_unreadable_file_is_named(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{ not json")
    with pytest.raises(ParameterError, match="broken.json: not valid JSON"):
        load_parameters(path)
    with pytest.raises(ParameterError, match="no such parameter file"):
        load_parameters(tmp_path / "absent.json")


def test_cli_model_reports_a_bad_file_and_exits_2(tmp_path):
    d = reference_dict()
    d["base"]["mass"] = -2000.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    proc = subprocess.run([sys.executable, "-m", "satfmu.cli", "model", "--params", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "base.mass: must be > 0, got -2000.0" in proc.stderr


def test_cli_model_json_summary(model, q0):
    proc = subprocess.run([sys.executable, "-m", "satfmu.cli", "model", "--json"],
                          capture_output=True, text=True, check=True)
    s = json.loads(proc.stdout)
    raw = json.loads(REFERENCE_FILE.read_text())
    assert s["mass_kg"]["total"] == pytest.approx(raw_total_mass(), abs=1e-9)
    assert s["payload_ratio"]["target_to_base"] == pytest.approx(raw["target"]["mass"] / raw["base"]["mass"],
                                                                 abs=1e-12)
    # docs/reference-model.md §9.2: shoulder-to-wrist grows from 1.79 m to 2.30 m of 3.0 m. The summary solves
    # it from the target's poses; here forward kinematics of the joints gives it, shoulder = frame {1}'s origin
    # (axes 1-2-3 meet), wrist = frame {5}'s (axes 5-6-7). At t = 0 the file's angles, printed to 1e-6 deg, move
    # the wrist by at most 2.1e-7 m (test_kinematics.py; measured 8e-9); at tf the plan snapshot's angles
    # (1e-9 deg on 7 joints at <= 3.4 m: 4.2e-10 m; measured 0)
    def reach(q):
        frames = kin.chain_frames(model.arm_a, np.zeros(3), np.eye(3), q)
        return np.linalg.norm(frames.p[5] - frames.p[1])

    assert s["arm_a_reach"]["initial_m"] == pytest.approx(reach(q0), abs=3e-7)
    assert s["arm_a_reach"]["final_m"] == pytest.approx(reach(np.radians(ARM_A_FINAL_DEG + ARM_B_FINAL_DEG)), abs=1e-9)
    assert s["arm_a_reach"]["reachable"] is True
    # docs/reference-model.md §9.2: manipulability w(0) = 3.581, sqrt(det J J^T) there, here the product of J's
    # singular values (J against finite differences: test_kinematics.py); measured 2.7e-15 apart, held to 1e-13
    J = kin.arm_a_tip_jacobian(model, np.zeros(3), np.eye(3), q0)
    assert s["arm_a_manipulability_t0"] == pytest.approx(np.prod(np.linalg.svd(J, compute_uv=False)), abs=1e-13)
