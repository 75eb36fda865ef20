"""A minimal base controller for the transposition study: a plain PD on the base pose, FMI 2.0 CS.

Build:   pythonfmu build -f PDController.py          (writes PDController.fmu here)
Run:     satfmu run --fmu controller=PDController.fmu --stop 5

It reads the package's connectors (base.r, base.euler, base.v, base.w from the plant), writes the
twelve thrusts and four wheel torques the plant applies, and holds both arms at the initial pose of
the reference model (the study's controller plans the transposition instead: see
docs/own-controller.md). Its gains and desired base pose are named as the study's controller names
them, so the package's values for them are applied; every other value of the package is not.

Imports numpy and math only: pythonfmu 0.7 runs inside the host's interpreter, and SciPy loaded
there can abort the host when pythonfmu finalizes Python.
"""
import math

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real

#: initial joint angles of the reference model (plant/reference_model.json, mission.*_initial_deg)
ARM_A_Q0_DEG = (2.244117, 42.050225, -6.537731, -106.691727, -4.830481, 64.905741, 4.672625)
ARM_B_Q0_DEG = (2.216438, 8.589927, -6.623945, 1.995486, -10.544193, -5.587144, -4.860519, -7.809072,
                5.337936, -3.976139)
#: lever arm of each firing thruster pair about the base CoM (m): pairs 1&4, 5&8, 9&12 give
#: +0.6 |F0x| about y0, +0.6 |F0y| about z0, +0.6 |F0z| about x0 (docs/own-controller.md)
PAIR_LEVER = 0.6


def rot_xyz(e):
    """R = Rx(a) Ry(b) Rz(c): base -> inertial (the study's base attitude convention)."""
    ca, sa, cb, sb, cc, sc = (math.cos(e[0]), math.sin(e[0]), math.cos(e[1]), math.sin(e[1]),
                              math.cos(e[2]), math.sin(e[2]))
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rx @ ry @ rz


class PDController(Fmi2Slave):

    author = "satfmu template"
    description = "plain PD on the base pose, thruster pairs for force, wheels 1-3 for torque; arms held"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp_p, self.kd_p, self.kp_o, self.kd_o = 1.69, 2.6, 0.64, 4.8       # 1/s2, 1/s (normalised)
        self.mass, self.fmax = 2000.0, 5.0                                      # kg, N
        self.J = np.array([1210.0, 1190.0, 1080.0])                             # kg m2, base axes
        self.r_des, self.e_des = np.zeros(3), np.zeros(3)
        self.qa0 = np.radians(ARM_A_Q0_DEG)
        self.qb0 = np.radians(ARM_B_Q0_DEG)
        self.r, self.e, self.v, self.w = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
        self.thrust, self.tau = np.zeros(12), np.zeros(4)
        for name, attr in (("gain.pos.kp_bar", "kp_p"), ("gain.pos.kd_bar", "kd_p"), ("gain.att.kp_bar", "kp_o"),
                           ("gain.att.kd_bar", "kd_o"), ("base.mass", "mass"), ("thruster.Fmax", "fmax")):
            self._scalar(name, attr)
        for prefix, array in (("base_des.r", self.r_des), ("base_des.euler", self.e_des), ("base.J", self.J),
                              ("armA.q0", self.qa0), ("armB.q0", self.qb0)):
            self._vector(prefix, array, Fmi2Causality.parameter)
        for prefix, array in (("base.r", self.r), ("base.euler", self.e), ("base.v", self.v), ("base.w", self.w)):
            self._vector(prefix, array, Fmi2Causality.input)
        self.zero_a, self.zero_b = np.zeros(7), np.zeros(10)
        for prefix, array in (("thruster.F", self.thrust), ("wheel.tau", self.tau), ("armA.q", self.qa0),
                              ("armA.qd", self.zero_a), ("armA.qdd", self.zero_a), ("armB.q", self.qb0),
                              ("armB.qd", self.zero_b), ("armB.qdd", self.zero_b)):
            self._vector(prefix, array, Fmi2Causality.output)

    def _scalar(self, name, attr):
        self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                    getter=lambda: getattr(self, attr),
                                    setter=lambda x: setattr(self, attr, float(x))))

    def _vector(self, prefix, array, causality):
        variability = {Fmi2Causality.parameter: Fmi2Variability.fixed, Fmi2Causality.input: Fmi2Variability.continuous,
                       Fmi2Causality.output: Fmi2Variability.discrete}[causality]
        writable = causality != Fmi2Causality.output
        # outputs start as the held values of t0 (initial exact: fmpy's validation then needs no InitialUnknowns)
        extra = {} if writable else {"initial": Fmi2Initial.exact}
        for i in range(len(array)):
            def get(i=i):
                return float(array[i])

            def put(x, i=i):
                array[i] = x
            self.register_variable(Real(f"{prefix}[{i + 1}]", causality=causality, variability=variability,
                                        getter=get, setter=put if writable else None, **extra))

    def exit_initialization_mode(self):
        self.control()

    def do_step(self, current_time, step_size):
        self.control()            # from the inputs at current_time; held over the step
        return True

    def control(self):
        # PD in inertial axes (the attitude error as Euler-angle differences: small angles)
        force = -self.mass * (self.kp_p * (self.r - self.r_des) + self.kd_p * self.v)
        torque = -self.J * (self.kp_o * (self.e - self.e_des) + self.kd_o * self.w)
        R = rot_xyz(self.e)
        f0, t0 = R.T @ force, R.T @ torque                       # in base axes
        thrust = np.zeros(12)
        for axis, (pos, neg) in enumerate(((0, 3), (4, 7), (8, 11))):   # pairs 1&4, 5&8, 9&12
            thrust[pos if f0[axis] >= 0 else neg] = min(abs(f0[axis]), self.fmax)
        pair = np.array([thrust[8] + thrust[11], thrust[0] + thrust[3], thrust[4] + thrust[7]])
        thruster_torque = PAIR_LEVER * pair                      # about x0, y0, z0
        self.thrust[:] = thrust
        self.tau[:3] = -(t0 - thruster_torque)                   # the base receives -tau_k a_k
        self.tau[3] = 0.0
