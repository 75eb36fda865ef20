"""The BaseController FMUs never crash their host: any exception (KeyboardInterrupt, SystemExit, any
BaseException) in any callback, Ctrl-C at any time, freeInstance afterwards and process exit, in
fmpy, libcosim and a native C host (fmu_src/controller_fmu/guard.py).

Every scenario runs in a subprocess (a crash must not take pytest down) and checks its return code;
processes run two at a time. Without the guard these crash: a KeyboardInterrupt in doStep segfaults
fmi2FreeInstance (pythonfmu releases the slave twice), Ctrl-C in a plain fmpy loop segfaults 5 of 8
runs, the native host aborts at exit 6 of 6 (use-after-free in pythonfmu's teardown).
"""
from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fmpy import read_model_description

from satfmu.fmu_src import cc
from satfmu.fmu_src.controller_fmu.build import FMU_NAMES, build
from satfmu.fmu_src.fmu_build import fmi_headers_dir

PARALLEL = 2
PY = sys.executable


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("build")
    build(out)
    return {v: out / "fmus" / name for v, name in FMU_NAMES.items()}


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """A complete `satfmu build` (plant, both controllers, the SSP package): its Transposition.ssp."""
    from satfmu.build import build_all
    from satfmu.ssp.run import default_ssp

    out = tmp_path_factory.mktemp("package")
    build_all(out, report=lambda *a: None)
    return default_ssp(out)


def _run_all(cmds, **kw) -> list[subprocess.CompletedProcess]:
    with ThreadPoolExecutor(PARALLEL) as pool:
        return list(pool.map(lambda c: subprocess.run(c, capture_output=True, text=True, **kw), cmds))


def _crashed(proc: subprocess.CompletedProcess) -> bool:
    text = proc.stderr.lower()
    return proc.returncode < 0 or proc.returncode in (134, 139) or any(
        w in text for w in ("corrupted", "double free", "segmentation fault", "aborted", "core dumped"))


# ------------------------------------------------------------------------------------------------
# any BaseException in any callback, then freeInstance (in-process fmpy host)
# ------------------------------------------------------------------------------------------------

