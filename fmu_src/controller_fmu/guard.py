"""What keeps a pythonfmu FMU from crashing its host: exceptions, interrupts and process exit.

pythonfmu 0.7.0 (FMI 2) and pythonfmu3 0.3.4 (FMI 3) run the slave class in Python from a C++
binary with three defects that can take the host process down. We cannot ship a patched binary;
this module, bundled in the FMU's resources, works around them from the Python side.

1. **A double release after an exception.** When a Python call fails, pythonfmu's
   ``handle_py_exception`` releases its references to the slave instance, its log queue and its
   class (``cleanPyObject``) but keeps the pointers and uses them for the next calls, and
   ``fmi2FreeInstance`` / ``fmi3FreeInstance`` releases them again: the host crashes (SIGSEGV in
   fmi2FreeInstance) or corrupts its heap. Every entry point pythonfmu calls on the instance is
   therefore :func:`guarded`: on any exception - ``KeyboardInterrupt``, ``SystemExit`` and every
   other ``BaseException`` included - it first takes one extra reference to each of the three,
   which pythonfmu's extra release gives back. The class-level calls (``_fmu_state_to_bytes``,
   ``_fmu_state_from_bytes``) have no instance to protect and never raise, nor does ``__init__``
   when the binary calls it (:func:`binary_init`): in ``fmi2Reset`` an exception there would
   release the class and the previous log queue twice; the failure is reported by the next call.

2. **Interrupts.** A pending signal can also surface at the entry of a Python function, before
   its first line, where no ``try`` catches it. In a Python host whose SIGINT handler is a Python
   function (Python's ``default_int_handler`` or the host's own), :func:`defer_interrupts` wraps
   it: an interrupt that arrives while FMU code runs is held and delivered when the FMU call has
   returned to the host (the host then gets its own ``KeyboardInterrupt`` between two FMI calls,
   and the FMU's state is consistent); a third Ctrl-C during one FMU call is delivered inside it
   (an FMU stuck in a loop can still be stopped; the guard above keeps that safe). In a native
   host signals are never handled in Python code at all: only the interpreter's main thread
   handles them, and there that is pythonfmu's own idle thread.

3. **Process exit.** pythonfmu keeps its interpreter state in a static ``std::shared_ptr``
   (``pyState``). At exit the C++ runtime destroys it (an exit handler registered when the binary
   was loaded) and then the library destructor ``onLibraryUnload`` (run by ``_dl_fini``) assigns
   it again: a use-after-free on the freed control block (valgrind: invalid read in
   ``finalizePythonInterpreter``) that corrupts the heap and aborts the host a moment later
   (``free(): corrupted unsorted chunks`` in libgfortran's ``close_units``, which numpy's OpenBLAS
   loads as well as SciPy). :func:`protect_binary` registers, for each pythonfmu binary in the
   process, an exit handler that calls the binary's own exported ``finalizePythonInterpreter()``
   (``pyState = nullptr``) *before* the C++ static destructors: exit handlers run in reverse
   order of registration and ours is registered after the binary was loaded. The static then
   holds nothing, and both its destructor and ``onLibraryUnload`` do nothing. In a native host
   (where pythonfmu started the interpreter) this finalises Python in pythonfmu's own thread while
   every library is still loaded, the order of a plain ``python`` process (Py_Finalize, then the
   C++ destructors and ``_dl_fini``); in a Python host the interpreter is already finalised when C
   exit handlers run and the call only joins pythonfmu's finished thread (no Python API is used).
   The binary is pinned (``RTLD_NODELETE``) so that the handler's address stays valid if a host
   dlcloses it; pythonfmu's binaries carry STB_GNU_UNIQUE symbols and are never unloaded anyway.
   A host that calls ``exit()`` while one of its threads holds the GIL (inside an FMU call)
   would wait for that call to end.

Each bundled copy of this module (one per FMU, PythonFMU issue #228) guards its own classes; the
SIGINT handler is one per process, shared by every FMU that finds it installed, and registering the
exit handler twice for one binary is harmless.

The three guards are one module because they share the record of the binary's entry points
(:data:`ENTRY_CODES`: the guarded wrappers add themselves, the interrupt handler looks a frame up
in it to tell whether FMU code runs), and the slave module imports this one first, before the
rest of the FMU, so that interrupts are held while the rest loads.
"""
from __future__ import annotations

