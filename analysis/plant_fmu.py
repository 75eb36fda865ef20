"""The CombinedSystem plant FMU as the linear analysis uses it.

Variable names (the plant's variable table, fmu_src/plant_fmu/variables.py),
the operating point (joint configuration and motion, thrust bias, built-in
disturbance off), the linearised base plant, and fixed-step Co-Simulation
runs of the FMU driven by a Python function (open-loop pulses, or the PD law
in a small closed loop).

Thrusters push only: the plant clamps thruster.F to [0, Fmax]. A central
difference at F = 0 would see half the slope, so the plant is linearised with
every thruster at a bias inside the range (default Fmax/2); the reference
layout's pairs cancel, so the bias exerts no net wrench and the base stays at
rest. The thrust enters the dynamics linearly, so the slope at the bias is the
slope for any thrust in (0, Fmax).

It is one module because its parts address the one FMU through the same variable names and
operating point: the linearisation and the runs that check it must agree on both.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import AnalysisError
from .channels import BasePlant
from .fmu_io import Instance
from ..docstrings import parameters_from
from .linearize import LinearModel, linearize, reduce_states
from satfmu.plant.model import N_ARM_A
from satfmu.plant.parameters import Parameters
from satfmu.plant.rotations import cross


def names(prefix: str, n: int) -> list[str]:
    return [f"{prefix}[{i}]" for i in range(1, n + 1)]


WRENCH_INPUTS = names("dist.F", 3) + names("dist.T", 3)
POSE_OUTPUTS = names("base.r", 3) + names("base.euler", 3)
RATE_OUTPUTS = names("base.v", 3) + names("base.w", 3)
QUATERNION = names("base.quat", 4)
WHEEL_STATES = names("wheel.speed", 4)


#: the first arguments of the checks that run the plant FMU, described once
FMU_CHECK_ARGUMENTS = {"params": ("Parameters", "The parameter set."),
                       "path": ("str or Path", "The plant FMU (Co-Simulation).")}
fmu_check = parameters_from(FMU_CHECK_ARGUMENTS)


def actuator_inputs(params: Parameters) -> tuple[list[str], list[str]]:
    """The plant FMU's actuator input names: the thrusts ``thruster.F[1]`` ... ``thruster.F[n]`` and the
    reaction-wheel torques ``wheel.tau[1]`` ... ``wheel.tau[m]``.

    Parameters
    ----------
    params : Parameters
        The parameter set; its thrusters and wheels give the counts.

    Returns
    -------
    tuple of (list of str, list of str)
        One input name per thruster and one per wheel, in the plant's order.
    """
    return names("thruster.F", len(params.thrusters)), names("wheel.tau", len(params.wheels))


def fmu_path(fmi_version: int = 2, directory: str | Path | None = None) -> Path:
    """Path of the plant FMU of an FMI version in `directory` (default: ``fmus`` in the build folder,
    :func:`satfmu.ssp.run.default_build_dir`).

    Parameters
    ----------
    fmi_version : int, optional
        2 or 3 (default 2).
    directory : str or Path, optional
        Folder holding the FMU; default ``fmus`` in the build folder.

    Returns
    -------
    Path
        The FMU's path (not checked to exist).

    Raises
    ------
    AnalysisError
        When `fmi_version` is not one the plant FMU is built for.
    """
    from satfmu.fmu_src.plant_fmu.build import FMU_NAMES

    if fmi_version not in FMU_NAMES:
        raise AnalysisError(f"fmi_version: one of {sorted(FMU_NAMES)}, got {fmi_version!r}")
    if directory is None:
        from satfmu.ssp.run import default_build_dir
        directory = default_build_dir() / "fmus"
    return Path(directory) / FMU_NAMES[fmi_version]


@dataclass(frozen=True)
class OperatingPoint:
    """Joint motion of both arms (17 active joints), base at its initial (desired) state."""
    time: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    thrust_bias_fraction: float = 0.5
    source: str = "initial configuration, arms at rest"

    def __post_init__(self):
        for name in ("q", "qd", "qdd"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.ndim != 1 or not np.all(np.isfinite(v)):
                given = np.asarray(getattr(self, name))
                text = repr(given.tolist())
                raise AnalysisError(f"operating point {name}: expected a finite vector, got shape {given.shape}: "
                                    f"{text if len(text) <= 80 else text[:77] + '...'}")
            object.__setattr__(self, name, v)
        if not 0.0 < self.thrust_bias_fraction < 1.0:
            raise AnalysisError(f"thrust_bias_fraction: must be in (0, 1), got {self.thrust_bias_fraction!r}")

    def joint_inputs(self) -> dict:
        if not len(self.q) == len(self.qd) == len(self.qdd) > N_ARM_A:
            raise AnalysisError(f"operating point: q, qd, qdd need the same length > {N_ARM_A}")
        out = {}
        for arm, sl in (("armA", slice(0, N_ARM_A)), ("armB", slice(N_ARM_A, len(self.q)))):
            for kind, values in (("q", self.q), ("qd", self.qd), ("qdd", self.qdd)):
                out.update(dict(zip(names(f"{arm}.{kind}", len(values[sl])), values[sl])))
        return out

    def thrust_bias(self, params: Parameters) -> np.ndarray:
        return np.array([self.thrust_bias_fraction * t.max_thrust for t in params.thrusters])

    def inputs(self, params: Parameters, biased: bool) -> dict:
        """Every input of the plant at this point (thrusters at the bias, or off)."""
        thrust = self.thrust_bias(params) if biased else np.zeros(len(params.thrusters))
        out = self.joint_inputs()
        thrusts, torques = actuator_inputs(params)
        out.update(dict(zip(thrusts, thrust)))
        out.update(dict.fromkeys(torques, 0.0))
        out.update(dict.fromkeys(WRENCH_INPUTS, 0.0))
        return out

    def start_values(self, params: Parameters, biased: bool) -> dict:
        """The plant FMU's parameters as ``params`` gives them (so the FMU is the model the numpy side of
        the analysis uses, whatever set the FMU was built from), the built-in disturbance off, and the
        inputs at this point."""
        return {**plant_parameter_values(params), "dist.builtin": False, **self.inputs(params, biased)}

    def describe(self, params: Parameters) -> dict:
        return {"time_s": self.time, "source": self.source, "q_rad": self.q.tolist(),
                "qd_rad_s": self.qd.tolist(), "qdd_rad_s2": self.qdd.tolist(),
                "thrust_bias_N": self.thrust_bias(params).tolist(),
                "thrust_bias_net_wrench": bias_wrench(params, self.thrust_bias(params)).tolist(),
                "base": "initial state of the parameter set (the desired pose), at rest",
                "built_in_disturbance": "off (dist.builtin = false)"}


def plant_parameter_values(params: Parameters) -> dict:
    """Every parameter of the plant FMU as the FMU builder generates it from ``params``."""
    from satfmu.ssp.cases import PLANT
    from satfmu.ssp.overrides import fmu_values

    prefix = PLANT + "."
    return {k[len(prefix):]: v for k, v in fmu_values(params).items() if k.startswith(prefix)}


def bias_wrench(params: Parameters, thrust: np.ndarray) -> np.ndarray:
    """Net wrench [F; T] (base frame, about the base CoM) of the thrusters at the given thrusts."""
    F = sum(f * t.direction for f, t in zip(thrust, params.thrusters))
    T = sum(f * cross(t.position, t.direction) for f, t in zip(thrust, params.thrusters))
    return np.concatenate([F, T])


def initial_operating_point(params: Parameters, thrust_bias_fraction: float = 0.5) -> OperatingPoint:
    """Arms at rest in the mission's initial configuration.

    Parameters
    ----------
    params : Parameters
        The parameter set; its mission gives both arms' initial joint angles.
    thrust_bias_fraction : float, optional
        Thrust bias as a fraction of each thruster's Fmax (default 0.5).

    Returns
    -------
    OperatingPoint
        At t = 0 with zero joint rates and accelerations.
    """
    m = params.mission
    q = np.concatenate([m.arm_a_initial, m.arm_b_initial])
    return OperatingPoint(0.0, q, np.zeros_like(q), np.zeros_like(q), thrust_bias_fraction)


def plan_operating_point(plan, t: float, thrust_bias_fraction: float = 0.5) -> OperatingPoint:
    """Joint motion of the planned mission at time t (a controller :class:`Plan`), replayed.

    Parameters
    ----------
    plan : Plan
        The controller's planned mission (:func:`mission_plan`).
    t : float
        Mission time (s) at which the plan is sampled.
    thrust_bias_fraction : float, optional
        Thrust bias as a fraction of each thruster's Fmax (default 0.5).

    Returns
    -------
    OperatingPoint
        The planned joint angles, rates and accelerations at `t`.
    """
    n = plan.q.shape[1]
    q, qd, qdd = np.empty(n), np.empty(n), np.empty(n)
    plan.joints_at(t, q, qd, qdd)
    return OperatingPoint(t, q, qd, qdd, thrust_bias_fraction, f"planned mission at t = {t:g} s, replayed")


def linearize_plant(params: Parameters, op: OperatingPoint, path: str | Path, method: str = "auto") -> LinearModel:
    """Full linear model of the plant FMU: inputs wrench, thrusters, wheels; outputs base pose and rate.

    Parameters
    ----------
    params : Parameters
        The parameter set the FMU's start values come from.
    op : OperatingPoint
        The operating point (joint motion, thrust bias, time).
    path : str or Path
        The plant FMU (Model Exchange).
    method : str, optional
        Linearisation method passed to :func:`linearize` (default ``"auto"``).

    Returns
    -------
    LinearModel
        With the operating point's description in ``notes["operating_point"]``.
    """
    thrusts, torques = actuator_inputs(params)
    inputs = WRENCH_INPUTS + thrusts + torques
    lin = linearize(path, inputs, POSE_OUTPUTS + RATE_OUTPUTS, start_values=op.start_values(params, True),
                    operating_inputs=op.inputs(params, True), time=op.time, method=method)
    lin.notes["operating_point"] = op.describe(params)
    return lin


def reduced_plant(lin: LinearModel) -> LinearModel:
    """The linear model in the base's 12 coordinates [r, theta, v, w] (quaternion reduced, wheels dropped)."""
    red = reduce_states(lin, quaternions=[QUATERNION], drop=[n for n in WHEEL_STATES if n in lin.states])
    expected = names("base.r", 3) + [None] * 3 + names("base.v", 3) + names("base.w", 3)
    got = [None if n.startswith("theta(") else n for n in red.states]
    if got != expected:
        raise AnalysisError(f"the plant's states are not [base.r, base.quat, base.v, base.w, wheel.speed]: {lin.states}")  # internal
    return red


