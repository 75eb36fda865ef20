"""The FF+PD controller of any tree robot (fmu_src/core/treectl.c, controller/tree_controller.py, the tree
controller FMU; issue 16): its numerics against numpy references written here, its feedforward against the
tree core's reaction, and the closed loop of the serial7 plant and controller FMUs."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from satfmu.controller import tree_controller as tcm
from satfmu.controller.tree_trajectory import TrajectoryError, load_trajectory, quintic, read_csv_table
from satfmu.plant.actuators import load_actuators
from satfmu.plant.ctree import TreeDynamics
from satfmu.plant.urdf import load_urdf

ROBOTS = Path(__file__).parent / "robots"
TORQUE = ("elbow", "wrist_roll")          # the torque-driven joints of the closed-loop robot
#: a small actuator set: a thruster along each +-axis, one wheel per axis, sized above the motion's peak wrench
ACTUATORS = {"thrusters": [{"r": r, "u": u, "Fmax": 40.0} for r, u in (
    ([-0.8, 0, 0.5], [1, 0, 0]), ([0.8, 0, -0.5], [-1, 0, 0]), ([0.5, -0.8, 0], [0, 1, 0]),
    ([-0.5, 0.8, 0], [0, -1, 0]), ([0, 0.5, -0.8], [0, 0, 1]), ([0, -0.5, 0.8], [0, 0, -1]))],
    "wheels": [{"axis": a, "J": 1.0, "tau_max": 60.0, "speed_max": 600.0} for a in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]}


def make_case(folder: Path, actuators: dict) -> tuple:
    """serial7 (TORQUE joints torque-driven) with the given actuators and the quintic of every joint to 0.1 rad
    over [0.5, 4.5] s, written to folder's act.json and q.json: (folder, robot, names, actuators, trajectory)."""
    (folder / "act.json").write_text(json.dumps(actuators))
    robot = load_urdf(ROBOTS / "serial7.urdf", {j: "torque" for j in TORQUE}, "prescribed")
    names = [robot.joints[k].name for k in robot.independent]
    (folder / "q.json").write_text(json.dumps({"t0": 0.5, "T": 4.0, "qf": {n: 0.1 for n in names}}))
    return folder, robot, names, load_actuators(folder / "act.json"), load_trajectory(robot, folder / "q.json")


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    return make_case(tmp_path_factory.mktemp("treectl"), ACTUATORS)


@pytest.fixture(scope="module")
def controller(setup):
    _, robot, _, actuators, trajectory = setup
    return tcm.TreeController(robot, actuators, trajectory, tcm.default_settings(robot, actuators, trajectory))


def test_quintic_matches_the_formula(setup, controller):
    _, robot, names, _, tr = setup
    for t in (0.0, 0.5, 1.3, 2.5, 4.4, 4.5, 7.0):
        s = np.clip((t - tr.t0) / tr.T, 0.0, 1.0)
        dq = tr.qf - tr.q0
        q, qd, qdd = controller.trajectory_at(t)
        # the closed form and its derivatives; round-off only (1e-15 on values of order 0.1)
        np.testing.assert_allclose(q, tr.q0 + dq * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-15)
        np.testing.assert_allclose(qd, dq * 30 * s**2 * (1 - s)**2 / tr.T, atol=1e-15)
        np.testing.assert_allclose(qdd, dq * 60 * s * (1 - s) * (1 - 2 * s) / tr.T**2, atol=1e-15)


def _clamped_spline(t, y, x):
    """numpy reference: the clamped cubic spline (end slopes 0) through (t, y) at x: q, qd, qdd."""
    n, h = len(t), np.diff(t)
    A, b = np.zeros((n, n)), np.zeros(n)
    slopes = np.diff(y) / h
    A[0, :2], b[0] = [2 * h[0], h[0]], 6 * slopes[0]
    A[-1, -2:], b[-1] = [h[-1], 2 * h[-1]], -6 * slopes[-1]
    for i in range(1, n - 1):
        A[i, i - 1:i + 2] = [h[i - 1], 2 * (h[i - 1] + h[i]), h[i]]
        b[i] = 6 * (slopes[i] - slopes[i - 1])
    m = np.linalg.solve(A, b)
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, n - 2)
    a, c = (t[i + 1] - x) / h[i], (x - t[i]) / h[i]
    q = a * y[i] + c * y[i + 1] + ((a**3 - a) * m[i] + (c**3 - c) * m[i + 1]) * h[i]**2 / 6
    qd = slopes[i] - (3 * a**2 - 1) * h[i] * m[i] / 6 + (3 * c**2 - 1) * h[i] * m[i + 1] / 6
    return q, qd, a * m[i] + c * m[i + 1]


