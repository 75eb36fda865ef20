"""Issue 13 ("Hardening"), rows 9, 10 and 15, on the FMUs through fmpy's low-level FMU2Slave / FMU3Slave:

* row 9: a controller FMU's doStep whose communication point is not the FMU's time (backwards, a gap),
  a doStep after terminate, and an input (1e308) that makes an output overflow are FMI errors with a
  message (the variable's name for the output); the overflowing step's outputs are not handed out;
* row 10: instantiate / free cycles of every controller FMU leave no native memory behind (RSS in a
  fresh process, after a warm-up; pythonfmu 0.7.0's own residue for the FMI 2 one is bounded apart);
* row 15: a serialized FMU state with a valid header and a damaged payload is refused (plant and
  native controller: the generic layer's checksum; pythonfmu controllers: the SHA-256 of runtime.py).

Every FMU kind: native FMI 2 / 3 (BaseControllerC), pythonfmu FMI 2 / 3 (BaseController), and for
row 15 the plant (CombinedSystem). Subprocesses run with TMPDIR set to an empty folder that stays empty.
"""
from __future__ import annotations

import math
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

from plant_fmu_harness import FMICallException, Plant

ERROR = 3  # fmi2Error == fmi3Error; pythonfmu turns the FMU's exception into Fatal (4)
H = 0.01
KINDS = ["native2", "native3", "python2", "python3"]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """{kind: path} of the four controller FMUs and the two plant FMUs, built once for this module."""
    from satfmu.fmu_src.controller_c_fmu.build import build as build_native
    from satfmu.fmu_src.controller_fmu.build import FMU_NAMES as PY_NAMES
    from satfmu.fmu_src.controller_fmu.build import build as build_python
    from satfmu.fmu_src.plant_fmu.build import FMU_NAMES as PLANT_NAMES
    from satfmu.fmu_src.plant_fmu.build import build as build_plant

    out = tmp_path_factory.mktemp("build")
    native = {v: path for v, (path, _) in zip((2, 3), build_native(out))}
    build_python(out)
    build_plant(out)
    return {"native2": native[2], "native3": native[3],
            "python2": out / "fmus" / PY_NAMES[2], "python3": out / "fmus" / PY_NAMES[3],
            "plant2": out / "fmus" / PLANT_NAMES[2], "plant3": out / "fmus" / PLANT_NAMES[3]}


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory):
    """{kind: folder} of every FMU extracted once here (the harness would extract into TMPDIR and
    leave the folders behind)."""
    from fmpy import extract

    root = tmp_path_factory.mktemp("unzipped")
    return {kind: Path(extract(str(path), unzipdir=str(root / kind))) for kind, path in fmus.items()}


class Controller(Plant):
    """The plant harness on a controller FMU, with logging on (pythonfmu 0.7.0 forwards messages
    only then)."""

    def __init__(self, fmu, **kw):
        super().__init__(fmu, name="controller", **kw)

    @property
    def messages(self) -> str:
        return "\n".join(m for _, m in self.log)


def _logging_on(monkeypatch):
    """fmpy's instantiate with loggingOn=True for both FMI versions (pythonfmu's FMI 2 logs only then)."""
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    for cls in (FMU2Slave, FMU3Slave):
        original = cls.instantiate

        def instantiate(self, *args, _original=original, **kwargs):
            kwargs.setdefault("loggingOn", True)
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(cls, "instantiate", instantiate)


def fails(call) -> None:
    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status >= ERROR


@pytest.fixture
def controller(unzipped, monkeypatch):
    _logging_on(monkeypatch)
    made = []

    def make(kind, **kw):
        c = Controller(unzipped[kind], **kw)
        made.append(c)
        return c
    yield make
    for c in made:
        c.free()


# --------------------------------------------------------------------------------------------
# row 9: time continuity, doStep after terminate, non-finite outputs
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_step_back_in_time_or_with_a_gap_is_an_error(controller, kind):
    c = controller(kind)
    c.step(H)
    c.step(H)
    for t in (0.0, 0.01, 0.5):                    # back to the start, one step back, ahead with a gap
        fails(lambda: c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H))
        assert "does not match the FMU's time 0.02" in c.messages
        c.log.clear()
    c.step(H, t=0.02)                             # the instance goes on from its own time
    c.step(H, t=0.03 + 1e-12)                     # within the tolerance


@pytest.mark.parametrize("kind", ["native2", "native3", "python2"])
def test_step_from_a_start_time_must_start_there(controller, kind):
    """(pythonfmu3 0.3.4 does not pass fmi3EnterInitializationMode's startTime on to the slave: the
    pythonfmu FMI 3 FMU takes its first doStep's communication point as its time.)"""
    c = controller(kind, start_time=2.0)
    fails(lambda: c.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H))
    assert "does not match the FMU's time 2" in c.messages
    c.step(H, t=2.0)