def base_plant(lin: LinearModel) -> BasePlant:
    """The plant as the six channels see it: wrench at the base CoM to base pose and rate.

    Parameters
    ----------
    lin : LinearModel
        The plant's full linear model (:func:`linearize_plant`).

    Returns
    -------
    BasePlant
        The reduced model from the six wrench inputs to base pose and rate, with its source named.
    """
    red = reduced_plant(lin).select(WRENCH_INPUTS, POSE_OUTPUTS + RATE_OUTPUTS)
    return BasePlant(red.A, red.B, red.C, red.D, source=f"plant FMU (FMI {lin.fmi_version}), {lin.method} "
                                                        f"linearisation at t = {lin.time:g} s")


@dataclass
class Run:
    """Outputs of a Co-Simulation run sampled at every communication point."""
    t: np.ndarray
    y: np.ndarray
    outputs: list
    inputs: dict = field(default_factory=dict)

    def column(self, name: str) -> np.ndarray:
        return self.y[:, self.outputs.index(name)]


def simulate(path: str | Path, params: Parameters, op: OperatingPoint, duration: float, step: float,
             drive: Callable[[float, np.ndarray], dict], outputs=POSE_OUTPUTS + RATE_OUTPUTS) -> Run:
    """Fixed-step Co-Simulation of the plant: at each t_k, y_k -> drive(t_k, y_k) -> inputs, doStep(h).

    The joints are held at the operating point's motion, thrusters start off.
    drive returns the inputs to set for the step (held over it, like a
    zero-order-hold controller under the Jacobi master).

    Parameters
    ----------
    path : str or Path
        The plant FMU (Co-Simulation).
    params : Parameters
        The parameter set the FMU's start values come from.
    op : OperatingPoint
        The operating point: joint motion held, start time.
    duration : float
        Length of the run (s), > 0.
    step : float
        Communication step (s), > 0.
    drive : callable
        ``drive(t, y) -> dict`` of input name to value, held over the step.
    outputs : sequence of str, optional
        Output names sampled at each communication point (default base pose and rate).

    Returns
    -------
    Run
        The outputs at every communication point, ``round(duration / step) + 1`` samples.

    Raises
    ------
    AnalysisError
        When `duration` or `step` is not positive, or an output is not finite.
    """
    if not (duration > 0.0 and step > 0.0):
        raise AnalysisError(f"simulate: duration and step must be > 0, got {duration!r}, {step!r}")
    n = int(round(duration / step))
    outputs = list(outputs)
    t = np.arange(n + 1) * step + op.time
    Y = np.empty((n + 1, len(outputs)))
    with Instance(path, "CS", op.start_values(params, False), start_time=op.time,
                  instance_name="satfmu_analysis_run") as inst:
        for k in range(n + 1):
            Y[k] = inst.get(outputs)
            if not np.all(np.isfinite(Y[k])):
                raise AnalysisError(f"simulate: non-finite plant output at t = {t[k]:g} s")
            if k == n:
                break
            inst.set(drive(t[k], Y[k]))
            inst.do_step(step)
    return Run(t, Y, outputs)


