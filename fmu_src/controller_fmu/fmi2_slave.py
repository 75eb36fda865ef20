"""BaseController FMU, FMI 2.0 Co-Simulation (pythonfmu 0.7).

Inside the FMU this file is the top-level module ``<name>.py`` beside the
package ``<name>_pkg`` that bundles the controller (see build.py); imported from
the source tree it uses the package it lives in. Everything FMI-independent is
in runtime.py; this class only registers the variables and forwards the calls.
"""
import importlib

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status
from pythonfmu.default_experiment import DefaultExperiment

if __package__:
    from . import runtime as _runtime
else:
    _runtime = importlib.import_module(f"{__name__}_pkg.fmu_src.controller_fmu.runtime")


def _guarded(method):
    return _runtime.guarded(method, Fmi2Status.error)


class BaseController(Fmi2Slave):

    author = "satfmu"
    description = _runtime.DESCRIPTION

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._instance = _runtime.ControllerInstance()
        s = self._instance.settings
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=float(s.tf),
                                                    step_size=float(s.control_period))
        for var in _runtime.VARIABLES:
            kind = Integer if var.type == "Integer" else Real
            self.register_variable(kind(var.name, **self._instance.attributes(var, Fmi2Causality, Fmi2Variability)))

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
        return self._instance.do_step(current_time, step_size)

    @_guarded
    def get_real(self, vrs):
        return super().get_real(vrs)

    @_guarded
    def get_integer(self, vrs):
        return super().get_integer(vrs)

    @_guarded
    def set_real(self, vrs, values):
        super().set_real(vrs, values)

    @_guarded
    def set_integer(self, vrs, values):
        super().set_integer(vrs, values)

    @_guarded
    def _get_fmu_state(self):
        return self._instance.get_state()

    @_guarded
    def _set_fmu_state(self, state):
        self._instance.set_state(state)

    @staticmethod
    def _fmu_state_from_bytes(state):
        return _runtime.state_from_bytes(state)
