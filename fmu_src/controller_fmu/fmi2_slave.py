"""BaseController FMU, FMI 2.0 Co-Simulation (pythonfmu 0.7).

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
        self._instance.do_step(current_time, step_size)
        for message in self._instance.take_warnings():
            self.log(message, Fmi2Status.warning)
        return True

    # pythonfmu's get_real / set_real call one Python getter / setter per variable; these read and
    # write the instance's output and input vectors at once (runtime.ControllerInstance.get_values)
    def get_real(self, vrs):
        return self._instance.get_values(vrs)

    def set_real(self, vrs, values):
        self._instance.set_values(vrs, values)


_runtime.install_entry_points(BaseController, Fmi2Status.error)

if globals() is not locals():
    # pythonfmu 0.7.0 runs this file once more at every fmi2Instantiate (its findClass: this module's
    # dict as globals, a fresh dict as locals), looks for the slave class among the classes it finds in
    # the locals and never releases the list of each one's __mro__: a new BaseController class with its
    # guarded entry points (about 25 KB) stayed alive per instance, and every class imported above with
    # it. The locals hold only the class of the first import instead (the one pythonfmu instantiates);
    # the class made by this run is garbage (and a reference to this module's dict that pythonfmu
    # releases once too often is given back).
    _runtime.release_pythonfmu_reexecution(globals())
    locals().clear()
    BaseController = globals()["BaseController"]
