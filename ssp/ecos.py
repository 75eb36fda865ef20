"""Run one FMU, or a variant of an SSP package, in Ecos (Ecos-platform, PyPI package ``ecospy``).

Ecos is a second third-party importer beside libcosim (:mod:`.libcosim`), independent of it and of
satfmu: a C++ engine with its own SSD/SSV parser (pugixml), its own FMI layer on fmi4c (FMI 1, 2
and 3 Co-Simulation) and a fixed-step algorithm that is a Jacobi scheme (every instance steps from
the values exchanged after the previous step; the instances step in parallel threads).
:func:`run_ecos` hands the package to Ecos's own SSP loader, which reads the .ssd and the .ssv
files itself; :func:`run_ecos_fmu` runs one FMU through Ecos's simulation-structure API. Both
step with a fixed step and return a :class:`~.results.Result`.

What Ecos 0.7.2 does with a package, and what this runner does about it:

* It reads only ``SystemStructure.ssd`` at the root of the package. For any other variant the
  runner copies that variant's .ssd, unchanged, over ``SystemStructure.ssd`` in an extracted copy of
  the package. (The runner always hands Ecos an extracted folder: given an archive, Ecos unzips it
  into ``$TMPDIR/ecos_ssp_*`` and leaves that folder behind.)
* It files the components' parameter bindings under the ``name`` of their ``ssv:ParameterSet`` and
  applies exactly one such named set when it initialises (``init(start, parameter_set)``): sets of
  any other name are dropped without a word. Every set of our package carries the one name
  ``Transposition`` (ssp/author.py ``PARAMETER_SET``), so Ecos applies the plant's and the
  controller's values together. For a package whose components' sets have several names, the runner
  asks by default for the one bound to the controller (the one that selects the case) and says in
  ``info["parameter_sets_not_applied"]`` which it could not apply; ``parameter_set=`` chooses
  another. A name that no binding of the variant carries is an error here (Ecos would quietly apply
  nothing).
* It ignores the status of every FMI call (a failing ``fmi2DoStep`` does not stop it) and writes
  FMU log messages to its debug log on standard output only. The runner captures that log (file
  descriptor 1) while Ecos runs and raises :class:`EcosError` at the first FMU message of status
  Error or Fatal, naming the step it came from; Ecos's own warnings (e.g. an .ssv parameter that
  names no variable of the FMU) are returned in ``info["ecos_warnings"]``, anything else it printed
  in ``info["ecos_output"]``.
* Its clock starts at 0 whatever start time it is given, so only start time 0 is supported.
* A C++ exception inside a step aborts the process (Ecos's C API does not catch it there): run it
  in a subprocess where that matters, as the tests do.
* It matches XML element names with their prefixes (``ssd:``, ``ssc:``, ``ssv:``), which is how our
  files are written; it does not read units, the ``type``/``implementation`` attributes of a
  component or the OSP step annotation (the step is given here), nor system-level bindings.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import math
import os
import re
import shutil
import sys
import tempfile
import time as _time
import zipfile
from pathlib import Path

import numpy as np

from ..errors import FMUError
from .cases import CONTROLLER
from .fmi import VariableValueError, convert, fmi_major
from .reader import DEFAULT_VARIANT, read_for_run
from .results import Result


class EcosError(FMUError):
    """Ecos is missing, could not load or run the model, or an FMU reported an error in Ecos."""


def _ecospy():
    """The ecospy module, imported on first use; a clear EcosError if it is missing or cannot load."""
    try:
        import ecospy
    except ImportError as exc:
        raise EcosError(f"Ecos is not installed ({exc}): pip install 'ecospy>=0.7', or the project's "
                        f"test extra: pip install -e '.[test]'") from None
    except OSError as exc:          # the wheel's libecosc.so is there but one of its libraries is not
        hint = " (it needs Intel TBB's runtime: apt-get install libtbb12)" if "tbb" in str(exc) else ""
        raise EcosError(f"ecospy is installed but its native library does not load: {exc}{hint}") from None
    return ecospy


def ecos_version() -> str:
    """The version of the Ecos library ecospy loads, e.g. ``v0.7.2``."""
    return repr(_ecospy().EcosLib.version())


# --------------------------------------------------------------------------
# Ecos's log: FMU errors and Ecos's warnings
# --------------------------------------------------------------------------

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_LOG_LINE = re.compile(r"\[ecos\] \[(?P<level>\w+)\] (?P<text>.*)")
#: an FMU's log message as Ecos forwards it: "[instance] <status> message" (FMI 2: fmi2Error, FMI 3: Error)
_FMU_MESSAGE = re.compile(r"\[(?P<instance>[^\]]*)\] (?P<status>(?:fmi[123])?(?:Error|Fatal|Warning)) "
                          r"(?P<message>.*)")


class _EcosLog:
    """Ecos's standard output (its log, and fmi4c's prints) redirected to a file while Ecos runs."""

    def __init__(self, names: dict[str, str]):
        self.names = names            # Ecos's instance label -> component name
        self.warnings: list[str] = []
        self.other: list[str] = []    # what else was printed (fmi4c's "Loading FMI version 3..."), once each
        self._read = None

    @contextlib.contextmanager
    def captured(self):
        ecospy = _ecospy()
        sys.stdout.flush()
        fd, path = tempfile.mkstemp(prefix="satfmu_ecos_log_")
        os.close(fd)
        # Ecos writes through its own descriptor (append mode), we read through another: no shared offset
        write_fd = os.open(path, os.O_WRONLY | os.O_APPEND)
        self._read = open(path, "rb")
        saved = os.dup(1)
        os.dup2(write_fd, 1)
        os.close(write_fd)
        ecospy.EcosLib.set_log_level("debug")      # FMU messages come at debug level only
        try:
            yield self
        finally:
            ecospy.EcosLib.set_log_level("info")   # Ecos's default
            _libc().fflush(None)                   # fmi4c's printf output, buffered by C stdio
            os.dup2(saved, 1)
            os.close(saved)
            self._read.close()
            os.unlink(path)

    def check(self, when: str) -> None:
        """Read what Ecos logged since the last check; raise at an FMU error, keep Ecos's warnings."""
        _libc().fflush(None)
        text = self._read.read().decode(errors="replace")
        for raw in text.splitlines():
            m = _LOG_LINE.search(_ANSI.sub("", raw))
            if m is None:
                if raw.strip() and raw.strip() not in self.other and len(self.other) < 50:
                    self.other.append(raw.strip())
                continue
            level, line = m["level"], m["text"].strip()
            fmu = _FMU_MESSAGE.match(line)
            if fmu is not None:
                name, status, message = self._component(fmu["instance"]), fmu["status"], fmu["message"].strip()
                if not status.endswith("Warning"):
                    raise EcosError(f"{name} reported {status} {when}: {message}")
                self.warnings.append(f"{name}: {status} {when}: {message}")
            elif level in ("warning", "error", "critical"):
                self.warnings.append(line)

    def _component(self, instance: str) -> str:
        """Ecos labels FMI 2 messages with the FMU's path, FMI 3 ones with the instance name."""
        if instance in self.names.values():
            return instance
        for label, name in self.names.items():
            if instance == label or instance.endswith("/" + label):
                return name
        return instance


