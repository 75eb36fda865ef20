"""FMI 2 / FMI 3 plumbing on fmpy shared by the co-simulation master and :mod:`satfmu.analysis.fmu_io`."""
from __future__ import annotations

from typing import Callable

# fmpy's FMI 2 classes name their accessors by the FMI 2 base types; Enumeration is an Integer
_FMI2_ACCESSOR = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
                  "String": "String"}


#: the SSP connector type (ssc:Real, ssc:Integer, ...) of each FMI 2 / FMI 3 variable type
FMI_TO_SSP = {
    "Real": "Real", "Float64": "Real", "Float32": "Real",
    "Integer": "Integer", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer", "UInt16": "Integer",
    "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer",
    "Enumeration": "Enumeration", "Boolean": "Boolean", "String": "String", "Binary": "Binary",
    "Clock": "Clock",
}


def fmi_major(md) -> int:
    """The FMI major version of an fmpy model description: 2 for "2.0", 3 for "3.0"."""
    return int(md.fmiVersion.split(".")[0])


def accessor(fmu, fmi: int, type_: str, direction: str) -> Callable:
    """fmpy's get or set method (``direction`` "get" or "set") for variables of the FMI ``type_``.

    FMI 2: getReal/getInteger/getBoolean/getString (Enumeration through Integer); FMI 3: the method
    named by the type (getFloat64, getInt32, ...), Enumeration through Int64. A type the FMI
    version does not have raises KeyError (FMI 2) or AttributeError (FMI 3).
    """
    if fmi == 2:
        return getattr(fmu, direction + _FMI2_ACCESSOR[type_])
    return getattr(fmu, direction + ("Int64" if type_ == "Enumeration" else type_))
