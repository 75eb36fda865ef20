"""The controller's measurement (sensor noise, bias, delay) and per-body model error, in Python and in
the BaseController FMU: statistics of the noise, reproducibility with its seed, a delay of k periods
delays the response by k steps, the FMU state carries the noise stream and the delay line, and the
defaults leave the controller exactly as it was (sensor bypassed, internal model = common scaling)."""
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from satfmu.controller.base_controller import BaseController, ControllerSettings, SettingsError
from satfmu.controller.internal_model import InternalModel, ModelError, scaled_parameters
from satfmu.controller.laws import BACKSTEPPING, PD
from satfmu.controller.sensor import Sensor
from satfmu.plant import build_model
from satfmu.plant import newton_euler as ne
from satfmu.plant.rotations import euler_xyz_to_matrix
from satfmu.ssp import Master, load_case


INPUTS = [f"base.{s}[{i}]" for s in ("r", "euler", "v", "w") for i in (1, 2, 3)]


def states(n, seed=5):
    """n plausible measured base states (tens of micrometres and microradians)."""
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 1.0, (n, 12)) * np.repeat([1e-5, 2e-5, 1e-6, 3e-6], 3)


# ------------------------------------------------------------------ the sensor alone

def test_noise_is_white_with_the_given_std_and_bias():
    """20000 samples of x = 0: per component the sample std is s to 3 % (its relative standard error
    is 1/sqrt(2n) = 0.5 %), the mean is the bias to 6 s/sqrt(n), and successive samples are
    uncorrelated (|lag-1 correlation| < 6/sqrt(n))."""
    std = np.repeat([2e-5, 1e-5, 3e-6, 1e-6], 3)
    bias = np.linspace(-1e-5, 1e-5, 12)
    s = Sensor(std, bias, 0, seed=42)
    n = 20000
    m = np.array([s.measure(np.zeros(12)) for _ in range(n)])
    np.testing.assert_allclose(m.std(axis=0, ddof=1), std, rtol=0.03)
    assert np.all(np.abs(m.mean(axis=0) - bias) < 6 * std / np.sqrt(n))
    e = (m - m.mean(axis=0)) / m.std(axis=0)
    lag1 = np.mean(e[1:] * e[:-1], axis=0)
    assert np.all(np.abs(lag1) < 6 / np.sqrt(n))
    # components are independent too
    c = np.corrcoef(m.T)
    assert np.max(np.abs(c - np.eye(12))) < 6 / np.sqrt(n)


def test_same_seed_same_noise_and_peeking_does_not_advance():
    std = np.full(12, 1e-5)
    x = states(50)
    a, b, c = Sensor(std, np.zeros(12), 0, 7), Sensor(std, np.zeros(12), 0, 7), Sensor(std, np.zeros(12), 0, 8)
    ma = [a.measure(xi).copy() for xi in x]
    mb = []
    for xi in x:
        peek = b.measure(xi, commit=False).copy()
        mb.append(b.measure(xi).copy())
        np.testing.assert_array_equal(peek, mb[-1])
    np.testing.assert_array_equal(ma, mb)
    mc = [c.measure(xi).copy() for xi in x]
    assert not np.any(np.array(ma) == np.array(mc))
    a.reset()
    np.testing.assert_array_equal(a.measure(x[0]), ma[0])


@pytest.mark.parametrize("k", [1, 3])
def test_delay_line_returns_the_measurement_of_k_periods_ago(k):
    x = states(20)
    s = Sensor(np.zeros(12), np.zeros(12), k, 0)
    used = np.array([s.measure(xi).copy() for xi in x])
    np.testing.assert_array_equal(used[k:], x[:-k])
    np.testing.assert_array_equal(used[:k], np.repeat(x[:1], k, axis=0))   # history starts at the first reading


# ------------------------------------------------------------------ the Python controller

