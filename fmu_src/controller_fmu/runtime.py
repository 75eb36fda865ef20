"""What both BaseController FMU classes (FMI 2.0 and FMI 3.0) delegate to.

:class:`ControllerInstance` holds the parameter values, the inputs and the held
outputs of one FMU instance and drives a :class:`~satfmu.controller.ccontroller.NativeController`
(the controller numerics in C, ``fmu_src/core/satctl.c``, in the bundled ``lib/libsatdyn.so``; nothing
the runtime imports needs SciPy):

* ``__init__`` is cheap (pythonfmu instantiates the class at build time to write
  the modelDescription): it reads the parameter set for the start values only;
* the mission is planned (in C, tens of milliseconds) when initialisation ends
  (or when an output is read during initialisation), after every parameter has
  been set; bad parameters
  raise :class:`FmuError`, whose message pythonfmu hands to the FMI logger
  (the call returns fmi2Fatal / fmi3Fatal; the host keeps running);
* ``do_step(t, h)`` computes the outputs for the interval [t, t + h] from the
  inputs at t (the planned joint motion at t, the control wrench and its
  allocation) and holds them: in a Gauss-Seidel master (controller first) the
  plant applies them over the same step, in a Jacobi master one step later;
* the measurement (``sensor.*``: noise, bias, delay) starts afresh from its seed
  when initialisation begins and ends; the outputs shown during initialisation
  are those of the first step (the sensor is not advanced by them);
* ``get_state`` / ``set_state`` round-trip everything needed to resume: the
  parameters, inputs, held outputs, time and phase, and the sensor (noise stream
  and delay line: the raw bytes of the C ``satctl_sensor``, base64 in the JSON
  state); the plan is rebuilt from the parameters.

It is one module because it is what the FMU classes bundle and delegate to:
the instance, its entry points and its state's serialisation are one FMU's behaviour, and the
pythonfmu FMUs carry this file as their runtime.
"""
from __future__ import annotations

import base64
import binascii
import ctypes
import hashlib
import json
import math
from pathlib import Path

import numpy as np

from ...errors import FMUError
from ...controller.ccontroller import NativeController, SatctlOutputs
from ...controller.planning import PlanningError
from ...controller.settings import ControllerSettings, SettingsError
from ...plant.parameters import load_parameters
from . import guard
from .variables import UNITS, VARIABILITY, VARIABLES, Variable, input_starts  # noqa: F401 (UNITS: the slaves read it here)

# Read once, when the module is imported: a host that instantiates the FMU again after deleting
# the first extraction directory (fmpy.simulate_fmu does) gets this module from sys.modules.
#: the C core's shared library inside an FMU's resources (absent in the source tree: built on demand)
_BUNDLED_LIBRARY = Path(__file__).resolve().parents[2] / "lib" / "libsatdyn.so"
LIBRARY = str(_BUNDLED_LIBRARY) if _BUNDLED_LIBRARY.is_file() else None
#: the parameter set (start values, the controller's model)
PARAMETERS = load_parameters()

INPUT_NAMES = [v.name for v in VARIABLES if v.causality == "input"]

