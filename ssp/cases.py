"""The study cases of the paper (Tables 4 and 5) and the names used for them everywhere.

A case is one controller (``method`` of the BaseController FMU: 1 FF+PD, 2 PD, 3 Backstepping)
with one model uncertainty of the controller's internal model (``model.uncertainty``, a fraction;
the plant always keeps the true values). Each case is its own variant of the SSP package, per
controller FMU and FMI version:

| controller FMU | FMI 2.0 | FMI 3.0 |
| --- | --- | --- |
| native C (``BaseControllerC*.fmu``) | ``<case>_c.ssd`` | ``<case>_c_fmi3.ssd`` |
| Python (``BaseController*.fmu``, pythonfmu) | ``<case>.ssd`` | ``<case>_fmi3.ssd`` |

with its own controller parameter set ``controller_<case>.ssv`` (the same for both controllers:
they have the same parameters); ``SystemStructure.ssd`` is the nominal case ``ffpd`` with the
default controller (:data:`DEFAULT_CONTROLLER`) and the FMI 2 FMUs.
"""
from __future__ import annotations

from dataclasses import dataclass

#: command-line name -> value of the controller FMU's Integer parameter ``method``
METHODS = {"ffpd": 1, "pd": 2, "backstepping": 3}
METHOD_LABELS = {"ffpd": "FF+PD", "pd": "PD", "backstepping": "Backstepping"}

#: model uncertainties of the paper's Table 5 study, applied to FF+PD
UNCERTAINTIES = (0.02, 0.05, 0.10, 0.15)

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
    method: str           # ffpd | pd | backstepping
    uncertainty: float = 0.0

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r} (choose from {', '.join(METHODS)})")
        if not 0.0 <= self.uncertainty < 1.0:
            raise ValueError(f"model uncertainty must be a fraction in [0, 1), e.g. 0.05 for 5 %, "
                             f"got {self.uncertainty!r}")

    @property
    def name(self) -> str:
        if self.uncertainty == 0.0:
            return self.method
        return f"{self.method}_u{round(self.uncertainty * 100):02d}"

    @property
    def method_id(self) -> int:
        return METHODS[self.method]

    @property
    def label(self) -> str:
        text = METHOD_LABELS[self.method]
        if self.uncertainty:
            text += f", model uncertainty {self.uncertainty * 100:g} %"
        return text

    def variant(self, fmi: int = 2, controller: str = DEFAULT_CONTROLLER) -> str:
        """The .ssd file of this case in the package for that FMI version and controller FMU."""
        check_fmi(fmi)
        stem = self.name + ("_c" if check_controller(controller) == "c" else "")
        return f"{stem}.ssd" if fmi == 2 else f"{stem}_fmi3.ssd"

    @property
    def parameter_set(self) -> str:
        return f"controller_{self.name}"

    def controller_values(self) -> dict[str, tuple[str, object]]:
        """The controller parameters that make this case: name -> (SSP type, value)."""
        return {"method": ("Integer", self.method_id), "model.uncertainty": ("Real", self.uncertainty)}


def check_fmi(fmi: int) -> int:
    if fmi not in FMI_VERSIONS:
        raise ValueError(f"FMI version must be 2 or 3, got {fmi!r}")
    return fmi


def check_controller(controller: str) -> str:
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)} (c = the native C FMU, "
                         f"python = the pythonfmu FMU), got {controller!r}")
    return controller


#: the paper's study, in the order of its tables: nominal controllers, then the uncertainty sweep
STUDY_CASES = tuple([Case(m) for m in METHODS] + [Case("ffpd", u) for u in UNCERTAINTIES])
NOMINAL = STUDY_CASES[0]


def case_by_name(name: str) -> Case:
    for case in STUDY_CASES:
        if case.name == name:
            return case
    raise ValueError(f"unknown case {name!r} (cases: {', '.join(c.name for c in STUDY_CASES)})")
