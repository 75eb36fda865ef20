"""Run a variant of an SSP package in libcosim (Open Simulation Platform) through libcosimpy.

libcosim reads the SSD itself (its own parser, FMI Library for the FMUs), applies each component's
first parameter binding and the connections, and runs its fixed-step algorithm (a Jacobi scheme:
all components step from the values exchanged at the start of the step). It supports FMI 1 and 2
Co-Simulation only, so only the FMI 2 variants run here. This is the third-party check that the
package is usable outside satfmu, and the reference for our Jacobi master.
"""
from __future__ import annotations

import math
import shutil
import tempfile
import time as _time
import zipfile
from pathlib import Path

import numpy as np

from ..errors import FMUError
from .reader import DEFAULT_VARIANT, read_for_run
from .results import Result

NS_PER_S = 1_000_000_000


class LibcosimError(FMUError):
    """libcosim could not load or run the package."""


def run_libcosim(ssp: str | Path, variant: str = DEFAULT_VARIANT, step: float | None = None,
                 stop: float | None = None, record: list[str] | None = None) -> Result:
    """Run ``variant`` of ``ssp`` in libcosim; record ``record`` (``component.variable`` Real outputs,
    default: every output connector of the SSD) at every step. ``info``: ``wall_time_s`` (the
    simulation, loading excluded), ``first_step_time_s`` (initialisation and the first step) and
    ``loop_time_s`` (the remaining ``loop_steps`` steps)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    ssp = Path(ssp)
    desc, step, stop = read_for_run(ssp, variant, step, stop, LibcosimError)
    h_ns = round(step * NS_PER_S)
    if h_ns <= 0 or abs(h_ns / NS_PER_S - step) > 1e-15:
        raise LibcosimError(f"step {step!r} s is not a whole number of nanoseconds (libcosim's time unit)")
    n = round((stop - desc.start_time) / step)
    if record is None:
        record = [f"{c.name}.{con.name}" for c in desc.components for con in c.connectors.values()
                  if con.kind == "output" and con.type in (None, "Real")]

    log_output_level(CosimLogLevel.ERROR)
    tmp = Path(tempfile.mkdtemp(prefix="satfmu_libcosim_"))
    try:
        if ssp.is_dir():
            root = ssp
        else:
            with zipfile.ZipFile(ssp) as zf:
                zf.extractall(tmp)
            root = tmp
        load0 = _time.perf_counter()
        try:
            ex = CosimExecution.from_ssp_file(str(root / variant), step_size=h_ns)
        except AssertionError:
            raise LibcosimError(f"libcosim could not load {variant}: {get_last_error_message()}") from None
        load_s = _time.perf_counter() - load0
        observer = CosimObserver.create_time_series(buffer_size=n + 16)
        ex.add_observer(observer)
        refs = []
        for name in record:
            split = desc.split_name(name)
            if split is None:
                raise LibcosimError(f"cannot record {name!r}: no component of that name")
            comp, var = split
            index = ex.slave_index_from_instance_name(comp)
            variables = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
            if var not in variables:
                raise LibcosimError(f"cannot record {name!r}: libcosim knows no variable {var!r} of {comp}")
            refs.append((index, variables[var]))
            observer.start_time_series(index, variables[var], CosimVariableType.REAL)
        # the first step includes libcosim's initialisation (and the FMUs'); time the others apart
        run0 = _time.perf_counter()
        ok = ex.simulate_until(round((desc.start_time + step) * NS_PER_S))
        first = _time.perf_counter() - run0
        if ok and n > 1:
            loop0 = _time.perf_counter()
            ok = ex.simulate_until(round(stop * NS_PER_S))
            loop_s = _time.perf_counter() - loop0
        else:
            loop_s = 0.0
        wall = _time.perf_counter() - run0
        if not ok:
            raise LibcosimError(f"libcosim stopped before {stop} s: {get_last_error_message()}")
        columns, times = [], None
        for index, ref in refs:
            t, values = _real_samples(observer, index, ref, n + 1)
            if times is None:
                times = t
            elif len(t) != len(times) or np.any(t != times):
                raise LibcosimError("libcosim returned samples at different times for different variables")  # internal
            columns.append(values)
        data = np.column_stack(columns) if columns else np.zeros((len(times), 0))
        del ex, observer
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    info = {"master": "libcosim fixed-step", "step_s": step, "wall_time_s": wall, "load_time_s": load_s,
            "first_step_time_s": first, "loop_time_s": loop_s, "loop_steps": max(n - 1, 0),
            "variant": variant, "fmi_version": 2, "completed": bool(math.isclose(times[-1], stop))}
    return Result(times, list(record), data, info)


def _real_samples(observer, index: int, ref: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Samples of one Real variable from step 0 on. (libcosimpy's own getter trims its result by
    counting zero step numbers, which drops one sample since step 0 is a real sample.)"""
    from ctypes import POINTER, c_double, c_int, c_int64, c_size_t, c_uint32

    from libcosimpy._internal import libcosimc, wrap_function
    from libcosimpy.CosimObserver import CosimObserver

    get = wrap_function(lib=libcosimc(), funcname="cosim_observer_slave_get_real_samples",
                        argtypes=[POINTER(CosimObserver), c_int, c_uint32, c_int64, c_size_t,
                                  c_double * count, c_int64 * count, c_int64 * count],
                        restype=c_int64)
    values, steps, times = (c_double * count)(), (c_int64 * count)(), (c_int64 * count)()
    got = get(observer.ptr(), index, ref, 0, count, values, steps, times)
    if got < 0:
        raise LibcosimError(f"libcosim returned no samples for slave {index}, variable {ref}")  # internal
    return np.array(times[:got], dtype=float) / NS_PER_S, np.array(values[:got], dtype=float)
