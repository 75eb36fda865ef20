"""Fixed-step co-simulation master on fmpy's low-level FMI 2 and FMI 3 Co-Simulation classes.

One communication step of length h from t_k to t_(k+1) = t_0 + (k + 1) h:

* **Jacobi**: every component gets its inputs from the outputs read at t_k, then every component
  steps from t_k, then every output is read at t_(k+1);
* **Gauss-Seidel**: components in order (the SSD's order; for the transposition study the
  controller first), each one sets its inputs from the latest values (so the plant sees the
  controller's fresh outputs), steps and is read before the next one.

Before the first step the master propagates outputs to inputs in initialisation mode and again
after it (two passes in component order), so both algorithms start from the same consistent
point at t_0. Row k of the result holds every Real output read at t_k.

The hot loop uses arrays built once: the output values of all components live in one float64
vector whose slices fmi2GetReal / fmi3GetFloat64 fill directly, input values are gathered from it
by index (or passed as a slice when they are contiguous). The loop itself runs in C
(``master_loop.c``, compiled on first use into the build folder's ``lib/``; its ctypes side is
:mod:`.master_loop`): one call per chunk of
steps calls the FMUs' set, doStep and get functions through their addresses and records the rows,
so a communication step costs the FMUs' time plus well under a microsecond; between chunks Python
updates the progress bar and sees Ctrl-C. ``loop="python"`` (or ``SATFMU_MASTER_LOOP=python``)
runs the same loop in Python through ctypes prototypes; both give the same result bit for bit.
A status above Warning or a non-finite output stops the run with a :class:`MasterError` that
names the component, the variable (when it is known), the time and the FMI status, and carries
the partial :class:`Result`.

Loading and instantiating the FMUs, their logs and the conversion of parameter values are
:mod:`.fmi`'s. It is one module of more than the project's ~450 lines because the master algorithm
is one state machine (instantiate or reset, parameters, initialisation, the loop in C or Python,
failures turned into messages with the partial result, the private temporary folders its
extractions live in) whose parts share the slots and the signal vector; split, each part would
reach into the others' private state.
"""
from __future__ import annotations

import ctypes
import difflib
import math
import os
import re
import shutil
import signal
import tempfile
import time as _time
import weakref
from ctypes import c_bool, c_double, c_uint32, c_void_p
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from ..errors import FMUError
from .fmi import FMULog, VariableValueError, accessor, convert, fmi_major, instantiate, interface_of, status_name
from .master_loop import (IN_CONTIGUOUS, IN_GATHER, IN_NONE, IN_TRANSFORM, KERNEL_KINDS, KernelFailure, KernelSlot,
                          fmi_function, kernel_library)
from .results import Result
from .system import SystemDescription

ALGORITHMS = ("jacobi", "gauss-seidel")
#: the hot loop: "c" (master_loop.c) or "python"
LOOPS = ("c", "python")
class MasterError(FMUError):
    """A co-simulation stopped: FMU error, non-finite value, or a system the master cannot run.

    Parameters
    ----------
    message : str
        The one-line message.
    component, variable : str or None
        The component and the variable concerned, when known.
    time : float or None
        The simulation time of the failure.
    status : str or None
        The FMI status the failing call returned (e.g. ``Error``).
    result : Result or None
        The partial result: the rows recorded up to the failure.
    """

    def __init__(self, message: str, *, component: str | None = None, variable: str | None = None,
                 time: float | None = None, status: str | None = None, result: Result | None = None):
        super().__init__(message)
        self.component = component
        self.variable = variable
        self.time = time
        self.status = status
        self.result = result


class MasterTimeout(MasterError):
    """A run took longer than the ``timeout`` it was given; ``.result`` holds the steps done.

    Parameters
    ----------
    message, component, variable, time, status, result
        As for :class:`MasterError`.
    """


class _Failure(Exception):
    """Raised inside the hot loop; turned into a MasterError with the partial result."""

    def __init__(self, slot: "_Slot", kind: str, call: str, status: int | None, t: float,
                 nonfinite: bool = False):
        self.slot, self.kind, self.call, self.status, self.t, self.nonfinite = slot, kind, call, status, t, nonfinite


def _call_text(s: "_Slot", kind: str, t: float, h: float, nonfinite: bool = False) -> str:
    """The failing call as the error message names it."""
    if kind == "set":
        name = "fmi2SetReal" if s.fmi == 2 else "fmi3SetFloat64"
        if nonfinite:
            return f"{name} (inputs after the connections' linear transformation)"
        return f"{name} of the inputs at t = {t:.6g} s"
    if kind == "get":
        return f"{'fmi2GetReal' if s.fmi == 2 else 'fmi3GetFloat64'} of the outputs at t = {t:.6g} s"
    text = f"fmi{s.fmi}DoStep(t = {t:.6g} s, h = {h:.6g} s)"
    return text + " asked to terminate the simulation" if kind == "terminate" else text


