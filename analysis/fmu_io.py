"""A small, version-neutral driver of FMI 2.0 and 3.0 FMUs for the analysis.

It opens a Model Exchange or Co-Simulation instance, sets start values before
initialisation, and then gets and sets variables by name (scalar names such
as ``base.r[1]``, or elements of FMI 3 arrays addressed the same way). Model
Exchange instances are left in continuous-time mode, ready for
set-states/get-derivatives; Co-Simulation instances in step mode.

Loading, instantiating, the FMU's log and the conversion of a value to a
variable's type are :mod:`satfmu.ssp.fmi`'s, as for the co-simulation master;
this module adds what the analysis needs: names resolved to value references
(FMI 3 array elements too), Model Exchange states and derivatives, and
directional derivatives.
"""
from __future__ import annotations

import math
import re
import shutil
from ctypes import POINTER, c_double
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description

from satfmu.ssp.fmi import INTERFACES, FMULog, accessor, convert, fmi_major, instantiate, interface_of

from ..errors import FMUError  # the error family's kind, raised (and re-exported) here

_ELEMENT = re.compile(r"^(.*)\[(\d+(?:,\d+)*)\]$")
_REALS = ("Real", "Float64")


@dataclass(frozen=True)
class Ref:
    """Where one scalar lives: value reference, FMI type, element index in an FMI 3 array (None: scalar)."""
    vr: int
    type: str
    index: int | None
    size: int
    variable: object


class VariableIndex:
    """Name -> :class:`Ref` for every scalar of a model description (FMI 3 arrays flattened row-major)."""

    def __init__(self, md):
        self.md = md
        self.by_name = {v.name: v for v in md.modelVariables}
        self._cache: dict[str, Ref] = {}

    def ref(self, name: str) -> Ref:
        cached = self._cache.get(name)
        if cached is None:
            cached = self._cache[name] = self._resolve(name)
        return cached

    def _resolve(self, name: str) -> Ref:
        v = self.by_name.get(name)
        if v is not None:
            size = int(np.prod([int(d.start) for d in v.dimensions])) if v.dimensions else 1
            return Ref(v.valueReference, v.type, None if not v.dimensions else 0, size, v) if size == 1 \
                else self._array_error(name, v)
        m = _ELEMENT.match(name)
        if m and m.group(1) in self.by_name:
            v = self.by_name[m.group(1)]
            if not v.dimensions:
                raise FMUError(f"{name}: {m.group(1)} is a scalar, not an array")
            dims = [int(d.start) for d in v.dimensions]
            idx = [int(k) - 1 for k in m.group(2).split(",")]
            if len(idx) != len(dims) or any(not 0 <= k < n for k, n in zip(idx, dims)):
                raise FMUError(f"{name}: index out of the array's dimensions {dims}")
            return Ref(v.valueReference, v.type, int(np.ravel_multi_index(idx, dims)), int(np.prod(dims)), v)
        raise FMUError(f"{name}: no such variable in {self.md.modelName}")

    @staticmethod
    def _array_error(name, v):
        raise FMUError(f"{name}: an array variable; address one element as {name}[i]")

    def nominal(self, name: str) -> float:
        """The variable's nominal value (1 if none is declared)."""
        v = self.ref(name).variable
        nominal = getattr(v, "nominal", None)
        if nominal is None and getattr(v, "declaredType", None) is not None:
            nominal = v.declaredType.nominal
        try:
            value = abs(float(nominal))
        except (TypeError, ValueError):
            return 1.0
        return value if math.isfinite(value) and value > 0.0 else 1.0


