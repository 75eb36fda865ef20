"""Importing FMUs on fmpy: FMI 2.0 and 3.0, Co-Simulation and Model Exchange.

The one module that loads an FMU and speaks to it by variable type. The co-simulation master
(:mod:`.master`) and the analysis's driver (:mod:`satfmu.analysis.fmu_io`) instantiate through it,
and every place that turns a user's or a file's value into an FMU variable's value (the master's
parameters and overrides, the analysis's start values and inputs, the Ecos runner's start values)
converts it with :func:`convert`:

* :func:`fmi_major`, :data:`FMI_TO_SSP`, :func:`accessor`: the FMI version, the SSP connector type of
  a variable type, and fmpy's get/set method for a type;
* :func:`status_label`, :func:`status_name`: an FMI status as the standard names it;
* :func:`interface_of`, :class:`FMULog`, :func:`instantiate`: an fmpy instance whose log messages are kept, not printed
  (FMI 2: one process-wide logger callback, since fmpy's variadic proxy keeps a single target,
  dispatched on the componentEnvironment pointer; FMI 3: a callback per instance);
* :func:`initialize`, :func:`open_slave`: initialisation in either FMI version, and a plain fmpy
  Co-Simulation instance for scripts and test hosts;
* :func:`convert`: a value as a variable's type, checked against the variable's min and max.
"""
from __future__ import annotations

import ctypes
import math
from collections import deque
from typing import Any, Callable

from ..errors import FMUError

# fmpy's FMI 2 classes name their accessors by the FMI 2 base types; Enumeration is an Integer
_FMI2_ACCESSOR = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
                  "String": "String"}


#: the SSP connector type (ssc:Real, ssc:Integer, ...) of each FMI 2 / FMI 3 variable type
FMI_TO_SSP = {
    "Real": "Real", "Float64": "Real", "Float32": "Real",
    "Integer": "Integer", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer", "UInt16": "Integer",
    "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer",
    "Enumeration": "Enumeration", "Boolean": "Boolean", "String": "String", "Binary": "Binary",
    "Clock": "Clock",
}

#: the FMI 2 / FMI 3 types whose values are Python floats
FLOAT_TYPES = ("Real", "Float64", "Float32")

#: the interfaces :func:`instantiate` opens: Model Exchange and Co-Simulation
INTERFACES = ("ME", "CS")

_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class VariableValueError(FMUError):
    """A value that is not one of an FMU variable's type, or lies outside its min .. max."""


def fmi_major(md) -> int:
    """The FMI major version of a model description.

    Parameters
    ----------
    md : fmpy.model_description.ModelDescription
        The model description (``fmpy.read_model_description``).

    Returns
    -------
    int
        2 for ``fmiVersion="2.0"``, 3 for ``"3.0"``.
    """
    return int(md.fmiVersion.split(".")[0])


def accessor(fmu, fmi: int, type_: str, direction: str) -> Callable:
    """fmpy's get or set method for variables of one FMI type.

    Parameters
    ----------
    fmu : fmpy.fmi2.FMU2Slave, fmpy.fmi3.FMU3Slave, ...
        The fmpy instance.
    fmi : int
        Its FMI major version (2 or 3).
    type_ : str
        The variable type as the model description names it (``Real``, ``Float64``, ``Enumeration``, ...).
    direction : str
        ``"get"`` or ``"set"``.

    Returns
    -------
    callable
        FMI 2: getReal/getInteger/getBoolean/getString (Enumeration through Integer); FMI 3: the method
        named by the type (getFloat64, getInt32, ...), Enumeration through Int64.

    Raises
    ------
    KeyError, AttributeError
        A type the FMI version does not have (FMI 2: KeyError; FMI 3: AttributeError).
    """
    if fmi == 2:
        return getattr(fmu, direction + _FMI2_ACCESSOR[type_])
    return getattr(fmu, direction + ("Int64" if type_ == "Enumeration" else type_))


def status_label(status: int) -> str:
    """An FMI status code as its name without the version: ``"OK"``, ``"Error"``, ... (``"status 9"``
    for a code the standard does not have)."""
    return _STATUS[status] if 0 <= status < len(_STATUS) else f"status {status}"


def status_name(fmi: int, status: int) -> str:
    """An FMI status code as the standard names it in FMI ``fmi``: ``fmi2Error``, ``fmi3OK``, ...

    Parameters
    ----------
    fmi : int
        The FMI version, 2 or 3.
    status : int
        The status code.

    Returns
    -------
    str
        The status's name.
    """
    return f"fmi{fmi}{status_label(status)}"


# --------------------------------------------------------------------------
# log messages
# --------------------------------------------------------------------------

_LOGS: dict[int, "FMULog"] = {}
_next_env = [1]
_FMI2_CALLBACKS = None