def test_table_is_the_clamped_spline_and_holds_outside(setup):
    _, robot, names, actuators, _ = setup
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.2, 0.9, 8))
    Q = rng.normal(0.0, 0.3, (8, robot.n_q))
    text = "t," + ",".join(reversed(names)) + "\n" + "\n".join(
        f"{float(ti)!r}," + ",".join(repr(float(x)) for x in row[::-1]) for ti, row in zip(t, Q))
    tr = read_csv_table(robot, text)
    c = tcm.TreeController(robot, actuators, tr, tcm.default_settings(robot, actuators, tr))
    for x in np.linspace(t[0] + 1e-3, t[-1] - 1e-3, 37):
        q, qd, qdd = c.trajectory_at(x)
        for col in range(robot.n_q):
            ref = _clamped_spline(t, Q[:, col], x)
            # the Thomas solve against a dense solve of the same system: round-off (values of order 1)
            np.testing.assert_allclose([q[col], qd[col], qdd[col]], ref, atol=1e-12)
    for x, k in ((t[0] - 1.0, 0), (t[-1], -1), (t[-1] + 5.0, -1)):   # outside: the end sample at rest
        q, qd, qdd = c.trajectory_at(x)
        np.testing.assert_array_equal(q, Q[k])
        assert not qd.any() and not qdd.any()
    with pytest.raises(TrajectoryError, match="missing"):
        read_csv_table(robot, "t," + ",".join(names[1:]) + "\n0," + ",".join("0" * (robot.n_q - 1)))


def test_feedforward_is_the_reaction_at_zero_base_acceleration(setup, controller):
    """Independent route: the core's forward dynamics with the external wrench that holds the base (acc = 0)."""
    _, robot, _, _, _ = setup
    prescribed = load_urdf(ROBOTS / "serial7.urdf", {}, "prescribed")
    dyn = TreeDynamics(prescribed)
    rng = np.random.default_rng(5)
    from satfmu.plant.rotations import euler_xyz_to_matrix
    for _ in range(4):
        r, v, w = rng.normal(size=3), rng.normal(0, 0.2, 3), rng.normal(0, 0.2, 3)
        R = euler_xyz_to_matrix(rng.normal(0, 0.5, 3))
        q, qd, qdd = rng.normal(0, 0.5, (3, robot.n_q))
        acc, _ = dyn.forward_dynamics(r, R, v, w, q, qd, qdd)
        hold = -dyn.last_H @ acc        # the acceleration is affine in the wrench, H acc = W + ...
        acc0, _ = dyn.forward_dynamics(r, R, v, w, q, qd, qdd, wrench_ext=hold)
        assert np.abs(acc0).max() < 1e-12
        ff = controller.feedforward(r, R, v, w, q, qd, qdd)
        # two routes through the same core, round-off on wrenches of order 100
        np.testing.assert_allclose(ff, dyn.last_reaction, atol=1e-10 * max(1.0, np.abs(ff).max()))


def test_law_and_allocation(setup, controller):
    from scipy.optimize import nnls as scipy_nnls

    _, robot, _, actuators, tr = setup
    s = tcm.default_settings(robot, actuators, tr)
    base = robot.links[0]
    rng = np.random.default_rng(7)
    x = np.r_[rng.normal(0, 1e-3, 6), rng.normal(0, 1e-3, 6)]
    out = controller.step(1.7, x, np.zeros(robot.n_q), np.zeros(robot.n_q))
    from satfmu.plant.rotations import euler_xyz_to_matrix
    R = euler_xyz_to_matrix(x[3:6])
    ff = np.clip(controller.feedforward(x[:3], R, x[6:9], x[9:12], out["q"], out["qd"], out["qdd"]),
                 [-s.ff_limit_F] * 3 + [-s.ff_limit_T] * 3, [s.ff_limit_F] * 3 + [s.ff_limit_T] * 3)
    J = np.asarray(base.inertia)
    F = -ff[:3] - base.mass * (s.kp_bar_p * x[:3] + s.kd_bar_p * x[6:9])
    T = -ff[3:] - J @ (s.kp_bar_o * x[3:6] + s.kd_bar_o * x[9:12])
    np.testing.assert_allclose(out["cmd"], np.r_[F, T], rtol=1e-12, atol=1e-12)
    # the allocation realises the wrench: the force is inside the thrusters' cone (one per +-axis)
    U = np.array([t.direction for t in actuators.thrusters]).T
    L = np.array([np.cross(t.position, t.direction) for t in actuators.thrusters]).T
    A = np.array([w.axis for w in actuators.wheels]).T
    assert (out["thrust"] >= 0).all()
    np.testing.assert_allclose(U @ out["thrust"], R.T @ F, atol=1e-9)
    np.testing.assert_allclose(L @ out["thrust"] - A @ out["wheel_tau"], R.T @ T, atol=1e-9)
    # NNLS against scipy's on random problems, and exact on a wrench inside the cone
    for m, n in ((3, 6), (6, 12), (6, 5)):
        B, b = rng.normal(size=(m, n)), rng.normal(size=m)
        ref, _ = scipy_nnls(B, b)
        np.testing.assert_allclose(tcm.nnls(B, b), ref, atol=1e-10)
        f = rng.uniform(0, 2, n)
        np.testing.assert_allclose(B @ tcm.nnls(B, B @ f), B @ f, atol=1e-10)