class Instance:
    """One instantiated, initialised FMU (Model Exchange or Co-Simulation; FMI 2 or 3).

    Parameters
    ----------
    path : str or Path
        The .fmu file.
    interface : str, optional
        ``"ME"`` (Model Exchange, default) or ``"CS"`` (Co-Simulation).
    start_values : dict, optional
        Variable name -> value, set before initialisation.
    start_time : float, optional
        The start time (s, default 0).
    instance_name : str, optional
        The FMU instance's name.

    Raises
    ------
    FMUError
        When the file is missing, the interface unknown, a start value's name not a variable, or the
        event iteration at initialisation does not converge.
    """

    def __init__(self, path: str | Path, interface: str = "ME", start_values: dict | None = None,
                 start_time: float = 0.0, instance_name: str = "satfmu_analysis"):
        path = Path(path)
        if not path.is_file():
            raise FMUError(f"{path}: no such FMU (build it with `satfmu build`)")
        if interface not in INTERFACES:
            raise FMUError(f"interface: 'ME' or 'CS', got {interface!r}")
        self.md = read_model_description(str(path))
        self.version = fmi_major(self.md)
        self.interface_description = interface_of(self.md, interface, str(path))
        self.interface = interface
        self.path = path
        self.vars = VariableIndex(self.md)
        self.time = float(start_time)
        self._unzipdir = extract(str(path))
        #: the FMU's last log messages (kept, not printed)
        self.log = FMULog()
        self._alive = False
        try:
            self.fmu = instantiate(self.md, self._unzipdir, interface, instance_name, self.log, logging_on=False)
            self._alive = True
            if self.version == 2:
                self.fmu.setupExperiment(startTime=self.time)
            self.set(start_values or {})
            if self.version == 2:
                self.fmu.enterInitializationMode()
            else:
                self.fmu.enterInitializationMode(startTime=self.time)
            self.fmu.exitInitializationMode()
            if interface == "ME":
                self._event_iteration()
                self.fmu.enterContinuousTimeMode()
                self._init_states()
        except Exception:
            self.close()
            raise

    # ------------------------------------------------------------------ plumbing
    def _event_iteration(self):
        for _ in range(100):
            if self.version == 2:
                more = self.fmu.newDiscreteStates()[0]
            else:
                more = self.fmu.updateDiscreteStates()[0]
            if not more:
                return
        raise FMUError("event iteration at initialisation did not converge in 100 iterations")

    def _init_states(self):
        ders = self.md.derivatives
        self.state_names = []
        for unknown in ders:
            state = unknown.variable.derivative
            if state is None:
                raise FMUError(f"{unknown.variable.name}: a derivative without its state")
            dims = [int(d.start) for d in state.dimensions] if state.dimensions else []
            if dims:
                for idx in np.ndindex(*dims):
                    self.state_names.append(state.name + "[" + ",".join(str(k + 1) for k in idx) + "]")
            else:
                self.state_names.append(state.name)
        self.derivative_vrs = [u.variable.valueReference for u in ders]
        self.nx = len(self.state_names)
        self._x = np.zeros(self.nx)
        self._dx = np.zeros(self.nx)
        self._px = self._x.ctypes.data_as(POINTER(c_double))
        self._pdx = self._dx.ctypes.data_as(POINTER(c_double))

    def close(self):
        if self._alive:
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.freeInstance()
            self.log.release()
            self._alive = False
        if getattr(self, "_unzipdir", None):
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ values
    def _get_raw(self, vr: int, typ: str, n: int):
        getter = accessor(self.fmu, self.version, typ, "get")
        return getter([vr]) if self.version == 2 else getter([vr], nValues=n)

    def _set_raw(self, vr: int, typ: str, values: list):
        accessor(self.fmu, self.version, typ, "set")([vr], values)

    def set(self, values: dict):
        """Set variables by name.

        Parameters
        ----------
        values : dict
            ``{name: value}``; each value is converted to its variable's type and checked against its
            range (:func:`satfmu.ssp.fmi.convert`); floating-point values must be finite.

        Raises
        ------
        FMUError
            An unknown name, or a value that is not one of its variable's type, not finite or out of range.
        """
        arrays: dict[int, tuple[Ref, dict]] = {}
        real_vrs, real_values = [], []
        for name, value in values.items():
            ref = self.vars.ref(name)
            value = convert(ref.variable, value, name, finite=True)     # a VariableValueError is an FMUError
            if ref.index is None and ref.type in _REALS:
                real_vrs.append(ref.vr)
                real_values.append(value)
            elif ref.index is None:
                self._set_raw(ref.vr, ref.type, [value])
            else:
                arrays.setdefault(ref.vr, (ref, {}))[1][ref.index] = value
        if real_vrs:
            (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(real_vrs, real_values)
        for vr, (ref, items) in arrays.items():
            current = list(self._get_raw(vr, ref.type, ref.size))
            for k, v in items.items():
                current[k] = v
            self._set_raw(vr, ref.type, current)

    def get(self, names) -> np.ndarray:
        """Values of Real variables by name, as a float array (scalars read in one FMI call)."""
        refs = [self.vars.ref(n) for n in names]
        out = np.empty(len(refs))
        scalar = [i for i, r in enumerate(refs) if r.index is None]
        if scalar:
            vrs = [refs[i].vr for i in scalar]
            if any(refs[i].type not in _REALS for i in scalar):
                bad = next(names[i] for i in scalar if refs[i].type not in _REALS)
                raise FMUError(f"{bad}: get() reads Real variables only")
            out[scalar] = self.fmu.getReal(vrs) if self.version == 2 else self.fmu.getFloat64(vrs)
        for i, r in enumerate(refs):
            if r.index is not None:
                out[i] = self._get_raw(r.vr, r.type, r.size)[r.index]
        return out

    # ------------------------------------------------------------------ Model Exchange
    def evaluate(self, x: np.ndarray, inputs: dict, outputs) -> tuple[np.ndarray, np.ndarray]:
        """Set states and inputs, return (state derivatives, outputs) at the instance's time."""
        if self.interface != "ME":
            raise FMUError("evaluate needs a Model Exchange instance")
        self.fmu.setTime(self.time)
        self._x[:] = x
        self.fmu.setContinuousStates(self._px, self.nx)
        self.set(inputs)
        if self.version == 2:
            self.fmu.getDerivatives(self._pdx, self.nx)
        else:
            self.fmu.getContinuousStateDerivatives(self._pdx, self.nx)
        return self._dx.copy(), self.get(outputs)

    def states(self) -> np.ndarray:
        self.fmu.getContinuousStates(self._px, self.nx)
        return self._x.copy()

    def state_nominals(self) -> np.ndarray:
        nominal = np.zeros(self.nx)
        self.fmu.getNominalsOfContinuousStates(nominal.ctypes.data_as(POINTER(c_double)), self.nx)
        return np.where(np.isfinite(nominal) & (nominal > 0.0), np.abs(nominal), 1.0)

    @property
    def provides_directional_derivatives(self) -> bool:
        d = self.interface_description
        return bool(getattr(d, "providesDirectionalDerivative", False)
                    or getattr(d, "providesDirectionalDerivatives", False))

    def directional_derivative(self, unknowns, knowns, seed) -> np.ndarray:
        """d(unknowns) for a change `seed` of `knowns` (names), from the FMU's directional derivatives."""
        u = [self.vars.ref(n) for n in unknowns]
        k = [self.vars.ref(n) for n in knowns]
        if any(r.index is not None for r in u + k):
            raise FMUError("directional derivatives of FMI 3 array elements are not supported")
        # fmpy's FMI 2 and FMI 3 classes take (unknown vrs, known vrs, seed) in the same order
        return np.array(self.fmu.getDirectionalDerivative([r.vr for r in u], [r.vr for r in k], list(seed)))

    # ------------------------------------------------------------------ Co-Simulation
    def do_step(self, h: float):
        if self.interface != "CS":
            raise FMUError("do_step needs a Co-Simulation instance")
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h