class FMULog:
    """The last log messages of one FMU instance, ``(status, category, message)`` each.

    Parameters
    ----------
    maxlen : int
        How many messages are kept (the latest ones).
    """

    def __init__(self, maxlen: int = 20):
        self.messages: deque = deque(maxlen=maxlen)
        self.env = _next_env[0]          # the FMI 2 componentEnvironment that routes messages here
        _next_env[0] += 1

    def append(self, status: int, category: bytes | None, message: bytes | None) -> None:
        self.messages.append((status, (category or b"").decode("utf-8", "replace"),
                              (message or b"").decode("utf-8", "replace")))

    def clear(self) -> None:
        self.messages.clear()

    def __iter__(self):
        return iter(self.messages)

    def text(self, last: int = 5) -> str:
        """The last ``last`` messages in one line, only the warnings and errors if there are any."""
        msgs = [m for m in self.messages if m[0] >= 1] or list(self.messages)
        return "; ".join(f"[{status_label(s)}] {m.strip()}" for s, _, m in msgs[-last:])

    def release(self) -> None:
        """Stop routing FMI 2 messages here (the instance is freed)."""
        _LOGS.pop(self.env, None)

    def _fmi3_callback(self, env, status, category, message) -> None:
        self.append(status, category, message)


def _fmi2_logger(env, instance_name, status, category, message):
    log = _LOGS.get(env or 0)
    if log is not None:
        log.append(status, category, message)


def _fmi2_callbacks(log: FMULog):
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    global _FMI2_CALLBACKS
    if _FMI2_CALLBACKS is None:
        _FMI2_CALLBACKS = (fmi2CallbackLoggerTYPE(_fmi2_logger), fmi2CallbackAllocateMemoryTYPE(calloc),
                           fmi2CallbackFreeMemoryTYPE(free))
    cb = fmi2CallbackFunctions()
    cb.logger, cb.allocateMemory, cb.freeMemory = _FMI2_CALLBACKS
    cb.componentEnvironment = log.env
    addLoggerProxy(ctypes.byref(cb))   # formats the variadic message, then calls _fmi2_logger
    _LOGS[log.env] = log
    return cb


# --------------------------------------------------------------------------
# loading and instantiating
# --------------------------------------------------------------------------

def interface_of(md, interface: str, label: str):
    """The model description's Co-Simulation or Model Exchange part, checked.

    Parameters
    ----------
    md : fmpy.model_description.ModelDescription
        The FMU's model description.
    interface : str
        ``"CS"`` (Co-Simulation) or ``"ME"`` (Model Exchange).
    label : str
        The FMU as the messages name it (its path, or the component and its file).

    Returns
    -------
    fmpy.model_description.CoSimulation or ModelExchange
        The interface's description (``modelIdentifier``, capability flags).

    Raises
    ------
    FMUError
        An interface other than ME or CS, an FMI version other than 2.0 and 3.0, or an FMU without the
        interface.
    """
    if interface not in INTERFACES:
        raise FMUError(f"interface: 'ME' or 'CS', got {interface!r}")
    if fmi_major(md) not in (2, 3):
        raise FMUError(f"{label}: FMI {md.fmiVersion} is not supported (FMI 2.0 or 3.0)")
    iface = md.modelExchange if interface == "ME" else md.coSimulation
    if iface is None:
        raise FMUError(f"{label}: the FMU has no {'Model Exchange' if interface == 'ME' else 'Co-Simulation'} "
                       "interface")
    return iface


def instantiate(md, unzipdir, interface: str, instance_name: str, log: FMULog, logging_on: bool = True):
    """Load an extracted FMU's binary and instantiate it, its log messages going to ``log``.

    Parameters
    ----------
    md : fmpy.model_description.ModelDescription
        The FMU's model description (FMI 2.0 or 3.0).
    unzipdir : str or pathlib.Path
        The folder the FMU was extracted to.
    interface : str
        ``"CS"`` (Co-Simulation) or ``"ME"`` (Model Exchange).
    instance_name : str
        The instance's name.
    log : FMULog
        Receives the FMU's log messages (nothing is printed).
    logging_on : bool
        The ``loggingOn`` argument of the FMU's instantiate function.

    Returns
    -------
    fmpy.fmi2.FMU2Slave, FMU2Model, fmpy.fmi3.FMU3Slave or FMU3Model
        The instantiated fmpy object; ``.component`` is the instance pointer. Free it with
        ``freeInstance()`` and then ``log.release()``.

    Raises
    ------
    FMUError
        As :func:`interface_of`.
    Exception
        What fmpy raises when the binary does not load or the FMU does not instantiate (a library that
        loaded stays loaded: unloading a Python FMU's half-initialised interpreter state is not safe).
    """
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    from fmpy.fmi3 import FMU3Model, FMU3Slave

    iface = interface_of(md, interface, instance_name)
    fmi = fmi_major(md)
    cls = {(2, "ME"): FMU2Model, (2, "CS"): FMU2Slave, (3, "ME"): FMU3Model, (3, "CS"): FMU3Slave}[(fmi, interface)]
    fmu = cls(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=iface.modelIdentifier,
              instanceName=instance_name)     # loads the binary: may fail too
    if fmi == 2:
        fmu.instantiate(callbacks=_fmi2_callbacks(log), loggingOn=logging_on)   # fmpy keeps the callbacks
    else:
        fmu.instantiate(loggingOn=logging_on, logMessage=log._fmi3_callback)
    return fmu