import _signal
import _thread
import atexit
import ctypes
import os
import signal
import sys
import time
from collections import deque
from pathlib import Path
from sys import _getframe

# --------------------------------------------------------------------------------------------
# 1. exceptions
# --------------------------------------------------------------------------------------------

#: Py_IncRef through a private prototype (ctypes.pythonapi's own function objects are shared)
_INCREF = ctypes.PYFUNCTYPE(None, ctypes.c_void_p)(("Py_IncRef", ctypes.pythonapi))
_consume = deque(maxlen=0).extend

#: code objects of every function the binary calls directly: a frame running one of them means
#: "inside an FMU call" (see defer_interrupts)
ENTRY_CODES: set = set()


def entry_point(func):
    """Mark ``func`` as called by the pythonfmu binary (for :func:`defer_interrupts`).

    Parameters
    ----------
    func : function
        The function the binary calls.

    Returns
    -------
    function
        ``func`` itself (a decorator), its code object recorded in :data:`ENTRY_CODES`.
    """
    ENTRY_CODES.add(func.__code__)
    return func


def _pythonfmu_refs(slave) -> tuple[int, ...]:
    """The objects pythonfmu releases once more after each failed call: the instance, the log
    queue it got from ``_get_log_queue``, the class it instantiated."""
    return (id(slave), id(slave.log_queue), id(type(slave)))


def describe(exc: BaseException) -> str:
    """The message logged for an exception leaving an entry point.

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        Its message (an ``Exception``'s text, else its class name first).
    """
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted (KeyboardInterrupt): the call did not complete"
    if isinstance(exc, Exception):
        return str(exc) or type(exc).__name__
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _report(slave, exc: BaseException, error_status) -> None:
    """Log the failure and, for an interrupt, hand it back to the host. Never raises."""
    try:
        slave.log(describe(exc), error_status)
        if isinstance(exc, KeyboardInterrupt):
            redeliver_interrupt()
    except BaseException:       # noqa: BLE001 - nothing may leave the entry point but the original
        pass


class FailedInstance(RuntimeError):
    """The slave could not be set up when the binary instantiated it (see :func:`binary_init`)."""


def guarded(method, error_status):
    """Wrap a slave method the binary calls: any exception is logged (``error_status``) and
    re-raised (pythonfmu turns it into fmi2Fatal / fmi3Fatal) after the extra references that
    keep pythonfmu's double release harmless have been taken (see the module docstring).

    Parameters
    ----------
    method : function
        The slave method.
    error_status : object
        The log status of the failure message (pythonfmu's Fmi2Status.error or Fmi3Status.error).

    Returns
    -------
    function
        The wrapper, with the method's name, docstring and ``__wrapped__``.
    """
    def call(self, *args):
        try:
            host = _getframe().f_back         # the host's frame that called the FMU (through C), if any
            if host is not None:
                HOST_CALL[0], HOST_CALL[1] = host, host.f_lasti
            if self._init_error is not None:
                raise FailedInstance(self._init_error)
            return method(self, *args)
        except BaseException as exc:
            _consume(map(_INCREF, self._pythonfmu_refs))    # first, in one step
            _report(self, exc, error_status)
            raise
    call.__name__ = method.__name__
    call.__qualname__ = getattr(method, "__qualname__", method.__name__)
    call.__doc__ = method.__doc__
    call.__wrapped__ = method
    ENTRY_CODES.add(call.__code__)
    return call


