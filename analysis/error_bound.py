"""The steady-state error bound of the PD law (paper Eq. 44) against the plant FMU.

Under a constant lumped disturbance d the closed loop of Eq. 36-37 settles
where the PD term balances it: Kp e = d, so e = Kp^-1 d and

    |e| <= |d| / lambda_min(Kp)                                   (Eq. 44)

for each of position (Kp_p) and attitude (Kp_o). The check runs the plant FMU
in Co-Simulation in a small closed loop of the controller's own PD law
(controller.laws) sampled and held at the control period, its actuator
allocation (thruster pairs and reaction wheels, controller.allocation), and
the disturbance d on the plant's extra-wrench inputs (dist.F, dist.T; the
built-in profile off); the arms are held at rest, so the plant is the locked
composite body and the settled error must equal Kp^-1 d.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import AnalysisError
from .channels import gain_matrices, pd_gain_matrix
from .plant_fmu import POSE_OUTPUTS, RATE_OUTPUTS, WRENCH_INPUTS, actuator_inputs, fmu_check, \
    initial_operating_point, simulate
from satfmu.controller.allocation import Allocator
from satfmu.controller.laws import control_wrench
from satfmu.plant.parameters import Parameters
from satfmu.plant.rotations import euler_xyz_to_matrix


def constant_disturbance(params: Parameters) -> np.ndarray:
    """The constant part d0 of the reference disturbance, [F; T] (inertial, at the base CoM)."""
    d = params.disturbance
    return np.concatenate([d.force_d0, d.torque_d0])


def eq44(params: Parameters, d: np.ndarray) -> dict:
    """The bound |d| / lambda_min(Kp) and the exact linear steady state Kp^-1 d (position, attitude).

    Parameters
    ----------
    params : Parameters
        The parameter set (the PD gains).
    d : array_like
        The constant disturbance wrench [F; T], 6 finite numbers.

    Returns
    -------
    dict
        Per group (``position``, ``attitude``): ``lambda_min_Kp``, the disturbance and its norm,
        ``bound``, ``predicted_error`` and its norm.

    Raises
    ------
    AnalysisError
        When `d` is not 6 finite numbers.
    """
    d = np.asarray(d, dtype=float)
    if d.shape != (6,) or not np.all(np.isfinite(d)):
        raise AnalysisError(f"disturbance: expected 6 finite numbers [F; T], got {d!r}")
    Kp, _ = gain_matrices(params)
    out = {}
    for key, s in (("position", slice(0, 3)), ("attitude", slice(3, 6))):
        K = Kp[s, s]
        lam = float(np.linalg.eigvalsh(0.5 * (K + K.T)).min())
        e = np.linalg.solve(K, d[s])
        out[key] = {"lambda_min_Kp": lam, "disturbance": d[s].tolist(), "disturbance_norm": float(np.linalg.norm(d[s])),
                    "bound": float(np.linalg.norm(d[s]) / lam), "predicted_error": e.tolist(),
                    "predicted_error_norm": float(np.linalg.norm(e))}
    return out


def settle(params: Parameters, path: str | Path, d: np.ndarray, duration: float = 90.0,
           step: float | None = None):
    """Closed loop of the PD law on the plant FMU under the constant disturbance d; returns the run."""
    step = params.controller.control_period if step is None else step
    G = pd_gain_matrix(params)
    alloc = Allocator(params)
    desired = np.concatenate([params.base.initial_position, params.base.initial_euler_xyz, np.zeros(6)])
    thrust, wheel = np.zeros(len(params.thrusters)), np.zeros(len(params.wheels))
    no_ff, wrench = np.zeros(6), np.zeros(6)
    t_names, w_names = actuator_inputs(params)
    dist = dict(zip(WRENCH_INPUTS, np.asarray(d, dtype=float)))

    def drive(t, y):
        # y = [r, euler, v, w]: errors [e_p; e_o; de_p; de_o] with de_o ~ w (small angles)
        control_wrench(G, y - desired, no_ff, wrench)                        # PD alone (Eq. 21-22, no ff)
        R = euler_xyz_to_matrix(y[3:6])
        alloc.allocate(R.T @ wrench[:3], R.T @ wrench[3:], thrust, wheel)    # Eq. 23-29
        return {**dict(zip(t_names, thrust)), **dict(zip(w_names, wheel)), **dist}

    return simulate(path, params, initial_operating_point(params), duration, step, drive,
                    POSE_OUTPUTS + RATE_OUTPUTS)


#: how far from its final value the run may still be: the slowest closed-loop mode (0.138 rad/s at t = 0,
#: docs/reference-model.md §8.2) decays by e^-12 ~ 6e-6 over the default 90 s run; 1e-4 leaves room for the transient
SETTLE_RTOL = 1e-4


@fmu_check
def error_bound_check(params: Parameters, path: str | Path, d: np.ndarray | None = None,
                      duration: float = 90.0, average: float = 1.0) -> dict:
    """Eq. 44 against the error the co-simulation settles to (mean over the last `average` seconds).

    within_bound allows the settling tolerance SETTLE_RTOL: with the isotropic
    Kp_p = m_b kp_bar I the bound is an equality for position, so the check is
    |e| <= bound (1 + SETTLE_RTOL).

    Parameters
    ----------
    d : array_like, optional
        The disturbance wrench [F; T]; default :func:`constant_disturbance`.
    duration : float, optional
        Length of the run (s, default 90).
    average : float, optional
        The settled error's averaging window at the end (s, default 1).

    Returns
    -------
    dict
        The settings, the Eq. 44 ``bound``, the ``run`` and its ``error``, and per group the settled
        error against the bound and the prediction.
    """
    d = constant_disturbance(params) if d is None else np.asarray(d, dtype=float)
    bound = eq44(params, d)
    run = settle(params, path, d, duration)
    n_avg = max(1, int(round(average / (run.t[1] - run.t[0]))))
    e = run.y[:, :6] - np.concatenate([params.base.initial_position, params.base.initial_euler_xyz])
    settled = e[-n_avg:].mean(axis=0)
    k10 = int(round(10.0 / (run.t[1] - run.t[0])))
    out = {"duration_s": duration, "disturbance": d.tolist(), "bound": bound, "run": run, "error": e}
    for key, s in (("position", slice(0, 3)), ("attitude", slice(3, 6))):
        b = bound[key]
        pred = np.array(b["predicted_error"])
        sim = settled[s]
        out[key] = {
            "settled_error": sim.tolist(), "settled_error_norm": float(np.linalg.norm(sim)),
            "bound": b["bound"], "predicted_error": b["predicted_error"],
            "within_bound": bool(np.linalg.norm(sim) <= b["bound"] * (1.0 + SETTLE_RTOL)),
            "settle_rtol": SETTLE_RTOL,
            "bound_is_equality": bool(abs(b["predicted_error_norm"] - b["bound"]) <= 1e-12 * b["bound"]),
            "rel_deviation_from_prediction": float(np.linalg.norm(sim - pred) / np.linalg.norm(pred)),
            "change_over_last_10s": float(np.linalg.norm(e[-1, s] - e[-1 - k10, s])),
            "peak_error_norm": float(np.max(np.linalg.norm(e[:, s], axis=1))),
        }
    return out
