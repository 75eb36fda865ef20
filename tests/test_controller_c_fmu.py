"""The native controller FMUs BaseControllerC.fmu (FMI 2.0 CS) and BaseControllerC_fmi3.fmu
(FMI 3.0 CS): standards (fmpy validation, exported symbols, libc/libm only), the same variables
as the pythonfmu FMUs, outputs bit-identical to the C controller's binding (NativeController) and
equal to the Python reference to round-off, error reporting, FMU state, and third-party hands
(libcosim, fmpy's CMake rebuild from the sources, a plain C host under valgrind)."""
from __future__ import annotations

import ctypes
import math
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from importer_checks import libcosim_run, rebuilt_from_sources, relative_differences, valgrind_c_host
from plant_fmu_harness import FMICallException, Plant
from satfmu.controller.base_controller import BaseController
from satfmu.controller.ccontroller import NativeController, SatctlSensor
from satfmu.controller.settings import ControllerSettings
from satfmu.fmu_src.controller_c_fmu.build import build
from satfmu.fmu_src.controller_fmu.variables import VARIABLES

ERROR = 3  # fmi2Error == fmi3Error
H = 0.01
INPUTS = [v.name for v in VARIABLES if v.causality == "input"]
OUTPUTS = [v.name for v in VARIABLES if v.causality == "output"]
INTEGERS = {v.name for v in VARIABLES if v.type == "Integer"}

#: a noisy, biased and delayed measurement (sensor.* parameters)
SENSOR = {**{f"sensor.r_std[{i}]": 2e-5 for i in (1, 2, 3)}, **{f"sensor.w_std[{i}]": 2e-6 for i in (1, 2, 3)},
          "sensor.euler_bias[2]": 4e-6, "sensor.delay": 2, "sensor.seed": 20261216}