# --------------------------------------------------------------------------
# the FMUs: built once by the CLI, coupled by a few lines of fmpy
# --------------------------------------------------------------------------

def build_pair(folder: Path) -> Path:
    """`satfmu build` of serial7 (TORQUE joints torque-driven) with folder's act.json and q.json: its FMUs and SSP."""
    from satfmu.cli import main

    args = ["build", "--urdf", str(ROBOTS / "serial7.urdf"), "--actuators", str(folder / "act.json"),
            "--quintic", str(folder / "q.json"), "--out", str(folder / "fmus")]
    for j in TORQUE:
        args += ["--mode", f"{j}=torque"]
    assert main(args) == 0
    return folder / "fmus"


@pytest.fixture(scope="module")
def fmus(setup):
    return build_pair(setup[0])


def _slave(path, name, real=None, integer=None):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), instanceName=name,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    if real:
        fmu.setReal([vr[k] for k in real], list(real.values()))
    if integer:
        fmu.setInteger([vr[k] for k in integer], list(integer.values()))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return md, vr, fmu


def _closed_loop(fmus, record, real=None, integer=None, stop=5.0, h=0.01):
    """The controller steps first from the plant's outputs at t, then the plant with the held commands."""
    mdp, vp, plant = _slave(fmus / "serial7.fmu", "plant")
    mdc, vc, ctl = _slave(fmus / "serial7_controller.fmu", "controller", real, integer)
    inputs = [v.name for v in mdc.modelVariables if v.causality == "input"]
    outputs = [v.name for v in mdc.modelVariables if v.causality == "output" and v.name in vp]
    assert {f"{j}.tau" for j in TORQUE} <= set(outputs) and "thruster.F[6]" in outputs and "wheel.tau[3]" in outputs
    rows = []
    for k in range(int(round(stop / h))):
        ctl.setReal([vc[n] for n in inputs], plant.getReal([vp[n] for n in inputs]))
        ctl.doStep(k * h, h)
        plant.setReal([vp[n] for n in outputs], ctl.getReal([vc[n] for n in outputs]))
        plant.doStep(k * h, h)
        rows.append([(k + 1) * h, *plant.getReal([vp[n] for n in record])])
    for f in (plant, ctl):
        f.terminate()
        f.freeInstance()
    return np.array(rows)


def test_fmus_validate(fmus):
    from fmpy.validation import validate_fmu

    for name in ("serial7_controller.fmu", "serial7_controller_fmi3.fmu"):
        assert validate_fmu(str(fmus / name)) == []


BASE = [f"base.{k}[{i}]" for k in ("r", "euler") for i in (1, 2, 3)]


def test_closed_loop_ff_pd_beats_pd(fmus):
    """Without disturbance the feedforward cancels the joints' reaction up to the one-step hold of the command
    (the reaction changes by ~h * 2 pi / T_motion ~ 2 % over a step) and the joint servos' tracking error (a few
    mrad); PD alone carries the whole reaction. FF+PD must keep the peak base errors below 5 % of PD's
    (measured about 2 %: 4e-5 m against 2e-3 m, 2e-4 rad against 1.2e-2 rad)."""
    peaks = {m: np.abs(_closed_loop(fmus, BASE, integer={"method": m})[:, 1:]).reshape(-1, 2, 3).max(axis=(0, 2))
             for m in (1, 2)}
    assert peaks[2][0] > 1e-3 and peaks[2][1] > 5e-3     # PD: mm and 0.3 deg errors, a real test
    assert (peaks[1] < 0.05 * peaks[2]).all(), peaks