def binary_init(init, error_status):
    """Wrap a slave class's ``__init__``: instantiated by the pythonfmu binary (which passes
    ``logger``) it never raises; a failure is logged and every later guarded call fails with
    it. Instantiated by pythonfmu's builder (no ``logger``) it raises as usual. From the binary
    it also installs the interrupt and exit guards (:func:`defer_interrupts`, :func:`protect_binary`).

    Parameters
    ----------
    init : function
        The slave class's ``__init__``.
    error_status : object
        The log status of the failure message (pythonfmu's Fmi2Status.error or Fmi3Status.error).

    Returns
    -------
    function
        The wrapping ``__init__``, with the original's docstring and ``__wrapped__``.
    """
    def __init__(self, **kwargs):
        from_binary = "logger" in kwargs
        self._init_error = None
        self._pythonfmu_refs = ()
        try:
            init(self, **kwargs)
        except BaseException as exc:
            if not from_binary:
                raise
            self.__dict__.setdefault("log_queue", [])
            self.__dict__.setdefault("vars", {})
            self._init_error = f"instantiation failed: {describe(exc)}"
            _report(self, exc, error_status)
        if from_binary:
            drop_repeated_path()
            self._pythonfmu_refs = _pythonfmu_refs(self)
            defer_interrupts()
            native_host_sigint()
            resources = getattr(self, "resources", None)
            protect_binary(resources if isinstance(resources, str) else None)
    __init__.__doc__ = init.__doc__
    __init__.__wrapped__ = init
    ENTRY_CODES.add(__init__.__code__)
    return __init__


def drop_repeated_path() -> None:
    """pythonfmu 0.7.0 and pythonfmu3 0.3.4 put the FMU's resources folder in front of sys.path at every
    instantiation (just before they instantiate the slave): sys.path grew by one entry per instance, and
    every later import searched them all. The entry is removed again when it is already there (the
    string itself, a reference pythonfmu never releases, stays). Never raises."""
    try:
        path = sys.path
        if len(path) > 1 and path[0] in path[1:]:
            del path[0]
    except Exception:                   # noqa: BLE001 - a guard must never be the failure
        pass


def get_log_queue(self):
    """pythonfmu's ``_get_log_queue``, recording the queue the binary will release.

    Parameters
    ----------
    self : Fmi2Slave or Fmi3Slave
        The slave instance (this function is installed as its method).

    Returns
    -------
    list
        The slave's ``log_queue``.
    """
    if self._pythonfmu_refs:
        self._pythonfmu_refs = _pythonfmu_refs(self)
    return self.log_queue


ENTRY_CODES.add(get_log_queue.__code__)


# --------------------------------------------------------------------------------------------
# 2. interrupts
# --------------------------------------------------------------------------------------------

#: a held interrupt is offered to the host again this often (s) until it lands outside the FMU
_RETRY_S = 0.0005
#: Ctrl-C presses during one FMU call after which the interrupt is delivered inside it
_INSIST = 3


#: files and folders whose module-level code runs inside an FMU call (the FMU's imports at its first
#: instantiation; pythonfmu executes the slave module a second time under its module name)
ENTRY_FILES: set = set()
ENTRY_FOLDERS: list = []
#: what marks a frame as this FMU's code, shared by reference with the held-interrupt handler
#: the host frame of the latest FMU call and the instruction it was at: while that frame is still
#: at that instruction and below the running code, the host is in a callback from inside the FMU
#: call (its logger, which pythonfmu calls after the Python code returned): an interrupt there would
#: be swallowed by ctypes, so it is held too
HOST_CALL: list = [None, -1]
_MARKS = (ENTRY_CODES, ENTRY_FILES, ENTRY_FOLDERS, HOST_CALL)