FAULT_HOST = r'''
"""Instantiate the controller FMU, make one callback fail with an exception, free it; repeat."""
import gc, json, sys, time
from pathlib import Path
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

path, version = sys.argv[1], int(sys.argv[2])
md = read_model_description(path)
vr = {v.name: v.valueReference for v in md.modelVariables}
ins = [vr[f"base.{s}[{i}]"] for s in ("r", "euler", "v", "w") for i in (1, 2, 3)]
outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
unzip = extract(path)
module = (Path(unzip) / "resources" / "slavemodule.txt").read_text().strip()


class Custom(BaseException):
    pass


def raiser(exc):
    def fail(*args, **kwargs):
        raise exc("injected")
    return fail


def absorb():
    """A KeyboardInterrupt from inside the FMU reaches the host once the call has returned."""
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 0.2:
            pass
    except KeyboardInterrupt:
        return True
    return False


def new(name):
    fmu = (FMU2Slave if version == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=unzip, instanceName=name,
                                                      modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate(loggingOn=True)
    return fmu


def enter(fmu):
    if version == 2:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=0.0)


def init(fmu):
    enter(fmu)
    fmu.exitInitializationMode()


def step(fmu, t):
    (fmu.setReal if version == 2 else fmu.setFloat64)(ins, [1e-4] * 12)
    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
    return (fmu.getReal if version == 2 else fmu.getFloat64)(outs)


def runtime():
    return sys.modules[f"{module}_pkg.fmu_src.controller_fmu.runtime"]


# (where, exception): `where` names the ControllerInstance method that raises
FAULTS = [("do_step", KeyboardInterrupt), ("do_step", SystemExit), ("do_step", GeneratorExit),
          ("do_step", Custom), ("do_step", ValueError), ("exit_initialization_mode", KeyboardInterrupt),
          ("enter_initialization_mode", SystemExit), ("get_state", KeyboardInterrupt),
          ("set_state", KeyboardInterrupt), ("set_values", KeyboardInterrupt), ("get_values", Custom),
          ("set_values", SystemExit), ("get_values", KeyboardInterrupt)]
calls = {
    "do_step": lambda f: step(f, 0.0),
    "exit_initialization_mode": lambda f: f.exitInitializationMode(),
    "enter_initialization_mode": lambda f: enter(f),
    "get_state": lambda f: f.getFMUstate() if version == 2 else f.getFMUState(),
    "set_state": lambda f: (f.setFMUstate if version == 2 else f.setFMUState)(
        f.getFMUstate() if version == 2 else f.getFMUState()),
    "set_values": lambda f: (f.setReal if version == 2 else f.setFloat64)(ins, [0.0] * 12),
    "get_values": lambda f: (f.getReal if version == 2 else f.getFloat64)(outs),
}
print(f"faults: {len(FAULTS)}", flush=True)
first = new("first")              # imports the FMU's modules
init(first)
step(first, 0.0)
for k, (where, exc) in enumerate(FAULTS):
    fmu = new(f"fault{k}")
    if where not in ("exit_initialization_mode", "enter_initialization_mode"):
        init(fmu)
        step(fmu, 0.0)
    elif where == "exit_initialization_mode":
        enter(fmu)
    cls = runtime().ControllerInstance
    if not hasattr(cls, where):
        raise SystemExit(f"no ControllerInstance.{where}: update the test")
    original = getattr(cls, where)
    setattr(cls, where, raiser(exc))
    outcome = "returned"
    try:
        calls[where](fmu)
    except KeyboardInterrupt:
        outcome = "KeyboardInterrupt"
    except FMICallException as e:
        outcome = f"status {e.status}"
    finally:
        setattr(cls, where, original)
    late = absorb()
    try:
        fmu.terminate()
    except FMICallException:
        pass
    fmu.freeInstance()
    gc.collect()
    print(f"fault {where} {exc.__name__}: {outcome}{' + interrupt' if late else ''}", flush=True)
# a failing __init__ at fmi2Reset / fmi3Reset: the call returns, the next one fails, free is safe
fmu = new("reset")
init(fmu)
cls = runtime().ControllerInstance
original = cls.__init__
cls.__init__ = raiser(KeyboardInterrupt)
try:
    fmu.reset()
finally:
    cls.__init__ = original
absorb()
try:
    enter(fmu)
    print("reset: next call succeeded")
except FMICallException:
    print("reset: next call failed", flush=True)
fmu.freeInstance()
# an FMU state that cannot be serialized: both calls return the same blob, restoring it fails
fmu = new("serialize")
init(fmu)
rt = runtime()
state = fmu.getFMUstate() if version == 2 else fmu.getFMUState()
real_json = rt.json


class BrokenJson:
    loads = staticmethod(json.loads)

    @staticmethod
    def dumps(*a, **k):
        raise KeyboardInterrupt


rt.json = BrokenJson
try:
    blob = (fmu.serializeFMUstate if version == 2 else fmu.serializeFMUState)(state)
finally:
    rt.json = real_json
absorb()
try:
    (fmu.setFMUstate if version == 2 else fmu.setFMUState)(
        (fmu.deSerializeFMUstate if version == 2 else fmu.deserializeFMUState)(blob))
    print("serialize: restored")
except FMICallException:
    print(f"serialize: restore failed ({len(blob)} bytes)", flush=True)
fmu.freeInstance()
step(first, 0.01)
first.terminate()
first.freeInstance()
gc.collect()
print("done", flush=True)
'''


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_any_exception_in_any_callback_then_free_does_not_crash(fmus, tmp_path, fmi_version):
    script = tmp_path / "fault_host.py"
    script.write_text(FAULT_HOST)
    proc = subprocess.run([PY, str(script), str(fmus[fmi_version]), str(fmi_version)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0 and not _crashed(proc), (proc.returncode, proc.stdout, proc.stderr[-3000:])
    lines = proc.stdout.splitlines()
    assert lines[-1] == "done", proc.stdout
    faults = [line for line in lines if line.startswith("fault ")]
    assert f"faults: {len(faults)}" in lines and len(faults) == 13, proc.stdout
    for line in faults:
        # every injected exception fails the call (fmi2Fatal / fmi3Fatal, or the interrupt reaches the host)
        assert "returned" not in line.split(": ")[1], line
        if "KeyboardInterrupt:" in line:            # an interrupt is handed back to the host
            assert "interrupt" in line.split(": ")[1].lower(), line
    assert "reset: next call failed" in lines and any(x.startswith("serialize: restore failed") for x in lines)


# ------------------------------------------------------------------------------------------------
# Ctrl-C at a random time in a plain fmpy host
# ------------------------------------------------------------------------------------------------

SIGINT_HOST = r'''
"""A plain fmpy loop over the controller FMU; SIGINT arrives at a random time; then terminate, free, exit."""
import os, signal, sys, threading
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

path, version, delay, own = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "own"
md = read_model_description(path)
vr = {v.name: v.valueReference for v in md.modelVariables}
ins = [vr[f"base.{s}[{i}]"] for s in ("r", "euler", "v", "w") for i in (1, 2, 3)]
outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
fmu = (FMU2Slave if version == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=extract(path), instanceName="c",
                                                  modelIdentifier=md.coSimulation.modelIdentifier)
fmu.instantiate()
if version == 2:
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
else:
    fmu.enterInitializationMode(startTime=0.0)
fmu.exitInitializationMode()
if own:                           # a host that installs its own handler after loading the FMU
    def handler(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, handler)
set_, get_ = (fmu.setReal, fmu.getReal) if version == 2 else (fmu.setFloat64, fmu.getFloat64)
threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()
t = 0.0
try:
    while t < 1e4:
        set_(ins, [0.0] * 12)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        get_(outs)
        t += 0.01
    print("not interrupted")
except KeyboardInterrupt:
    print(f"interrupted in the host at t = {t:.2f}", flush=True)
fmu.terminate()
fmu.freeInstance()
print("freed", flush=True)
'''


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_sigint_at_random_times_in_a_plain_fmpy_host(fmus, tmp_path, fmi_version):
    """Python's default handler and a host's own handler: the interrupt always reaches the host as
    a KeyboardInterrupt between FMI calls (the FMU holds it while its code runs), then the host
    terminates and frees the instance and exits; 8 runs each."""
    script = tmp_path / "sigint_host.py"
    script.write_text(SIGINT_HOST)
    rng = random.Random(fmi_version)
    cmds = [[PY, str(script), str(fmus[fmi_version]), str(fmi_version), f"{rng.uniform(0.02, 0.6):.3f}", own]
            for own in ("default", "own") for _ in range(8)]
    for cmd, proc in zip(cmds, _run_all(cmds, timeout=300)):
        assert proc.returncode == 0 and not _crashed(proc), (cmd[-2:], proc.returncode, proc.stderr[-2000:])
        assert proc.stdout.startswith("interrupted in the host") and proc.stdout.rstrip().endswith("freed"), \
            (cmd[-2:], proc.stdout, proc.stderr[-2000:])


# ------------------------------------------------------------------------------------------------
# process exit of a native C host (libpython preloaded)
# ------------------------------------------------------------------------------------------------

def _libpython() -> Path:
    libdir, name = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    return Path(libdir) / name if libdir and name else Path("/nonexistent")


@pytest.mark.skipif(not _libpython().is_file(), reason="this Python has no shared libpython to preload")
def test_native_host_exits_cleanly_20_times(fmus, tmp_path):
    """tests/controller_fmu_native.c returns from main (exit() runs every exit handler, the C++
    static destructors and _dl_fini) after freeing the instance: 20 of 20 runs exit 0 without
    'corrupted' / 'double free' (before the guard: `free(): corrupted unsorted chunks`, SIGABRT, 6 of 6)."""
    driver = cc.compile_program([Path(__file__).with_name("controller_fmu_native.c")], tmp_path / "native",
                                include_dirs=[fmi_headers_dir()], libraries=("dl",))
    shutil.unpack_archive(fmus[2], tmp_path / "fmu", "zip")
    (binary,) = (tmp_path / "fmu" / "binaries").rglob("*.so")
    md = read_model_description(str(fmus[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cmd = [str(driver), str(binary), (tmp_path / "fmu" / "resources").as_uri(), md.guid, "20",
           str(vr["armA.q[4]"]), str(vr["ff.T[3]"])]
    site = [p for p in sys.path if p.endswith("site-packages")]
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    env.update(LD_PRELOAD=str(_libpython()), PYTHONPATH=os.pathsep.join(site))
    runs = _run_all([cmd] * 20, env=env, timeout=300)
    bad = [(p.returncode, p.stderr[-500:]) for p in runs if p.returncode != 0 or _crashed(p)]
    assert not bad, f"{len(bad)} of 20 native runs failed: {bad[:3]}"
    assert len({p.stdout for p in runs}) == 1 and len(runs[0].stdout.split()) == 2


# ------------------------------------------------------------------------------------------------
# `satfmu run` with the Python controller: many processes, and Ctrl-C at random times
# ------------------------------------------------------------------------------------------------

SATFMU = str(Path(sys.executable).with_name("satfmu"))


def _run_cmd(package, tmp_path, name, stop, fmi=2):
    return [SATFMU, "run", "--controller", "python", "--fmi", str(fmi), "--stop", str(stop), "--no-progress",
            "--ssp", str(package), "--out", str(tmp_path / name)]


def test_satfmu_run_processes_all_exit_cleanly(package, tmp_path):
    """`satfmu run --controller python --stop 5` in 10 fresh processes (FMI 2 and 3; 50 in the
    report): every one exits 0 with its results written and nothing on stderr about the heap."""
    cmds = [_run_cmd(package, tmp_path, f"r{k}", 5, fmi=2 + k % 2) for k in range(10)]
    for cmd, proc in zip(cmds, _run_all(cmds, timeout=300)):
        assert proc.returncode == 0 and not _crashed(proc), (cmd, proc.returncode, proc.stderr[-2000:])
        assert "written:" in proc.stdout


def _interrupt(cmd, delay):
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


def test_ctrl_c_during_satfmu_run_exits_130_with_one_line(package, tmp_path):
    """SIGINT at random times while `satfmu run` works (imports, loading and instantiating the FMUs,
    initialisation, the co-simulation loop): 20 of 20 exit with status 130, print one line
    (`satfmu[ run]: interrupted`) and dump no core. Half of the times fall in the co-simulation
    itself (the window is measured on an uninterrupted run first)."""
    calibration = _run_all([_run_cmd(package, tmp_path, f"cal{k}", 20) for k in range(PARALLEL)], timeout=300)
    assert all(p.returncode == 0 for p in calibration), [p.stderr[-1000:] for p in calibration]
    t0 = time.perf_counter()
    proc = subprocess.run(_run_cmd(package, tmp_path, "cal", 20), capture_output=True, text=True, timeout=300)
    total = time.perf_counter() - t0
    wall = float(proc.stdout.split(" s wall")[0].rsplit(" in ", 1)[1])    # the co-simulation's own time
    done = total - 0.15                                                  # results written, shutdown left
    rng = random.Random(20)
    delays = [rng.uniform(0.3, done - 0.3) if k % 2 else rng.uniform(max(0.3, done - wall), done - 0.3)
              for k in range(20)]
    cmds = [_run_cmd(package, tmp_path, f"i{k}", 20, fmi=2 + (k // 2) % 2) for k in range(20)]
    with ThreadPoolExecutor(PARALLEL) as pool:
        results = list(pool.map(_interrupt, cmds, delays))
    for delay, (code, out, err) in zip(delays, results):
        lines = [line for line in err.splitlines() if line.strip()]
        assert code == 130 and len(lines) == 1 and lines[0].endswith(": interrupted"), (delay, code, err[-2000:])
        assert lines[0] in ("satfmu: interrupted", "satfmu run: interrupted") and "core" not in err
