"""The BaseController FMUs (FMI 2.0 and 3.0 Co-Simulation, pythonfmu): build, validation, runs in fmpy,
FMU state, error reporting."""
import ctypes
import shutil
import subprocess
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import defaultCallbacks as fmi2_default_callbacks
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from satfmu.controller.ccontroller import NativeController
from satfmu.controller.settings import ControllerSettings
from satfmu.fmu_src.controller_fmu.build import FMU_NAMES, build, built_module_name

from native_host import libpython, native_host, with_libpython

PLANT_INPUTS = ([f"thruster.F[{i}]" for i in range(1, 13)] + [f"wheel.tau[{i}]" for i in range(1, 5)]
                + [f"armA.{s}[{i}]" for s in ("q", "qd", "qdd") for i in range(1, 8)]
                + [f"armB.{s}[{i}]" for s in ("q", "qd", "qdd") for i in range(1, 11)])
EXTRA_OUTPUTS = [f"{p}[{i}]" for p in ("cmd.F", "cmd.T", "ff.F", "ff.T", "target_des.r", "target_des.euler")
                 for i in (1, 2, 3)]
INPUTS = [f"base.{s}[{i}]" for s in ("r", "euler", "v", "w") for i in (1, 2, 3)]
OUTPUTS = PLANT_INPUTS + EXTRA_OUTPUTS


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("build")
    build(out)                      # the `satfmu build` entry
    return out


@pytest.fixture(scope="module")
def fmus(build_dir):
    return {v: build_dir / "fmus" / name for v, name in FMU_NAMES.items()}


def test_build_is_idempotent(build_dir, fmus):
    """A second `satfmu build` finds both FMUs up to date (same sources, same unique module name)."""
    assert build(build_dir) == [(fmus[2], False), (fmus[3], False)]
    names = {built_module_name(fmus[v]) for v in (2, 3)}
    assert len(names) == 2 and all(n.startswith("satfmu_base_controller_fmi") for n in names)


class Runner:
    """One FMU instance driven through fmpy's low-level classes."""

    def __init__(self, path, fmi_version, name, logger=None):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        cls = FMU2Slave if fmi_version == 2 else FMU3Slave
        self.fmi = fmi_version
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.dir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if fmi_version == 2:
            callbacks = None
            if logger is not None:
                callbacks = fmi2CallbackFunctions()
                callbacks.logger = fmi2CallbackLoggerTYPE(
                    lambda env, inst, status, cat, msg: logger(status, msg.decode()))
                callbacks.allocateMemory = fmi2_default_callbacks.allocateMemory
                callbacks.freeMemory = fmi2_default_callbacks.freeMemory
                from fmpy.logging import addLoggerProxy
                addLoggerProxy(ctypes.byref(callbacks))
            self._callbacks = callbacks
            # pythonfmu 0.7.0 forwards log messages only with logging on
            self.fmu.instantiate(callbacks=callbacks, loggingOn=logger is not None)
            self.fmu.setupExperiment(startTime=0.0)
        else:
            kw = {} if logger is None else {"logMessage": lambda env, status, cat, msg: logger(status, msg.decode())}
            self.fmu.instantiate(**kw)
        self.in_vr = [self.vr[n] for n in INPUTS]
        self.out_vr = [self.vr[n] for n in OUTPUTS]

    def set_real(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.fmu.setReal if self.fmi == 2 else self.fmu.setFloat64)(vrs, list(values))

    def set_int(self, name, value):
        (self.fmu.setInteger if self.fmi == 2 else self.fmu.setInt32)([self.vr[name]], [value])

    def init(self):
        if self.fmi == 2:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def outputs(self):
        get = self.fmu.getReal if self.fmi == 2 else self.fmu.getFloat64
        return np.array(get(self.out_vr))

    def step(self, t, h, inputs):
        (self.fmu.setReal if self.fmi == 2 else self.fmu.setFloat64)(self.in_vr, list(inputs))
        self.fmu.doStep(t, h)
        return self.outputs()

    def get_state(self):
        return self.fmu.getFMUstate() if self.fmi == 2 else self.fmu.getFMUState()

    def set_state(self, state):
        (self.fmu.setFMUstate if self.fmi == 2 else self.fmu.setFMUState)(state)

    def serialize(self, state):
        return (self.fmu.serializeFMUstate if self.fmi == 2 else self.fmu.serializeFMUState)(state)

    def deserialize(self, blob):
        return (self.fmu.deSerializeFMUstate if self.fmi == 2 else self.fmu.deserializeFMUState)(blob)

    def run(self, t, h, n):
        """n steps from t; the outputs after each."""
        out = []
        for k in range(n):
            out.append(self.step(t + k * h, h, base_state(t + k * h)))
        return np.array(out)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def controller_outputs(controller, t, x):
    o = controller.step(t, x[0:3], x[3:6], x[6:9], x[9:12])
    return np.concatenate([o.thrust, o.wheel_tau, o.q[:7], o.qd[:7], o.qdd[:7], o.q[7:], o.qd[7:], o.qdd[7:],
                           o.cmd_F, o.cmd_T, o.ff_F, o.ff_T, o.target_r, o.target_euler])