@dataclass
class _Slot:
    name: str
    path: Path
    md: Any
    fmi: int
    unzipdir: Path
    parameters: dict
    fmu: Any = None
    instance: int | None = None
    log: FMULog = field(default_factory=FMULog)
    variables: dict | None = None
    state: str = "none"    # none | instantiated | configured | initialising | stepping | terminated | failed
    # outputs: Real outputs, read into v[out0 : out0 + n_out]
    out_names: list = field(default_factory=list)
    out_vrs: list = field(default_factory=list)
    out0: int = 0
    # inputs: Real inputs fed by connections, value = factor * v[src] + offset
    in_names: list = field(default_factory=list)
    in_vrs: list = field(default_factory=list)
    in_src: list = field(default_factory=list)
    in_factor: list = field(default_factory=list)
    in_offset: list = field(default_factory=list)
    in_from: list = field(default_factory=list)      # "component.variable" of each source
    # filled by _bind()
    push: Callable = None
    step: Callable = None
    pull: Callable = None
    kernel: Any = None                  # the KernelSlot of master_loop.c
    calls_s: float = 0.0                # wall time inside set/get calls
    step_s: float = 0.0                 # wall time inside doStep

    @property
    def n_out(self) -> int:
        return len(self.out_vrs)

    def log_text(self, last: int = 5) -> str:
        """The FMU's last messages, warnings and errors only if there are any."""
        return self.log.text(last)