#: bias and delay only
BIAS_DELAY = {"sensor.r_bias[1]": 5e-6, "sensor.v_bias[3]": -1e-6, "sensor.delay": 3}
#: other settings: PD with a failed wheel and a wrong internal model
OTHER = {"method": 2, "wheel.failed": 2, "model.uncertainty": 0.05, "model.armA.mass_error[3]": 0.1}
#: compensated arm tracking with the estimated base acceleration (run-time state beyond the sensor)
COMPENSATED = {"arm.tracking": 1, "ff.base_accel": 1, "ff.accel_tau": 0.02}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Both native FMUs, built by the `satfmu build` entry: {2: FMI 2.0 path, 3: FMI 3.0 path}."""
    return {v: path for v, (path, _) in zip((2, 3), build(tmp_path_factory.mktemp("build")))}


@pytest.fixture(scope="module")
def python_fmus(tmp_path_factory):
    """The pythonfmu controller FMUs, whose variables the native ones must have."""
    from satfmu.fmu_src.controller_fmu.build import FMU_NAMES as PY_NAMES
    from satfmu.fmu_src.controller_fmu.build import build as build_python

    out = tmp_path_factory.mktemp("pybuild")
    build_python(out)
    return {v: out / "fmus" / name for v, name in PY_NAMES.items()}


class Controller(Plant):
    """The plant harness (fmpy low-level classes, every log message kept) with Int32 parameters."""

    def __init__(self, fmu, name="controller", start=None, start_time=0.0, initialize=True):
        super().__init__(fmu, name=name, start_time=start_time, initialize=False)
        if start:
            self.set(start)
        if initialize:
            self.initialize()

    def set(self, values: dict):
        ints = {k: v for k, v in values.items() if k in INTEGERS}
        super().set({k: v for k, v in values.items() if k not in INTEGERS})
        if ints:
            (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(self.vr(list(ints)), [int(v) for v in ints.values()])

    def get_int(self, names_: list[str]) -> list[int]:
        return list((self.fmu.getInt32 if self.fmi3 else self.fmu.getInteger)(self.vr(names_)))

    def run(self, xs, t0: float = 0.0) -> np.ndarray:
        """One step per row of xs (the 12 inputs at the step's start); the outputs after each."""
        rows = []
        for k, x in enumerate(xs):
            self.set(dict(zip(INPUTS, x)))
            self.step(H, t0 + k * H)
            rows.append(self.get(OUTPUTS))
        return np.array(rows)


def fails(call) -> FMICallException:
    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == ERROR
    return info.value


def base_states(n: int, t0: float = 0.0, wheel_fails: tuple[int, int] | None = None) -> np.ndarray:
    """A plausible measured base state per step (sub-millimetre, sub-milliradian, varying); with
    ``wheel_fails`` = (wheel, step) also the four wheel.ok inputs, that wheel failed from that step on."""
    t = t0 + H * np.arange(n)[:, None]
    s = np.sin(0.7 * t + np.arange(12))
    x = np.hstack([1e-4 * s[:, :3], 2e-4 * s[:, 3:6], 1e-5 * s[:, 6:9], 3e-5 * s[:, 9:]])
    if wheel_fails is None:
        return x
    ok = np.ones((n, 4))
    ok[wheel_fails[1]:, wheel_fails[0] - 1] = 0.0
    return np.hstack([x, ok])


def settings_of(params, values: dict) -> ControllerSettings:
    """The ControllerSettings of FMU parameter values (by FMU name)."""
    s = ControllerSettings.from_parameters(params)
    for v in VARIABLES:
        if v.causality == "parameter" and v.name in values:
            if v.index is None:
                setattr(s, v.field, values[v.name])
            else:
                getattr(s, v.field)[v.index] = values[v.name]
    return s


def output_row(outputs) -> np.ndarray:
    """The table's outputs from a controller's output object (ControllerOutputs or NativeOutputs)."""
    return np.array([getattr(outputs, v.field)[v.index] for v in VARIABLES if v.causality == "output"])


def reference_run(controller, xs, t0: float = 0.0, commit: bool = True) -> np.ndarray:
    return np.array([output_row(controller.step(t0 + k * H, x[0:3], x[3:6], x[6:9], x[9:12], commit,
                                                x[12:] if len(x) > 12 else None))
                     for k, x in enumerate(xs)])


# ----------------------------------------------------------------------------------------------
# the FMUs as files
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_fmu_passes_fmpy_validation(fmus, version):
    assert validate_fmu(str(fmus[version])) == []


def test_build_is_idempotent_and_deterministic(fmus, tmp_path):
    assert build(fmus[2].parent.parent) == [(fmus[2], False), (fmus[3], False)]
    again = build(tmp_path, force=True)
    for version, (path, rebuilt) in zip((2, 3), again):
        assert rebuilt and path.read_bytes() == fmus[version].read_bytes()


@pytest.mark.parametrize("version", [2, 3])
def test_binary_exports_only_fmi_functions_and_needs_only_libc_and_libm(fmus, version, tmp_path):
    if shutil.which("nm") is None or shutil.which("readelf") is None:
        pytest.skip("nm / readelf (binutils) are not installed")
    shutil.unpack_archive(fmus[version], tmp_path, "zip")
    (binary,) = (tmp_path / "binaries").rglob("*.so")
    out = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
    symbols = [line.split()[-1] for line in out.stdout.splitlines() if line.strip()]
    assert len([s for s in symbols if s.startswith(f"fmi{version}")]) >= 40
    assert [s for s in symbols if not s.startswith(f"fmi{version}")] == []
    dynamic = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    needed = {line.split("[")[1].split("]")[0] for line in dynamic.splitlines() if "(NEEDED)" in line}
    assert needed <= {"libc.so.6", "libm.so.6"}, needed
    sources = sorted(p.name for p in (tmp_path / "sources").iterdir())
    from satfmu.fmu_src.controller_c_fmu.build import HEADERS, SHARED_SOURCES

    listed = {p.name for p in (*SHARED_SOURCES, *HEADERS)}
    # the core (recursion, model, algebra, controller) and the FMI layer (with its state table)
    assert {"satdyn.c", "satdyn_model.c", "spatial.h", "core_msg.h", "satctl.c", "guard.h", "model.h"} <= listed
    assert listed | {"variables.h", "BaseControllerC_unity.c", f"fmi{version}Functions.c"} <= set(sources)


def _variable_rows(path) -> list[tuple]:
    md = read_model_description(str(path))
    rows = []
    for v in md.modelVariables:
        if v.start is None:
            start = None
        elif v.type in ("Integer", "Int32"):
            start = int(v.start)
        else:
            start = float(v.start)
        rows.append((v.name, v.causality, v.variability, v.type, v.unit, start, v.initial, v.description))
    return rows


@pytest.mark.parametrize("version", [2, 3])
def test_same_variables_as_the_pythonfmu_fmu(fmus, python_fmus, version):
    """Names, causality, variability, type, unit, start, initial and description, in the same order:
    either FMU drops into the same SSP. A Real start value is the same double; pythonfmu prints 16
    significant digits (1.69 for 1.3**2 = 1.6900000000000002), this generator the shortest exact repr."""
    native, python = _variable_rows(fmus[version]), _variable_rows(python_fmus[version])
    assert len(native) == len(python) == len(VARIABLES) + (1 if version == 3 else 0)
    for a, b in zip(native, python):
        start_a, start_b = a[5], b[5]
        assert a[:5] + a[6:] == b[:5] + b[6:]
        if isinstance(start_a, float) and isinstance(start_b, float):
            assert math.isclose(start_a, start_b, rel_tol=6e-16, abs_tol=0.0), (a[0], start_a, start_b)
        else:
            assert start_a == start_b, a[0]
    settings = ControllerSettings.from_parameters()
    assert native[[r[0] for r in native].index("gain.pos.kp_bar")][5] == settings.kp_bar_p   # exact here
    types = {row[0]: row[3] for row in native}
    assert {types[n] for n in INTEGERS} == {"Integer" if version == 2 else "Int32"}
    assert INTEGERS == {"method", "wheel.failed", "sensor.delay", "sensor.seed", "arm.tracking", "arm.lead",
                        "ff.base_accel"}
    md = read_model_description(str(fmus[version]))
    assert md.modelExchange is None and md.coSimulation.canGetAndSetFMUstate
    assert md.defaultExperiment.stopTime == "60.0" and md.defaultExperiment.stepSize == "0.01"


# ----------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------

CASES = {"ffpd": {}, "pd": {"method": 2}, "backstepping": {"method": 3}, "ffpd_sensor": SENSOR,
         "other": {**OTHER, **BIAS_DELAY}, "compensated": COMPENSATED, "wheel_fails": {}}
#: cases whose inputs carry wheel.ok flags: (wheel, step from which it is reported failed)
WHEEL_FAILS = {"wheel_fails": (2, 40)}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", list(CASES))
def test_outputs_are_those_of_the_c_binding_bit_for_bit(fmus, params, version, case):
    """Three seconds of the mission and one second from t = 20 s, inputs from a varying base state:
    every output equals NativeController's (the same C code), during initialisation (the first
    step's outputs, the sensor not advanced) and after every step."""
    values = CASES[case]
    for t0, n in ((0.0, 300), (20.0, 100)):
        xs = base_states(n, t0, WHEEL_FAILS.get(case))
        ref = NativeController(settings_of(params, values), params)
        ref.initialize()
        c = Controller(fmus[version], start={**values, **dict(zip(INPUTS, xs[0]))}, start_time=t0)
        np.testing.assert_array_equal(c.get(OUTPUTS), reference_run(ref, xs[:1], t0, commit=False)[0])
        np.testing.assert_array_equal(c.run(xs, t0), reference_run(ref, xs, t0))
        c.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", ["ffpd", "pd", "backstepping", "ffpd_sensor", "other"])
def test_outputs_equal_the_python_reference(fmus, params, version, case):
    """Against controller.base_controller.BaseController (numpy; its sensor draws the C noise stream):
    over the run the planned joint angles agree to 1e-12 of their size; given the C plan's samples
    (the IK's last-digit differences, amplified by 1/dt^2 in the central differences of the rates
    and accelerations, are the planner's business and tested with it) every output agrees to 1e-12
    of its largest magnitude over the run."""
    values = CASES[case]
    xs = base_states(300)
    c = Controller(fmus[version], start={**values, **dict(zip(INPUTS, xs[0]))})
    got = c.run(xs)
    c.free()
    python = BaseController(settings_of(params, values), params)
    python.initialize()
    angles = [i for i, name in enumerate(OUTPUTS) if name.startswith(("armA.q[", "armB.q["))]
    own_plan = reference_run(python, xs)
    assert np.max(np.abs(got[:, angles] - own_plan[:, angles])) <= 1e-12 * np.max(np.abs(own_plan[:, angles]))
    native = NativeController(settings_of(params, values), params)
    python = BaseController(settings_of(params, values), params)
    python.plan = native.initialize()
    python.initialize()                                    # the internal model; the plan is kept
    assert python.plan is native.plan
    want = reference_run(python, xs)
    worst = relative_differences(got, want)
    assert worst.max() <= 1e-12, (OUTPUTS[int(np.argmax(worst))], worst.max())
    assert np.max(np.abs(want[:, OUTPUTS.index("thruster.F[1]"):OUTPUTS.index("wheel.tau[4]") + 1])) > 0.1


@pytest.mark.parametrize("version", [2, 3])
def test_outputs_follow_inputs_in_initialisation_and_hold_over_a_step(fmus, version):
    c = Controller(fmus[version], initialize=False)
    c.fmu.enterInitializationMode(**({"startTime": 0.0} if version == 3 else {}))
    before = c.get(["cmd.F[1]"])[0]
    c.set({"base.r[1]": 1e-3})
    during = c.get(["cmd.F[1]"])[0]
    assert during < before - 1.0               # Kp_p = 3380 N/m: 1 mm is -3.4 N
    c.fmu.exitInitializationMode()
    assert c.get(["cmd.F[1]"])[0] == during
    c.step(H)
    held = c.get(OUTPUTS)
    c.set({"base.r[1]": -1e-3})
    np.testing.assert_array_equal(c.get(OUTPUTS), held)   # held until the next step
    c.step(H)
    assert c.get(["cmd.F[1]"])[0] > 1.0
    c.free()


# ----------------------------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value, text", [
    ("method", 7, "method = 7: unknown control law; choose 1 (FF+PD), 2 (PD), 3 (Backstepping)"),
    ("wheel.failed", 5, "wheel.failed = 5: must be 0 (no failure) or the failed wheel 1, 2 or 3"),
    ("mission.tf", -1.0, "mission.tf = -1.0: must be finite and > 0"),
])
def test_bad_parameter_fails_initialisation_naming_it(fmus, version, name, value, text, capfd):
    """fmi2Error / fmi3Error with the message of satctl_init; the value can be corrected in
    initialisation mode and the instance goes on."""
    c = Controller(fmus[version], start={name: value}, initialize=False)
    good = c.vars[name].start
    fails(c.initialize)
    assert f"initialisation failed: {text}" in c.last_message, c.last_message
    fails(lambda: c.get(["thruster.F[1]"]))               # no outputs from bad parameters either
    c.set({name: float(good) if name not in INTEGERS else int(good)})
    c.fmu.exitInitializationMode()
    c.step(H)
    c.free()
    assert capfd.readouterr() == ("", "")                 # nothing printed by the FMU


