"""Linearisation of the plant FMU through Model Exchange (FMI 2 and 3) against closed forms."""
import numpy as np
import pytest

from satfmu.analysis.channels import AnalysisError
from satfmu.analysis.fmu_io import FMUError, Instance
from satfmu.analysis.linearize import LinearModel, linearize, reduce_states
from satfmu.analysis.plant_fmu import (POSE_OUTPUTS, QUATERNION, WRENCH_INPUTS, base_plant, initial_operating_point,
                                       linearize_plant, names)
from satfmu.plant import build_model
from satfmu.plant import newton_euler as ne
from satfmu.plant.rotations import euler_xyz_to_matrix


@pytest.fixture(scope="module")
def closed_form(params):
    """The locked system is one rigid body: mass M, inertia H about the base CoM, I_c about the system CoM."""
    op = initial_operating_point(params)
    model = build_model(params)
    R = euler_xyz_to_matrix(params.base.initial_euler_xyz)
    H = ne.composite_inertia(model, R, op.q)
    c = ne.center_of_mass(model, params.base.initial_position, R, op.q) - params.base.initial_position
    M = params.total_mass
    I_c = H[3:, 3:] - M * (c @ c * np.eye(3) - np.outer(c, c))      # parallel-axis theorem
    return {"M": M, "H": H, "I_c": I_c, "op": op}


@pytest.mark.parametrize("version", [2, 3])
def test_linearisation_recovers_the_rigid_body(plant_fmus, params, closed_form, version):
    """With the arms at rest the plant is a free rigid body, so (with G = C (sI - A)^-1 B):
    force at the base CoM -> system CoM: 1/(M s^2) I; torque -> base attitude: I_c^-1 / s^2 (I_c about the
    system CoM); wrench -> base pose: H^-1 / s^2. Checked at three frequencies to 1e-6 relative."""
    outputs = names("system.com", 3) + POSE_OUTPUTS
    op = closed_form["op"]
    lin = linearize(plant_fmus[version], WRENCH_INPUTS, outputs, start_values=op.start_values(params, False),
                    operating_inputs=op.inputs(params, False))
    assert lin.method == "central" and lin.fmi_version == version
    for w in (0.1, 1.0, 10.0):
        G = lin.frequency_response([w])[0] * (1j * w) ** 2         # s^2 G(s): the inverse inertias
        com, pose = G[:3], G[3:]
        np.testing.assert_allclose(com[:, :3], np.eye(3) / closed_form["M"], rtol=0, atol=1e-6 / closed_form["M"])
        np.testing.assert_allclose(com[:, 3:], 0.0, atol=1e-6 / closed_form["M"])
        Ic_inv = np.linalg.inv(closed_form["I_c"])
        np.testing.assert_allclose(pose[3:, 3:], Ic_inv, rtol=0, atol=1e-6 * np.abs(Ic_inv).max())
        Hinv = np.linalg.inv(closed_form["H"])
        np.testing.assert_allclose(pose, Hinv, rtol=0, atol=1e-6 * np.abs(Hinv).max())


def test_base_plant_is_a_double_integrator_with_the_composite_inertia(plant_fmus, params, closed_form):
    lin = linearize_plant(params, closed_form["op"], plant_fmus[2])
    plant = base_plant(lin)
    H = closed_form["H"]
    np.testing.assert_allclose(plant.inertia, H, rtol=0, atol=1e-6 * np.abs(H).max())
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    np.testing.assert_allclose(plant.A, A, atol=1e-9)                  # no stiffness, no damping at rest
    np.testing.assert_allclose(plant.C, np.eye(12), atol=1e-9)         # euler ~ rotation vector at zero attitude
    # the thrusters' columns (taken at the thrust bias) are the wrench columns times each thruster's wrench
    B_thr = lin.select([f"thruster.F[{k}]" for k in range(1, 13)]).B
    B_w = lin.B[:, [lin.inputs.index(n) for n in WRENCH_INPUTS]]
    W = np.array([np.concatenate([t.direction, np.cross(t.position, t.direction)]) for t in params.thrusters]).T
    np.testing.assert_allclose(B_thr, B_w @ W, rtol=0, atol=1e-9 * np.abs(B_w).max())