def zoh_discretise(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of dx/dt = A x + B u with u held over each step h (zero-order hold)."""
    from scipy.linalg import expm

    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n:]


@fmu_check
def pulse_check(params: Parameters, path: str | Path, lin: LinearModel, thrusters=(1, 5, 9),
                amplitude: float = 1.0, start: float = 1.0, width: float = 0.5, duration: float = 20.0,
                step: float | None = None) -> dict:
    """Response to a small thrust pulse: the linear model against the nonlinear plant FMU, open loop.

    The thrusters fire with `amplitude` newtons from `start` for `width`
    seconds (one of each group: x, y and z pairs, which also excite all three
    attitude axes through their levers); the FMU runs in Co-Simulation, the
    linear model (its thruster columns, taken at the thrust bias) is
    discretised exactly with a zero-order hold at the same step. Agreement is
    the largest deviation over the run relative to the largest response of
    the group (positions, attitudes).

    Parameters
    ----------
    lin : LinearModel
        The plant's linear model whose thruster columns are compared.
    thrusters : sequence of int, optional
        The thrusters fired (1-based; default 1, 5, 9).
    amplitude : float, optional
        Pulse thrust (N), in (0, Fmax] (default 1).
    start : float, optional
        Pulse start (s, default 1).
    width : float, optional
        Pulse length (s, default 0.5).
    duration : float, optional
        Length of the run (s, default 20).
    step : float, optional
        Communication step (s); default the control period.

    Returns
    -------
    dict
        The pulse's settings, ``max_rel_error``, ``max_abs_error`` and ``peak_response`` per group
        (position, attitude), the nonlinear ``run`` and the ``linear`` response.

    Raises
    ------
    AnalysisError
        When `amplitude` is outside (0, Fmax].
    """
    step = params.controller.control_period if step is None else step
    if not 0.0 < amplitude <= min(t.max_thrust for t in params.thrusters):
        raise AnalysisError(f"amplitude: must be in (0, Fmax], got {amplitude!r}")
    op = initial_operating_point(params)
    fire = [f"thruster.F[{k}]" for k in thrusters]
    k_on, k_off = int(round(start / step)), int(round((start + width) / step))

    def drive(t, y):
        k = int(round((t - op.time) / step))
        return dict.fromkeys(fire, amplitude if k_on <= k < k_off else 0.0)

    run = simulate(path, params, op, duration, step, drive, POSE_OUTPUTS)
    sub = reduced_plant(lin).select(fire, POSE_OUTPUTS)
    Ad, Bd = zoh_discretise(sub.A, sub.B, step)
    x = np.zeros(sub.A.shape[0])
    y_lin = np.empty_like(run.y)
    for k in range(len(run.t)):
        y_lin[k] = run.y[0] + sub.C @ x
        u = np.full(len(fire), amplitude if k_on <= k < k_off else 0.0)
        x = Ad @ x + Bd @ u
    err = np.abs(run.y - y_lin)
    groups = {"position": slice(0, 3), "attitude": slice(3, 6)}
    rel = {g: float(err[:, s].max() / np.abs(run.y[:, s] - run.y[0, s]).max()) for g, s in groups.items()}
    return {
        "thrusters": list(thrusters), "amplitude_N": amplitude, "start_s": start, "width_s": width,
        "duration_s": duration, "step_s": step,
        "max_rel_error": rel, "max_abs_error": {g: float(err[:, s].max()) for g, s in groups.items()},
        "peak_response": {g: float(np.abs(run.y[:, s]).max()) for g, s in groups.items()},
        "run": run, "linear": y_lin,
    }


def mission_plan(params: Parameters):
    """The controller's plan of the mission (joint trajectories of both arms), for replaying operating points.

    Planned as the controller plans it (controller.planning, IK relative to
    the base's desired pose, sampled at the control period), on the C core's
    kinematics.

    Parameters
    ----------
    params : Parameters
        The parameter set (model, mission, control period).

    Returns
    -------
    Plan
        The planned joint trajectories of both arms.
    """
    from satfmu.controller.ik import CoreKinematics, DualArmIK
    from satfmu.controller.planning import Mission, plan_mission
    from satfmu.plant.cdynamics import CoreModel
    from satfmu.plant.model import build_model
    from satfmu.plant.rotations import euler_xyz_to_matrix

    model = build_model(params)
    q_rest = np.concatenate([params.mission.arm_a_initial, params.mission.arm_b_initial])
    kin = CoreKinematics(CoreModel(params), params.base.initial_position,
                         euler_xyz_to_matrix(params.base.initial_euler_xyz))
    return plan_mission(DualArmIK(model, kin, q_rest), Mission.from_parameters(model),
                        params.controller.control_period, q_rest)