def initialize(fmu, fmi: int, start_time: float = 0.0) -> None:
    """Take an instantiated FMU through initialisation at ``start_time`` (FMI 2: ``setupExperiment``
    first; FMI 3: the start time is an argument of ``enterInitializationMode``).

    Parameters
    ----------
    fmu : fmpy.fmi2.FMU2Slave, FMU2Model, fmpy.fmi3.FMU3Slave or FMU3Model
        The instance, just instantiated.
    fmi : int
        Its FMI major version (:func:`fmi_major`).
    start_time : float
        The start time (s).
    """
    if fmi == 2:
        fmu.setupExperiment(startTime=start_time)
        fmu.enterInitializationMode()
    else:
        fmu.enterInitializationMode(startTime=start_time)
    fmu.exitInitializationMode()


def open_slave(path, instance_name: str, start_time: float = 0.0):
    """A Co-Simulation instance of an FMU file on plain fmpy (its default callbacks, logging off), initialised.

    For scripts and test hosts that drive one FMU by hand; the master and the analysis instantiate
    with :func:`instantiate` and their own log.

    Parameters
    ----------
    path : str or pathlib.Path
        The .fmu file (FMI 2.0 or 3.0).
    instance_name : str
        The instance's name.
    start_time : float
        The start time (s).

    Returns
    -------
    tuple
        (model description, the folder it was extracted to, the fmpy FMU2Slave / FMU3Slave in step mode).
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    unzipdir = extract(str(path))
    fmi = fmi_major(md)
    fmu = (FMU2Slave if fmi == 2 else FMU3Slave)(guid=md.guid, unzipDirectory=unzipdir, instanceName=instance_name,
                                                 modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    initialize(fmu, fmi, start_time)
    return md, unzipdir, fmu


# --------------------------------------------------------------------------
# typed values
# --------------------------------------------------------------------------

def _typed(type_: str, value: Any) -> Any:
    if type_ in FLOAT_TYPES:
        if isinstance(value, bool):
            raise TypeError(value)  # internal
        return float(value)
    if type_ == "Boolean":
        if isinstance(value, str):
            if value.lower() not in ("true", "false", "1", "0"):
                raise ValueError(value)  # internal
            return value.lower() in ("true", "1")
        return bool(value)
    if type_ == "String":
        return str(value)
    if isinstance(value, bool) or float(value) != int(float(value)):
        raise ValueError(value)  # internal
    return int(float(value))


def convert(var, value: Any, where: str, origin: str | None = None, finite: bool = False) -> Any:
    """A value as an FMU variable's type, checked against the variable's min and max.

    Parameters
    ----------
    var : fmpy.model_description.ScalarVariable
        The variable (its ``type``, ``min`` and ``max``); an FMI 3 array's elements share its type and range.
    value : float, int, bool or str
        The value: a number, a bool, or text (``"true"``/``"false"``/``"1"``/``"0"`` for a Boolean).
    where : str
        The variable as the messages name it, e.g. ``plant.base.mass``.
    origin : str, optional
        Where the value comes from (an .ssv file, ``override``), named in the messages.
    finite : bool
        Refuse NaN and infinite floating-point values too.

    Returns
    -------
    float, int, bool or str
        float for Real / Float64 / Float32, bool for Boolean, str for String, int for the integer types
        and Enumeration (a whole number only: 2.0 is 2, 2.5 is refused).

    Raises
    ------
    VariableValueError
        The value is not one of the type (a bool for a Real, 2.5 for an Integer, text that is no number),
        not finite when ``finite`` asks for it, or below the variable's min or above its max.
    """
    src = f" ({origin})" if origin else ""
    try:
        converted = _typed(var.type, value)
    except (TypeError, ValueError, OverflowError):
        raise VariableValueError(f"{where} is {var.type}; {value!r}{src} is not a valid value") from None
    if isinstance(converted, (bool, str)):
        return converted
    if finite and not math.isfinite(converted):
        raise VariableValueError(f"{where}: value must be finite, got {value!r}{src}")
    for bound, below in ((var.min, True), (var.max, False)):
        if bound is None:
            continue
        limit = float(bound)
        if (converted < limit) if below else (converted > limit):
            side = "below its minimum" if below else "above its maximum"
            raise VariableValueError(f"{where} = {converted!r}{src} is {side} {bound}")
    return converted
