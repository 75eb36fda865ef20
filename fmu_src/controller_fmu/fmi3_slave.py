"""BaseController FMU, FMI 3.0 Co-Simulation (pythonfmu3 0.3).

Inside the FMU this file is the top-level module ``<name>.py`` beside the
package ``<name>_pkg`` that bundles the controller (see build.py); imported from
the source tree it uses the package it lives in. Everything FMI-independent is
in runtime.py; this class only registers the variables and forwards the calls.
"""
import importlib
import os

if not __package__:
    # Inside the FMU: hold Ctrl-C from the first line on, while the FMU's modules load (guard.py,
    # "Interrupts"; pythonfmu3 crashes its host when this module fails to import). Until the guard
    # is imported a stopgap handler only records the signals; the guard replaces it in one step.
    import _signal
    _host, _held = _signal.getsignal(2), []
    _stopgap = callable(_host) and not hasattr(_host, "satfmu_fmu_registry")
    if _stopgap:
        try:
            _signal.signal(2, lambda signum, frame: _held.append(signum))    # records, never raises
        except ValueError:       # not the main thread: signals are not handled in this thread anyway
            _stopgap = False
    try:
        importlib.import_module(f"{__name__}_pkg.fmu_src.controller_fmu.guard").hold_interrupts_in(
            os.path.dirname(os.path.abspath(__file__)), __name__, _host if _stopgap else None, _held)
    except BaseException:
        if _stopgap:             # never leave the stopgap behind
            import _thread
            _signal.signal(2, _host)
            for _signum in _held:
                _thread.interrupt_main(_signum)
        raise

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
