"""The BaseController FMU's variable table: one list for the FMI 2.0 and FMI 3.0 FMUs.

Every variable is a scalar with a structured name (``base.r[1]``, ``armA.q[3]``),
an SI unit and a description. The parameters are the controller's settings, each
as its declaration in ``controller/settings.py`` states it (name, type, unit,
description), in field order; they take their start values from the parameter set
(reference model). Inputs and outputs are the plant's outputs and inputs with the
same names. Value references are the positions in this list
(FMI 3 adds the independent variable ``time`` in front).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...controller.settings import SETTINGS
from ..units import unit_exponents

#: inputs: (prefix, count, unit, description)
_INPUTS = (
    ("base.r", 3, "m", "measured base CoM position (inertial)"),
    ("base.euler", 3, "rad", "measured base attitude, X-Y-Z Euler angles"),
    ("base.v", 3, "m/s", "measured base CoM velocity (inertial)"),
    ("base.w", 3, "rad/s", "measured base angular velocity (inertial)"),
    ("wheel.ok", 4, "1", "reaction wheel k works (1) or has failed (0), from the plant: a failed wheel 1..3 "
     "switches the allocation to the backup wheel 4 (unless wheel.failed is set); unconnected = 1"),
)

#: outputs: (prefix, ControllerOutputs attribute, first index, count, unit, description)
_OUTPUTS = (
    ("thruster.F", "thrust", 0, 12, "N", "thrust of each thruster (>= 0; firing pairs 1&4, 5&8, 9&12)"),
    ("wheel.tau", "wheel_tau", 0, 4, "N.m",
     "motor torque on each reaction wheel (J_w dOmega/dt = tau; the base receives -tau * axis)"),
    ("armA.q", "q", 0, 7, "rad", "planned Arm-a joint angle"),
    ("armA.qd", "qd", 0, 7, "rad/s", "planned Arm-a joint rate"),
    ("armA.qdd", "qdd", 0, 7, "rad/s2", "planned Arm-a joint acceleration"),
    ("armB.q", "q", 7, 10, "rad", "planned Arm-b active joint angle (segment i: pitch 2i-1, yaw 2i)"),
    ("armB.qd", "qd", 7, 10, "rad/s", "planned Arm-b active joint rate"),
    ("armB.qdd", "qdd", 7, 10, "rad/s2", "planned Arm-b active joint acceleration"),
    ("cmd.F", "cmd_F", 0, 3, "N", "commanded control force (inertial)"),
    ("cmd.T", "cmd_T", 0, 3, "N.m", "commanded control torque about the base CoM (inertial)"),
    ("ff.F", "ff_F", 0, 3, "N", "feedforward force after the limiter (zero unless method = 1)"),
    ("ff.T", "ff_T", 0, 3, "N.m", "feedforward torque after the limiter (zero unless method = 1)"),
    ("target_des.r", "target_r", 0, 3, "m", "planned target centroid position (inertial)"),
    ("target_des.euler", "target_euler", 0, 3, "rad", "planned target attitude, Z-Y-X Euler angles"),
)

#: FMI variability of each causality: parameters are fixed (set before initialisation ends),
#: inputs continuous (the plant's measured state), outputs discrete (held over a step)
VARIABILITY = {"parameter": "fixed", "input": "continuous", "output": "discrete"}


def input_starts(params) -> np.ndarray:
    """Start values of the inputs (in table order): the base's initial state of the parameter set.

    Parameters
    ----------
    params : Parameters
        The parameter set (its base's initial state, its number of wheels).

    Returns
    -------
    numpy.ndarray
        One start value per input: base r, Euler angles, v, w, then one per wheel (1 = working).
    """
    b = params.base
    x = np.concatenate([b.initial_position, b.initial_euler_xyz, b.initial_velocity,
                        b.initial_angular_velocity, np.ones(len(params.wheels))]).astype(float)
    if len(x) != N_INPUTS:
        raise RuntimeError(f"the parameter set's initial base state has {len(x)} numbers, the FMU {N_INPUTS} inputs")
    return x


@dataclass(frozen=True)
class Variable:
    """One variable of the controller FMUs' table (both FMUs' modelDescriptions are generated from it).

    Parameters
    ----------
    name : str
        Its name in both modelDescriptions (``base.r[1]``).
    causality : str
        ``"parameter"``, ``"input"`` or ``"output"``.
    type : str
        ``"Real"`` or ``"Integer"``.
    unit : str
        The SI unit (``""`` for none).
    description : str
        The modelDescription's description.
    field : str
        The ControllerSettings field, ``"inputs"`` array or ControllerOutputs attribute it maps to.
    index : int or None
        The element of that field (None: a scalar field).
    """
    name: str
    causality: str       # "parameter" | "input" | "output"
    type: str            # "Real" | "Integer"
    unit: str
    description: str
    field: str           # ControllerSettings field, "inputs" array or ControllerOutputs attribute
    index: int | None    # element of that field (None: a scalar field)


def _build() -> tuple[Variable, ...]:
    out = []
    for s in SETTINGS:
        if s.size is None:
            out.append(Variable(s.fmu, "parameter", s.type, s.unit, s.description, s.name, None))
        else:
            out += [Variable(f"{s.fmu}[{i + 1}]", "parameter", s.type, s.unit, s.description, s.name, i)
                    for i in range(s.size)]
    first = 0
    for prefix, n, unit, desc in _INPUTS:
        for i in range(n):
            out.append(Variable(f"{prefix}[{i + 1}]", "input", "Real", unit, desc, "inputs", first + i))
        first += n
    for prefix, attr, first, n, unit, desc in _OUTPUTS:
        for i in range(n):
            out.append(Variable(f"{prefix}[{i + 1}]", "output", "Real", unit, desc, attr, first + i))
    return tuple(out)


VARIABLES: tuple[Variable, ...] = _build()
N_INPUTS = sum(n for _, n, _, _ in _INPUTS)
#: unit name -> SI base-unit exponents of every unit the variables use (fmu_src/units.py; the controller
#: FMUs declare no display units)
UNITS = unit_exponents(v.unit for v in VARIABLES)