def base_state(t):
    """A plausible measured base state (sub-millimetre, sub-milliradian, varying in time)."""
    s = np.sin(0.7 * t + np.arange(12))
    return np.concatenate([1e-4 * s[:3], 2e-4 * s[3:6], 1e-5 * s[6:9], 3e-5 * s[9:12]])


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmu_validates_and_declares_the_plant_names(fmus, fmi_version):
    assert validate_fmu(str(fmus[fmi_version])) == []
    md = read_model_description(str(fmus[fmi_version]))
    by_name = {v.name: v for v in md.modelVariables}
    for name in INPUTS:
        assert by_name[name].causality == "input"
    for name in OUTPUTS:
        assert by_name[name].causality == "output"
    assert by_name["base.r[1]"].unit == "m" and by_name["wheel.tau[4]"].unit == "N.m"
    assert by_name["method"].causality == "parameter" and by_name["method"].start == "1"
    assert float(by_name["mission.tf"].start) == 60.0
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    if fmi_version == 2:
        assert len(md.initialUnknowns) == len(OUTPUTS)


def test_both_fmus_in_one_process_reproduce_the_c_controller(fmus):
    """FMI 2 and FMI 3 instances side by side (each FMU has its own module names) give the
    C controller's outputs (NativeController, which the runtime drives) exactly, before the first
    step and after each one."""
    ref = NativeController(ControllerSettings.from_parameters())
    ref.initialize()
    runners = [Runner(fmus[2], 2, "c2"), Runner(fmus[3], 3, "c3")]
    try:
        x0 = base_state(0.0)
        for r in runners:
            r.set_real(INPUTS, x0)
            r.init()
            np.testing.assert_array_equal(r.outputs(), controller_outputs(ref, 0.0, x0))
        t = 0.0
        times = [0.0, 0.01, 0.02, 0.03, 12.6, 12.61, 47.3]
        for t_next in times[1:]:
            x = base_state(t)
            want = controller_outputs(ref, t, x)
            for r in runners:
                np.testing.assert_array_equal(r.step(t, t_next - t, x), want)
            t = t_next
        # the feedforward is working inside the FMU: at 12.6 s it is near its peak (~1.7 N m about z)
        ff_tz = OUTPUTS.index("ff.T[3]")
        assert abs(controller_outputs(ref, 12.6, base_state(12.6))[ff_tz]) > 1.5
    finally:
        for r in runners:
            r.close()


