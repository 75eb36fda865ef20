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
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from native_host import libpython, native_host, with_libpython

PARALLEL = 2
PY = sys.executable


@pytest.fixture(scope="module")
def fmus(controller_fmus):
    return controller_fmus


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
    # every KeyboardInterrupt is handed back to the host as an interrupt (it once got lost now and then
    # in CI: delivered inside fmpy's logger callback, which pythonfmu calls from inside the FMU call,
    # where ctypes swallowed it; such callbacks are held now - 48 of 48 runs, three in parallel)
    interrupts = [line.split(": ")[1].lower() for line in faults if "KeyboardInterrupt:" in line]
    assert interrupts and all("interrupt" in r for r in interrupts), faults
    assert "reset: next call failed" in lines and any(x.startswith("serialize: restore failed") for x in lines)


# ------------------------------------------------------------------------------------------------
# Ctrl-C at a random time in a plain fmpy host
# ------------------------------------------------------------------------------------------------

SIGINT_HOST = r'''
"""A plain fmpy loop over the controller FMU; SIGINT arrives at a random time; then terminate, free, exit."""
import os, signal, sys, threading
from satfmu.ssp.fmi import open_slave

path, version, delay, own = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "own"
md, _, fmu = open_slave(path, "c")
vr = {v.name: v.valueReference for v in md.modelVariables}
ins = [vr[f"base.{s}[{i}]"] for s in ("r", "euler", "v", "w") for i in (1, 2, 3)]
outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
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


INSTANTIATE_HOST = r'''
"""SIGINT at a random time during the first instantiation (the FMU imports its modules then)."""
import os, signal, sys, threading, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

path, version, delay = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
md = read_model_description(path)
fmu = (FMU2Slave if version == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=extract(path), instanceName="c",
                                                  modelIdentifier=md.coSimulation.modelIdentifier)
done = False
try:
    threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()
    fmu.instantiate()
    done = True
    time.sleep(1.0)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted after instantiation" if done else "interrupted before the FMU ran", flush=True)
except Exception as exc:
    # the FMU's Python had begun if its prelude imported the guard (the slave module itself is gone from
    # sys.modules after a failed import, the guard stays)
    began = any(m.endswith(".fmu_src.controller_fmu.guard") for m in sys.modules)
    print(f"failed {'after' if began else 'before'} the FMU's Python began: {exc}", flush=True)
if done:
    fmu.freeInstance()
