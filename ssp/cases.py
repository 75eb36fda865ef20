"""The study cases of the paper (Tables 4 and 5) and the names used for them everywhere.

A case is one controller (``method`` of the BaseController FMU: 1 FF+PD, 2 PD, 3 Backstepping)
with one model uncertainty of the controller's internal model (``model.uncertainty``, a fraction;
the plant always keeps the true values), the arm tracking (``arm.tracking``: 0 the joints follow
the plan, the paper's mechanism; 1 compensated, names ending ``_comp``), the base acceleration in
the feedforward (``ff.base_accel``: 0 zero, 1 estimated, ``_accel``) and, optionally, a reaction
wheel that fails in the plant (``wheel.fail_time[k]``, names ending ``_wheelfail``). Each case is
its own variant of the SSP package, per controller FMU and FMI version:

| controller FMU | FMI 2.0 | FMI 3.0 |
| --- | --- | --- |
| native C (``BaseControllerC*.fmu``) | ``<case>_c.ssd`` | ``<case>_c_fmi3.ssd`` |
| Python (``BaseController*.fmu``, pythonfmu) | ``<case>.ssd`` | ``<case>_fmi3.ssd`` |

with its own controller parameter set ``controller_<case>.ssv`` (the same for both controllers:
they have the same parameters) and the plant's ``plant_nominal.ssv``, or ``plant_<case>.ssv`` for a
case that changes plant parameters (the wheel failure); ``SystemStructure.ssd`` is the nominal case
``ffpd`` with the default controller (:data:`DEFAULT_CONTROLLER`) and the FMI 2 FMUs.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..controller import laws
from ..controller.internal_model import check_uncertainty
from ..errors import ParameterError

#: command-line name -> value of the controller FMU's Integer parameter ``method`` (controller/laws.py)
METHODS = {name: method for method, name in laws.METHOD_NAMES.items()}
#: command-line name -> label
METHOD_LABELS = {name: laws.METHODS[method] for name, method in METHODS.items()}

#: model uncertainties of the paper's Table 5 study, applied to FF+PD
UNCERTAINTIES = (0.02, 0.05, 0.10, 0.15)
#: the study's wheel failure: (wheel, time in s) - wheel 1 (about x0) fails a third into the mission
WHEEL_FAILURE = (1, 20.0)

PLANT = "plant"
CONTROLLER = "controller"
FMI_VERSIONS = (2, 3)

#: the controller FMUs: "c" = the native C FMUs (libc and libm only, run in any FMI importer),
#: "python" = the pythonfmu FMUs (need a Python with this project in the host process). Both run
#: the same C numerics and give the same results; the native one is the default: it needs no
#: Python in the host and steps several times faster.
CONTROLLERS = ("c", "python")
DEFAULT_CONTROLLER = "c"
CONTROLLER_LABELS = {"c": "native C controller FMU", "python": "Python controller FMU (pythonfmu)"}
#: file names of the controller FMUs by (controller, FMI version)
CONTROLLER_FMUS = {("python", 2): "BaseController.fmu", ("python", 3): "BaseController_fmi3.fmu",
                   ("c", 2): "BaseControllerC.fmu", ("c", 3): "BaseControllerC_fmi3.fmu"}


@dataclass(frozen=True)
class Case:
    """One case of the study: a control law and the settings it runs with; its :attr:`name` names its
    SSP variant and parameter set.

    Parameters
    ----------
    method : str
        A command-line name of :data:`METHODS` (``ffpd``, ``pd``, ``backstepping``).
    uncertainty : float
        The controller's model error as a fraction in (-1, 1) (0.05: 5 %, negative: underestimated).
    compensated : bool
        Compensated arm tracking (``arm.tracking = 1``).
    estimated_accel : bool
        Feedforward with the estimated base acceleration (``ff.base_accel = 1``).
    wheel_failure : tuple of (int, float) or None
        ``(wheel 1..4, time in s)``: the plant's wheel failing at that time; None for none.

    Raises
    ------
    ParameterError
        An unknown method, an uncertainty outside (-1, 1) or a bad wheel failure.
    """
    method: str           # ffpd | pd | backstepping
    uncertainty: float = 0.0
    compensated: bool = False                       # arm.tracking = 1
    estimated_accel: bool = False                   # ff.base_accel = 1
    wheel_failure: tuple[int, float] | None = None  # (wheel 1..4, time): the plant's wheel.fail_time[wheel]

    def __post_init__(self):
        if self.method not in METHODS:
            raise ParameterError(f"unknown method {self.method!r} (choose from {', '.join(METHODS)})")
        check_uncertainty(self.uncertainty)            # the controller's own rule (UncertaintyError)
        if self.wheel_failure is not None:
            wheel, t = self.wheel_failure
            if wheel not in (1, 2, 3, 4) or not t >= 0.0:
                raise ParameterError(f"wheel failure {self.wheel_failure!r}: expected (wheel 1..4, time >= 0 s)")

    @property
    def name(self) -> str:
        name = self.method
        if self.uncertainty != 0.0:
            u = round(self.uncertainty * 100)      # a name without a hyphen: _u05, _um05 (underestimated)
            name += f"_u{u:02d}" if u >= 0 else f"_um{-u:02d}"
        if self.compensated:
            name += "_comp"
        if self.estimated_accel:
            name += "_accel"
        if self.wheel_failure is not None:
            name += "_wheelfail" if self.wheel_failure == WHEEL_FAILURE else \
                f"_wheel{self.wheel_failure[0]}fail{self.wheel_failure[1]:g}s"
        return name

    @property
    def method_id(self) -> int:
        return METHODS[self.method]

    @property
    def label(self) -> str:
        text = METHOD_LABELS[self.method]
        if self.uncertainty:
            text += f", model uncertainty {self.uncertainty * 100:g} %"
        if self.compensated:
            text += ", compensated arm tracking"
        if self.estimated_accel:
            text += ", feedforward with the estimated base acceleration"
        if self.wheel_failure is not None:
            text += f", wheel {self.wheel_failure[0]} fails at {self.wheel_failure[1]:g} s"
        return text

    def variant(self, fmi: int = 2, controller: str = DEFAULT_CONTROLLER) -> str:
        """The .ssd file of this case in the package for that FMI version and controller FMU."""
        check_fmi(fmi)
        stem = self.name + ("_c" if check_controller(controller) == "c" else "")
        return f"{stem}.ssd" if fmi == 2 else f"{stem}_fmi3.ssd"

    @property
    def parameter_set(self) -> str:
        return f"controller_{self.name}"

    @property
    def plant_parameter_set(self) -> str:
        """The plant's parameter set: the nominal one unless the case changes plant parameters."""
        return f"plant_{self.name}" if self.plant_values() else "plant_nominal"

    def controller_values(self) -> dict[str, tuple[str, object]]:
        """The controller parameters that make this case: name -> (SSP type, value)."""
        values = {"method": ("Integer", self.method_id), "model.uncertainty": ("Real", self.uncertainty)}
        if self.compensated:
            values["arm.tracking"] = ("Integer", 1)
        if self.estimated_accel:
            values["ff.base_accel"] = ("Integer", 1)
        return values

    def plant_values(self) -> dict[str, tuple[str, object]]:
        """The plant parameters this case changes from the reference set: name -> (SSP type, value)."""
        if self.wheel_failure is None:
            return {}
        wheel, t = self.wheel_failure
        return {f"wheel.fail_time[{wheel}]": ("Real", float(t))}