def test_closed_loop_servo_tracks_within_the_gain_bound(setup, fmus, controller):
    """A torque joint's servo error is the torque its motion needs over the stiffness (quasi-static, the motion's
    content ~0.3 rad/s far below wn): halving wn quarters the error (measured 3.95), and at the default
    wn = 10 rad/s it stays within 3 tau_req / kp (measured 2.3: the held output and the neighbouring servo add to
    the quasi-static term) with tau_req the peak torque of exact tracking from the tree core."""
    _, robot, names, _, tr = setup
    cols = [names.index(j) for j in TORQUE]
    record = [f"{j}.q" for j in TORQUE]
    errors = {}
    for wn in (5.0, 10.0):
        kp, kd = tcm.servo_gains(robot, tr.initial, wn)
        gains = {f"{j}.{k}": g[c] for j, c in zip(TORQUE, cols) for k, g in (("kp", kp), ("kd", kd))}
        rows = _closed_loop(fmus, record, real=gains)
        cmd = np.array([controller.trajectory_at(t)[0][cols] for t in rows[:, 0]])
        errors[wn] = np.abs(rows[:, 1:] - cmd).max(axis=0)
    ratio = errors[5.0] / errors[10.0]
    assert ((3.5 < ratio) & (ratio < 4.5)).all(), ratio
    dyn = TreeDynamics(robot)
    tau_req = np.zeros(len(cols))
    for t in np.arange(0.0, 5.0, 0.05):      # exact tracking: qdd_torque(tau) is affine, solve for the command
        q, qd, qdd = controller.trajectory_at(t)
        u = qdd.copy()
        u[cols] = 0.0
        a0 = dyn.forward_dynamics(np.zeros(3), np.eye(3), None, None, q, qd, u)[1][cols]
        M = np.column_stack([dyn.forward_dynamics(np.zeros(3), np.eye(3), None, None, q, qd,
                                                  u + np.eye(robot.n_q)[c])[1][cols] - a0 for c in cols])
        tau_req = np.maximum(tau_req, np.abs(np.linalg.solve(M, qdd[cols] - a0)))
    kp, _ = tcm.servo_gains(robot, tr.initial)
    assert (errors[10.0] < 3.0 * tau_req / kp[cols]).all(), (errors[10.0], tau_req / kp[cols])


def test_feedforward_on_the_reference_robot_is_satdyns(setup):
    """The reference robot as a tree (its base frame at the base CoM): treectl's feedforward is the reference
    core's reaction wrench (satdyn, the native controller's Eq. 20) to round-off."""
    from satfmu.plant.actuators import Actuators
    from satfmu.plant.cdynamics import CoreModel
    from satfmu.plant.robot import from_parameters
    from satfmu.plant.rotations import euler_xyz_to_matrix

    robot = from_parameters()
    assert not np.any(robot.links[0].com)
    c = tcm.TreeController(robot, Actuators((), ()), quintic(robot, 0.0, 1.0), tcm.TreeControllerSettings())
    core = CoreModel()
    rng = np.random.default_rng(11)
    for _ in range(3):
        r, v, w = rng.normal(size=3), rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3)
        R = euler_xyz_to_matrix(rng.normal(0, 0.3, 3))
        q, qd, qdd = rng.normal(0, 0.3, (3, robot.n_q))
        ref = core.reaction_wrench_at(r, R, v, w, q, qd, qdd)
        # two cores, two recursions: round-off relative to wrenches of order 1e3 (measured 3e-15)
        np.testing.assert_allclose(c.feedforward(r, R, v, w, q, qd, qdd), ref, atol=1e-13 * np.abs(ref).max())


