"""The joint trajectory of the tree-robot controller (``satfmu build --urdf R --trajectory T.csv | --quintic Q.json``).

Two forms, both naming the robot's independent joints by their URDF names (the joint coordinates):

* a table, CSV: a header ``t,<joint>,<joint>,...`` naming every independent joint once (any order),
  then one row per sample, times in seconds strictly increasing, joint values in rad (m for a prismatic
  joint). The controller interpolates each column with a clamped C2 cubic spline (rates zero at both ends:
  a rest-to-rest motion) and holds the end samples at rest outside the table;
* a quintic, JSON: ``{"t0": 0.0, "T": 5.0, "q0": {"elbow": 0.0}, "qf": {"elbow": 0.6}}``: every joint
  moves q = q0 + (qf - q0)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t0) / T, at rest before t0 and after
  t0 + T; a joint missing from ``q0`` starts at 0, one missing from ``qf`` stays at its ``q0``.

The numerics are the C controller's (``fmu_src/core/treectl.h``); docs/urdf-plant.md describes the files.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..plant.parameters import read_json_file, read_text_file

#: the kinds of trajectory (treectl.h TC_TABLE, TC_QUINTIC)
KINDS = {"table": 0, "quintic": 1}


class TrajectoryError(ParameterError):
    """A trajectory file or value that does not describe a joint motion of the robot (names the item)."""


@dataclass(frozen=True)
class Trajectory:
    """A joint command: a sampled table or a joint-space quintic.

    Parameters
    ----------
    kind : str
        ``"table"`` or ``"quintic"``.
    t : numpy.ndarray
        Table: the sample times (K,); quintic: empty.
    q : numpy.ndarray
        Table: the samples (K, n_q); quintic: empty.
    t0, T : float
        Quintic: start time and duration (s).
    q0, qf : numpy.ndarray
        Quintic: start and final configuration (n_q).
    """
    kind: str
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    t0: float = 0.0
    T: float = 1.0
    q0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qf: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def initial(self) -> np.ndarray:
        """The configuration the command starts from (the first sample, or q0)."""
        return np.array(self.q[0] if self.kind == "table" else self.q0, dtype=float)

    @property
    def end_time(self) -> float:
        """When the motion ends (the last sample, or t0 + T)."""
        return float(self.t[-1] if self.kind == "table" else self.t0 + self.T)


def _joint_names(robot) -> list[str]:
    return [robot.joints[k].name for k in robot.independent]


def _finite(value, what: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} = {value!r}: not a number") from None
    if not math.isfinite(x):
        raise TrajectoryError(f"{what} = {value!r}: must be finite")
    return x


def quintic(robot, t0: float, T: float, q0: dict | None = None, qf: dict | None = None) -> Trajectory:
    """The joint-space quintic between two configurations given by joint name.

    Parameters
    ----------
    robot : Robot
        The robot (its independent joints are the coordinates).
    t0, T : float
        Start time and duration (s, T > 0).
    q0, qf : dict, optional
        ``{joint name: value}``; a joint missing from q0 starts at 0, one missing from qf stays at q0.

    Returns
    -------
    Trajectory
        The quintic.

    Raises
    ------
    TrajectoryError
        For an unknown joint name, a value that is not finite, or T <= 0.
    """
    names = _joint_names(robot)
    t0, T = _finite(t0, "t0"), _finite(T, "T")
    if T <= 0.0:
        raise TrajectoryError(f"T = {T!r}: the duration must be > 0")
    out = []
    for key, given in (("q0", q0 or {}), ("qf", qf or {})):
        unknown = sorted(set(given) - set(names))
        if unknown:
            raise TrajectoryError(f"{key}: no independent joint named {unknown[0]!r} in robot {robot.name!r} "
                                  f"(joints: {', '.join(names)})")
        base = np.zeros(len(names)) if key == "q0" else out[0]
        out.append(np.array([_finite(given[n], f"{key}.{n}") if n in given else base[i]
                             for i, n in enumerate(names)]))
    return Trajectory("quintic", t0=t0, T=T, q0=out[0], qf=out[1])


def table(robot, t, q) -> Trajectory:
    """A sampled joint table, checked.

    Parameters
    ----------
    robot : Robot
        The robot.
    t : array_like
        Sample times (K >= 2, strictly increasing).
    q : array_like
        Samples (K, n_q), columns in coordinate order.

    Returns
    -------
    Trajectory
        The table.

    Raises
    ------
    TrajectoryError
        For a bad shape, non-finite values or times that do not increase.
    """
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    if t.ndim != 1 or t.size < 2 or q.shape != (t.size, robot.n_q):
        raise TrajectoryError(f"trajectory table: {t.size} times and samples of shape {q.shape}; expected at least "
                              f"2 samples of {robot.n_q} joint values")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise TrajectoryError("trajectory table: every time and joint value must be finite")
    bad = np.nonzero(np.diff(t) <= 0.0)[0]
    if bad.size:
        raise TrajectoryError(f"trajectory table: t = {t[bad[0] + 1]!r} (row {bad[0] + 2}) does not follow "
                              f"{t[bad[0]]!r}: the times must increase strictly")
    return Trajectory("table", t=t, q=q)


def read_csv_table(robot, text: str, what: str = "trajectory") -> Trajectory:
    """A table from CSV text (header ``t,<joint>,...``).

    Parameters
    ----------
    robot : Robot
        The robot.
    text : str
        The CSV text.
    what : str
        The file's name in messages.

    Returns
    -------
    Trajectory
        The table, checked as :func:`table` checks one.

    Raises
    ------
    TrajectoryError
        For a header that is not ``t`` and every independent joint once, or a bad value.
    """
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    if not rows:
        raise TrajectoryError(f"{what}: empty; expected a header t,<joint>,... and rows")
    header = [c.strip() for c in rows[0]]
    names = _joint_names(robot)
    if header[0] != "t" or sorted(header[1:]) != sorted(names):
        missing = sorted(set(names) - set(header[1:]))
        extra = sorted(set(header[1:]) - set(names))
        raise TrajectoryError(f"{what}: header {','.join(header)!r}; expected t and every independent joint of "
                              f"robot {robot.name!r} once (missing: {missing or 'none'}, unknown: {extra or 'none'})")
    column = [header.index(n) for n in names]
    t, q = [], []
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise TrajectoryError(f"{what}: row {i} has {len(row)} fields, the header {len(header)}")
        t.append(_finite(row[0], f"{what}: row {i}, t"))
        q.append([_finite(row[c], f"{what}: row {i}, {header[c]}") for c in column])
    return table(robot, t, np.array(q).reshape(len(t), len(names)))


def load_trajectory(robot, path: str | Path) -> Trajectory:
    """A trajectory file: CSV (``.csv``, a table) or JSON (a quintic).

    Parameters
    ----------
    robot : Robot
        The robot.
    path : str or Path
        The file.

    Returns
    -------
    Trajectory
        The trajectory.

    Raises
    ------
    TrajectoryError
        For an unreadable file or one that does not describe a motion of the robot.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv":
        return read_csv_table(robot, read_text_file(path, "trajectory file", TrajectoryError), str(path))
    data = read_json_file(path, "quintic file", TrajectoryError)
    if not isinstance(data, dict) or set(data) - {"t0", "T", "q0", "qf"} or "T" not in data:
        raise TrajectoryError(f"{path}: expected an object with T and optional t0, q0, qf")
    return quintic(robot, data.get("t0", 0.0), data["T"], data.get("q0"), data.get("qf"))
