"""Test driver of the CombinedSystem plant FMU on fmpy's low-level classes
(FMI 2.0 or 3.0, Co-Simulation or Model Exchange) that keeps every log
message the FMU sends, so tests can check statuses and messages.
"""
from __future__ import annotations

import ctypes
from functools import lru_cache
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Model, FMU3Slave

__all__ = ["Plant", "FMICallException", "cs_rows", "names"]

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def names(prefix: str, n: int) -> list[str]:
    return [f"{prefix}[{i}]" for i in range(1, n + 1)]


@lru_cache(maxsize=None)
def _open(fmu: str):
    """Model description and extracted folder of an .fmu (or an already extracted folder)."""
    md = read_model_description(fmu)
    return md, (fmu if Path(fmu).is_dir() else extract(fmu))


class Plant:
    """One instance. `start` values are set after instantiation, before initialization."""

    def __init__(self, fmu: str | Path, interface: str = "CS", name: str = "plant", start: dict | None = None,
                 start_time: float = 0.0, initialize: bool = True):
        self.md, unzipdir = _open(str(fmu))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.me = interface == "ME"
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log: list[tuple[int, str]] = []
        kw = dict(guid=self.md.guid, unzipDirectory=unzipdir, instanceName=name,
                  modelIdentifier=(self.md.modelExchange if self.me else self.md.coSimulation).modelIdentifier)
        if self.fmi3:
            self.fmu = (FMU3Model if self.me else FMU3Slave)(**kw)
            self.fmu.instantiate(logMessage=self._log3)
        else:
            self.fmu = (FMU2Model if self.me else FMU2Slave)(**kw)
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(self._log2)
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_libc.calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(_libc.free)
            self._callbacks = cb
            self.fmu.instantiate(callbacks=cb)
        self.time = start_time
        self.nx = sum(1 for v in self.md.modelVariables if v.derivative is not None)
        if not self.fmi3:
            self.fmu.setupExperiment(startTime=start_time)
        if start:
            self.set(start)
        if initialize:
            self.initialize()

    # logging -------------------------------------------------------------
    def _log2(self, env, instance, status, category, message):
        self.log.append((int(status), message.decode()))

    def _log3(self, env, status, category, message):
        self.log.append((int(status), message.decode()))

    @property
    def last_message(self) -> str:
        return self.log[-1][1] if self.log else ""

    # life cycle ------------------------------------------------------------
    def initialize(self):
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=self.time)
        else:
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        if self.me:
            self.next_event = self.update_discrete_states()
            self.fmu.enterContinuousTimeMode()

    def free(self):
        self.fmu.freeInstance()

    # variables -----------------------------------------------------------------
    def vr(self, names_: list[str]) -> list[int]:
        return [self.vars[n].valueReference for n in names_]

    def set(self, values: dict):
        reals = {k: v for k, v in values.items() if self.vars[k].type in ("Real", "Float64")}
        bools = {k: v for k, v in values.items() if self.vars[k].type == "Boolean"}
        ints = {k: v for k, v in values.items() if self.vars[k].type in ("Integer", "Int32")}
        if ints:
            (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(self.vr(list(ints)), [int(v) for v in ints.values()])
        if reals:
            vrs, vals = self.vr(list(reals)), [float(v) for v in reals.values()]
            (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vrs, vals)
        if bools:
            self.fmu.setBoolean(self.vr(list(bools)), [bool(v) for v in bools.values()])

    def get(self, names_: list[str]) -> np.ndarray:
        vrs = self.vr(names_)
        return np.array((self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal)(vrs))

    # Co-Simulation ---------------------------------------------------------------
    def step(self, h: float, t: float | None = None):
        t = self.time if t is None else t
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.time = t + h

    # Model Exchange --------------------------------------------------------------
    def set_time(self, t: float):
        self.fmu.setTime(t)
        self.time = t

    def states(self) -> np.ndarray:
        x = (ctypes.c_double * self.nx)()
        self.fmu.getContinuousStates(x, self.nx)
        return np.array(x)

    def set_states(self, x):
        arr = (ctypes.c_double * self.nx)(*x)
        self.fmu.setContinuousStates(arr, self.nx)

    def derivatives(self) -> np.ndarray:
        dx = (ctypes.c_double * self.nx)()
        if self.fmi3:
            self.fmu.getContinuousStateDerivatives(dx, self.nx)
        else:
            self.fmu.getDerivatives(dx, self.nx)
        return np.array(dx)

    def update_discrete_states(self) -> float | None:
        """In event mode: fmi2NewDiscreteStates / fmi3UpdateDiscreteStates; the next time event (None: none)."""
        info = (self.fmu.updateDiscreteStates if self.fmi3 else self.fmu.newDiscreteStates)()
        return info[5] if info[4] else None

    # FMU state ---------------------------------------------------------------
    def get_state(self):
        return self.fmu.getFMUState() if self.fmi3 else self.fmu.getFMUstate()

    def set_state(self, state):
        (self.fmu.setFMUState if self.fmi3 else self.fmu.setFMUstate)(state)

    def free_state(self, state):
        (self.fmu.freeFMUState if self.fmi3 else self.fmu.freeFMUstate)(state)

    def serialize(self, state) -> bytes:
        return bytes((self.fmu.serializeFMUState if self.fmi3 else self.fmu.serializeFMUstate)(state))

    def deserialize(self, data: bytes):
        return (self.fmu.deserializeFMUState if self.fmi3 else self.fmu.deSerializeFMUstate)(data)


def cs_rows(fmu, start: dict, outputs: list[str], steps: int, h: float) -> np.ndarray:
    """The outputs after each of ``steps`` Co-Simulation steps of ``h`` of a fresh instance with the start
    values ``start``: (steps, len(outputs))."""
    p = Plant(fmu, start=start)
    rows = []
    for _ in range(steps):
        p.step(h)
        rows.append(p.get(outputs))
    p.free()
    return np.array(rows)