print("done", flush=True)
'''


@pytest.mark.parametrize("fmi_version", [2, pytest.param(3, marks=pytest.mark.xfail(
    strict=False, reason="known limitation: a Ctrl-C that lands while pythonfmu3 itself imports the slave module, "
                         "before its first line can hold the signal, fails that import, and pythonfmu3 then crashes "
                         "its host (the first ~2 ms of the first instantiation, more on a loaded machine: seen 1 of "
                         "10 in CI); the native FMU has no such window"))])
def test_sigint_while_the_fmu_loads_its_modules(fmus, tmp_path, fmi_version):
    """Ctrl-C during the first fmi2Instantiate / fmi3InstantiateCoSimulation, while the FMU imports its
    modules: the FMU holds it from the first line of its slave module and the host gets it when the
    call has returned; 10 runs each. (Before: FMI 2 failed to instantiate, pythonfmu3 segfaulted its
    host 36 of 40 times - it crashes whenever the slave module fails to import.) The signal comes 10 to
    80 ms after the call: in its first 2-5 ms pythonfmu has not run any of the FMU's Python yet, and a
    Ctrl-C then is the host's to hold (controller/README.md; satfmu's master does). On a loaded machine
    that window can outlast the earliest delays: a run whose signal landed before the FMU's Python began
    (the FMU's guard was never imported) is the host's case, not the FMU's, and passes; one that
    landed after must have been held."""
    script = tmp_path / "instantiate_host.py"
    script.write_text(INSTANTIATE_HOST)
    rng = random.Random(fmi_version + 10)
    cmds = [[PY, str(script), str(fmus[fmi_version]), str(fmi_version), f"{rng.uniform(0.01, 0.08):.3f}"]
            for _ in range(10)]
    for cmd, proc in zip(cmds, _run_all(cmds, timeout=300)):
        assert proc.returncode == 0 and not _crashed(proc), (cmd[-1], proc.returncode, proc.stderr[-2000:])
        held = proc.stdout.startswith("interrupted ") or proc.stdout.startswith("failed before the FMU's Python began")
        assert held and proc.stdout.rstrip().endswith("done"), (cmd[-1], proc.stdout, proc.stderr[-2000:])


# ------------------------------------------------------------------------------------------------
# process exit of a native C host (libpython preloaded)
# ------------------------------------------------------------------------------------------------

@pytest.mark.skipif(not libpython().is_file(), reason="this Python has no shared libpython to preload")
def test_native_host_exits_cleanly_20_times(fmus, tmp_path):
    """tests/controller_fmu_native.c returns from main (exit() runs every exit handler, the C++
    static destructors and _dl_fini) after freeing the instance: 20 of 20 runs exit 0 without
    'corrupted' / 'double free' (before the guard: `free(): corrupted unsorted chunks`, SIGABRT, 6 of 6)."""
    cmd, env = native_host(fmus[2], tmp_path, 20, ["armA.q[4]", "ff.T[3]"])
    runs = _run_all([cmd] * 20, env=with_libpython(env), timeout=300)
    bad = [(p.returncode, p.stderr[-500:]) for p in runs if p.returncode != 0 or _crashed(p)]
    assert not bad, f"{len(bad)} of 20 native runs failed: {bad[:3]}"
    assert len({p.stdout for p in runs}) == 1 and len(runs[0].stdout.split()) == 2


@pytest.mark.skipif(not libpython().is_file(), reason="this Python has no shared libpython to preload")
def test_ctrl_c_stops_a_native_host(fmus, tmp_path):
    """Ctrl-C stops a native host as it would without the FMU (killed by SIGINT, no core): pythonfmu's
    Py_Initialize had replaced the default action by Python's handler, which nothing runs there; the
    FMU restores it at the first line of its slave module. (A Ctrl-C in the tens of milliseconds
    between pythonfmu's Py_Initialize and that line is lost: the signal is sent once the FMU's
    modules are loading - numpy mapped into the process - when a CI run of four at a fixed 1.5 s
    had hit that window.)"""
    cmd, env = native_host(fmus[2], tmp_path, 10000000, ["armA.q[4]", "ff.T[3]"])
    native_ctrl_c(cmd, with_libpython(env))


def native_ctrl_c(cmd, env) -> None:
    cmd = list(cmd)
    cmd[4] = "10000000"
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + 60
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            if "_multiarray_umath" in maps.read_text():
                break
        except OSError:
            pass
        time.sleep(0.01)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError("the native host did not stop within 30 s of a SIGINT") from None
    assert proc.returncode == -signal.SIGINT and "core" not in err, (proc.returncode, err[-1000:])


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


def _interrupt(cmd, delay, tmp: Path, after_start: bool):
    """Run ``cmd`` (its temporary files in ``tmp``), send SIGINT ``delay`` s after it started - or,
    with ``after_start``, after the master has extracted the FMUs (its folder appears in ``tmp``).
    Returns (status, stderr, late): ``late`` when the run had already written its results
    (unbuffered stdout, timed as it arrives) when the signal was sent."""
    tmp.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1", "TMPDIR": str(tmp)})
    written = []

    def read():
        for line in proc.stdout:
            if line.startswith("written:"):
                written.append(time.monotonic())
    reader = threading.Thread(target=read)
    reader.start()
    if after_start:
        while not any(tmp.glob("satfmu_master_*")) and proc.poll() is None:
            time.sleep(0.002)
    time.sleep(delay)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read()
    proc.wait(timeout=120)
    reader.join()
    return proc.returncode, err, bool(written) and written[0] < sent


def test_ctrl_c_during_satfmu_run_exits_130_with_one_line(package, tmp_path):
    """SIGINT at random times while `satfmu run` works: 20 of 20 exit with status 130, print one line
    (`satfmu[ run]: interrupted`) and dump no core. Half of the signals come at a random time of the
    whole process (imports mostly), half at a random time after the master has extracted the FMUs
    (instantiation, initialisation, the co-simulation loop). A signal that comes only after the run
    had written its results (seen on its unbuffered stdout) is sent again earlier."""
    calibration = _run_all([_run_cmd(package, tmp_path, f"cal{k}", 20) for k in range(PARALLEL)], timeout=300)
    assert all(p.returncode == 0 for p in calibration), [p.stderr[-1000:] for p in calibration]
    t0 = time.perf_counter()
    proc = subprocess.run(_run_cmd(package, tmp_path, "cal", 20), capture_output=True, text=True, timeout=300)
    total = time.perf_counter() - t0
    wall = float(proc.stdout.split(" s wall")[0].rsplit(" in ", 1)[1])     # the co-simulation's own time
    rng = random.Random(20)
    plan = [(rng.uniform(0.0, 0.9 * wall), True) if k % 2 == 0 else (rng.uniform(0.05, total - 0.3), False)
            for k in range(20)]
    cmds = [_run_cmd(package, tmp_path, f"i{k}", 20, fmi=2 + (k // 2) % 2) for k in range(20)]

    def attempt(k):
        delay, after_start = plan[k]
        for n in range(5):
            code, err, late = _interrupt(cmds[k], delay, tmp_path / f"tmp{k}_{n}", after_start)
            if not late:
                return delay, after_start, code, err
            delay *= 0.7
        raise AssertionError(f"{cmds[k]}: the run always ended before the signal")

    with ThreadPoolExecutor(PARALLEL) as pool:
        results = list(pool.map(attempt, range(20)))
    for delay, after_start, code, err in results:
        lines = [line for line in err.splitlines() if line.strip()]
        assert code == 130 and len(lines) == 1, (delay, after_start, code, err[-2000:])
        assert lines[0] in ("satfmu: interrupted", "satfmu run: interrupted") and "core" not in err
        if after_start:
            assert lines[0] == "satfmu run: interrupted"


# ------------------------------------------------------------------------------------------------
# libcosim (libcosimpy): a KeyboardInterrupt inside doStep, Ctrl-C at random times, process exit
# ------------------------------------------------------------------------------------------------

LIBCOSIM_HOST = r'''
import os, signal, sys, threading, time
from satfmu.ssp.libcosim import LibcosimError, run_libcosim