def check_fmi(fmi: int) -> int:
    """An FMI version the FMUs are built for (2 or 3), checked.

    Parameters
    ----------
    fmi : int
        The version.

    Returns
    -------
    int
        `fmi`.

    Raises
    ------
    ParameterError
        When `fmi` is not 2 or 3.
    """
    if fmi not in FMI_VERSIONS:
        raise ParameterError(f"FMI version must be 2 or 3, got {fmi!r}")
    return fmi


def check_controller(controller: str) -> str:
    """A controller FMU's name (``c`` or ``python``), checked.

    Parameters
    ----------
    controller : str
        The name.

    Returns
    -------
    str
        `controller`.

    Raises
    ------
    ParameterError
        When `controller` is not one of :data:`CONTROLLERS`.
    """
    if controller not in CONTROLLERS:
        raise ParameterError(f"controller must be one of {', '.join(CONTROLLERS)} (c = the native C FMU, "
                         f"python = the pythonfmu FMU), got {controller!r}")
    return controller


#: the paper's study, in the order of its tables: nominal controllers, the uncertainty sweep (Table 5),
#: the controllers with compensated arm tracking (Table 4b), FF+PD with the estimated base acceleration
#: in its feedforward, FF+PD with a wheel failing in the plant
COMPENSATED_CASES = tuple(Case(m, compensated=True) for m in METHODS)
ACCEL_CASE = Case("ffpd", estimated_accel=True)
WHEEL_FAILURE_CASE = Case("ffpd", wheel_failure=WHEEL_FAILURE)
STUDY_CASES = tuple([Case(m) for m in METHODS] + [Case("ffpd", u) for u in UNCERTAINTIES]
                    + list(COMPENSATED_CASES) + [ACCEL_CASE, WHEEL_FAILURE_CASE])
NOMINAL = STUDY_CASES[0]


def case_by_name(name: str) -> Case:
    """The study case of :data:`STUDY_CASES` with that name.

    Parameters
    ----------
    name : str
        A case's :attr:`Case.name`, e.g. ``ffpd_u05``.

    Returns
    -------
    Case
        The case.

    Raises
    ------
    ParameterError
        No study case has that name (the message lists them).
    """
    for case in STUDY_CASES:
        if case.name == name:
            return case
    raise ParameterError(f"unknown case {name!r} (cases: {', '.join(c.name for c in STUDY_CASES)})")
