"""The ctypes side of the master's hot loop: ``master_loop.c`` and the FMI functions it calls.

:func:`kernel_library` compiles ``master_loop.c`` (the project's compiler driver,
:mod:`satfmu.fmu_src.cc`) into the build folder's ``lib/`` when it is missing or older than its
source and loads it once per process; :class:`KernelSlot` and :class:`KernelFailure` are its
``sm_slot`` and ``sm_failure`` structs (their sizes are checked against the C ones on loading).
:func:`fmi_function` gives an FMU's ``fmi2SetReal`` / ``fmi3DoStep`` / ... as a ctypes function on its
address, which both the Python loop and ``master_loop.c`` call without fmpy's per-call wrappers.
"""
from __future__ import annotations

import ctypes
import threading
from ctypes import CFUNCTYPE, c_bool, c_double, c_int, c_int32, c_int64, c_size_t, c_void_p
from pathlib import Path

from ..errors import BuildError


class KernelSlot(ctypes.Structure):
    """master_loop.c ``sm_slot``: one component as the C loop sees it."""
    _fields_ = [("fmi", c_int32), ("in_mode", c_int32), ("instance", c_void_p), ("set_fn", c_void_p),
                ("get_fn", c_void_p), ("step_fn", c_void_p), ("n_in", c_int64), ("n_out", c_int64),
                ("in_vr", c_void_p), ("in_src", c_void_p), ("in_fac", c_void_p), ("in_off", c_void_p),
                ("in_buf", c_void_p), ("in_first", c_int64), ("out_vr", c_void_p), ("out0", c_int64),
                ("step_s", c_double), ("io_s", c_double)]


class KernelFailure(ctypes.Structure):
    """master_loop.c ``sm_failure``: where and how a chunk of steps stopped."""
    _fields_ = [("k", c_int64), ("slot", c_int32), ("kind", c_int32), ("status", c_int32), ("nonfinite", c_int32),
                ("t", c_double)]


#: how a slot's inputs are gathered (master_loop.c SM_IN_*): none, one contiguous slice of the signal
#: vector, gathered by index, gathered and linearly transformed
IN_NONE, IN_CONTIGUOUS, IN_GATHER, IN_TRANSFORM = range(4)
#: KernelFailure.kind: the call that failed
KERNEL_KINDS = {1: "set", 2: "step", 3: "get", 4: "terminate"}

_KERNEL: dict[Path, ctypes.CDLL] = {}
_KERNEL_LOCK = threading.Lock()
_KERNEL_SOURCE = Path(__file__).with_name("master_loop.c")


def kernel_library() -> ctypes.CDLL:
    """``master_loop.c`` as a loaded shared library, ``<build>/lib/libsatmaster.so``.

    Returns
    -------
    ctypes.CDLL
        The library with ``sm_run``'s signature set; compiled when missing or older than its source,
        loaded once per process and build folder.

    Raises
    ------
    satfmu.fmu_src.cc.CompilerError
        No C compiler, or the compilation failed.
    BuildError
        The library's structs differ in size from :class:`KernelSlot` / :class:`KernelFailure`.
    """
    from satfmu.fmu_src import build_dir
    from satfmu.fmu_src.cc import compile_shared, needs_rebuild

    with _KERNEL_LOCK:
        path = build_dir() / "lib" / "libsatmaster.so"
        lib = _KERNEL.get(path)
        if lib is None:
            if needs_rebuild(path, (_KERNEL_SOURCE,)):
                compile_shared([_KERNEL_SOURCE], path, extra_flags=["-fvisibility=hidden"], libraries=())
            lib = ctypes.CDLL(str(path))
            lib.sm_run.restype = c_int
            lib.sm_run.argtypes = [c_void_p, c_int32, c_void_p, c_double, c_double, c_int64, c_int64, c_int32,
                                   c_void_p, c_int64, c_void_p, c_void_p]
            for name, cls in (("sm_slot_size", KernelSlot), ("sm_failure_size", KernelFailure)):
                getattr(lib, name).restype = c_size_t
                if getattr(lib, name)() != ctypes.sizeof(cls):
                    raise BuildError(f"{path}: {name[:-5]} is {getattr(lib, name)()} bytes in C but "  # internal
                                     f"{ctypes.sizeof(cls)} in {__name__}: rebuild it")
            _KERNEL[path] = lib
        return lib


_RW2 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
_RW3 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p, c_size_t)
#: the prototypes of the FMI functions the hot loop calls
PROTOTYPES = {
    "fmi2SetReal": _RW2, "fmi2GetReal": _RW2, "fmi2DoStep": CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int),
    "fmi3SetFloat64": _RW3, "fmi3GetFloat64": _RW3,
    "fmi3DoStep": CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_bool, c_void_p, c_void_p, c_void_p, c_void_p),
}


def fmi_function(fmu, name: str):
    """One of an fmpy instance's FMI functions as a ctypes function on its address.

    Parameters
    ----------
    fmu : fmpy.fmi2.FMU2Slave or fmpy.fmi3.FMU3Slave
        The loaded FMU (``fmu.dll`` is its shared library).
    name : str
        A name of :data:`PROTOTYPES`, e.g. ``"fmi2SetReal"``.

    Returns
    -------
    ctypes function
        Callable from Python; ``ctypes.cast(f, c_void_p).value`` is the address ``master_loop.c`` calls.
    """
    return PROTOTYPES[name](ctypes.cast(getattr(fmu.dll, name), c_void_p).value)