ssp, mode, delay = sys.argv[1], sys.argv[2], float(sys.argv[3])
record = ["controller.thruster.F[1]"]
if mode == "fault":          # libcosim steps the FMU in its own worker thread
    run_libcosim(ssp, "ffpd.ssd", stop=0.5, record=record)
    for name, module in list(sys.modules.items()):
        if name.startswith("satfmu_base_controller") and name.endswith("controller_fmu.runtime"):
            def fail(self, t, h):
                raise KeyboardInterrupt("injected")
            module.ControllerInstance.do_step = fail
    try:
        run_libcosim(ssp, "ffpd.ssd", stop=0.5, record=record)
        print("no error")
    except (LibcosimError, KeyboardInterrupt) as exc:
        print(f"stopped: {type(exc).__name__}", flush=True)
    try:
        time.sleep(0.3)
    except KeyboardInterrupt:
        pass
else:
    threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()
    try:
        for k in range(50):
            run_libcosim(ssp, "ffpd.ssd", stop=5.0, record=record)
        print("not interrupted")
    except KeyboardInterrupt:
        print("interrupted", flush=True)
    except LibcosimError as exc:      # Ctrl-C while libcosim was loading, before any FMU Python ran
        print(f"not loaded: {exc}", flush=True)
print("done", flush=True)
'''


def test_libcosim_host_survives_exceptions_and_ctrl_c(package, tmp_path):
    """libcosim (FMI Library, its own threads) runs the FMI 2 Python-controller variant: a
    KeyboardInterrupt raised in doStep stops the run without a crash; Ctrl-C at random times (8 runs)
    reaches the host as a KeyboardInterrupt (or is lost by libcosimpy, as without Python FMUs), or,
    when it arrived while libcosim was loading the system in C, fails the FMU's instantiation (the signal surfaces in the first Python code the FMU
    runs, pythonfmu's import of the slave module, before the FMU can hold it); every process exits 0."""
    pytest.importorskip("libcosimpy")
    script = tmp_path / "libcosim_host.py"
    script.write_text(LIBCOSIM_HOST)
    rng = random.Random(3)
    cmds = [[PY, str(script), str(package), "fault", "0"]]
    cmds += [[PY, str(script), str(package), "sigint", f"{rng.uniform(0.0, 0.8):.3f}"] for _ in range(8)]
    results = _run_all(cmds, timeout=300)
    for cmd, proc in zip(cmds, results):
        assert proc.returncode == 0 and not _crashed(proc), (cmd[-2:], proc.returncode, proc.stderr[-2000:])
        assert proc.stdout.rstrip().endswith("done"), (cmd[-2:], proc.stdout, proc.stderr[-2000:])
    assert "stopped: " in results[0].stdout
    # libcosimpy itself loses an interrupt now and then (2 of 60 with the native controller FMU, no
    # Python FMU in the process; or the host is in a finalizer, CosimExecution.__del__): allowed
    outcomes = [[line for line in p.stdout.splitlines()
                 if line.startswith(("interrupted", "not interrupted", "not loaded: "))][0] for p in results[1:]]
    assert all(o in ("interrupted", "not interrupted") or o.startswith("not loaded: ") and "findClass" in o
               for o in outcomes), outcomes
    assert outcomes.count("interrupted") >= 4, outcomes