def run_controller(settings, x, t0=10.0, h=0.01):
    c = BaseController(settings)
    c.initialize()
    rows = []
    for j, xi in enumerate(x):
        o = c.step(t0 + j * h, xi[:3], xi[3:6], xi[6:9], xi[9:])
        rows.append(np.concatenate([o.cmd, o.ff, o.thrust, o.wheel_tau, o.q]))
    return np.array(rows)


@pytest.mark.parametrize("k", [1, 2, 5])
def test_a_delay_of_k_periods_delays_the_pd_response_by_k_steps(params, k):
    """PD's wrench depends on the measurement only: with delay k its command at step j is the
    undelayed command of step j - k (bit for bit); the planned arm motion is not delayed."""
    x = states(40)
    x[20:, 0] += 1e-3                         # a 1 mm step in the measured x position at step 20
    now = run_controller(ControllerSettings.from_parameters(params, method=PD), x)
    late = run_controller(ControllerSettings.from_parameters(params, method=PD, sensor_delay=k), x)
    np.testing.assert_array_equal(late[k:, :28], now[:-k, :28])          # cmd, ff, thrust, wheels
    np.testing.assert_array_equal(late[:, 28:], now[:, 28:])             # the planned joints
    jump = np.flatnonzero(np.abs(np.diff(late[:, 0])) > 1.0)              # Kp_p * 1 mm = 3.4 N
    assert list(jump + 1) == [20 + k]


def test_defaults_bypass_the_sensor_and_keep_the_common_scaling(params):
    """With every new parameter at its default the controller is the one before they existed: no
    sensor (the law gets the plant's outputs themselves) and an internal model scaled by exactly
    1 + u everywhere."""
    s = ControllerSettings.from_parameters(params, uncertainty=0.05)
    assert s.sensor() is None
    c = BaseController(s)
    c.initialize()
    assert c.sensor is None
    p = c.internal.params
    assert p.base.mass == params.base.mass * 1.05
    np.testing.assert_array_equal(p.target.inertia, params.target.inertia * 1.05)
    for mine, true in zip(p.arm_a.links, params.arm_a.links):
        assert mine.mass == true.mass * 1.05
        np.testing.assert_array_equal(mine.inertia, true.inertia * 1.05)
    assert p.arm_b.camera.mass == params.arm_b.camera.mass * 1.05
    # zero noise and bias with a zero delay: still no sensor, whatever the seed
    assert ControllerSettings.from_parameters(params, sensor_seed=99).sensor() is None


def test_per_body_model_error_is_the_feedforward_of_that_model(params):
    """The feedforward with per-body errors equals the numpy Newton-Euler reaction of a parameter set
    with exactly those masses and inertias (Eq. 20 with the perturbed model)."""
    rng = np.random.default_rng(2)
    s = ControllerSettings.from_parameters(params, uncertainty=0.02, target_mass_error=0.1,
                                           target_inertia_error=-0.2, base_mass_error=0.3,
                                           arm_a_mass_error=rng.uniform(-0.2, 0.2, 7),
                                           arm_a_inertia_error=rng.uniform(-0.2, 0.2, 7),
                                           arm_b_link_inertia_error=0.15)
    c = BaseController(s)
    c.initialize()
    p = c.internal.params
    assert p.target.mass == pytest.approx(params.target.mass * 1.02 * 1.1, rel=1e-15)
    np.testing.assert_allclose(p.arm_a.links[3].inertia,
                               params.arm_a.links[3].inertia * 1.02 * (1 + s.arm_a_inertia_error[3]), rtol=1e-15)
    assert p.arm_b.link.mass == pytest.approx(params.arm_b.link.mass * 1.02, rel=1e-15)
    q = np.concatenate([params.mission.arm_a_initial, params.mission.arm_b_initial]) + rng.normal(0, 0.05, 17)
    qd, qdd = rng.normal(0, 0.02, 17), rng.normal(0, 0.01, 17)
    r, R, v, w = rng.normal(0, 1e-3, 3), euler_xyz_to_matrix(rng.normal(0, 1e-2, 3)), rng.normal(0, 1e-3, 3), rng.normal(0, 1e-3, 3)
    ff = c.internal.feedforward(r, R, v, w, q, qd, qdd).copy()
    ref = ne.reaction_wrench(build_model(p), ne.BaseMotion(r, R, v, w), q, qd, qdd)
    np.testing.assert_allclose(ff, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))
    nominal = InternalModel(params, 0.02).feedforward(r, R, v, w, q, qd, qdd)
    assert np.max(np.abs(ff - nominal)) > 1e-3 * np.max(np.abs(nominal))
    assert scaled_parameters(params, 1.0, ModelError()).base.mass == params.base.mass


