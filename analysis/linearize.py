"""Linearisation of an FMU through its Model Exchange interface (FMI 2.0 and 3.0).

At an operating point (states x0, inputs u0, time t) the FMU's equations
dx/dt = f(x, u, t), y = g(x, u, t) are linearised to

    d(dx)/dt = A dx + B du,   dy = C dx + D du

by setting states and inputs and reading the state derivatives and outputs:

* central differences (default): column j of [A; C] is
  (f(x0 + h_j e_j) - f(x0 - h_j e_j)) / (2 h_j). The truncation error is
  h^2 |f'''| / 6 and the rounding error eps |f| / h; with f varying on the
  scale s_j of the variable (its nominal value, or |x0_j| if larger),
  |f'''| ~ |f| / s^3 and the total error is smallest at
  h_j = (3 eps)^(1/3) s_j ~ eps^(1/3) s_j = 6e-6 s_j, where it is about
  eps^(2/3) ~ 4e-11 relative. The step is rounded so that x0 +- h is exact in
  floating point;
* the FMU's directional derivatives, when its modelDescription says it
  provides them (``providesDirectionalDerivative``), or when asked for.

A unit quaternion among the states (4 numbers for 3 degrees of freedom) is
replaced afterwards by a rotation vector in its tangent space:
:func:`reduce_states`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import control as ct
import numpy as np

from ..errors import AnalysisError, FMUError
from .fmu_io import Instance
from satfmu.plant.rotations import quat_derivative

#: eps^(1/3): relative central-difference step (see the module docstring)
STEP_FACTOR = float(np.finfo(float).eps ** (1.0 / 3.0))
METHODS = ("auto", "central", "directional")


@dataclass
class LinearModel:
    """A linear model of an FMU around an operating point.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        dx = A x + B u, y = C x + D u (deviations from the operating point).
    states, inputs, outputs : list of str
        The variable names of x, u and y.
    x0, u0, y0, dx0 : numpy.ndarray
        The operating point: states, inputs, outputs and state derivatives.
    time : float, optional
        The operating point's time (s).
    method : str, optional
        How it was linearised (``"central"`` or ``"directional"``).
    steps : dict, optional
        The finite-difference step of each state and input.
    fmi_version : int, optional
        The FMU's FMI version.
    notes : dict, optional
        Free-form notes (the operating point's description).
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: list
    inputs: list
    outputs: list
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    dx0: np.ndarray
    time: float = 0.0
    method: str = "central"
    steps: dict = field(default_factory=dict)
    fmi_version: int = 2
    notes: dict = field(default_factory=dict)

    def ss(self) -> ct.StateSpace:
        return ct.ss(self.A, self.B, self.C, self.D)

    def select(self, inputs=None, outputs=None) -> "LinearModel":
        """The same model restricted to some inputs and outputs (by name, in the order given)."""
        inputs = list(self.inputs if inputs is None else inputs)
        outputs = list(self.outputs if outputs is None else outputs)
        try:
            iu = [self.inputs.index(n) for n in inputs]
            iy = [self.outputs.index(n) for n in outputs]
        except ValueError as exc:
            raise AnalysisError(f"select: {exc} (inputs {self.inputs}, outputs {self.outputs})") from None
        return LinearModel(self.A, self.B[:, iu], self.C[iy], self.D[np.ix_(iy, iu)], self.states, inputs, outputs,
                           self.x0, self.u0[iu], self.y0[iy], self.dx0, self.time, self.method,
                           {k: v for k, v in self.steps.items() if k in self.states or k in inputs},
                           self.fmi_version, dict(self.notes))

    def frequency_response(self, w) -> np.ndarray:
        """G(jw) = C (jw I - A)^-1 B + D for each w: array (len(w), n_outputs, n_inputs)."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        n = self.A.shape[0]
        M = 1j * w[:, None, None] * np.eye(n) - self.A
        X = np.linalg.solve(M, np.broadcast_to(self.B, (len(w),) + self.B.shape))
        return self.C @ X + self.D


def _step(x0: float, scale: float, factor: float) -> float:
    h = factor * max(abs(x0), scale)
    return (x0 + h) - x0          # representable: x0 + h and x0 - h differ from x0 by the same h


def linearize(path: str | Path, inputs, outputs, start_values: dict | None = None,
              operating_inputs: dict | None = None, states: np.ndarray | None = None, time: float = 0.0,
              method: str = "auto", step_factor: float = STEP_FACTOR) -> LinearModel:
    """Linearise an FMU's Model Exchange interface around an operating point.

    path: the .fmu (FMI 2.0 or 3.0 with Model Exchange);
    inputs, outputs: variable names of the linear model's inputs and outputs;
    start_values: parameters and start values set before initialisation;
    operating_inputs: input values of the operating point, set after
        initialisation (inputs not named keep their start values);
    states: the state vector x0 (default: the FMU's state after initialisation);
    time: the operating point's time;
    method: "central", "directional", or "auto" (directional derivatives if
        the FMU provides them, else central differences).

    Parameters
    ----------
    path : str or Path
        The FMU.
    inputs, outputs : iterable of str
        The linear model's input and output names.
    start_values : dict, optional
        Set before initialisation.
    operating_inputs : dict, optional
        Input values set after initialisation.
    states : numpy.ndarray, optional
        The state vector x0.
    time : float, optional
        The operating point's time (s, default 0).
    method : str, optional
        ``"central"``, ``"directional"`` or ``"auto"`` (default).
    step_factor : float, optional
        The finite-difference step relative to a value's magnitude or nominal, in (0, 0.01).

    Returns
    -------
    LinearModel
        The model at the operating point.

    Raises
    ------
    AnalysisError
        When `method`, `step_factor`, an input name or the state vector's length is wrong.
    FMUError
        When the FMU has no directional derivatives for ``"directional"``, or the result is not finite.
    """
    if method not in METHODS:
        raise AnalysisError(f"method: one of {METHODS}, got {method!r}")
    if not 0.0 < step_factor < 1e-2:
        raise AnalysisError(f"step_factor: must be in (0, 0.01), got {step_factor!r}")
    inputs, outputs = list(inputs), list(outputs)
    with Instance(path, "ME", start_values, start_time=time, instance_name="satfmu_linearize") as inst:
        if method == "auto":
            method = "directional" if inst.provides_directional_derivatives else "central"
        if method == "directional" and not inst.provides_directional_derivatives:
            raise FMUError(f"{path}: the FMU does not provide directional derivatives")
        op = dict(operating_inputs or {})
        unknown = [n for n in inputs if inst.vars.ref(n).variable.causality != "input"]
        if unknown:
            raise AnalysisError(f"inputs: {unknown[0]} is not an input of the FMU")
        x0 = inst.states() if states is None else np.asarray(states, dtype=float).copy()
        if x0.shape != (inst.nx,):
            raise AnalysisError(f"states: expected {inst.nx} values ({inst.state_names}), got shape {x0.shape}")
        dx0, y0 = inst.evaluate(x0, op, outputs)
        u0 = inst.get(inputs)
        nx, nu, ny = inst.nx, len(inputs), len(outputs)
        A, B = np.zeros((nx, nx)), np.zeros((nx, nu))
        C, D = np.zeros((ny, nx)), np.zeros((ny, nu))
        steps = {}
        if method == "central":
            nominal = inst.state_nominals()
            for j in range(nx):
                h = _step(x0[j], nominal[j], step_factor)
                steps[inst.state_names[j]] = h
                xp, xm = x0.copy(), x0.copy()
                xp[j] += h
                xm[j] -= h
                fp, yp = inst.evaluate(xp, {}, outputs)
                fm, ym = inst.evaluate(xm, {}, outputs)
                A[:, j], C[:, j] = (fp - fm) / (2 * h), (yp - ym) / (2 * h)
            for k, name in enumerate(inputs):
                h = _step(u0[k], inst.vars.nominal(name), step_factor)
                steps[name] = h
                fp, yp = inst.evaluate(x0, {name: u0[k] + h}, outputs)
                fm, ym = inst.evaluate(x0, {name: u0[k] - h}, outputs)
                inst.set({name: u0[k]})
                B[:, k], D[:, k] = (fp - fm) / (2 * h), (yp - ym) / (2 * h)
        else:
            inst.evaluate(x0, {}, outputs)
            ders = [u.variable.name for u in inst.md.derivatives]
            unknowns = ders + outputs
            for j, name in enumerate(inst.state_names):
                col = inst.directional_derivative(unknowns, [name], [1.0])
                A[:, j], C[:, j] = col[:nx], col[nx:]
            for k, name in enumerate(inputs):
                col = inst.directional_derivative(unknowns, [name], [1.0])
                B[:, k], D[:, k] = col[:nx], col[nx:]
        lin = LinearModel(A, B, C, D, list(inst.state_names), inputs, outputs, x0, u0, y0, dx0, time, method,
                          steps, inst.version)
    for name, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(M)):
            raise FMUError(f"{path}: the linearisation gave non-finite entries in {name}")
    return lin


def reduce_states(lin: LinearModel, quaternions=(), drop=(), coupling_tol: float = 1e-9) -> LinearModel:
    """Replace unit quaternions by rotation vectors and drop decoupled states.

    quaternions: groups of 4 state names [w, x, y, z] (scalar first) of a
        quaternion with dq/dt = 0.5 [0, w_I] (x) q, i.e. the angular velocity
        w_I in the frame the quaternion rotates into. The tangent coordinate
        is the rotation vector theta of a small rotation applied on that side,
        q = exp(theta/2) (x) q0: dq = T dtheta with T = 0.5 [0, .] (x) q0
        (4 x 3, orthogonal columns of length 1/2) and dtheta = P dq with
        P = T^+ = 4 T^T, which ignores the radial (norm) direction. The
        reduction is exact when q0 is constant (dq0/dt = 0: no rotation at the
        operating point); otherwise raises.
    drop: states to remove. They must not act on the kept states and outputs
        (columns of A and C below coupling_tol relative), e.g. wheel speeds
        at zero base rate.

    Parameters
    ----------
    lin : LinearModel
        The model.
    quaternions : iterable of sequence of str, optional
        The quaternions' state-name groups.
    drop : iterable of str, optional
        The states to remove.
    coupling_tol : float, optional
        The relative size below which a dropped state's columns count as decoupled (default 1e-9).

    Returns
    -------
    LinearModel
        The reduced model (states renamed for the rotation vectors).

    Raises
    ------
    AnalysisError
        When a group or name is not a state, a quaternion is not unit or rotates at the operating
        point, or a dropped state acts on the kept ones.
    """
    names = list(lin.states)
    index = {n: i for i, n in enumerate(names)}
    groups = []
    for g in quaternions:
        g = list(g)
        if len(g) != 4 or any(n not in index for n in g):
            raise AnalysisError(f"quaternions: expected 4 state names of {names}, got {g}")
        groups.append([index[n] for n in g])
    dropped = []
    for n in drop:
        if n not in index:
            raise AnalysisError(f"drop: {n} is not a state ({names})")
        dropped.append(index[n])
    quat_idx = {i for g in groups for i in g}
    if quat_idx & set(dropped):
        raise AnalysisError("drop: a quaternion state cannot be dropped")

    cols = []      # columns of T_full: for every reduced state, its direction in the full state space
    rows = []      # rows of P_full
    red_names = []
    red_x0 = []    # operating point in reduced coordinates: theta = 0 for every quaternion
    done = set()
    for i, n in enumerate(names):
        if i in dropped or i in done:
            continue
        group = next((g for g in groups if i in g), None)
        if group is None:
            e = np.zeros(len(names))
            e[i] = 1.0
            cols.append(e)
            rows.append(e)
            red_names.append(n)
            red_x0.append(lin.x0[i])
            continue
        q0 = lin.x0[group]
        if abs(np.linalg.norm(q0) - 1.0) > 1e-9:
            raise AnalysisError(f"quaternion {[names[k] for k in group]} = {q0.tolist()} is not a unit quaternion")
        rate = np.linalg.norm(lin.dx0[group])
        if rate > 1e-12:
            raise AnalysisError(f"quaternion {[names[k] for k in group]}: |dq/dt| = {rate:.3g} at the operating "
                                "point; the tangent reduction needs no rotation there")
        T = np.column_stack([quat_derivative(q0, e) for e in np.eye(3)])
        P = 4.0 * T.T
        for k in range(3):
            col, row = np.zeros(len(names)), np.zeros(len(names))
            col[group], row[group] = T[:, k], P[k]
            cols.append(col)
            rows.append(row)
            red_names.append(f"theta({names[group[0]]}..{names[group[-1]]})[{k + 1}]")
            red_x0.append(0.0)
        done.update(group)
    Tf, Pf = np.array(cols).T, np.array(rows)
    if dropped:
        kept_rows = np.abs(Pf @ lin.A[:, dropped]).max(initial=0.0)
        out_rows = np.abs(lin.C[:, dropped]).max(initial=0.0)
        scale = max(np.abs(lin.A).max(), np.abs(lin.C).max(), 1e-300)
        if max(kept_rows, out_rows) > coupling_tol * scale:
            raise AnalysisError(f"drop: the dropped states act on the kept ones (max {max(kept_rows, out_rows):.3g}, "
                                f"scale {scale:.3g}); they cannot be removed")
    notes = dict(lin.notes)
    notes["reduction"] = {"quaternions": [list(map(names.__getitem__, g)) for g in groups],
                          "dropped": [names[i] for i in dropped]}
    return LinearModel(Pf @ lin.A @ Tf, Pf @ lin.B, lin.C @ Tf, lin.D, red_names, lin.inputs, lin.outputs,
                       np.array(red_x0), lin.u0, lin.y0, Pf @ lin.dx0, lin.time, lin.method, lin.steps, lin.fmi_version,
                       notes)
