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
        self._instance.bind(self.vars, Real, "Real")

    def do_step(self, current_time, step_size):
        return self._instance.do_step(current_time, step_size)

    # pythonfmu's get_real / set_real call one Python getter / setter per variable; these read and
    # write the instance's output and input vectors at once (runtime.ControllerInstance.get_values)
    def get_real(self, vrs):
        return self._instance.get_values(vrs)

    def set_real(self, vrs, values):
        self._instance.set_values(vrs, values)


_runtime.install_entry_points(BaseController, Fmi2Status.error)