@pytest.mark.parametrize("method", [PD, BACKSTEPPING])
def test_model_error_does_not_reach_the_laws_without_feedforward(params, method):
    """PD and Backstepping use the nominal m_b, J_b for their gains and no internal model: large
    per-body errors leave their outputs bit-identical (a Monte Carlo campaign's correlations of their
    errors with model errors are chance)."""
    x = states(20)
    wrong = dict(base_mass_error=0.5, base_inertia_error=-0.5, target_mass_error=0.3, arm_a_mass_error=np.full(7, 0.2))
    np.testing.assert_array_equal(run_controller(ControllerSettings.from_parameters(params, method=method), x),
                                  run_controller(ControllerSettings.from_parameters(params, method=method, **wrong), x))


@pytest.mark.parametrize("field, value, message", [
    ("target_mass_error", -1.0, "model.target.mass_error = -1.0: must be a finite relative error > -1"),
    ("arm_a_inertia_error", np.array([0, 0, -2.0, 0, 0, 0, 0]), r"model.armA.inertia_error\[3\] = -2.0"),
    ("sensor_r_std", np.array([1e-5, -1e-5, 0.0]), "sensor.r_std = .*: expected 3 finite numbers >= 0"),
    ("sensor_w_bias", np.array([np.nan, 0.0, 0.0]), "sensor.w_bias = .*: expected 3 finite numbers"),
    ("sensor_delay", -1, "sensor.delay = -1: must be a whole number of control periods"),
    ("sensor_seed", 2**31, "sensor.seed = 2147483648: must be an integer in 0..2147483647"),
])
def test_bad_sensor_and_model_error_settings_are_rejected(params, field, value, message):
    with pytest.raises(SettingsError, match=message):
        BaseController(ControllerSettings.from_parameters(params, **{field: value}))


# ------------------------------------------------------------------ the FMU

@pytest.fixture(scope="module")
def controller_fmus(ssp):
    folder = ssp.parent.parent / "fmus"
    return {2: folder / "BaseController.fmu", 3: folder / "BaseController_fmi3.fmu"}


def test_noise_changes_the_cosimulation_reproducibly_with_its_seed(ssp):
    """Master runs on the package: noise with seed 1 twice is the same run bit for bit, seed 2 another
    one. The noise moves the base by the order its force gives: 20 um through Kp_p = 3380 N/m is a
    0.068 N white force per 10 ms sample; on the 2553 kg system, open loop, that is a random walk of
    sigma_F h sqrt(N) t / (m sqrt(3)) ~ 3 um after N = 150 samples (the loop only damps it)."""
    noise = {f"controller.sensor.{q}_std[{i}]": 2e-5 for q in ("r", "euler") for i in (1, 2, 3)}
    with Master(load_case("ffpd", ssp=ssp)) as m:
        nominal = m.run(stop_time=1.5, progress=False).vector("plant.base.r")
        a = m.run(stop_time=1.5, progress=False, parameters={**noise, "controller.sensor.seed": 1})
        b = m.run(stop_time=1.5, progress=False, parameters={**noise, "controller.sensor.seed": 1})
        c = m.run(stop_time=1.5, progress=False, parameters={**noise, "controller.sensor.seed": 2})
    np.testing.assert_array_equal(a.data, b.data)
    ra, rc = a.vector("plant.base.r"), c.vector("plant.base.r")
    assert np.max(np.abs(ra - rc)) > 1e-8
    d = np.max(np.abs(ra - nominal))
    assert 1e-6 < d < 9e-6           # the ~3 um estimate within a factor 3 (measured 2.2 um)