def test_fmu_runs_in_fmpy_simulate(fmus):
    """The standard fmpy driver (extracts, instantiates, steps, frees) with its default settings."""
    res = simulate_fmu(str(fmus[3]), stop_time=0.5, step_size=0.01, output_interval=0.01, output=["armA.q[4]", "thruster.F[1]"])
    assert len(res) == 51
    assert res["armA.q[4]"][0] == pytest.approx(np.radians(-106.691727), abs=1e-8)
    res = simulate_fmu(str(fmus[2]), stop_time=0.2, step_size=0.01, output_interval=0.01, output=["armA.q[4]"])
    assert len(res) == 21


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmu_state_round_trip(fmus, fmi_version):
    """get state, step, set state, step again: bit-identical; a serialized state restored in a
    second instance set up differently (PD, 10 % uncertainty, another limiter) holds the
    same outputs and continues identically: the state carries the parameters too."""
    a = Runner(fmus[fmi_version], fmi_version, "a")
    b = Runner(fmus[fmi_version], fmi_version, "b")
    try:
        a.set_int("method", 1)
        a.init()
        b.set_int("method", 2)
        b.set_real(["model.uncertainty", "ff.limit_T"], [0.1, 0.5])
        b.init()
        h = 0.01
        a.run(0.0, h, 5)
        held = a.outputs()
        state = a.get_state()
        blob = a.serialize(state)
        first = a.run(0.05, h, 5)
        a.set_state(state)
        np.testing.assert_array_equal(a.outputs(), held)
        np.testing.assert_array_equal(a.run(0.05, h, 5), first)
        assert not np.array_equal(b.run(0.0, h, 1)[0], first[0])
        b.set_state(b.deserialize(blob))
        np.testing.assert_array_equal(b.outputs(), held)
        np.testing.assert_array_equal(b.run(0.05, h, 5), first)
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("name, value, message", [
    ("method", 7, "method = 7: unknown control law"),
    ("model.uncertainty", -1.0, "model.uncertainty = -1.0: must be in (-1, 1)"),
    ("mission.tf", 0.0, "mission.tf = 0.0: must be finite and > 0"),
    ("wheel.failed", 5, "wheel.failed = 5"),
    ("mission.target0.r[1]", 9.0, "out of reach"),
])
def test_bad_parameter_fails_initialisation_with_a_logged_message(fmus, name, value, message):
    """The call fails (fmi2Fatal: pythonfmu turns a Python exception into it), the logger gets
    the message naming the variable, and freeing the failed instance does not crash the host."""
    messages = []
    r = Runner(fmus[2], 2, "bad", logger=lambda status, msg: messages.append((status, msg)))
    try:
        if name in ("method", "wheel.failed"):
            r.set_int(name, value)
        else:
            r.set_real([name], [value])
        r.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            r.fmu.exitInitializationMode()
        assert any(message in msg and status >= 3 for status, msg in messages), messages
    finally:
        r.fmu.freeInstance()
        shutil.rmtree(r.dir, ignore_errors=True)


def test_bad_parameter_fails_initialisation_fmi3(fmus):
    messages = []
    r = Runner(fmus[3], 3, "bad3", logger=lambda status, msg: messages.append((status, msg)))
    try:
        r.set_int("method", 0)
        r.fmu.enterInitializationMode(startTime=0.0)
        with pytest.raises(FMICallException):
            r.fmu.exitInitializationMode()
        assert any("method = 0: unknown control law" in msg for _, msg in messages), messages
    finally:
        r.fmu.freeInstance()
        shutil.rmtree(r.dir, ignore_errors=True)


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_vectorised_get_and_set_keep_every_check(fmus, fmi_version):
    """fmi2Get/SetReal and fmi3Get/SetFloat64 read and write the output and input vectors at once
    (any order, subsets, mixed with parameters) and keep every check: unknown value reference, wrong
    type, an output set, a fixed parameter set after initialisation (nothing set then), non-finite inputs."""
    messages = []
    r = Runner(fmus[fmi_version], fmi_version, "vec", logger=lambda status, msg: messages.append(msg))
    get = r.fmu.getReal if fmi_version == 2 else r.fmu.getFloat64
    set_ = r.fmu.setReal if fmi_version == 2 else r.fmu.setFloat64

    def fails(call, text):
        messages.clear()
        with pytest.raises(FMICallException):
            call()
        assert any(text in m for m in messages), (text, messages)

    try:
        if fmi_version == 2:
            r.fmu.enterInitializationMode()
        else:
            r.fmu.enterInitializationMode(startTime=0.0)
        before = get([r.vr["cmd.F[1]"]])[0]
        set_([r.vr["base.r[1]"]], [1e-3])                # outputs follow the inputs during initialisation
        assert get([r.vr["cmd.F[1]"]])[0] < before - 1.0
        set_([r.vr["model.uncertainty"], r.vr["base.r[1]"]], [0.0, 0.0])
        r.fmu.exitInitializationMode()
        x = base_state(0.3)
        outputs = r.step(0.0, 0.01, x)
        rng = np.random.default_rng(1)
        order = rng.permutation(len(OUTPUTS))[:40]
        np.testing.assert_array_equal(get([r.out_vr[i] for i in order]), outputs[order])
        names = ["mission.tf", "ff.T[3]", "base.w[2]", "thruster.F[1]", "plan.dt"]
        want = [60.0, outputs[OUTPUTS.index("ff.T[3]")], x[10], outputs[0], 0.01]
        np.testing.assert_array_equal(get([r.vr[n] for n in names]), want)
        np.testing.assert_array_equal(get([r.in_vr[i] for i in (11, 3, 0)]), x[[11, 3, 0]])
        fails(lambda: get([r.vr["thruster.F[1]"], 100000]), "value reference 100000: no such variable")
        fails(lambda: get([r.vr["method"]]), "is not of type")
        fails(lambda: set_([r.vr["base.r[1]"], r.vr["wheel.tau[2]"]], [0.0, 1.0]), "wheel.tau[2]: an output cannot be set")
        fails(lambda: set_([r.vr["base.r[2]"], r.vr["ff.limit_T"]], [0.5, 1.0]),
              "ff.limit_T: a fixed parameter cannot be set after initialisation")
        assert get([r.vr["base.r[2]"]]) == [x[1]]     # nothing was set
        set_([r.vr["base.v[2]"]], [float("nan")])
        fails(lambda: r.fmu.doStep(0.01, 0.01), "base.v[2] = nan at t = 0.01 s: inputs must be finite")
    finally:
        r.fmu.freeInstance()
        shutil.rmtree(r.dir, ignore_errors=True)