def _make_handler(previous):
    registry: list = []         # the _MARKS of every FMU (bundled copy of this module) using it
    state = {"held": 0, "presses": 0, "retrip": False, "stop": False}

    def inside_fmu(frame) -> bool:
        top = frame
        while frame is not None:
            code = frame.f_code
            for marks in registry:       # (codes, files, folders[, host call]): see _MARKS
                codes, files, folders = marks[:3]
                host = marks[3] if len(marks) > 3 else (None, -1)
                if code in codes or code.co_filename in files or \
                        (folders and code.co_filename.startswith(tuple(folders))) or \
                        (frame is host[0] and frame is not top and frame.f_lasti == host[1]):
                    return True
            frame = frame.f_back
        return False

    # the held interrupt is offered again from a helper thread: one at a time (`running` is held by
    # it), stopped before the interpreter finalises (a Python 3.11 thread waking up in a sleep while
    # the interpreter deletes thread states dies with a fatal error); once the host has replaced the
    # handler the interrupt goes to the host's new handler
    running = _thread.allocate_lock()
    main_thread = _thread.get_ident()   # created in the main thread (signal.signal works only there)

    def keep_offering(signum):
        while True:
            try:
                while True:
                    time.sleep(_RETRY_S)
                    if not state["held"] or state["stop"]:
                        break
                    if _signal.getsignal(signum) is not handler:
                        # the host replaced the handler: hand the interrupt to its new one, once,
                        # when its main thread is outside FMU code (the new one may raise anywhere)
                        if inside_fmu(sys._current_frames().get(main_thread)):
                            continue
                        state["held"] = 0
                        _thread.interrupt_main(signum)
                        break
                    state["retrip"] = True
                    _thread.interrupt_main(signum)
            finally:
                running.release()
            # held again just as this helper was ending (the handler saw it running): go on
            if not state["held"] or state["stop"] or not running.acquire(False):
                return

    def stop_offering():
        state["stop"] = True
        with running:                    # wait for a running helper (at most one retry period)
            pass

    def handler(signum, frame):
        retrip, state["retrip"] = state["retrip"], False
        if inside_fmu(frame):                             # an FMU call is running
            if not retrip:
                state["presses"] += 1
            if state["presses"] < _INSIST:
                state["held"] = signum
                if not state["stop"] and running.acquire(False):   # else the running helper goes on
                    _thread.start_new_thread(keep_offering, (signum,))
                return None
        state["held"] = state["presses"] = 0
        return previous(signum, frame)

    atexit.register(stop_offering)
    handler.satfmu_fmu_registry = registry
    handler.satfmu_previous = previous
    return handler


_SIGINT = int(signal.SIGINT)
#: the held-interrupt handler this module installed or found last (fast path of defer_interrupts)
_installed = [None]


def defer_interrupts(host=None) -> None:
    """Make the host's SIGINT handler hold interrupts while FMU code runs (module docstring, 2).

    Only possible, and only needed, in the main thread of a Python host whose handler is a Python
    callable; elsewhere (a native host, another thread, SIG_DFL, SIG_IGN) nothing changes. Called
    while the FMU's modules are imported, at instantiation and by every doStep (a host may install
    its own handler after loading the FMU; it is wrapped in turn), in ~0.05 us when nothing changed.
    ``host``: the host's handler to wrap when a temporary one is installed (see :func:`hold_interrupts_in`).

    Parameters
    ----------
    host : callable or None
        The host's handler to wrap; None: the SIGINT handler installed now.
    """
    try:
        current = _signal.getsignal(_SIGINT) if host is None else host   # the C function (signal.getsignal
        if current is _installed[0] and host is None:                      # maps enums, ~2 us)
            return
        registry = getattr(current, "satfmu_fmu_registry", None)
        if registry is None:
            if not callable(current):
                return
            current = _make_handler(current)
            registry = current.satfmu_fmu_registry
            signal.signal(_SIGINT, current)
        elif host is not None:
            signal.signal(_SIGINT, current)
        if not any(marks is _MARKS for marks in registry):     # wrapped by another FMU: join it
            registry.append(_MARKS)
        _installed[0] = current
    except (ValueError, OSError, TypeError):   # not the main thread of the main interpreter
        pass


def hold_interrupts_in(folder: str, module_name: str, host=None, held=()) -> None:
    """Called first by the FMU's slave module: hold interrupts from now on while this FMU's modules
    are imported (``folder``: the FMU's resources; ``module_name``: the file name pythonfmu gives its
    second execution of the slave module), not only once the slave exists. The slave module's first
    lines may have replaced the host's handler ``host`` by a stopgap that only recorded the signals
    ``held`` (while this module was imported): the stopgap is replaced by the held-interrupt handler
    around ``host`` in one step, and the recorded signals are raised again (held, now)."""
    ENTRY_FILES.add(module_name)
    folder = str(folder).rstrip("/") + "/"
    if folder not in ENTRY_FOLDERS:
        ENTRY_FOLDERS.append(folder)
    native_host_sigint()
    defer_interrupts(host)
    for signum in held:
        _thread.interrupt_main(signum)


