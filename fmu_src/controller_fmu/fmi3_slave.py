"""BaseController FMU, FMI 3.0 Co-Simulation (pythonfmu3 0.3).

Inside the FMU this file is the top-level module ``<name>.py`` beside the
package ``<name>_pkg`` that bundles the controller (see build.py); imported from
the source tree it uses the package it lives in. Everything FMI-independent is
in runtime.py; this class only registers the variables and forwards the calls.
"""
import importlib

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3StepResult, Fmi3Variability, Float64, Int32
from pythonfmu3.default_experiment import DefaultExperiment
from pythonfmu3.unit import Unit

if __package__:
    from . import runtime as _runtime
else:
    _runtime = importlib.import_module(f"{__name__}_pkg.fmu_src.controller_fmu.runtime")


def _guarded(method):
    return _runtime.guarded(method, Fmi3Status.error)


class BaseController(Fmi3Slave):

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "satfmu"
        self.description = _runtime.DESCRIPTION
        self._instance = _runtime.ControllerInstance()
        s = self._instance.settings
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=float(s.tf),
                                                    step_size=float(s.control_period))
        self.register_units([Unit(name, **exponents) for name, exponents in _runtime.UNITS.items()])
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous, description="simulation time",
                                       unit="s", getter=lambda: self._instance.time))
        for var in _runtime.VARIABLES:
            attributes = self._instance.attributes(var, Fmi3Causality, Fmi3Variability)
            if var.type == "Integer":
                self.register_variable(Int32(var.name, **attributes))
            else:
                self.register_variable(Float64(var.name, unit=var.unit or None, **attributes))

    @_guarded
    def setup_experiment(self, start_time, *args):
        self._instance.setup_experiment(start_time)

    @_guarded
    def enter_initialization_mode(self):
        self._instance.enter_initialization_mode()

    @_guarded
    def exit_initialization_mode(self):
        self._instance.exit_initialization_mode()

    @_guarded
    def do_step(self, current_time, step_size):
        self._instance.do_step(current_time, step_size)
        return Fmi3StepResult()

    @_guarded
    def get_float64(self, vrs):
        return super().get_float64(vrs)

    @_guarded
    def get_int32(self, vrs):
        return super().get_int32(vrs)

    @_guarded
    def set_float64(self, vrs, values):
        super().set_float64(vrs, values)

    @_guarded
    def set_int32(self, vrs, values):
        super().set_int32(vrs, values)

    @_guarded
    def _get_fmu_state(self):
        return self._instance.get_state()

    @_guarded
    def _set_fmu_state(self, state):
        self._instance.set_state(state)

    @staticmethod
    def _fmu_state_from_bytes(state):
        return _runtime.state_from_bytes(state)