@pytest.mark.parametrize("version", [2, 3])
def test_non_finite_input_is_refused_naming_it(fmus, version):
    c = Controller(fmus[version])
    c.step(H)
    before = c.get(OUTPUTS)
    fails(lambda: c.set({"base.euler[2]": math.nan}))
    assert 'input "base.euler[2]" = nan is not a finite number' in c.last_message
    assert c.get(["base.euler[2]"])[0] == 0.0             # not stored ...
    np.testing.assert_array_equal(c.get(OUTPUTS), before)
    c.step(H)                                             # ... and the instance goes on
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_variable_types_modes_and_references_are_checked(fmus, version):
    c = Controller(fmus[version], initialize=False)
    method, tf = c.vr(["method"])[0], c.vr(["mission.tf"])[0]
    set_real = c.fmu.setFloat64 if version == 3 else c.fmu.setReal
    set_int = c.fmu.setInt32 if version == 3 else c.fmu.setInteger
    fails(lambda: set_real([method], [2.0]))
    assert "(method) is not of type Float64/Real" in c.last_message
    fails(lambda: set_int([tf, method], [30, 2]))
    assert "(mission.tf) is not of type Int32/Integer" in c.last_message
    fails(lambda: set_int([method, 100000], [2, 2]))
    assert "unknown value reference 100000" in c.last_message
    c.initialize()
    assert c.get_int(["method", "sensor.seed"]) == [1, 0]  # the failed sets set nothing
    fails(lambda: c.set({"sensor.delay": 3}))
    assert 'parameter "sensor.delay" (variability fixed) cannot be set in state StepMode' in c.last_message
    fails(lambda: c.set({"thruster.F[1]": 1.0}))
    assert 'output "thruster.F[1]"' in c.last_message
    fails(lambda: c.fmu.getBoolean([method]))
    assert "has no variables of this type" in c.last_message
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_there_is_no_model_exchange_interface(fmus, version):
    """Instantiation for Model Exchange is refused with a message, and so is a Model Exchange
    function called on the Co-Simulation instance."""
    c = Controller(fmus[version])
    x = (ctypes.c_double * 1)()
    if version == 2:
        from fmpy.fmi2 import fmi2ModelExchange
        instance = c.fmu.fmi2Instantiate(b"me", fmi2ModelExchange, c.md.guid.encode(), b"",
                                         ctypes.byref(c._callbacks), 0, 0)
        get_states = c.fmu.dll.fmi2GetContinuousStates      # not among FMU2Slave's functions
        get_states.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
        get_states.restype = ctypes.c_int
        assert get_states(c.fmu.component, x, 0) == ERROR
    else:
        from fmpy.fmi3 import fmi3LogMessageCallback
        log = fmi3LogMessageCallback(c._log3)
        instance = c.fmu.fmi3InstantiateModelExchange(b"me", c.md.guid.encode(), b"", False, False, None, log)
        fails(lambda: c.fmu.fmi3GetContinuousStates(c.fmu.component, x, 0))
    assert not instance
    assert any("Instantiate" in m and "has no Model Exchange interface (Co-Simulation only)" in m for _, m in c.log)
    assert f"fmi{version}GetContinuousStates: this FMU has no Model Exchange interface" in c.last_message
    c.free()


