"""The study cases of the paper (Tables 4 and 5) and the names used for them everywhere.

A case is one controller (``method`` of the BaseController FMU: 1 FF+PD, 2 PD, 3 Backstepping)
with one model uncertainty of the controller's internal model (``model.uncertainty``, a fraction;
the plant always keeps the true values). Each case is its own variant of the SSP package
(``<case>.ssd`` for the FMI 2 FMUs, ``<case>_fmi3.ssd`` for the FMI 3 FMUs), with its own
controller parameter set ``controller_<case>.ssv``; ``SystemStructure.ssd`` is the nominal case
``ffpd`` with the FMI 2 FMUs.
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

    def variant(self, fmi: int = 2) -> str:
        """The .ssd file of this case in the package."""
        check_fmi(fmi)
        return f"{self.name}.ssd" if fmi == 2 else f"{self.name}_fmi3.ssd"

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


#: the paper's study, in the order of its tables: nominal controllers, then the uncertainty sweep
STUDY_CASES = tuple([Case(m) for m in METHODS] + [Case("ffpd", u) for u in UNCERTAINTIES])
NOMINAL = STUDY_CASES[0]


def case_by_name(name: str) -> Case:
    for case in STUDY_CASES:
        if case.name == name:
            return case
    raise ValueError(f"unknown case {name!r} (cases: {', '.join(c.name for c in STUDY_CASES)})")