#: the C output struct as one float64 vector: offset of each field (satctl_outputs is all doubles)
OUTPUT_FIELDS = {name: getattr(SatctlOutputs, name).offset // 8 for name, _ in SatctlOutputs._fields_}
N_OUTPUT_VALUES = ctypes.sizeof(SatctlOutputs) // 8
#: where each output variable's field (a ControllerOutputs attribute) starts in that vector
_OUTPUT_START = {**OUTPUT_FIELDS, "cmd_F": OUTPUT_FIELDS["cmd"], "cmd_T": OUTPUT_FIELDS["cmd"] + 3,
                 "ff_F": OUTPUT_FIELDS["ff"], "ff_T": OUTPUT_FIELDS["ff"] + 3,
                 "target_r": OUTPUT_FIELDS["target"], "target_euler": OUTPUT_FIELDS["target"] + 3}


def output_index(var: Variable) -> int:
    """The position of an output variable in the flat output vector (the C ``satctl_outputs``)."""
    return _OUTPUT_START[var.field] + var.index


#: the output variable's name at each position of the flat output vector
OUTPUT_NAMES = {output_index(v): v.name for v in VARIABLES if v.causality == "output"}
#: relative tolerance of doStep's communication point against the FMU's time (as the native FMUs)
TIME_TOLERANCE = 1e-9


def _flat(outputs: SatctlOutputs) -> np.ndarray:
    """The struct's doubles as one numpy vector (a view)."""
    return np.ctypeslib.as_array((ctypes.c_double * N_OUTPUT_VALUES).from_buffer(outputs))


DESCRIPTION = ("Base pose controller of the dual-arm space robot transposing a captured satellite "
               "(Hu et al., Sensors 2026): quintic mission planning and inverse kinematics of both arms at "
               "initialisation, FF+PD / PD / Backstepping, thruster and reaction-wheel allocation. "
               "doStep(t, h) computes the outputs for [t, t+h] from the inputs at t and holds them.")


class FmuError(FMUError):
    """An FMU call cannot be served; the message names the variable and its value."""


# kinds of value references (ControllerInstance.bind)
_UNKNOWN, _OTHER_TYPE, _OUTPUT, _INPUT, _SCALAR, _MIXED = -2, -1, 0, 1, 2, 3


#: every method the pythonfmu / pythonfmu3 binaries call on a slave instance (those a class has are
#: guarded; the binaries also call _get_log_queue, and _fmu_state_to_bytes / _from_bytes on the class)
PYTHONFMU_ENTRY_POINTS = (
    "setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step", "terminate",
    "update_discrete_states", "_get_fmu_state", "_set_fmu_state",
    "get_real", "get_integer", "get_boolean", "get_string", "set_real", "set_integer", "set_boolean", "set_string",
    "get_float64", "get_int32", "get_int64", "get_uint64", "set_float64", "set_int32", "set_int64", "set_uint64",
    "get_number_of_event_indicators", "get_event_indicators", "get_number_of_continuous_states",
    "get_continuous_states", "set_continuous_states", "get_continuous_state_derivatives",
    "get_nominals_of_continuous_states", "set_time",
)


def install_entry_points(cls, error_status) -> None:
    """Give a pythonfmu / pythonfmu3 slave class (with ``self._instance``, a :class:`ControllerInstance`)
    the entry points pythonfmu calls, and guard every one of them (``guard.py``: no exception,
    interrupt or teardown of pythonfmu's binary may crash the host):

    * setup, initialisation, terminate and the FMU state forward to the instance; the value accessors
      are the class's own; ``do_step`` stays in the class body (pythonfmu declares it abstract);
    * every entry point in :data:`PYTHONFMU_ENTRY_POINTS` the class has is :func:`guard.guarded`:
      an exception is logged with ``error_status`` and re-raised (pythonfmu returns fmi2Fatal /
      fmi3Fatal) after the compensation of pythonfmu's double release;
    * ``__init__`` never raises when the binary calls it, and installs the interrupt and exit guards;
    * the FMU state's (de)serialization never raises (it has no instance to protect).

    Parameters
    ----------
    cls : type
        The slave class (a pythonfmu ``Fmi2Slave`` or pythonfmu3 ``Fmi3Slave`` subclass), changed in place.
    error_status : object
        The log status of a failure (``Fmi2Status.error`` or ``Fmi3Status.error``).
    """
    def setup_experiment(self, start_time, *args):
        self._instance.setup_experiment(start_time)

    def enter_initialization_mode(self):
        self._instance.enter_initialization_mode()

    def exit_initialization_mode(self):
        self._instance.exit_initialization_mode()

    def terminate(self):
        self._instance.terminate()

    def _get_fmu_state(self):
        return self._instance.get_state()

    def _set_fmu_state(self, state):
        self._instance.set_state(state)

    for method in (setup_experiment, enter_initialization_mode, exit_initialization_mode, terminate,
                   _get_fmu_state, _set_fmu_state):
        method.__qualname__ = f"{cls.__name__}.{method.__name__}"
        setattr(cls, method.__name__, method)
    for name in PYTHONFMU_ENTRY_POINTS:
        method = getattr(cls, name, None)
        if callable(method) and not hasattr(method, "__wrapped__"):
            setattr(cls, name, guard.guarded(method, error_status))
    cls.__init__ = guard.binary_init(cls.__init__, error_status)
    cls._get_log_queue = guard.get_log_queue
    cls._fmu_state_to_bytes = staticmethod(state_to_bytes)
    cls._fmu_state_from_bytes = staticmethod(state_from_bytes)


class ControllerInstance:
    """Parameters, inputs and held outputs of one controller FMU instance."""

    def __init__(self):
        self.params = PARAMETERS
        self.settings = ControllerSettings.from_parameters(self.params)
        self.inputs = input_starts(self.params)
        self._zero = _flat(SatctlOutputs())          # the outputs before a controller exists: zeros
        #: the held outputs: a view on the C controller's output struct (or the zeros)
        self.outputs = self._zero
        self.controller: NativeController | None = None
        self._built_for: dict | None = None
        self.start_time = 0.0
        self.time = 0.0
        self.phase = "instantiated"      # -> "initialization" -> "stepping" -> "terminated"
        #: the start time is known: FMI 2's setupExperiment gives it, pythonfmu3 0.3.4 never passes FMI 3's
        #: startTime on (its first doStep's communication point is taken instead)
        self._time_known = False
        #: why the held outputs are not handed out (one is not a finite number), None: they are
        self._bad_output: str | None = None
        self._dirty = True
        self._unchecked = True           # inputs changed since they were last found finite
        self.warnings: list[str] = []    # for the FMU's logger (take_warnings)
        self._tracking_warned = False
        # vectorised access (bind): value reference -> kind and position, the last requests' plans
        self._kind = np.full(0, _UNKNOWN, dtype=np.int8)
        self._pos = np.zeros(0, dtype=np.intp)
        self._scalar: dict = {}
        self._type_name = "Real"
        self._get_plan: tuple = (None, None)
        self._set_plan: tuple = (None, None)

    # ------------------------------------------------------------------ variable access
    def attributes(self, var: Variable, causality_enum, variability_enum) -> dict:
        """Keyword arguments of a pythonfmu / pythonfmu3 variable for ``var`` (the enums of that FMI version)."""
        return dict(causality=causality_enum[var.causality],
                    variability=variability_enum[VARIABILITY[var.causality]],
                    description=var.description, getter=self.getter(var), setter=self.setter(var))

    def getter(self, var: Variable):
        if var.causality == "parameter":
            if var.index is None:
                return lambda: getattr(self.settings, var.field)
            return lambda: float(getattr(self.settings, var.field)[var.index])
        if var.causality == "input":
            return lambda: float(self.inputs[var.index])

        def output():
            if self.phase not in _HELD and self._dirty:
                self.refresh()
            if self._bad_output is not None:
                raise FmuError(self._bad_output)
            return float(self.outputs[k])
        k = output_index(var)
        return output

    def setter(self, var: Variable):
        if var.causality == "output":
            return None
        if var.causality == "input":
            def set_input(value):
                self.inputs[var.index] = value
                self._dirty = self._unchecked = True
            return set_input

        def set_parameter(value):
            if self.phase in _HELD:
                raise FmuError(f"{var.name}: a fixed parameter cannot be set after initialisation "
                               f"(tried {value!r} at t = {self.time:g} s)")
            if var.index is None:
                if var.type == "Integer":
                    value = int(value)
                setattr(self.settings, var.field, value)
            else:
                getattr(self.settings, var.field)[var.index] = value
            self._dirty = True
        return set_parameter

    # ------------------------------------------------------------------ vectorised value access
    def bind(self, variables: dict, real_type, type_name: str) -> None:
        """Index the slave's registered variables (pythonfmu's ``vars``: value reference -> variable)
        for :meth:`get_values` / :meth:`set_values`, the FMU's fmi2Get/SetReal and fmi3Get/SetFloat64:
        an output reads the held output vector (the C output struct) and an input the input vector
        by position; other Reals (parameters, FMI 3's ``time``) go through their getter / setter;
        variables of another type (``type_name`` names the accessor's type) are refused."""
        by_name = {v.name: v for v in VARIABLES}
        n = max(variables, default=-1) + 1
        self._kind = np.full(n, _UNKNOWN, dtype=np.int8)
        self._pos = np.zeros(n, dtype=np.intp)
        self._scalar = {}
        self._type_name = type_name
        for vr, sv in variables.items():
            var = by_name.get(sv.name)
            if not isinstance(sv, real_type):
                self._kind[vr] = _OTHER_TYPE
            elif var is not None and var.causality == "output":
                self._kind[vr], self._pos[vr] = _OUTPUT, output_index(var)
            elif var is not None and var.causality == "input":
                self._kind[vr], self._pos[vr] = _INPUT, var.index
            else:
                self._kind[vr] = _SCALAR
            self._scalar[vr] = sv
        self._get_plan = self._set_plan = (None, None)

    def _kinds(self, vrs: list) -> np.ndarray:
        """The kinds of ``vrs``, after checking that each is a variable of the accessor's type."""
        refs = np.asarray(vrs, dtype=np.int64).reshape(-1)
        known = (refs >= 0) & (refs < len(self._kind))
        kinds = np.full(len(refs), _UNKNOWN, dtype=np.int8)
        kinds[known] = self._kind[refs[known]]
        bad = np.flatnonzero(kinds < 0)
        if bad.size:
            vr = int(refs[bad[0]])
            if kinds[bad[0]] == _UNKNOWN:
                raise FmuError(f"value reference {vr}: no such variable")
            raise FmuError(f"value reference {vr} ({self._scalar[vr].name}) is not of type {self._type_name}")
        return kinds

    def _plan(self, vrs: list, kinds: np.ndarray, kind: int):
        """How to serve a request: (kind, positions) when every reference has that kind (positions None
        for the whole vector in order, a slice when contiguous), else ("mixed", vrs)."""
        if len(vrs) and np.all(kinds == kind):
            pos = self._pos[np.asarray(vrs, dtype=np.intp)]
            size = len(self.outputs) if kind == _OUTPUT else len(self.inputs)
            if len(pos) == size and np.array_equal(pos, np.arange(size)):
                return kind, None
            if np.array_equal(pos, np.arange(pos[0], pos[0] + len(pos))):
                return kind, slice(int(pos[0]), int(pos[0]) + len(pos))
            return kind, pos
        return _MIXED, [int(vr) for vr in vrs]

    def get_values(self, vrs: list) -> list:
        """The values of ``vrs`` (fmi2GetReal / fmi3GetFloat64): one vectorised read when they are all
        outputs or all inputs. During initialisation outputs follow the parameters and inputs."""
        last, plan = self._get_plan
        if vrs != last:
            plan = self._plan(vrs, self._kinds(vrs), _OUTPUT)
            self._get_plan = (list(vrs), plan)
        kind, pos = plan
        if kind == _OUTPUT:
            if self._dirty and self.phase not in _HELD:
                self.refresh()
            if self._bad_output is not None:
                raise FmuError(self._bad_output)
            out = self.outputs
            return out.tolist() if pos is None else out[pos].tolist()
        if kind == _INPUT:
            return self.inputs[pos].tolist()
        return [self._get_one(vr) for vr in pos]

    def _get_one(self, vr: int) -> float:
        kind = self._kind[vr]
        if kind == _OUTPUT:
            if self._dirty and self.phase not in _HELD:
                self.refresh()
            if self._bad_output is not None:
                raise FmuError(self._bad_output)
            return float(self.outputs[self._pos[vr]])
        if kind == _INPUT:
            return float(self.inputs[self._pos[vr]])
        return float(self._scalar[vr].getter())

    def set_values(self, vrs: list, values: list) -> None:
        """Set ``vrs`` to ``values`` (fmi2SetReal / fmi3SetFloat64): one vectorised write when they are
        all inputs. Every reference is checked before anything is set (unknown, not of this type, an
        output, a fixed parameter after initialisation); non-finite inputs fail the next doStep."""
        if len(values) != len(vrs):
            raise FmuError(f"{len(vrs)} value references but {len(values)} values")
        if self.phase == "terminated":
            raise FmuError(f"set must not be called in state Terminated (after terminate, t = {self.time:g} s)")
        last, plan = self._set_plan
        if vrs != last:
            kinds = self._kinds(vrs)
            for vr in np.asarray(vrs, dtype=np.int64)[kinds == _OUTPUT][:1]:
                raise FmuError(f"{self._scalar[int(vr)].name}: an output cannot be set")
            plan = self._plan(vrs, kinds, _INPUT)
            if plan[0] == _MIXED:
                for vr in plan[1]:
                    if self._kind[vr] == _SCALAR and self._scalar[vr].setter is None:
                        raise FmuError(f"{self._scalar[vr].name} cannot be set")
            else:
                self._set_plan = (list(vrs), plan)
        kind, pos = plan
        if kind == _INPUT:
            self.inputs[slice(None) if pos is None else pos] = values
            self._dirty = True
            if not math.isfinite(sum(values)):
                self._unchecked = True
            return
        if self.phase in _HELD:
            for vr, value in zip(pos, values):
                if self._kind[vr] == _SCALAR:      # parameters are fixed: nothing is set
                    raise FmuError(f"{self._scalar[vr].name}: a fixed parameter cannot be set after "
                                   f"initialisation (tried {value!r} at t = {self.time:g} s)")
        for vr, value in zip(pos, values):
            if self._kind[vr] == _INPUT:
                self.inputs[self._pos[vr]] = value
                self._dirty = self._unchecked = True
            else:
                self._scalar[vr].setter(value)

    # ------------------------------------------------------------------ life cycle
    def setup_experiment(self, start_time: float) -> None:
        guard.defer_interrupts()         # cheap; follows a host that installed its own SIGINT handler
        if not math.isfinite(start_time):
            raise FmuError(f"start time = {start_time!r}: must be finite")
        self.start_time = self.time = float(start_time)
        self._time_known = True

    def enter_initialization_mode(self) -> None:
        guard.defer_interrupts()
        self.phase = "initialization"
        self._restart_sensor()

    def exit_initialization_mode(self) -> None:
        guard.defer_interrupts()
        self._build()
        self._restart_sensor()
        self.refresh()
        self.phase = "stepping"

    def terminate(self) -> None:
        self.phase = "terminated"

    def _restart_sensor(self) -> None:
        if self.controller is not None and self.controller.sensor_active:
            self.controller.reset_sensor()
            self._dirty = True

    def _check_inputs(self, t: float) -> None:
        if not self._unchecked:
            return
        if not np.all(np.isfinite(self.inputs)):
            i = int(np.flatnonzero(~np.isfinite(self.inputs))[0])
            raise FmuError(f"{INPUT_NAMES[i]} = {float(self.inputs[i])!r} at t = {t:g} s: inputs must be finite")
        self._unchecked = False

    def _build(self) -> None:
        """(Re)build the controller for the current settings: validation, C model, planning."""
        wanted = self.settings.as_dict()
        if self.controller is not None and self._built_for == wanted:
            return
        self.controller = None
        self.outputs = self._zero
        try:
            controller = NativeController(self.settings, self.params, LIBRARY)
            controller.initialize()
        except (SettingsError, PlanningError) as exc:
            raise FmuError(f"initialisation failed: {exc}") from None
        self.controller = controller
        self._tracking_warned = False
        self.outputs = _flat(controller.outputs.struct)
        self._built_for = wanted

    def refresh(self) -> None:
        """Outputs at the current time from the current parameters and inputs (initialisation)."""
        self._build()
        self._check_inputs(self.time)
        self.controller.step_x(self.time, self.inputs, commit=False)
        self._dirty = False
        self._bad_output = self._non_finite_output(self.time)

    def _non_finite_output(self, t: float) -> str | None:
        """The message for the first held output that is not a finite number, None if all are."""
        out = self.outputs
        if np.isfinite(out).all():
            return None
        k = int(np.flatnonzero(~np.isfinite(out))[0])
        return (f"output {OUTPUT_NAMES.get(k, f'#{k}')} = {float(out[k])!r} at t = {t:g} s is not a finite number "
                f"(the inputs or parameters are out of the controller's range); no value is handed out")

    def do_step(self, t: float, h: float) -> bool:
        guard.defer_interrupts()         # cheap; follows a host that installed its own SIGINT handler
        if self.phase == "terminated":
            raise FmuError(f"doStep at t = {t:g} s must not be called in state Terminated (after terminate)")
        if self.phase != "stepping":
            raise FmuError(f"doStep at t = {t:g} s before initialisation has ended")
        if not (math.isfinite(h) and h > 0.0):
            raise FmuError(f"communication step size = {h!r} at t = {t:g} s: must be finite and > 0")
        if not math.isfinite(t):
            raise FmuError(f"communication point t = {t!r}: must be finite")
        if not self._time_known:
            self.start_time = self.time = float(t)
            self._time_known = True
        if abs(t - self.time) > TIME_TOLERANCE * max(1.0, abs(self.time)):
            raise FmuError(f"doStep: currentCommunicationPoint = {t!r} does not match the FMU's time {self.time!r} "
                           f"(steps must follow each other without gaps)")
        self._check_inputs(t)
        self.controller.step_x(t, self.inputs)
        self._bad_output = self._non_finite_output(t)
        if self._bad_output is not None:     # the step failed: its time stays t, its outputs are not handed out
            raise FmuError(f"doStep: {self._bad_output}")
        if self.controller.failed_arms and not self._tracking_warned:
            self._tracking_warned = True
            self.warnings.append(f"at t = {t:.9g} s the joints of {self.controller.failed_arms} arm(s) could not be "
                                 f"solved for the measured base pose (arm.tracking = 1): they follow the plan "
                                 f"made for the desired pose until they can be solved again.")
        self.time = t + h
        return True

    def take_warnings(self) -> list[str]:
        """The warnings the last calls raised for the FMU's logger (each said once per run), cleared."""
        out, self.warnings = self.warnings, []
        return out

    # ------------------------------------------------------------------ FMU state
    def get_state(self) -> "FmuState":
        """A plain-data (JSON-serialisable) copy of everything needed to resume."""
        return FmuState({
            "settings": self.settings.as_dict(),
            "inputs": self.inputs.tolist(),
            "outputs": {f: self.outputs[start:end].tolist() for f, (start, end) in _FIELD_SLICES.items()},
            "time": self.time,
            "start_time": self.start_time,
            "phase": self.phase,
            "dirty": self._dirty,
            # the raw C satctl_sensor (generator, next noise, delay line), base64
            "sensor": (base64.b64encode(self.controller.sensor_state()).decode("ascii")
                       if self.controller is not None and self.controller.sensor_active else None),
        })

    def set_state(self, state: dict) -> None:
        if "_error" in state:
            raise FmuError(state["_error"])
        try:
            values = state["settings"]
            settings = ControllerSettings(**{k: (np.array(v, dtype=float) if isinstance(v, list) else v)
                                             for k, v in values.items()})
            inputs = np.array(state["inputs"], dtype=float)
            outputs = state["outputs"]
            time, start, phase, dirty = state["time"], state["start_time"], state["phase"], state["dirty"]
            sensor = state["sensor"]
        except (KeyError, TypeError) as exc:
            raise FmuError(f"not a BaseController FMU state ({exc!r})") from None
        if inputs.shape != self.inputs.shape:
            raise FmuError(f"FMU state holds {inputs.size} inputs, expected {self.inputs.size}")
        self.settings = settings
        self.inputs[:] = inputs
        self._unchecked = True
        self.time, self.start_time, self.phase, self._dirty = float(time), float(start), phase, bool(dirty)
        self._time_known = True
        if phase == "stepping" or not dirty:
            self._build()
            try:
                for f, (start, end) in _FIELD_SLICES.items():
                    self.outputs[start:end] = outputs[f]
            except (KeyError, TypeError, ValueError) as exc:
                raise FmuError(f"FMU state: bad held outputs ({exc})") from None
            if (sensor is None) == self.controller.sensor_active:
                raise FmuError("FMU state: its sensor state does not match its sensor.* parameters")
            if sensor is not None:
                try:
                    self.controller.set_sensor_state(base64.b64decode(sensor, validate=True))
                except (binascii.Error, TypeError, ValueError) as exc:
                    raise FmuError(f"FMU state: {exc}") from None
        else:
            self.controller, self._built_for, self.outputs = None, None, self._zero
        self._bad_output = self._non_finite_output(self.time)


#: phases in which the outputs are held (not recomputed on a read) and parameters are fixed
_HELD = ("stepping", "terminated")

#: the fields of the held outputs in an FMU state: (start, end) in the flat output vector
_FIELD_SLICES = {name: (OUTPUT_FIELDS[name], OUTPUT_FIELDS[name] + ctypes.sizeof(ctype) // 8)
                 for name, ctype in SatctlOutputs._fields_}


#: the serialized FMU state: this line, the SHA-256 of the JSON payload (64 hex digits), a newline, the payload
STATE_MAGIC = b"satfmu BaseController state 2 sha256 "
_DIGEST_END = len(STATE_MAGIC) + 64


def _seal(payload: bytes) -> bytes:
    """The serialized form of a JSON payload: the header with its checksum, then the payload."""
    return STATE_MAGIC + hashlib.sha256(payload).hexdigest().encode("ascii") + b"\n" + payload


def _unseal(data: bytes) -> bytes:
    """The JSON payload of serialized bytes; ValueError when the header is missing or the checksum
    does not match the payload (damaged bytes)."""
    if not data.startswith(STATE_MAGIC) or data[_DIGEST_END:_DIGEST_END + 1] != b"\n":
        raise ValueError("not a BaseController FMU state of this version (no checksum header)")
    payload = data[_DIGEST_END + 1:]
    if hashlib.sha256(payload).hexdigest().encode("ascii") != data[len(STATE_MAGIC):_DIGEST_END]:
        raise ValueError(f"the checksum of its {len(payload)} bytes of data does not match: the state is damaged "
                         f"and was refused")
    return payload


_UNSERIALIZABLE = _seal(b'{"_error": "cannot serialize the FMU state"}')


class FmuState(dict):
    """An FMU state: plain data, plus its serialized form once computed (pythonfmu serializes a
    state twice, for its size and then its bytes: both must be the same bytes)."""
    __slots__ = ("blob",)


def state_to_bytes(state) -> bytes:
    """The serialized FMU state: JSON behind a header with its SHA-256 (:data:`STATE_MAGIC`). Never
    raises (pythonfmu calls it on the class, without an instance to protect): a failure gives a blob
    that set_state rejects with the message."""
    try:
        blob = getattr(state, "blob", None)
        if blob is None:
            try:
                blob = _seal(json.dumps(state).encode("utf-8"))
            except BaseException as exc:       # noqa: BLE001 - even an interrupt: see guard.py
                blob = _seal(json.dumps({"_error": f"cannot serialize the FMU state: {guard.describe(exc)}"}).encode())
                if isinstance(exc, KeyboardInterrupt):
                    guard.redeliver_interrupt()
            if isinstance(state, FmuState):
                state.blob = blob
        return blob
    except BaseException:                      # noqa: BLE001
        return _UNSERIALIZABLE


def state_from_bytes(data: bytes) -> dict:
    """The FMU state from its serialized form (checksum, then JSON). Never raises (see
    :func:`state_to_bytes`): a bad or damaged blob becomes a state that set_state rejects."""
    try:
        try:
            state = json.loads(_unseal(bytes(data)).decode("utf-8"))
            if not isinstance(state, dict):
                raise ValueError("not a JSON object")
            return FmuState(state)
        except BaseException as exc:           # noqa: BLE001 - any decoding problem, even an interrupt
            if isinstance(exc, KeyboardInterrupt):
                guard.redeliver_interrupt()
            return FmuState(_error=f"cannot deserialize the FMU state ({len(data)} bytes): {guard.describe(exc)}")
    except BaseException:                      # noqa: BLE001
        return FmuState(_error="cannot deserialize the FMU state")


guard.entry_point(state_to_bytes)
guard.entry_point(state_from_bytes)


def release_pythonfmu_reexecution(module_globals: dict) -> None:
    """What the slave module calls when pythonfmu 0.7.0 runs it again at an instantiation (see
    fmi2_slave.py). Its findClass ends with ``Py_DECREF`` of the module's dict, a borrowed reference
    (``PyModule_GetDict``): one reference is given back here, in place of the one the leaked class used
    to hold (without it the module's dict is freed after a few instances and the host crashes).
    Never raises.

    Parameters
    ----------
    module_globals : dict
        The slave module's ``globals()``.
    """
    try:
        guard._INCREF(id(module_globals))
    except Exception:                          # noqa: BLE001 - a clean-up must never be the failure
        pass