# ----------------------------------------------------------------------------------------------
# FMU state
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("start", [SENSOR, {**SENSOR, **COMPENSATED}], ids=["sensor", "sensor+compensated"])
@pytest.mark.parametrize("version", [2, 3])
def test_fmu_state_round_trip_continues_bit_identically(fmus, version, start):
    """get state, step, set state, step again: bit-identical, with the sensor's noise stream and delay
    line (and the base acceleration estimate); a serialized state restored into an instance set up with
    other parameters (another law, mission duration and seed: another plan) holds the same outputs and
    continues identically."""
    xs = base_states(100)
    a = Controller(fmus[version], start=start)
    a.run(xs[:50])
    held = a.get(OUTPUTS)
    state = a.get_state()
    blob = a.serialize(state)
    first = a.run(xs[50:], 0.5)
    a.set_state(state)
    np.testing.assert_array_equal(a.get(OUTPUTS), held)
    np.testing.assert_array_equal(a.run(xs[50:], 0.5), first)
    a.free_state(state)
    b = Controller(fmus[version], start={"method": 2, "mission.tf": 30.0, "sensor.seed": 7})
    other = b.run(xs[:1])
    assert not np.array_equal(other[0], first[0])
    restored = b.deserialize(blob)
    b.set_state(restored)
    np.testing.assert_array_equal(b.get(OUTPUTS), held)
    assert b.get_int(["method", "sensor.seed"]) == [1, SENSOR["sensor.seed"]]
    np.testing.assert_array_equal(b.run(xs[50:], 0.5), first)
    b.free_state(restored)
    a.free()
    b.free()