class Instance:
    """One controller FMU instance on fmpy's low-level classes."""

    def __init__(self, path, fmi, name):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmi = fmi
        cls = FMU2Slave if fmi == 2 else FMU3Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.dir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        if fmi == 2:
            self.fmu.setupExperiment(startTime=0.0)
        self.real = self.fmu.setReal if fmi == 2 else self.fmu.setFloat64
        self.get = self.fmu.getReal if fmi == 2 else self.fmu.getFloat64
        self.int = self.fmu.setInteger if fmi == 2 else self.fmu.setInt32
        self.out = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]
        self.names = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def setup(self, reals: dict, ints: dict):
        self.real([self.vr[k] for k in reals], list(reals.values()))
        self.int([self.vr[k] for k in ints], list(ints.values()))
        if self.fmi == 2:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def run(self, x, t0, h=0.01):
        out = []
        for j, xi in enumerate(x):
            self.real([self.vr[n] for n in INPUTS], list(xi))
            self.fmu.doStep(t0 + j * h, h)
            out.append(self.get(self.out))
        return np.array(out)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_fmu_delay_delays_the_response_by_k_steps(controller_fmus):
    k = 3
    x = states(30)
    x[10:, 1] += 1e-3
    a, b = Instance(controller_fmus[2], 2, "now"), Instance(controller_fmus[2], 2, "late")
    try:
        a.setup({}, {"method": PD})
        b.setup({}, {"method": PD, "sensor.delay": k})
        now, late = a.run(x, 0.0), b.run(x, 0.0)
    finally:
        a.close()
        b.close()
    col = a.names.index("cmd.F[2]")
    np.testing.assert_array_equal(late[k:, col], now[:-k, col])
    assert list(np.flatnonzero(np.abs(np.diff(late[:, col])) > 1.0) + 1) == [10 + k]


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_state_carries_the_noise_stream_and_the_delay_line(controller_fmus, fmi):
    """get state, step, restore, step again: bit-identical; the serialized state restored in a fresh
    instance continues identically (the noise stream and the delay line travel with it)."""
    reals = {f"sensor.{q}_std[{i}]": 2e-5 for q in ("r", "euler", "v", "w") for i in (1, 2, 3)}
    reals["sensor.r_bias[2]"] = 1e-5
    ints = {"sensor.delay": 2, "sensor.seed": 123}
    x = states(12)
    a, b = Instance(controller_fmus[fmi], fmi, "a"), Instance(controller_fmus[fmi], fmi, "b")
    get_state = a.fmu.getFMUstate if fmi == 2 else a.fmu.getFMUState
    set_state = a.fmu.setFMUstate if fmi == 2 else a.fmu.setFMUState
    serialize = a.fmu.serializeFMUstate if fmi == 2 else a.fmu.serializeFMUState
    try:
        a.setup(reals, ints)
        b.setup({}, {})
        a.run(x[:5], 0.0)
        state = get_state()
        blob = serialize(state)
        first = a.run(x[5:], 0.05)
        set_state(state)
        np.testing.assert_array_equal(a.run(x[5:], 0.05), first)
        restore = b.fmu.deSerializeFMUstate if fmi == 2 else b.fmu.deserializeFMUState
        (b.fmu.setFMUstate if fmi == 2 else b.fmu.setFMUState)(restore(blob))
        np.testing.assert_array_equal(b.run(x[5:], 0.05), first)
    finally:
        a.close()
        b.close()