@pytest.mark.skipif(not libpython().is_file(), reason="this Python has no shared libpython to preload")
def test_fmu_runs_in_a_native_host_with_libpython_preloaded(fmus, tmp_path):
    """A plain C importer (no Python in the process until the FMU needs it): the binary does not
    load alone, and runs with libpython preloaded and numpy on PYTHONPATH (controller/README.md)."""
    names = ["armA.q[4]", "ff.T[3]", "wheel.tau[3]", "thruster.F[5]"]
    steps = 1265                                             # the last step starts at 12.64 s
    cmd, env = native_host(fmus[2], tmp_path, steps, names)
    alone = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)
    assert alone.returncode == 3 and "undefined symbol" in alone.stderr, alone.stderr
    env = with_libpython(env)
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert run.returncode == 0, run.stderr
    got = np.array([float(x) for x in run.stdout.split()])
    ref = NativeController(ControllerSettings.from_parameters())
    ref.initialize()
    want = controller_outputs(ref, 0.01 * (steps - 1), np.zeros(12))
    np.testing.assert_array_equal(got, want[[OUTPUTS.index(n) for n in names]])


NO_SCIPY = r'''
import json, sys
from pathlib import Path

import satfmu.fmu_src.controller_fmu.runtime           # the source tree's runtime
source_tree = "scipy" in sys.modules
from satfmu.ssp.fmi import open_slave
md, unzip, fmu = open_slave(sys.argv[1], "c")
for k in range(10):
    fmu.doStep(currentCommunicationPoint=0.01 * k, communicationStepSize=0.01)
module = (Path(unzip) / "resources" / "slavemodule.txt").read_text().strip()
pkg = Path(unzip) / "resources" / f"{module}_pkg"
loaded = sorted(str(Path(m.__file__).relative_to(pkg)) for name, m in list(sys.modules.items())
                if name.startswith(module + "_pkg") and getattr(m, "__file__", None))
bundled = sorted(str(p.relative_to(pkg)) for p in pkg.rglob("*.py"))
print(json.dumps({"source_tree": source_tree, "fmu": "scipy" in sys.modules, "loaded": loaded, "bundled": bundled}))
fmu.terminate()
fmu.freeInstance()
'''


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmu_runtime_needs_no_scipy_and_bundles_exactly_what_it_imports(fmus, tmp_path, fmi_version):
    """The runtime runs the C controller (controller/ccontroller.py): neither importing it from the source
    tree nor running the FMU imports SciPy, and the FMU bundles exactly the modules its runtime loads."""
    import json

    script = tmp_path / "no_scipy.py"
    script.write_text(NO_SCIPY)
    proc = subprocess.run([sys.executable, str(script), str(fmus[fmi_version]), str(fmi_version)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["source_tree"] is False and got["fmu"] is False
    assert got["loaded"] == got["bundled"] and "controller/ccontroller.py" in got["loaded"]
    assert "controller/ik.py" not in got["bundled"] and "controller/base_controller.py" not in got["bundled"]