def test_fmi2_and_fmi3_linearisations_agree(plant_fmus, params, closed_form):
    l2 = linearize_plant(params, closed_form["op"], plant_fmus[2])
    l3 = linearize_plant(params, closed_form["op"], plant_fmus[3])
    assert l2.states == l3.states and l2.inputs == l3.inputs
    for a, b in ((l2.A, l3.A), (l2.B, l3.B), (l2.C, l3.C), (l2.D, l3.D)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15 * max(np.abs(a).max(), 1.0))


def test_directional_derivatives_are_refused_when_not_provided(plant_fmus, params, closed_form):
    op = closed_form["op"]
    with pytest.raises(FMUError, match="directional derivatives"):
        linearize(plant_fmus[2], WRENCH_INPUTS, POSE_OUTPUTS, op.start_values(params, False), method="directional")
    with pytest.raises(AnalysisError, match="not an input"):
        linearize(plant_fmus[2], ["base.r[1]"], POSE_OUTPUTS, op.start_values(params, False))
    with pytest.raises(FMUError, match="no such variable"):
        linearize(plant_fmus[2], ["dist.X[1]"], POSE_OUTPUTS, op.start_values(params, False))


def _toy(q0, qdot0):
    """A linear model with one quaternion and one extra state, for the reduction's checks."""
    n = 5
    states = ["q1", "q2", "q3", "q4", "s"]
    return LinearModel(np.zeros((n, n)), np.zeros((n, 1)), np.zeros((1, n)), np.zeros((1, 1)), states, ["u"], ["y"],
                       np.array(list(q0) + [0.0]), np.zeros(1), np.zeros(1), np.array(list(qdot0) + [0.0]))


def test_quaternion_reduction_checks_its_assumptions():
    q = ["q1", "q2", "q3", "q4"]
    red = reduce_states(_toy([1, 0, 0, 0], [0, 0, 0, 0]), quaternions=[q])
    assert red.A.shape == (4, 4) and red.x0.tolist() == [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(AnalysisError, match="not a unit quaternion"):
        reduce_states(_toy([1.1, 0, 0, 0], [0, 0, 0, 0]), quaternions=[q])
    with pytest.raises(AnalysisError, match="no rotation"):
        reduce_states(_toy([1, 0, 0, 0], [0, 0.1, 0, 0]), quaternions=[q])
    with pytest.raises(AnalysisError, match="4 state names"):
        reduce_states(_toy([1, 0, 0, 0], [0, 0, 0, 0]), quaternions=[q[:3]])
    coupled = _toy([1, 0, 0, 0], [0, 0, 0, 0])
    coupled.A[1, 4] = 1.0          # s drives the quaternion in a tangent direction
    with pytest.raises(AnalysisError, match="act on the kept ones"):
        reduce_states(coupled, quaternions=[q], drop=["s"])


def test_quaternion_reduction_is_the_tangent_map(plant_fmus, params, closed_form):
    """The reduced attitude coordinate is the rotation vector: theta' = w, and base.euler = theta to first order."""
    lin = linearize_plant(params, closed_form["op"], plant_fmus[2])
    red = reduce_states(lin, quaternions=[QUATERNION])
    th = [i for i, n in enumerate(red.states) if n.startswith("theta(")]
    w = [red.states.index(n) for n in names("base.w", 3)]
    np.testing.assert_allclose(red.A[np.ix_(th, w)], np.eye(3), atol=1e-9)
    eul = [red.outputs.index(n) for n in names("base.euler", 3)]
    np.testing.assert_allclose(red.C[np.ix_(eul, th)], np.eye(3), atol=1e-9)


def test_an_fmu_that_cannot_be_loaded_leaves_no_extracted_files(plant_fmus, tmp_path, monkeypatch):
    """The plant FMU without its binaries: loading fails, and the folder it was extracted to is removed."""
    import tempfile
    import zipfile

    bad = tmp_path / "no_binaries.fmu"
    with zipfile.ZipFile(plant_fmus[2]) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item))
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))      # where fmpy extracts the FMU
    with pytest.raises(Exception, match="shared library"):
        Instance(bad, "ME")
    assert list(scratch.iterdir()) == []