def test_fmi3_controller_samples_at_its_period(fmus):
    """sample.period = 0.05 s with steps of 0.01 s: the commanded wrench is recomputed at 0, 0.05, 0.10 s
    only (the base input changes every step); the FMI 2 controller gives the same values."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    path = fmus / "serial7_controller_fmi3.fmu"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)), instanceName="c3",
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setFloat64([vr["sample.period"]], [0.05])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    cmd = [vr[f"cmd.F[{i}]"] for i in (1, 2, 3)]
    values = []
    for k in range(12):
        fmu.setFloat64([vr["base.r[1]"]], [1e-3 * (k + 1)])
        fmu.doStep(currentCommunicationPoint=0.01 * k, communicationStepSize=0.01)
        values.append(fmu.getFloat64(cmd))
    fmu.terminate()
    fmu.freeInstance()
    changed = [k for k in range(1, 12) if values[k] != values[k - 1]]
    assert changed == [5, 10], changed
    _, vr2, fmu2 = _slave(fmus / "serial7_controller.fmu", "c2", real={"sample.period": 0.05})
    for k in range(12):
        fmu2.setReal([vr2["base.r[1]"]], [1e-3 * (k + 1)])
        fmu2.doStep(0.01 * k, 0.01)
        assert fmu2.getReal([vr2[f"cmd.F[{i}]"] for i in (1, 2, 3)]) == values[k]   # the same C, bit for bit
    fmu2.terminate()
    fmu2.freeInstance()


def test_cli_refuses_a_bad_trajectory_before_building(setup, tmp_path, capsys):
    from satfmu.cli import main

    (tmp_path / "q.json").write_text(json.dumps({"T": 2.0, "qf": {"elbw": 0.1}}))
    out = tmp_path / "fmus"
    assert main(["build", "--urdf", str(ROBOTS / "serial7.urdf"), "--quintic", str(tmp_path / "q.json"),
                 "--out", str(out)]) == 1
    assert "no independent joint named 'elbw'" in capsys.readouterr().err
    assert not out.exists()
    assert main(["build", "--quintic", str(tmp_path / "q.json")]) == 1
    assert "go with --urdf" in capsys.readouterr().err


def test_satfmu_run_runs_the_robots_package(fmus, tmp_path, capsys):
    """`satfmu build --urdf ... --quintic` also packs the pair (serial7.ssp); `satfmu run --ssp` runs it with the
    project's master, FMI 3.0 here: FF+PD keeps the base below 5 % of PD's error, as with FMI 2.0 above."""
    from satfmu.cli import main

    peaks = {}
    for method in ("ffpd", "pd"):
        assert main(["run", "--ssp", str(fmus / "serial7.ssp"), "--method", method, "--fmi", "3", "--out",
                     str(tmp_path), "--name", method, "--no-progress"]) == 0
        m = json.loads((tmp_path / f"{method}_metrics.json").read_text())
        peaks[method] = np.array([max(m["base_pos_absmax_mm"]), max(m["base_att_absmax_deg"])])
    capsys.readouterr()
    assert (peaks["ffpd"] < 0.05 * peaks["pd"]).all(), peaks


def test_fmu_state_round_trip(fmus):
    """A serialized and restored FMU state (with sample.period's next sample in it) repeats the steps bit for bit."""
    _, vr, fmu = _slave(fmus / "serial7_controller.fmu", "state", real={"sample.period": 0.03})
    outs = [vr[f"cmd.T[{i}]"] for i in (1, 2, 3)] + [vr["wrist_roll.tau"]]

    def steps(k0):
        got = []
        for k in range(k0, k0 + 6):
            fmu.setReal([vr["base.euler[2]"], vr["wrist_roll.q"]], [1e-4 * k, -1e-3 * k])
            fmu.doStep(0.01 * k, 0.01)
            got.append(fmu.getReal(outs))
        return got

    steps(0)
    state = fmu.deSerializeFMUstate(fmu.serializeFMUstate(fmu.getFMUstate()))
    first = steps(6)
    fmu.setFMUstate(state)
    assert steps(6) == first
    fmu.terminate()
    fmu.freeInstance()


def test_a_joint_named_like_a_controller_variable_is_refused(setup):
    # a joint called "ff" would name ff.q, ff.qd, ... beside the controller's own ff.F, ff.T
    import dataclasses

    from satfmu.fmu_src.tree_controller_fmu.generate import TreeControllerBuildError, table

    _, robot, _, actuators, trajectory = setup
    k = robot.independent[0]
    joints = list(robot.joints)
    joints[k] = dataclasses.replace(joints[k], name="ff")
    renamed = dataclasses.replace(robot, joints=tuple(joints))
    with pytest.raises(TreeControllerBuildError, match=r"joint 'ff' would name variables ff\.\*, which the "
                                                       r"controller's own variables use \(reserved: time, base, "):
        table(renamed, actuators, tcm.default_settings(renamed, actuators, trajectory))