class Master:
    """Runs a :class:`SystemDescription` of Co-Simulation FMUs (FMI 2 or 3) with a fixed step.

    The FMUs are extracted and loaded once; instances are created by the first :meth:`run` and
    reset (``fmi2Reset``/``fmi3Reset``) before each further run, so one master serves many runs
    (uncertainty sweeps, Monte Carlo). Use it as a context manager or call :meth:`close`.

    Parameters
    ----------
    system : SystemDescription
        The system to run (Co-Simulation FMUs only).
    order : iterable of str or None
        The components in Gauss-Seidel order, each exactly once; None: the SSD's order.
    record : iterable of str or None
        The ``component.variable`` Real outputs to record; None records every one.
    debug_logging : bool
        Ask the FMUs for debug logging.
    loop : str or None
        ``"c"`` (the compiled hot loop) or ``"python"``; None: ``$SATFMU_MASTER_LOOP``, else ``"c"``.

    Raises
    ------
    MasterError
        An unknown loop, an order that does not list every component once, a Model Exchange
        component, an FMU that cannot be read, a connection to an unknown variable, or a recorded
        name that is not a Real output.
    """

    def __init__(self, system: SystemDescription, order: Iterable[str] | None = None,
                 record: Iterable[str] | None = None, debug_logging: bool = False, loop: str | None = None):
        from fmpy import extract, read_model_description

        self.system = system
        self.debug_logging = debug_logging
        loop = loop if loop is not None else os.environ.get("SATFMU_MASTER_LOOP", "c")
        if loop not in LOOPS:
            raise MasterError(f"unknown master loop {loop!r} (choose {' or '.join(LOOPS)}; "
                              f"SATFMU_MASTER_LOOP may set it)")
        self.loop = loop
        self._kernel = kernel_library() if loop == "c" else None
        names = [c.name for c in system.components]
        order = list(order) if order is not None else names
        if sorted(order) != sorted(names):
            raise MasterError(f"order {order} must list every component exactly once: {names}")
        self._tmp = private_tmp("master")
        self._slots: list[_Slot] = []
        self._finalizer = weakref.finalize(self, _cleanup, self._slots, str(self._tmp))
        by_name = {c.name: c for c in system.components}
        for name in order:
            comp = by_name[name]
            if comp.implementation == "ModelExchange":
                raise MasterError(f"component {name!r}: the SSD asks for the Model Exchange interface; "
                                  "this master runs Co-Simulation FMUs only")
            try:
                md = read_model_description(str(comp.path))
            except Exception as exc:
                raise MasterError(f"component {name!r}: cannot read {comp.path} ({exc})") from None
            try:
                interface_of(md, "CS", f"component {name!r}: {comp.path.name}")
            except FMUError as exc:
                raise MasterError(str(exc), component=name) from None
            fmi = fmi_major(md)
            unzipdir = self._tmp / f"{len(self._slots)}_{_safe(name)}"   # the index: names never collide
            extract(str(comp.path), unzipdir=str(unzipdir))
            self._slots.append(_Slot(name, comp.path, md, fmi, unzipdir, dict(comp.parameters)))
        self._layout(record)

    # -- layout of the signal vector ---------------------------------------------------------

    def _layout(self, record: Iterable[str] | None) -> None:
        real = {"Real", "Float64"}
        index: dict[str, int] = {}
        pos = 0
        for s in self._slots:
            s.out0 = pos
            for v in s.md.modelVariables:
                if v.causality == "output" and v.type in real and not v.dimensions:
                    s.out_names.append(v.name)
                    s.out_vrs.append(v.valueReference)
                    index[f"{s.name}.{v.name}"] = pos
                    pos += 1
        self._v = np.zeros(pos)
        self._names = [f"{s.name}.{n}" for s in self._slots for n in s.out_names]
        by_name = {s.name: s for s in self._slots}
        for con in self.system.connections:
            dst = by_name[con.end_component]
            var = _variable(dst, con.end_variable)
            if var is None:
                raise MasterError(f"connection {con.start} -> {con.end}: {con.end_component} has no variable "
                                  f"{con.end_variable!r}")
            src_var = _variable(by_name[con.start_component], con.start_variable)
            if src_var is None:
                raise MasterError(f"connection {con.start} -> {con.end}: {con.start_component} has no variable "
                                  f"{con.start_variable!r}")
            if var.type not in real or src_var.type not in real:
                raise MasterError(f"connection {con.start} -> {con.end}: only Real (Float64) connections are "
                                  f"supported, this one is {src_var.type} -> {var.type}")
            if con.start not in index:
                raise MasterError(f"connection {con.start} -> {con.end}: {con.start} is not an output")
            dst.in_names.append(con.end_variable)
            dst.in_vrs.append(var.valueReference)
            dst.in_src.append(index[con.start])
            dst.in_factor.append(con.factor)
            dst.in_offset.append(con.offset)
            dst.in_from.append(con.start)
        for s in self._slots:       # order inputs by source so that contiguous sources need no gather
            order = sorted(range(len(s.in_src)), key=lambda i: s.in_src[i])
            for attr in ("in_names", "in_vrs", "in_src", "in_factor", "in_offset", "in_from"):
                setattr(s, attr, [getattr(s, attr)[i] for i in order])
        if record is None:
            self._record = None
            self.columns = list(self._names)
        else:
            record = list(record)
            unknown = [r for r in record if r not in index]
            if unknown:
                raise MasterError(f"cannot record {unknown}: not Real outputs of the system")
            self._record = np.array([index[r] for r in record], dtype=np.intp)
            self.columns = record

    # -- instances ---------------------------------------------------------------------------

    def _instantiate(self, s: _Slot) -> None:
        with _HeldInterrupts():
            try:
                s.fmu = instantiate(s.md, s.unzipdir, "CS", s.name, s.log)
            except Exception as exc:
                _reraise_interrupt(s)
                raise MasterError(f"component {s.name!r}: instantiation of {s.path.name} failed ({exc}); "
                                  f"FMU log: {s.log_text() or 'empty'}", component=s.name) from None
        s.instance = s.fmu.component
        s.state = "instantiated"
        self._logging(s)
        self._bind(s)

    def _logging(self, s: _Slot) -> None:
        """Debug logging on request; otherwise only the FMU's warning/error categories, so that error
        messages reach the log (pythonfmu sends nothing with logging off) without debug chatter."""
        if self.debug_logging:
            return
        names = [c.name for c in s.md.logCategories]
        keep = [n for n in names if any(w in n.lower() for w in ("error", "warning", "discard", "fatal"))]
        try:
            s.fmu.setDebugLogging(bool(keep), keep)
        except Exception:
            pass

    def _bind(self, s: _Slot) -> None:
        """The three hot-loop closures of a component: push inputs, step, pull outputs."""
        v = self._v
        inst = s.instance
        n_out = s.n_out
        out_vr = (c_uint32 * max(n_out, 1))(*s.out_vrs)
        out_vr_addr = ctypes.addressof(out_vr)
        out_addr = v.ctypes.data + 8 * s.out0
        out_view = v[s.out0:s.out0 + n_out]
        out_zero = np.zeros(n_out)
        n_in = len(s.in_vrs)
        in_vr = (c_uint32 * max(n_in, 1))(*s.in_vrs)
        in_vr_addr = ctypes.addressof(in_vr)
        src = np.array(s.in_src, dtype=np.intp)
        fac = np.array(s.in_factor)
        off = np.array(s.in_offset)
        transform = bool(n_in) and not (np.all(fac == 1.0) and np.all(off == 0.0))
        contiguous = bool(n_in) and not transform and np.array_equal(src, np.arange(src[0], src[0] + n_in))
        buf = np.zeros(max(n_in, 1))
        buf_zero = np.zeros(n_in)
        buf_addr = v.ctypes.data + 8 * int(src[0]) if contiguous else buf.ctypes.data
        s._keep = (out_vr, in_vr, buf)
        clock = _time.perf_counter
        fmi = s.fmi

        if fmi == 2:
            set_ = fmi_function(s.fmu, "fmi2SetReal")
            get_ = fmi_function(s.fmu, "fmi2GetReal")
            step_ = fmi_function(s.fmu, "fmi2DoStep")

            def do_set():
                return set_(inst, in_vr_addr, n_in, buf_addr)

            def do_get():
                return get_(inst, out_vr_addr, n_out, out_addr)

            def step(t, h):
                t0 = clock()
                st = step_(inst, t, h, 1)
                s.step_s += clock() - t0
                if st > 1:
                    raise _Failure(s, "step", _call_text(s, "step", t, h), st, t)
        else:
            set_ = fmi_function(s.fmu, "fmi3SetFloat64")
            get_ = fmi_function(s.fmu, "fmi3GetFloat64")
            step_ = fmi_function(s.fmu, "fmi3DoStep")
            flags = (c_bool * 3)()
            last = c_double()
            s._keep += (flags, last)
            a_event, a_term, a_early = (ctypes.addressof(flags) + i for i in range(3))
            a_last = ctypes.addressof(last)

            def do_set():
                return set_(inst, in_vr_addr, n_in, buf_addr, n_in)

            def do_get():
                return get_(inst, out_vr_addr, n_out, out_addr, n_out)

            def step(t, h):
                t0 = clock()
                st = step_(inst, t, h, True, a_event, a_term, a_early, a_last)
                s.step_s += clock() - t0
                if st > 1:
                    raise _Failure(s, "step", _call_text(s, "step", t, h), st, t)
                if flags[1]:
                    raise _Failure(s, "step", _call_text(s, "terminate", t, h), st, t)

        def push(t):
            if not n_in:
                return
            if not contiguous:
                np.take(v, src, out=buf)
                if transform:
                    np.multiply(buf, fac, out=buf)
                    np.add(buf, off, out=buf)
                    if buf.dot(buf_zero) != 0.0:
                        raise _Failure(s, "set", _call_text(s, "set", t, 0.0, True), None, t, nonfinite=True)
            t0 = clock()
            st = do_set()
            s.calls_s += clock() - t0
            if st > 1:
                raise _Failure(s, "set", _call_text(s, "set", t, 0.0), st, t)

        def pull(t):
            if not n_out:
                return
            t0 = clock()
            st = do_get()
            s.calls_s += clock() - t0
            if st > 1:
                raise _Failure(s, "get", _call_text(s, "get", t, 0.0), st, t)
            if out_view.dot(out_zero) != 0.0:      # NaN or Inf anywhere gives NaN, finite values 0
                raise _Failure(s, "get", _call_text(s, "get", t, 0.0), st, t, nonfinite=True)

        s.push, s.step, s.pull = push, step, pull
        s.input_values = (lambda: v[src] if contiguous else buf[:n_in])
        # the same component for master_loop.c
        src64 = src.astype(np.int64)
        s._keep += (src64, fac, off)
        s.kernel = KernelSlot(
            fmi=fmi, in_mode=(IN_NONE if not n_in else IN_CONTIGUOUS if contiguous else
                              IN_TRANSFORM if transform else IN_GATHER),
            instance=inst, set_fn=ctypes.cast(set_, c_void_p).value, get_fn=ctypes.cast(get_, c_void_p).value,
            step_fn=ctypes.cast(step_, c_void_p).value, n_in=n_in, n_out=n_out, in_vr=in_vr_addr,
            in_src=src64.ctypes.data, in_fac=fac.ctypes.data, in_off=off.ctypes.data, in_buf=buf.ctypes.data,
            in_first=int(src[0]) if contiguous else 0, out_vr=out_vr_addr, out0=s.out0)

    def _set_parameters(self, s: _Slot, overrides: dict) -> dict:
        """Set the SSD's bindings of ``s`` and then this run's ``overrides``; returns the overrides as
        applied, ``{"component.variable": value converted to the variable's type}``."""
        applied = {}
        values = dict(s.parameters)
        values.update(overrides)
        for name, p in values.items():
            var = _variable(s, name)
            origin = p.origin or "override"
            if var is None:
                near = difflib.get_close_matches(name, list(s.variables), n=3, cutoff=0.6)
                hint = f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else ""
                raise MasterError(f"component {s.name!r} has no variable {name!r} (set by {origin}){hint}",
                                  component=s.name, variable=name)
            try:
                value = convert(var, p.value, f"{s.name}.{name}", origin)
            except VariableValueError as exc:
                raise MasterError(str(exc), component=s.name, variable=name) from None
            if name in overrides:
                applied[f"{s.name}.{name}"] = value
            try:
                accessor(s.fmu, s.fmi, var.type, "set")([var.valueReference], [value])
            except Exception as exc:
                raise MasterError(
                    f"{s.name}.{name} = {value!r} ({origin}) was rejected: {exc}; "
                    f"FMU log: {s.log_text() or 'empty'}", component=s.name, variable=name,
                    status=_status_of(exc, s.fmi)) from None
        return applied

    # -- running -----------------------------------------------------------------------------

    def run(self, stop_time: float | None = None, step: float | None = None, algorithm: str = "jacobi",
            start_time: float | None = None, parameters: dict | None = None, progress: bool | None = None,
            description: str = "co-simulation", timeout: float | None = None,
            on_start: Callable[[], None] | None = None) -> Result:
        """Run from ``start_time`` to ``stop_time`` (defaults: the SSD's default experiment) with step ``step``.

        ``parameters`` overrides values for this run: ``{"controller.model.uncertainty": 0.05}``.
        ``timeout``: wall-clock seconds after which the run stops (checked between chunks of about a
        hundredth of the run) with a :class:`MasterTimeout`. ``on_start``: called once the FMUs are
        initialised, just before the first step.
        Returns the :class:`Result`; raises :class:`MasterError` (with ``.result``) if the run stops early.
        """
        wall0 = _time.perf_counter()
        if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
            raise MasterError(f"timeout = {timeout!r}: must be a number of seconds > 0")
        self._deadline = None if timeout is None else wall0 + float(timeout)
        self._timeout = timeout
        if algorithm not in ALGORITHMS:
            raise MasterError(f"unknown master algorithm {algorithm!r} (choose {' or '.join(ALGORITHMS)})")
        t0 = self.system.start_time if start_time is None else float(start_time)
        tend = self.system.stop_time if stop_time is None else float(stop_time)
        h = self.system.step_size if step is None else float(step)
        if tend is None:
            raise MasterError("no stop time: the SSD has no default experiment stop time; give one")
        if h is None:
            raise MasterError("no communication step: the SSD names none; give one")
        if not (math.isfinite(h) and h > 0):
            raise MasterError(f"communication step must be finite and > 0, got {h!r}")
        if not (math.isfinite(tend) and tend > t0):
            raise MasterError(f"stop time must be finite and after the start time {t0!r}, got {tend!r}")
        n = round((tend - t0) / h)
        if n < 1 or abs(t0 + n * h - tend) > 1e-9 * max(1.0, abs(tend)):
            raise MasterError(f"stop time {tend!r} s minus start time {t0!r} s is not a whole number of steps "
                              f"of {h!r} s")
        size = (n + 1) * len(self.columns) * 8
        limit = _result_limit()
        if size > limit:
            raise MasterError(f"{n} steps of {h!r} s from {t0!r} to {tend!r} s would hold {size / 2**30:.3g} GiB of "
                              f"results ({len(self.columns)} recorded outputs per row), more than the limit of "
                              f"{limit / 2**30:.3g} GiB (SATFMU_MAX_RESULT_GB): take a larger step, a shorter run or "
                              f"record fewer outputs")
        overrides = self._overrides(parameters or {})
        gauss_seidel = algorithm == "gauss-seidel"
        slots = self._slots

        # instantiate or reset, parameters, initialisation
        applied: dict = {}
        for s in slots:
            s.log.clear()
            s.calls_s = s.step_s = 0.0
            if s.instance is None:
                self._instantiate(s)
            elif s.state != "instantiated":
                self._reset(s)
            s.state = "configured"           # parameters changed: reset before the next run
            applied.update(self._set_parameters(s, overrides.get(s.name, {})))
        for s in slots:
            s.state = "initialising"
            if s.fmi == 2:
                self._call(s, "fmi2SetupExperiment", lambda s=s: s.fmu.setupExperiment(startTime=t0, stopTime=tend), t0)
                self._call(s, "fmi2EnterInitializationMode", s.fmu.enterInitializationMode, t0)
            else:
                self._call(s, "fmi3EnterInitializationMode",
                           lambda s=s: s.fmu.enterInitializationMode(startTime=t0, stopTime=tend), t0)
        v = self._v
        v[:] = 0.0
        rows = np.full((n + 1, len(self.columns)), np.nan)
        times = t0 + h * np.arange(n + 1)
        info = {"master": algorithm, "fmi_version": sorted({s.fmi for s in slots}), "step_s": h,
                "start_time_s": t0, "stop_time_s": tend, "steps": n,
                "components": {s.name: s.path.name for s in slots}}
        if applied:
            info["parameters"] = applied          # this run's overrides, as set on the FMUs
        if len(info["fmi_version"]) == 1:
            info["fmi_version"] = info["fmi_version"][0]
        last_row = -1
        self._k = None
        try:
            self._exchange(t0)
            for s in slots:
                self._call(s, f"fmi{s.fmi}ExitInitializationMode", s.fmu.exitInitializationMode, t0)
                s.state = "stepping"
            self._exchange(t0)
            self._store(rows, 0)
            last_row = 0
            init_s = _time.perf_counter() - wall0
            for s in slots:                  # FMU times below are those of the stepping loop only
                s.calls_s = s.step_s = 0.0
            if on_start is not None:
                on_start()
            loop0 = _time.perf_counter()
            last_row = self._loop(rows, n, t0, h, gauss_seidel, progress, description)
            loop_s = _time.perf_counter() - loop0
            for s in slots:
                self._call(s, f"fmi{s.fmi}Terminate", s.fmu.terminate, tend)
                s.state = "terminated"
        except KeyboardInterrupt as exc:     # Ctrl-C / SIGTERM: the rows complete so far go with it
            if last_row < n and self._k is not None:
                last_row = self._k
            info.update(self._timing(wall0, None, n))
            info.update(completed=False, interrupted=True)
            exc.result = Result(times[:last_row + 1], list(self.columns), rows[:last_row + 1], info)
            raise
        except (_Failure, MasterError) as exc:
            for s in slots:
                if s.state != "terminated":
                    s.state = "failed"
            if isinstance(exc, _Failure):
                _reraise_interrupt(exc.slot)
                last_row = self._failed_row(exc, rows, gauss_seidel, last_row)
                err = self._describe(exc)
            else:
                err = exc
                if isinstance(exc, MasterTimeout):
                    last_row = self._k
            info.update(self._timing(wall0, None, n))
            info.update(completed=False, error=str(err))
            err.result = Result(times[:last_row + 1], list(self.columns), rows[:last_row + 1], info)
            raise err from None
        info.update(self._timing(wall0, loop_s, n))
        info["init_time_s"] = init_s
        info["completed"] = True
        return Result(times, list(self.columns), rows, info)

    def _loop(self, rows, n, t0, h, gauss_seidel, progress, description) -> int:
        if self._kernel is not None:
            return self._loop_c(rows, n, t0, h, gauss_seidel, progress, description)
        slots = self._slots
        pushes = [s.push for s in slots]
        steps = [s.step for s in slots]
        pulls = [s.pull for s in slots]
        v = self._v
        record = self._record
        bar = _progress_bar(n, progress, description)
        self._k = 0
        try:
            for k0, k1 in _chunks(n):
                for k in range(k0, k1):
                    self._k = k
                    t = t0 + k * h
                    t1 = t0 + (k + 1) * h
                    if gauss_seidel:
                        for push, step, pull in zip(pushes, steps, pulls):
                            push(t)
                            step(t, h)
                            pull(t1)
                    else:
                        for push in pushes:
                            push(t)
                        for step in steps:
                            step(t, h)
                        for pull in pulls:
                            pull(t1)
                    if record is None:
                        rows[k + 1] = v
                    else:
                        np.take(v, record, out=rows[k + 1])
                bar.update(k1 - k0)
                self._check_deadline(k1, t0 + k1 * h)
        finally:
            bar.close()
        return n

    def _loop_c(self, rows, n, t0, h, gauss_seidel, progress, description) -> int:
        """The loop of :meth:`_loop` in master_loop.c, one call per chunk of steps."""
        slots = self._slots
        arr = (KernelSlot * len(slots))()
        for i, s in enumerate(slots):
            arr[i] = s.kernel
            arr[i].step_s = arr[i].io_s = 0.0
        failure = KernelFailure()
        record = self._record
        rec = None if record is None else np.ascontiguousarray(record, dtype=np.int64)
        n_cols = rows.shape[1]
        if not (rows.flags.c_contiguous and rows.dtype == np.float64):
            raise MasterError("internal: the result rows must be a C-contiguous float64 array")  # internal
        run = self._kernel.sm_run
        args = (ctypes.addressof(arr), len(slots), self._v.ctypes.data, t0, h)
        tail = (int(gauss_seidel), rows.ctypes.data, n_cols, None if rec is None else rec.ctypes.data,
                ctypes.addressof(failure))
        bar = _progress_bar(n, progress, description)
        self._k = 0
        try:
            for k0, k1 in _chunks(n):
                self._k = k0
                if run(*args, k0, k1, *tail):
                    self._k = int(failure.k)
                    s = slots[failure.slot]
                    kind = KERNEL_KINDS[failure.kind]
                    status = None if failure.status < 0 else int(failure.status)
                    raise _Failure(s, "step" if kind == "terminate" else kind,
                                   _call_text(s, kind, failure.t, h, bool(failure.nonfinite)), status, failure.t,
                                   nonfinite=bool(failure.nonfinite))
                bar.update(k1 - k0)
                self._check_deadline(k1, t0 + k1 * h)
        finally:
            bar.close()
            for i, s in enumerate(slots):
                s.step_s += arr[i].step_s
                s.calls_s += arr[i].io_s
        return n

    def _check_deadline(self, k: int, t: float) -> None:
        """After step k - 1 (rows 0 .. k written): stop if the run's timeout has passed."""
        if self._deadline is not None and _time.perf_counter() > self._deadline:
            self._k = k
            raise MasterTimeout(f"the run did not finish within its timeout of {self._timeout:g} s: stopped at "
                                f"t = {t:.6g} s after {k} steps", time=t)

    def _exchange(self, t: float) -> None:
        """Outputs to inputs at one instant: read everything, then two passes in component order."""
        for s in self._slots:
            s.pull(t)
        for _ in range(2):
            for s in self._slots:
                s.push(t)
                s.pull(t)

    def _store(self, rows, k: int) -> None:
        if self._record is None:
            rows[k] = self._v
        else:
            np.take(self._v, self._record, out=rows[k])

    def _failed_row(self, f: _Failure, rows, gauss_seidel: bool, last_row: int) -> int:
        """Index of the last row to keep. A non-finite output read in step k is kept in row k + 1,
        completed with the other components' outputs (Jacobi: they stepped too; Gauss-Seidel: those
        after the failing one have not, their columns are NaN)."""
        k = self._k
        if k is None:                        # failed before or during initialisation
            return last_row
        if f.nonfinite and f.kind == "get":
            later = self._slots[self._slots.index(f.slot) + 1:]
            for s in later:
                if gauss_seidel:
                    self._v[s.out0:s.out0 + s.n_out] = np.nan
                else:
                    try:
                        s.pull(f.t)
                    except _Failure:
                        pass
            self._store(rows, k + 1)
            return k + 1
        return k

    def _describe(self, f: _Failure) -> MasterError:
        s = f.slot
        status = status_name(s.fmi, f.status) if f.status is not None else None
        log = s.log_text()
        if f.nonfinite:
            if f.kind == "get":
                vals = self._v[s.out0:s.out0 + s.n_out]
                bad = [i for i in range(s.n_out) if not math.isfinite(vals[i])]
                names = [f"{s.name}.{s.out_names[i]} = {float(vals[i])!r}" for i in bad]
                variable = s.out_names[bad[0]] if bad else None
            else:
                vals = s.input_values()
                bad = [i for i in range(len(vals)) if not math.isfinite(vals[i])]
                names = [f"{s.name}.{s.in_names[i]} = {float(vals[i])!r} (from {s.in_from[i]})" for i in bad]
                variable = s.in_names[bad[0]] if bad else None
            shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
            msg = (f"non-finite value: {shown} at t = {f.t:.6g} s ({f.call} returned {status or 'no status'})")
        else:
            variable = None
            msg = f"component {s.name!r}: {f.call} returned {status}"
            bad_inputs = [f"{s.name}.{n} = {x!r}" for n, x in zip(s.in_names, s.input_values())
                          if not math.isfinite(x)]
            if bad_inputs:
                msg += f"; non-finite inputs: {', '.join(bad_inputs[:5])}"
                variable = bad_inputs[0].split(" = ")[0][len(s.name) + 1:]
        if log:
            msg += f"; FMU log: {log}"
        return MasterError(msg, component=s.name, variable=variable, time=f.t, status=status)

    def _call(self, s: _Slot, what: str, fn, t: float):
        try:
            return fn()
        except Exception as exc:
            _reraise_interrupt(s)
            raise MasterError(f"component {s.name!r}: {what} at t = {t:.6g} s failed ({exc}); "
                              f"FMU log: {s.log_text() or 'empty'}", component=s.name, time=t,
                              status=_status_of(exc, s.fmi)) from None

    def _reset(self, s: _Slot) -> None:
        """Back to the instantiated state; a failed instance that refuses reset is recreated."""
        try:
            if s.state in ("initialising", "stepping"):
                s.fmu.terminate()
            s.fmu.reset()
            s.state = "instantiated"
        except Exception:
            self._free(s)
            self._instantiate(s)

    def _free(self, s: _Slot) -> None:
        fmu, s.fmu, s.instance, s.state = s.fmu, None, None, "none"    # forgotten first: never freed twice
        try:
            fmu.freeInstance()
        except Exception:
            pass
        s.log.release()

    def _overrides(self, parameters: dict) -> dict:
        from .system import Parameter

        out: dict[str, dict] = {}
        for key, value in parameters.items():
            split = self.system.split_name(key)
            if split is None:
                names = sorted(s.name for s in self._slots)
                near = difflib.get_close_matches(key.split(".", 1)[0], names, n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise MasterError(f"parameter override {key!r}: expected 'component.variable' with a component "
                                  f"of {names}{hint}")
            comp, var = split
            out.setdefault(comp, {})[var] = Parameter(var, "", value, "override")
        return out

    def _timing(self, wall0: float, loop_s: float | None, n: int) -> dict:
        wall = _time.perf_counter() - wall0
        d = {"wall_time_s": wall,
             "fmu_step_time_s": {s.name: s.step_s for s in self._slots},
             "fmu_io_time_s": {s.name: s.calls_s for s in self._slots}}
        if loop_s is not None:
            d["loop_time_s"] = loop_s
            fmu = sum(s.step_s + s.calls_s for s in self._slots)
            d["master_overhead_us_per_step"] = (loop_s - fmu) / n * 1e6
        return d

    def close(self) -> None:
        """Free every instance and the extracted FMUs (the master cannot run afterwards). A Ctrl-C
        meanwhile is raised once everything is freed (an instance left half-freed by an interrupt
        would be freed a second time at exit)."""
        with _HeldInterrupts():
            for s in self._slots:
                if s.fmu is not None:
                    if s.state in ("initialising", "stepping"):
                        try:
                            s.fmu.terminate()
                        except Exception:
                            pass
                    self._free(s)
            self._finalizer()

    def __enter__(self) -> "Master":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: the largest result a run may hold in memory unless SATFMU_MAX_RESULT_GB says otherwise (GiB)
DEFAULT_MAX_RESULT_GB = 4.0


def _result_limit() -> float:
    """Bytes a run's result may take: SATFMU_MAX_RESULT_GB (GiB) or :data:`DEFAULT_MAX_RESULT_GB`."""
    text = os.environ.get("SATFMU_MAX_RESULT_GB")
    try:
        gb = float(text) if text else DEFAULT_MAX_RESULT_GB
    except ValueError:
        raise MasterError(f"SATFMU_MAX_RESULT_GB = {text!r}: expected a number of GiB") from None
    if not gb > 0:
        raise MasterError(f"SATFMU_MAX_RESULT_GB = {text!r}: must be > 0")
    return gb * 2**30


def _chunks(n: int) -> list[tuple[int, int]]:
    """The hot loop's chunks of steps (k0, k1): about a hundred, at most 1000 steps each; between two
    the progress bar moves and Python sees Ctrl-C."""
    chunk = max(1, min(n // 100, 1000))
    return [(k0, min(n, k0 + chunk)) for k0 in range(0, n, chunk)]


def _progress_bar(n: int, progress: bool | None, description: str):
    from tqdm import tqdm

    return tqdm(total=n, unit="step", desc=description, delay=1.0, leave=False, disable=(progress is False),
                mininterval=0.5)


#: a private temporary folder: satfmu_<kind>_pid<pid>-<mkdtemp's letters, digits, _>
_PRIVATE_TMP = re.compile(r"satfmu_[a-z]+_pid(\d+)-[a-z0-9_]+")
_SWEPT: set = set()


def private_tmp(kind: str) -> Path:
    """A new private temporary folder (mkdtemp: mode 0700) named after this process,
    ``satfmu_<kind>_pid<pid>-...``; the first one of a process in a temp dir sweeps the folders
    that killed processes left there (:func:`sweep_stale_tmp`).

    Parameters
    ----------
    kind : str
        What the folder is for, in its name.

    Returns
    -------
    Path
        The new folder.
    """
    root = tempfile.gettempdir()
    if root not in _SWEPT:
        _SWEPT.add(root)
        sweep_stale_tmp(root)
    return Path(tempfile.mkdtemp(prefix=f"satfmu_{kind}_pid{os.getpid()}-", dir=root))


def sweep_stale_tmp(root: str | Path | None = None) -> list[Path]:
    """Remove the ``satfmu_<kind>_pid<N>-*`` folders of ``root`` (default the temp dir) that belong
    to this user and whose process N is gone (killed: SIGKILL, a crash). Returns them."""
    root = Path(root if root is not None else tempfile.gettempdir())
    removed = []
    try:
        entries = list(os.scandir(root))
    except OSError:
        return removed
    for e in entries:
        m = _PRIVATE_TMP.fullmatch(e.name)
        if m is None:
            continue
        try:
            st = e.stat(follow_symlinks=False)
        except OSError:
            continue
        if not e.is_dir(follow_symlinks=False) or st.st_uid != os.getuid() or _alive(int(m.group(1))):
            continue
        shutil.rmtree(e.path, ignore_errors=True)
        removed.append(Path(e.path))
    return removed


def _alive(pid: int) -> bool:
    if pid <= 0 or pid == os.getpid():
        return pid > 0
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:          # another user's process: alive
        return True
    return True


def _cleanup(slots: list, tmp: str) -> None:
    for s in slots:
        if s.fmu is not None:
            fmu, s.fmu = s.fmu, None
            try:
                fmu.freeInstance()
            except Exception:
                pass
            s.log.release()
    shutil.rmtree(tmp, ignore_errors=True)


class _HeldInterrupts:
    """Ctrl-C while an FMU is loaded and instantiated is recorded and raised afterwards: a Python FMU
    cannot protect itself before its first line runs (pythonfmu imports its module), a failed import
    fails the instantiation, and pythonfmu3 (FMI 3) then crashes the process. Main thread only. An
    FMU that wrapped this handler meanwhile keeps its wrapper, which then reaches the previous one.
    SIGTERM likewise when a Python handler takes it (``satfmu`` turns it into an interrupt): its
    handler runs afterwards."""

    def __enter__(self):
        self.held, self.previous, self.active = [], {}, True
        for signum in (signal.SIGINT, signal.SIGTERM):
            try:
                previous = signal.getsignal(signum)
                if callable(previous):
                    signal.signal(signum, self._handle)
                    self.previous[signum] = previous
            except ValueError:
                pass
        return self

    def _handle(self, signum, frame):
        if self.active:
            self.held.append(signum)
            return None
        return self.previous[signum](signum, frame)

    def __exit__(self, *exc) -> None:
        self.active = False
        for signum, previous in self.previous.items():
            if signal.getsignal(signum) == self._handle:
                signal.signal(signum, previous)
        if signal.SIGINT in self.held:
            raise KeyboardInterrupt
        if self.held:
            self.previous[self.held[0]](self.held[0], None)


def _reraise_interrupt(s: _Slot) -> None:
    """A Python FMU (pythonfmu) turns a Ctrl-C that lands in its code into a failed call and logs the
    KeyboardInterrupt: stop as interrupted, not as an FMU error."""
    if any("KeyboardInterrupt" in m for _, _, m in s.log):
        raise KeyboardInterrupt


def _safe(name: str) -> str:
    """A file-name part from a component name: letters, digits and "_" (no "." either: ".." stays inside)."""
    return "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)


def _variable(slot: "_Slot", name: str):
    if slot.variables is None:
        slot.variables = {v.name: v for v in slot.md.modelVariables}
    return slot.variables.get(name)


def _status_of(exc: Exception, fmi: int) -> str | None:
    status = getattr(exc, "status", None)
    return status_name(fmi, status) if isinstance(status, int) else None