@pytest.mark.parametrize("version", [2, 3])
def test_reset_starts_again_from_the_start_values(fmus, version):
    xs = base_states(20)
    c = Controller(fmus[version], start={"method": 3, **SENSOR})
    c.run(xs)
    c.fmu.reset()
    c.time = 0.0
    if version == 2:
        c.fmu.setupExperiment(startTime=0.0)
    c.initialize()
    assert c.get_int(["method", "sensor.delay"]) == [1, 0]
    fresh = Controller(fmus[version])
    np.testing.assert_array_equal(c.run(xs), fresh.run(xs))
    c.free()
    fresh.free()


def _sensor_offset(blob: bytes, native: NativeController) -> int:
    """Where the satctl_sensor struct lies in a serialized FMU state (found by its generator state)."""
    rng = native.sensor_state()[:32]
    at = blob.find(rng)
    assert at > 0 and blob.find(rng, at + 1) < 0
    return at


@pytest.mark.parametrize("version", [2, 3])
def test_corrupt_serialized_state_is_refused(fmus, params, version):
    """Bytes with this FMU's token but a sensor state that does not fit (a delay-line index out of
    range) or parameters satctl_init rejects are refused with a message; so are wrong sizes."""
    c = Controller(fmus[version], start=SENSOR)
    state = c.get_state()
    blob = bytearray(c.serialize(state))
    native = NativeController(settings_of(params, SENSOR), params)
    offset = _sensor_offset(bytes(blob), native)
    head = offset + SatctlSensor.head.offset
    bad = bytearray(blob)
    bad[head:head + 4] = (5000).to_bytes(4, "little")
    fails(lambda: c.deserialize(bytes(bad)))
    assert "deserialize FMU state: sensor state does not fit this sensor (delay 2)" in c.last_message
    fails(lambda: c.deserialize(bytes(blob[:-1])))
    assert "bytes given, a state of this FMU has" in c.last_message
    restored = c.deserialize(bytes(blob))              # the intact bytes still work
    c.set_state(restored)
    c.step(H)
    c.free_state(restored)
    c.free_state(state)
    c.free()