@pytest.mark.parametrize("kind", KINDS)
def test_step_after_terminate_is_an_error_naming_the_state(controller, kind):
    c = controller(kind)
    c.step(H)
    c.fmu.terminate()
    fails(lambda: c.step(H))
    assert "Terminated" in c.messages


@pytest.mark.parametrize("kind", KINDS)
def test_input_that_makes_an_output_overflow_fails_the_step(controller, kind):
    c = controller(kind)
    outputs = [v.name for v in c.md.modelVariables if v.causality == "output"]
    c.step(H)
    c.set({"base.r[1]": 1e308})                  # finite, so accepted as an input
    fails(lambda: c.step(H))
    assert 'thruster.F[4]' in c.messages and "is not a finite number" in c.messages, c.messages
    c.log.clear()
    fails(lambda: c.get(outputs))                 # the failed step's outputs are not handed out
    assert "is not a finite number" in c.messages
    c.set({"base.r[1]": 0.0})                     # the step is done again from the same time
    c.step(H, t=H)
    assert all(math.isfinite(x) for x in c.get(outputs))


@pytest.mark.parametrize("kind", KINDS)
def test_overflowing_outputs_during_initialisation_are_not_handed_out(controller, kind):
    c = controller(kind, initialize=False)
    if c.fmi3:
        c.fmu.enterInitializationMode(startTime=0.0)
    else:
        c.fmu.enterInitializationMode()
    c.set({"base.r[1]": 1e308})
    fails(lambda: c.get(["thruster.F[4]"]))
    assert "is not a finite number" in c.messages


# --------------------------------------------------------------------------------------------
# row 10: native memory per instance cycle
# --------------------------------------------------------------------------------------------

#: run in a fresh process: RSS (after gc and malloc_trim) before and after n instantiate / free cycles on
#: one loaded binary (fmpy's FMU object is made once: its own ctypes objects would be measured otherwise),
#: after `warm` cycles; the first init_warm / init_n cycles of each loop also initialise, step and terminate
#: (the native plan, the pythonfmu controller); prints the growth per cycle (bytes), the BaseController classes alive and the
#: length of sys.path
CYCLES = r'''
import ctypes, gc, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
path, warm, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
init_warm, init_n = int(sys.argv[4]), int(sys.argv[5])
trim = ctypes.CDLL(None).malloc_trim

def rss():
    gc.collect(); trim(0)
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

md = read_model_description(path)
folder = extract(path)
fmi3 = md.fmiVersion.startswith("3")
fmu = (FMU3Slave if fmi3 else FMU2Slave)(guid=md.guid, unzipDirectory=folder, instanceName="c",
                                         modelIdentifier=md.coSimulation.modelIdentifier)

def cycle(init):
    if fmi3:
        fmu.instantiate(logMessage=lambda *a: None)
    else:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
    if init:
        fmu.enterInitializationMode(**({"startTime": 0.0} if fmi3 else {}))
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.01)
        fmu.terminate()
    (fmu.fmi3FreeInstance if fmi3 else fmu.fmi2FreeInstance)(fmu.component)

for k in range(warm):
    cycle(k < init_warm)
before = rss()
for k in range(n):
    cycle(k < init_n)
growth = (rss() - before) / n
classes = sum(1 for o in gc.get_objects() if isinstance(o, type) and o.__name__ == "BaseController")
print(f"{growth:.0f} {classes} {len(sys.path)}")
__import__("shutil").rmtree(folder, ignore_errors=True)
'''

#: bound of the growth per cycle (bytes). Today's pythonfmu FMI 2 FMU kept ~26 KB per cycle (its slave
#: module run again at every instantiation, each new class kept alive); after the fix what remains is
#: pythonfmu 0.7.0's own findClass residue, 12 objects per fmi2Instantiate that it never releases (the
#: list of the class's __mro__, 4 reprs and their 4 UTF-8 copies, the sys.path entry string, ~0.8 KB
#: by tracemalloc) plus allocator granularity, measured 1.1-1.6 KB. Everything else: 0-150 B measured.
BOUND = {"native2": 1024, "native3": 1024, "python2": 3072, "python3": 1024}


