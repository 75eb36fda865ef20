"""The BaseController FMU's variable table: one list for the FMI 2.0 and FMI 3.0 FMUs.

Every variable is a scalar with a structured name (``base.r[1]``, ``armA.q[3]``),
an SI unit and a description. Parameters take their start values from the
parameter set (reference model); inputs and outputs are the plant's outputs and
inputs with the same names. Value references are the positions in this list
(FMI 3 adds the independent variable ``time`` in front).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ...controller.settings import MODEL_ERROR_FIELDS, ControllerSettings

#: the measured quantities: (sensor field infix, unit, description)
_MEASURED = (("r", "m", "base position"), ("euler", "rad", "base attitude (X-Y-Z Euler angles)"),
             ("v", "m/s", "base velocity"), ("w", "rad/s", "base angular velocity"))

#: parameters: (ControllerSettings field, type, unit, description); the FMU names are
#: ControllerSettings.FMU_NAMES (vector fields get [1..n])
_PARAMETERS = (
    ("method", "Integer", "",
     "control law: 1 = FF+PD (Newton-Euler feedforward + PD, Eq. 20-22), 2 = PD, 3 = Backstepping"),
    ("kp_bar_p", "Real", "1/s2", "normalised position stiffness: Kp = m_b * kp_bar"),
    ("kd_bar_p", "Real", "1/s", "normalised position damping: Kd = m_b * kd_bar"),
    ("kp_bar_o", "Real", "1/s2", "normalised attitude stiffness: Kp = kp_bar * J_b"),
    ("kd_bar_o", "Real", "1/s", "normalised attitude damping: Kd = kd_bar * J_b"),
    ("c1_p", "Real", "1/s", "Backstepping virtual-control gain, position"),
    ("c2_p", "Real", "1/s", "Backstepping error gain, position"),
    ("c1_o", "Real", "1/s", "Backstepping virtual-control gain, attitude"),
    ("c2_o", "Real", "1/s", "Backstepping error gain, attitude"),
    ("uncertainty", "Real", "1",
     "the controller's internal model over- (> 0) or underestimates (< 0) every mass and inertia by this "
     "fraction, in (-1, 1) (0.05 = 5 %)"),
    ("wheel_failed", "Integer", "",
     "failed reaction wheel: 0 = none, 1..3 = that wheel (the oblique wheel 4 takes over its axis)"),
    ("ff_limit_force", "Real", "N", "feedforward limiter, force per axis (Eq. 30)"),
    ("ff_limit_torque", "Real", "N.m", "feedforward limiter, torque per axis (Eq. 30)"),
    ("control_period", "Real", "s", "sample period of the planned joint trajectories (the control period)"),
    ("tf", "Real", "s", "duration of the target transposition"),
    ("target_initial_position", "Real", "m", "initial target centroid position (inertial)"),
    ("target_initial_euler_zyx", "Real", "rad", "initial target attitude, Z-Y-X Euler angles (psi, theta, phi)"),
    ("target_final_position", "Real", "m", "final target centroid position (inertial)"),
    ("target_final_euler_zyx", "Real", "rad", "final target attitude, Z-Y-X Euler angles (psi, theta, phi)"),
    ("base_desired_position", "Real", "m", "desired base CoM position (the pose at grasp)"),
    ("base_desired_euler_xyz", "Real", "rad", "desired base attitude, X-Y-Z Euler angles"),
    # per-body model error of the internal model (controller/internal_model.py)
    *((f, "Real", "1", f"relative error of the internal model's {kind} of "
       f"{'Arm-a link i' if body == 'armA' else body}: (1 + model.uncertainty)(1 + error) times the true "
       f"{kind} (0 = none)")
      for f, (body, kind) in MODEL_ERROR_FIELDS.items()),
    # measurement of the base state (controller/sensor.py)
    *((f"sensor_{q}_std", "Real", unit, f"white-noise standard deviation of the measured {what}, per component, "
       f"drawn every control period (0 = none)") for q, unit, what in _MEASURED),
    *((f"sensor_{q}_bias", "Real", unit, f"bias of the measured {what}, per component") for q, unit, what in _MEASURED),
    ("sensor_delay", "Integer", "", "measurement delay in control periods: the controller uses the measurement "
     "of k periods ago (0 = none)"),
    ("sensor_seed", "Integer", "", "seed of the measurement noise stream (the same seed gives the same noise)"),
    # arm tracking (controller/tracking.py) and the base acceleration in the feedforward (sensor.py)
    ("arm_tracking", "Integer", "", "arm tracking: 0 = the joints follow the plan made for the desired base pose, "
     "1 = compensated: solved again every step for the measured base pose, so that the target follows its "
     "planned inertial trajectory"),
    ("arm_lead", "Integer", "", "compensated tracking: the joint command computed at t is for t + arm.lead control "
     "periods, the base carried forward to then (1 for a Jacobi master, 0 for Gauss-Seidel with the controller "
     "first)"),
    ("ff_base_accel", "Integer", "", "base acceleration in the feedforward: 0 = zero, 1 = estimated from the "
     "measured velocities (filtered differences, one period late)"),
    ("ff_accel_tau", "Real", "s", "time constant of the low-pass filter of the estimated base acceleration "
     "(ff.base_accel = 1; 0 = unfiltered differences)"),
)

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
    """Start values of the inputs (in table order): the base's initial state of the parameter set."""
    b = params.base
    x = np.concatenate([b.initial_position, b.initial_euler_xyz, b.initial_velocity,
                        b.initial_angular_velocity, np.ones(len(params.wheels))]).astype(float)
    if len(x) != N_INPUTS:
        raise RuntimeError(f"the parameter set's initial base state has {len(x)} numbers, the FMU {N_INPUTS} inputs")
    return x


UNITS = {  # unit name -> SI base-unit exponents (kg, m, s, rad)
    "m": dict(m=1), "m/s": dict(m=1, s=-1), "rad": dict(rad=1), "rad/s": dict(rad=1, s=-1),
    "rad/s2": dict(rad=1, s=-2), "N": dict(kg=1, m=1, s=-2), "N.m": dict(kg=1, m=2, s=-2),
    "s": dict(s=1), "1/s": dict(s=-1), "1/s2": dict(s=-2), "1": {},
}


@dataclass(frozen=True)
class Variable:
    name: str
    causality: str       # "parameter" | "input" | "output"
    type: str            # "Real" | "Integer"
    unit: str
    description: str
    field: str           # ControllerSettings field, "inputs" array or ControllerOutputs attribute
    index: int | None    # element of that field (None: a scalar field)


def _build() -> tuple[Variable, ...]:
    out = []
    defaults = ControllerSettings()
    for fld, typ, unit, desc in _PARAMETERS:
        name = ControllerSettings.FMU_NAMES[fld]
        if isinstance(getattr(defaults, fld), np.ndarray):
            for i in range(len(getattr(defaults, fld))):
                out.append(Variable(f"{name}[{i + 1}]", "parameter", typ, unit, desc, fld, i))
        else:
            out.append(Variable(name, "parameter", typ, unit, desc, fld, None))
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
if {f.name for f in fields(ControllerSettings)} != {p[0] for p in _PARAMETERS}:
    raise RuntimeError("the FMU's parameter table and ControllerSettings differ: every setting must be a parameter")