# ----------------------------------------------------------------------------------------------
# in other hands
# ----------------------------------------------------------------------------------------------

LIBCOSIM_START = {"method": 2, "base.r[1]": 2e-4, "base.euler[3]": -3e-4, "base.w[2]": 1e-5}


def test_libcosim_runs_the_fmi2_fmu_like_fmpy(fmus):
    steps = 200
    libcosim = libcosim_run(fmus[2], "controller", LIBCOSIM_START, OUTPUTS, steps, H, integers=INTEGERS)
    c = Controller(fmus[2], start=LIBCOSIM_START)
    x = c.get(INPUTS)
    reference = c.run([x] * steps)
    c.free()
    worst = relative_differences(libcosim, reference).max()
    print("largest relative difference libcosim - fmpy:", worst)
    assert worst <= 1e-12
    assert np.abs(reference[:, OUTPUTS.index("cmd.F[1]")]).max() > 0.5     # the controller acts


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_rebuilds_the_binary_from_the_sources(fmus, version, tmp_path):
    unzipped = rebuilt_from_sources(fmus[version], tmp_path, "BaseControllerC")
    xs = base_states(50)
    runs = []
    for fmu in (unzipped, fmus[version]):
        c = Controller(fmu, start=SENSOR)
        runs.append(c.run(xs))
        c.free()
    assert relative_differences(runs[0], runs[1]).max() <= 1e-12


def test_valgrind_finds_no_leak_or_invalid_access_in_a_c_host(fmus, tmp_path):
    """A plain C importer (tests/controller_c_fmu_driver.c): instantiate, a refused and corrected
    initialisation, 100 steps with an FMU state round trip and a refused NaN input, reset, 10 steps
    with the sensor on, free; twice. Exit 0, no error and no leak (the plan is released)."""
    md = read_model_description(str(fmus[2]))
    vr = {v.name: str(v.valueReference) for v in md.modelVariables}
    stderr = valgrind_c_host("controller_c_fmu_driver.c", fmus[2], tmp_path,
                             [vr["method"], vr["sensor.delay"], vr["sensor.r_std[1]"], vr["base.r[1]"],
                              vr["thruster.F[1]"], "100"], timeout=600)
    # the refused initialisation and the one deliberate NaN input, each with a message naming the variable
    assert "initialisation failed: method = 7: unknown control law" in stderr
    assert 'input "base.r[1]" = nan is not a finite number' in stderr