def _logged(log: _EcosLog) -> str:
    return "".join(f"\n  Ecos: {w}" for w in log.warnings)


@functools.lru_cache(maxsize=None)
def _libc():
    return ctypes.CDLL(None)


# --------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------

def _steps(start: float, stop: float, step: float) -> int:
    if start != 0.0:
        raise EcosError(f"start time {start} s: Ecos starts its clock at 0 whatever start time it is given")
    if not step > 0:
        raise EcosError(f"step {step!r} s must be positive")
    n = round((stop - start) / step)
    if n < 1 or abs(n * step - (stop - start)) > 1e-9 * max(1.0, abs(stop)):
        raise EcosError(f"stop time {stop} s is not a whole number of steps of {step} s after {start} s")
    return n


def _simulate(sim, log: _EcosLog, parameter_set: str | None, ids: list[str], n: int,
              step: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Initialise ``sim`` (applying ``parameter_set``), read ``ids`` after initialisation and after
    each of ``n`` steps, terminate."""
    run0 = _time.perf_counter()
    if not sim.init(0.0, parameter_set):
        raise EcosError(f"Ecos could not initialise the simulation: {_ecospy().EcosLib.get_last_error()}")
    log.check("during initialisation")
    try:
        rows = [[sim.get_real(i) for i in ids]]
    except Exception as exc:                       # ecospy raises a bare Exception with Ecos's message
        raise EcosError(f"cannot record: {exc}") from None
    times = [sim.get_time()]
    first = 0.0
    for k in range(n):
        t = sim.get_time()
        sim.step(1)
        log.check(f"in the step from t = {t!r} s (step {k + 1} of {n}, h = {step!r} s)")
        rows.append([sim.get_real(i) for i in ids])
        times.append(sim.get_time())
        if k == 0:
            first = _time.perf_counter() - run0
    sim.terminate()
    log.check("at termination")
    wall = _time.perf_counter() - run0
    data = np.array(rows, dtype=float).reshape(len(rows), len(ids))
    # the first step includes Ecos's initialisation (and the FMUs')
    timing = {"wall_time_s": wall, "first_step_time_s": first, "loop_time_s": wall - first,
              "loop_steps": max(n - 1, 0)}
    return np.array(times, dtype=float), data, timing


def _load_and_simulate(load, what: str, log, parameter_set, ids, n: int, step: float):
    """Ecos's simulation from ``load()`` -> (simulation, the release of what it was built from or None),
    timed; a failure raises EcosError naming ``what`` with Ecos's log. Then :func:`_simulate`, and the
    simulation freed: (times, data, timing, load time in s)."""
    load0 = _time.perf_counter()
    try:
        sim, release = load()
    except Exception as exc:
        log.check("while loading")
        raise EcosError(f"Ecos could not load {what}: {exc}{_logged(log)}") from None
    load_s = _time.perf_counter() - load0
    try:
        log.check("while loading")
        times, data, timing = _simulate(sim, log, parameter_set, ids, n, step)
    finally:
        sim.free()
        if release is not None:
            release()
    return times, data, timing, load_s


def run_ecos_fmu(fmu: str | Path, record: list[str], step: float, stop: float, start: dict | None = None,
                 instance: str = "model", start_time: float = 0.0) -> Result:
    """Run one Co-Simulation FMU alone in Ecos with fixed step ``step`` up to ``stop``. ``start``:
    values (float, int or bool by variable name) Ecos applies as a parameter set in initialisation
    mode, e.g. constant inputs; ``record``: the Real variables read after initialisation and after
    every step (columns named as given)."""
    ecospy = _ecospy()
    n = _steps(start_time, stop, step)
    fmu = Path(fmu).resolve()
    if fmu.is_file() and not zipfile.is_zipfile(fmu):   # Ecos's loader crashes the process on such a file
        raise EcosError(f"{fmu}: not an FMU (not a zip archive)")
    typed = _typed_start(fmu, start or {})
    log = _EcosLog({str(fmu): instance})
    with log.captured():
        def load():
            structure = ecospy.EcosSimulationStructure()
            structure.add_model(instance, str(fmu))
            if start:
                # Ecos's parameter sets name variables "instance::variable" (a plain name is dropped silently)
                structure.add_parameter_set("start", {f"{instance}::{k}": v for k, v in typed.items()})
            return ecospy.EcosSimulation(step_size=float(step), structure=structure), structure.free

        times, data, timing, load_s = _load_and_simulate(load, fmu.name, log, "start" if start else None,
                                                         [f"{instance}::{name}" for name in record], n, step)
    unknown = [w for w in log.warnings if w.startswith("No variable named")]
    if unknown:
        raise EcosError(f"{fmu.name}: start values Ecos could not apply: {'; '.join(unknown)}")
    info = {"master": "Ecos fixed-step", "step_s": float(step), "load_time_s": load_s, **timing,
            "fmu": fmu.name, "completed": bool(math.isclose(times[-1], stop)), "ecos_warnings": log.warnings,
            "ecos_output": log.other}
    return Result(times, list(record), data, info)


def _typed_start(fmu: Path, start: dict) -> dict:
    """Start values as ecospy's parameter set takes them: each converted to its variable's type (bool, int,
    float or str, :func:`.fmi.convert`), which selects the FMI setter Ecos calls."""
    if not start:
        return {}
    from fmpy import read_model_description

    variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    typed = {}
    for name, value in start.items():
        var = variables.get(name)
        if var is None:
            raise EcosError(f"{fmu.name}: no variable {name!r} to give a start value")
        try:
            typed[name] = convert(var, value, name)
        except VariableValueError as exc:
            raise EcosError(f"{fmu.name}: {exc}") from None
    return typed


def _binding_sets(ssd: Path, root: Path) -> dict[str, list[str]]:
    """The parameter sets Ecos files the SSD's component bindings under: {set name: [components]}.
    (Ecos names a set by the ``name`` attribute of its ``ssv:ParameterSet``, in an .ssv file or inline.)"""
    from lxml import etree

    from .schema import NS

    ssd_ns, ssv_ns = NS["ssd"], NS["ssv"]
    sets: dict[str, list[str]] = {}
    tree = etree.parse(str(ssd))
    for comp in tree.iterfind(f".//{{{ssd_ns}}}Elements/{{{ssd_ns}}}Component"):
        for binding in comp.iterfind(f"{{{ssd_ns}}}ParameterBindings/{{{ssd_ns}}}ParameterBinding"):
            inline = binding.find(f"{{{ssd_ns}}}ParameterValues/{{{ssv_ns}}}ParameterSet")
            pset = inline if inline is not None else etree.parse(str(root / binding.get("source", ""))).getroot()
            sets.setdefault(pset.get("name", ""), []).append(comp.get("name"))
    return sets


def run_ecos(ssp: str | Path, variant: str = DEFAULT_VARIANT, step: float | None = None,
             stop: float | None = None, record: list[str] | None = None,
             parameter_set: str | None = None) -> Result:
    """Run ``variant`` of the package ``ssp`` (an .ssp archive or its extracted folder) in Ecos's own
    SSP loader; record ``record`` (``component.variable`` Real variables, default: every Real output
    connector of the SSD) after initialisation and after every step. ``parameter_set``: the one
    named parameter set Ecos applies (default: the one bound to the controller; see the module
    docstring). ``info``: the set applied and the ones not applied, Ecos's warnings, times."""
    ecospy = _ecospy()
    ssp = Path(ssp)
    desc, step, stop = read_for_run(ssp, variant, step, stop, EcosError)
    n = _steps(desc.start_time, stop, step)
    if record is None:
        record = [f"{c.name}.{con.name}" for c in desc.components for con in c.connectors.values()
                  if con.kind == "output" and con.type in (None, "Real")]
    ids = []
    for name in record:
        split = desc.split_name(name)
        if split is None:
            raise EcosError(f"cannot record {name!r}: no component of that name")
        ids.append("::".join(split))

    tmp = Path(tempfile.mkdtemp(prefix="satfmu_ecos_"))
    try:
        root = tmp / "package"
        if ssp.is_dir():
            shutil.copytree(ssp, root)
        else:
            with zipfile.ZipFile(ssp) as zf:
                zf.extractall(root)
        if variant != DEFAULT_VARIANT:
            # Ecos reads SystemStructure.ssd only: the variant, byte for byte, under that name
            shutil.copyfile(root / variant, root / DEFAULT_VARIANT)
        sets = _binding_sets(root / DEFAULT_VARIANT, root)
        if parameter_set is None:
            owned = [s for s, comps in sets.items() if CONTROLLER in comps]
            parameter_set = owned[0] if owned else next(iter(sets), None)
        elif parameter_set not in sets:
            raise EcosError(f"{variant}: no component binding carries a parameter set named {parameter_set!r} "
                            f"(sets: {', '.join(sets) or 'none'})")
        labels = {c.source: c.name for c in desc.components}
        log = _EcosLog(labels)
        with log.captured():
            times, data, timing, load_s = _load_and_simulate(
                lambda: (ecospy.EcosSimulation(step_size=float(step), ssp_path=str(root)), None), variant, log,
                parameter_set, ids, n, step)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    fmi = {_fmi_major(c.path) for c in desc.components}
    info = {"master": "Ecos fixed-step", "step_s": step, "load_time_s": load_s, **timing, "variant": variant,
            "fmi_version": fmi.pop() if len(fmi) == 1 else sorted(fmi),
            "completed": bool(math.isclose(times[-1], stop)), "parameter_set": parameter_set,
            "parameter_sets_not_applied": [s for s in sets if s != parameter_set], "ecos_warnings": log.warnings,
            "ecos_output": log.other}
    return Result(times, list(record), data, info)


def _fmi_major(fmu: Path) -> int:
    from fmpy import read_model_description

    return fmi_major(read_model_description(str(fmu)))