@pytest.mark.parametrize("kind", KINDS)
def test_instantiate_free_cycles_keep_no_memory(fmus, kind, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    # the native plan is allocated at initialisation: measured over 20 initialised cycles (~35 ms each, a
    # lost plan would be ~100 KB each); pythonfmu's per-instance objects over 400 plain ones
    # (RSS grows in pymalloc arenas of 256 KB: 1000 cycles keep that granularity at ~260 B per cycle)
    n, init_n = ("1000", "0") if kind.startswith("python") else ("400", "20")
    proc = subprocess.run([sys.executable, "-c", CYCLES, str(fmus[kind]), "60", n, "3", init_n],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    growth, classes, _ = (int(x) for x in proc.stdout.split())
    assert growth < BOUND[kind], f"{kind}: {growth} B per instantiate/free cycle"
    if kind.startswith("python"):
        assert classes == 1                       # one slave class, however many instances were made
    assert list(tmp.iterdir()) == []


@pytest.mark.parametrize("kind", ["python2", "python3"])
def test_pythonfmu_keeps_sys_path_and_its_module_intact(fmus, kind, tmp_path):
    """pythonfmu 0.7.0 / pythonfmu3 0.3.4 put the resources folder in front of sys.path at every
    instantiation, and pythonfmu 0.7.0 releases a borrowed reference to the slave module's dict: sys.path
    stays as long, and 300 cycles later the module is alive (without the compensation the host crashed
    after a few cycles once the class was no longer leaked)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    lengths = []
    for n in (10, 300):
        proc = subprocess.run([sys.executable, "-c", CYCLES, str(fmus[kind]), "1", str(n), "0", "0"],
                              capture_output=True, text=True, env=env, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        lengths.append(int(proc.stdout.split()[2]))
    assert lengths[0] == lengths[1]
    assert list(tmp.iterdir()) == []


# --------------------------------------------------------------------------------------------
# row 15: damaged serialized FMU states
# --------------------------------------------------------------------------------------------

def _damaged(blob: bytes, header: int, seed: int = 15) -> list[bytes]:
    """The blob with its payload (after `header` bytes) replaced by random bytes, and with one bit of
    its payload flipped (first byte, middle, last byte)."""
    rnd = random.Random(seed)
    out = [blob[:header] + bytes(rnd.getrandbits(8) for _ in range(len(blob) - header))]
    for i in (header, (header + len(blob)) // 2, len(blob) - 1):
        b = bytearray(blob)
        b[i] ^= 0x01
        out.append(bytes(b))
    return out


#: the header in front of the payload: the generic layer's StateHeader (magic, format, size, token,
#: checksum), and runtime.py's checksum line
NATIVE_HEADER = 32


@pytest.mark.parametrize("kind", ["plant2", "plant3", "native2", "native3"])
def test_native_state_with_a_damaged_payload_is_refused(controller, kind):
    p = controller(kind)
    p.step(H)
    state = p.get_state()
    blob = p.serialize(state)
    outputs = [v.name for v in p.md.modelVariables if v.causality == "output"][:5]
    for bad in _damaged(blob, NATIVE_HEADER):
        p.log.clear()
        fails(lambda: p.deserialize(bad))
        assert "the state is damaged and was refused" in p.messages or "deserialize FMU state" in p.messages
    # a damaged state that the model's own checks cannot tell from a good one: only the checksum
    b = bytearray(blob)
    b[-1] ^= 0x01
    p.log.clear()
    fails(lambda: p.deserialize(bytes(b)))
    assert "checksum" in p.messages and "the state is damaged and was refused" in p.messages
    restored = p.deserialize(blob)                # the intact bytes still work
    p.set_state(restored)
    p.step(H, t=H)
    assert all(math.isfinite(x) for x in p.get(outputs))
    p.free_state(restored)
    p.free_state(state)


@pytest.mark.parametrize("kind", ["python2", "python3"])
def test_pythonfmu_state_with_a_damaged_payload_is_refused(controller, kind):
    from satfmu.fmu_src.controller_fmu.runtime import STATE_MAGIC

    c = controller(kind)
    c.step(H)
    state = c.get_state()
    blob = c.serialize(state)
    assert blob.startswith(STATE_MAGIC)
    header = len(STATE_MAGIC) + 65
    # the payload is JSON: keep it JSON, change one number (what a checksum-less reader would accept)
    text = blob[header:].decode()
    i = text.index('"time": ') + len('"time": ')
    forged = blob[:header] + (text[:i] + "7" + text[i + 1:]).encode()
    for bad in _damaged(blob, header) + [forged, blob[header:]]:
        c.log.clear()
        fails(lambda: c.set_state(c.deserialize(bad)))
        assert "checksum" in c.messages, c.messages
    restored = c.deserialize(blob)
    c.set_state(restored)
    c.step(H, t=H)
