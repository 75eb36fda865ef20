"""BaseController FMU, FMI 2.0 Co-Simulation (pythonfmu 0.7): the Fmi2Slave class registers the
variables and forwards the calls to runtime.py, which does everything FMI-independent. How the FMU
carries this module: the package's docstring (``__init__.py``).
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
