"""Time series of one co-simulation, its metrics, and the CSV/JSON files they are written to.

Row k of a :class:`Result` holds every recorded output read at the communication point t_k
(row 0: after initialisation). Columns are named ``component.variable``.

Alignment of the controller's outputs: the BaseController computes its outputs in
``doStep(t, h)`` from its inputs at t and holds them over [t, t + h], so the value read after the
step that ends at t_(k+1) (row k + 1) belongs to t_k. Metrics that compare a controller output
with a plant output at the same instant (the target tracking error) shift by
:data:`CONTROLLER_OUTPUT_LAG` rows; a test checks this against the planned trajectory.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cases import CONTROLLER, PLANT

#: rows between a controller output's instant and the row it is recorded in (see module docstring)
CONTROLLER_OUTPUT_LAG = 1


@dataclass
class Result:
    time: np.ndarray                    # (n,)
    columns: list[str]
    data: np.ndarray                    # (n, len(columns))
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self._index = {name: i for i, name in enumerate(self.columns)}

    def __len__(self) -> int:
        return len(self.time)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise KeyError(f"no recorded variable {name!r}") from None

    def vector(self, name: str, n: int = 3) -> np.ndarray:
        """Columns ``name[1]`` ... ``name[n]`` as an (rows, n) array."""
        return np.column_stack([self[f"{name}[{i}]"] for i in range(1, n + 1)])

    def has_vector(self, name: str, n: int = 3) -> bool:
        return all(f"{name}[{i}]" in self for i in range(1, n + 1))

    @property
    def completed(self) -> bool:
        return bool(self.info.get("completed", False))

    def metrics(self) -> dict:
        return compute_metrics(self)

    def write_csv(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        table = np.column_stack([self.time, self.data]) if len(self.time) else np.zeros((0, 1 + len(self.columns)))
        header = ",".join(["time"] + self.columns)
        np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.12g")
        return path

    def write(self, out_dir: str | Path, stem: str = "run") -> tuple[Path, Path]:
        """``<stem>.csv`` (time series) and ``<stem>_metrics.json`` in ``out_dir``."""
        out_dir = Path(out_dir)
        csv = self.write_csv(out_dir / f"{stem}.csv")
        js = out_dir / f"{stem}_metrics.json"
        js.write_text(json.dumps(self.metrics(), indent=2, allow_nan=False, default=_json_default) + "\n")
        return csv, js


def read_csv(path: str | Path) -> Result:
    """A CSV written by :meth:`Result.write_csv`, back as a Result (no info)."""
    path = Path(path)
    with path.open() as f:
        header = f.readline().strip().split(",")
    if not header or header[0] != "time":
        raise ValueError(f"{path}: not a satfmu time series (first column must be 'time')")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if table.size == 0:
        table = np.zeros((0, len(header)))
    return Result(table[:, 0], header[1:], table[:, 1:])


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {x!r}")


def _clean(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def signed_max(x: np.ndarray) -> list:
    """Per column, the value of largest magnitude with its sign (NaNs ignored)."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return [None] * (x.shape[1] if x.ndim == 2 else 1)
    out = []
    for col in np.atleast_2d(x.T):
        finite = col[np.isfinite(col)]
        out.append(_clean(finite[np.argmax(np.abs(finite))]) if finite.size else None)
    return out


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Into [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def tracking_error(result: Result, actual: str, planned: str, n: int = 3) -> np.ndarray:
    """``actual`` minus the controller's ``planned`` vector at the same instants t_0 .. t_(N-1-lag): the
    planned value of t_k is recorded in row k + :data:`CONTROLLER_OUTPUT_LAG` (see module docstring)."""
    lag = CONTROLLER_OUTPUT_LAG
    rows = max(len(result) - lag, 0)
    return result.vector(actual, n)[:rows] - result.vector(planned, n)[lag:]


def compute_metrics(result: Result, plant: str = PLANT, controller: str = CONTROLLER) -> dict:
    """The case metrics: base deviation from its initial pose, target tracking error, actuator use.

    * ``base_pos_max_mm`` / ``base_att_max_deg``: per axis, the signed extreme of r(t) - r(0) and of
      the X-Y-Z Euler angles' change (wrapped);
    * ``target_pos_max_mm`` / ``target_att_max_deg``: per axis, the signed extreme of the plant's
      target centroid pose minus the controller's planned one at the same instant;
    * ``peak_thrust_N``: the largest single thruster command; ``peak_wheel_torque_Nm``: the largest
      wheel motor torque magnitude; ``thruster_impulse_Ns``: the integral of the sum of all thrusts
      (trapezoidal rule over the communication points).
    """
    m: dict = {}
    info = dict(result.info)
    n = len(result)
    p, c = f"{plant}.", f"{controller}."
    if n and result.has_vector(p + "base.r"):
        r = result.vector(p + "base.r")
        m["base_pos_max_mm"] = signed_max((r - r[0]) * 1e3)
    if n and result.has_vector(p + "base.euler"):
        e = result.vector(p + "base.euler")
        m["base_att_max_deg"] = signed_max(np.degrees(wrap_angle(e - e[0])))
    lag = CONTROLLER_OUTPUT_LAG
    if n > lag and result.has_vector(p + "target.r") and result.has_vector(c + "target_des.r"):
        m["target_pos_max_mm"] = signed_max(tracking_error(result, p + "target.r", c + "target_des.r") * 1e3)
    if n > lag and result.has_vector(p + "target.euler") and result.has_vector(c + "target_des.euler"):
        err = tracking_error(result, p + "target.euler", c + "target_des.euler")
        m["target_att_max_deg"] = signed_max(np.degrees(wrap_angle(err)))
    thrust = [name for name in result.columns if name.startswith(c + "thruster.F[")]
    if n and thrust:
        F = np.column_stack([result[name] for name in thrust])
        m["peak_thrust_N"] = _clean(np.nanmax(F)) if np.isfinite(F).any() else None
        total = np.nan_to_num(F.sum(axis=1))
        m["thruster_impulse_Ns"] = float(np.sum(0.5 * (total[1:] + total[:-1]) * np.diff(result.time))) if n > 1 else 0.0
    wheels = [name for name in result.columns if name.startswith(c + "wheel.tau[")]
    if n and wheels:
        tau = np.column_stack([result[name] for name in wheels])
        m["peak_wheel_torque_Nm"] = _clean(np.nanmax(np.abs(tau))) if np.isfinite(tau).any() else None
    speeds = [name for name in result.columns if name.startswith(p + "wheel.speed[")]
    if n and speeds:
        w = np.column_stack([result[name] for name in speeds])
        m["wheel_speed_max_rad_s"] = signed_max(w)
    for key in ("wall_time_s", "step_s", "master", "fmi_version"):
        m[key] = info.pop(key, None)
    m["end_time_s"] = float(result.time[-1]) if n else None
    m.update(info)
    return m