def native_host_sigint() -> bool:
    """In a native host (pythonfmu initialised Python, without arguments, in its own thread), give
    SIGINT its default action back: Python's Py_Initialize replaced it by its own handler, which only
    the interpreter's main thread - pythonfmu's idle thread - would ever act on, so Ctrl-C did nothing
    at all while the FMU was loaded. True when restored. Never raises."""
    try:
        current = _signal.getsignal(_SIGINT)
        if sys.orig_argv or current is not _signal.default_int_handler:
            return False               # a Python host, or a handler someone chose
        try:
            signal.signal(_SIGINT, current)
            return False               # the interpreter's main thread: a host that embeds Python itself
        except ValueError:
            pass
        setsig = ctypes.PYFUNCTYPE(ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p)(("PyOS_setsig", ctypes.pythonapi))
        setsig(_SIGINT, ctypes.c_void_p(int(signal.SIG_DFL)))
        return True
    except Exception:                  # noqa: BLE001
        return False


def redeliver_interrupt() -> None:
    """A KeyboardInterrupt stopped an FMU call: raise it again in the host once the call has
    returned (only where the held-interrupt handler is installed, i.e. in a Python host)."""
    handler = _signal.getsignal(_SIGINT)
    if getattr(handler, "satfmu_fmu_registry", None) is not None:
        _thread.interrupt_main(_SIGINT)


# --------------------------------------------------------------------------------------------
# 3. process exit
# --------------------------------------------------------------------------------------------

_TEARDOWN_SYMBOL = "finalizePythonInterpreter"
#: addresses of the finalizePythonInterpreter functions with a registered exit handler
_REGISTERED: set[int] = set()
#: library files already examined: (device, inode) -> registered
_SEEN: dict[tuple[int, int], bool] = {}


def _cxa_atexit():
    fn = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
    return fn(("__cxa_atexit", ctypes.CDLL(None)))


def _register(path: str) -> bool:
    """If the library at ``path`` is loaded and is a pythonfmu binary, pin it and register the
    exit handler that empties its pyState first. True when registered (now or before)."""
    import _ctypes

    try:
        st = os.stat(path)
    except OSError:
        return False
    key = (st.st_dev, st.st_ino)
    if key in _SEEN:
        return _SEEN[key]
    try:
        lib = ctypes.CDLL(path, mode=os.RTLD_NOW | os.RTLD_NOLOAD)
    except OSError:                      # not loaded (yet): look again next time
        return False
    try:
        address = ctypes.cast(getattr(lib, _TEARDOWN_SYMBOL), ctypes.c_void_p).value
    except AttributeError:               # not a pythonfmu binary: give the reference back
        _ctypes.dlclose(lib._handle)
        _SEEN[key] = False
        return False
    ctypes.CDLL(path, mode=os.RTLD_NOW | os.RTLD_NOLOAD | os.RTLD_NODELETE)     # never unmapped
    if address not in _REGISTERED:
        if _cxa_atexit()(address, None, None) != 0:
            return False
        _REGISTERED.add(address)
    _SEEN[key] = True
    return True


def _mapped_fmu_binaries() -> list[str]:
    """Shared libraries of the process in an FMU's ``binaries/`` folder."""
    try:
        with open("/proc/self/maps") as f:
            paths = {parts[5] for parts in (line.split(None, 5) for line in f) if len(parts) == 6}
    except OSError:
        return []
    return sorted(p.strip() for p in paths if "/binaries/" in p and p.strip().endswith(".so"))


def protect_binary(resources: str | None) -> int:
    """Register the exit handler (module docstring, 3) for the pythonfmu binary of this FMU
    (``<resources>/../binaries/*/*.so``, where hosts load it from) and for any other pythonfmu
    binary the process has loaded. Returns the number of binaries protected. Linux only; never
    raises."""
    if not sys.platform.startswith("linux"):
        return 0
    try:
        found = 0
        if resources:
            for so in sorted(Path(resources).resolve().parent.glob("binaries/*/*.so")):
                found += _register(str(so))
        if not found:                    # the host loaded the binary from somewhere else
            found = sum(_register(p) for p in _mapped_fmu_binaries())
        return found
    except Exception:                   # noqa: BLE001 - a guard must never be the failure
        return 0
