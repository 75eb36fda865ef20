"""BaseController FMU, FMI 3.0 Co-Simulation (pythonfmu3 0.3), the twin of fmi2_slave.py for
pythonfmu3's Fmi3Slave (units, the independent variable ``time``, Int32 / Float64 variables).
"""
import importlib

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3StepResult, Fmi3Variability, Float64, Int32
from pythonfmu3.default_experiment import DefaultExperiment
from pythonfmu3.unit import Unit

if __package__:
    from . import runtime as _runtime
else:
    _runtime = importlib.import_module(f"{__name__}_pkg.fmu_src.controller_fmu.runtime")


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
        self._instance.bind(self.vars, Float64, "Float64")

    def do_step(self, current_time, step_size):
        self._instance.do_step(current_time, step_size)
        for message in self._instance.take_warnings():
            self.log(message, Fmi3Status.warning)
        return _STEP_RESULT

    # pythonfmu3's get_float64 / set_float64 call one Python getter / setter per variable; these read
    # and write the instance's output and input vectors at once (runtime.ControllerInstance.get_values)
    def get_float64(self, vrs):
        return self._instance.get_values(vrs)

    def set_float64(self, vrs, values):
        self._instance.set_values(vrs, values)


#: doStep's result is always the same (no event, no early return): one immutable object
_STEP_RESULT = Fmi3StepResult()


_runtime.install_entry_points(BaseController, Fmi3Status.error)
