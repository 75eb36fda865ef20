"""Time series of one co-simulation, its metrics, and the CSV/JSON files they are written to.

Row k of a :class:`Result` holds every recorded output read at the communication point t_k
(row 0: after initialisation). Columns are named ``component.variable``.

Alignment of the controller's outputs with the plant's: the BaseController computes its outputs in
``doStep(t, h)`` from its inputs at t and holds them over [t, t + h], so the value read after the
step that ends at t_(k+1) (row k + 1) belongs to t_k (:data:`CONTROLLER_OUTPUT_LAG`; row 0, read in
initialisation, holds the first step's outputs, those of t_0). The plant is given the planned joint
motion q, qd, qdd at the instant the master sets its inputs, t_k, and extrapolates it to second order
from then on (``fmu_src/plant_fmu/model.c``): over [t_k, t_(k+1)] its joints follow the plan of
instant tau + (t - t_k) if the inputs it got were the plan of tau (exactly the next plan sample at
t_(k+1) when h is the plan's sample step: the rates and accelerations are central differences of
those samples). So the plant's joints at t_j follow the plan of t_j - d h, d the steps by which the
plant applies the controller's outputs late:

* **Jacobi**: the plant is set at t_k from the outputs read at t_k (row k, the plan of t_(k-1)):
  d = 1, and its joints at t_j follow the plan recorded in row j;
* **Gauss-Seidel, controller before plant**: the plant is set at t_k from the controller's fresh
  outputs of the step from t_k (the plan of t_k): d = 0, the plan of t_j, recorded in row j + 1;
* Gauss-Seidel with the plant first behaves as Jacobi.

The plant's row j is therefore paired with the controller's row j + CONTROLLER_OUTPUT_LAG - d
(:func:`plan_rows`; d from the master algorithm and component order in the result's ``info``,
:func:`actuation_delay`), with one exception at the start: under Jacobi the plant's first step
extrapolates the plan of t_0 it got in initialisation, so its row 1 follows the plan of t_1 (row 2).
The target tracking error compares the plant's target pose with that plan; :func:`target_error_parts`
splits its position error into base translation, base rotation and arm tracking.
"""
from __future__ import annotations

import fcntl
import glob
import json
import math
import os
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
        """The time series as CSV, written to a temporary name beside ``path`` and renamed: a reader
        sees the whole file or none."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        table = np.column_stack([self.time, self.data]) if len(self.time) else np.zeros((0, 1 + len(self.columns)))
        header = ",".join(["time"] + self.columns)
        with _replacing(path) as f:
            np.savetxt(f, table, delimiter=",", header=header, comments="", fmt="%.12g")
        return path

    def write(self, out_dir: str | Path, stem: str = "run", partial: bool = False) -> tuple[Path, Path]:
        """``<stem>.csv`` (time series) and ``<stem>_metrics.json`` in ``out_dir``; with ``partial``
        (an interrupted run) ``<stem>.partial.csv`` and ``<stem>.partial_metrics.json``."""
        csv, js = result_paths(out_dir, stem, partial)
        metrics = json.dumps(self.metrics(), indent=2, allow_nan=False, default=_json_default) + "\n"
        self.write_csv(csv)
        with _replacing(js) as f:
            f.write(metrics)
        return csv, js


class OutputError(ValueError):
    """The results cannot be written where asked: not a directory, not writable, busy."""


def check_stem(stem: str) -> str:
    """A file name stem for the results: a plain name, so that they stay in the output directory."""
    bad = not stem or stem in (".", "..") or "\0" in stem or any(
        sep and sep in stem for sep in ("/", os.sep, os.altsep))
    if bad:
        raise OutputError(f"{stem!r}: the results' name must be a plain file name (no directory, not "
                          f"'.' or '..'): they go into the output directory")
    return stem


def result_paths(out_dir: str | Path, stem: str, partial: bool = False) -> tuple[Path, Path]:
    """The CSV and metrics files of ``stem`` in ``out_dir`` (``<stem>.partial.*`` for an interrupted run)."""
    base = check_stem(stem) + (".partial" if partial else "")
    return Path(out_dir) / f"{base}.csv", Path(out_dir) / f"{base}_metrics.json"


class _replacing:
    """A text file written under a temporary name in the same directory, renamed to ``path`` when
    complete; removed if writing fails."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")

    def __enter__(self):
        self.f = open(self.tmp, "w")
        return self.f

    def __exit__(self, kind, *exc) -> None:
        try:
            self.f.close()
            if kind is None:
                os.replace(self.tmp, self.path)
        finally:
            if kind is not None or self.tmp.exists():
                self.tmp.unlink(missing_ok=True)


def check_output_dir(out_dir: str | Path) -> Path:
    """``out_dir``, created if missing; OutputError if it is not a directory one can write in."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{out}: not a directory (a file is in the way)") from None
    except NotADirectoryError:
        raise OutputError(f"{out}: cannot create the output directory: a parent is a file") from None
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output directory ({exc.strerror})") from None
    if not out.is_dir():
        raise OutputError(f"{out}: not a directory")
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(f"{out}: the output directory is not writable")
    return out


class OutputLock:
    """Held while one run writes ``stem``'s results in ``out_dir``: ``<stem>.lock`` there, locked
    (flock, released by the system if the process dies) and holding the pid. Taking it checks the
    directory (:func:`check_output_dir`, and a file created in it) and refuses with OutputError while
    another process holds it; :meth:`clear_earlier`, called when the run starts, removes the files of
    an earlier run of the same name: whatever carries ``stem`` afterwards is this run's. Released
    (file removed) on exit; a lock file a killed run left is taken over."""

    def __init__(self, out_dir: str | Path, stem: str):
        self.out, self.stem = Path(out_dir), check_stem(stem)
        self.path = self.out / f"{stem}.lock"
        self.fd = None

    def __enter__(self) -> "OutputLock":
        check_output_dir(self.out)
        while self.fd is None:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise OutputError(f"{self.out}: cannot write in the output directory ({exc.strerror})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 200).decode("utf-8", "replace").strip() or "another process"
                os.close(fd)
                raise OutputError(f"{self.out / self.stem}: another run ({holder}) is writing these results; "
                                  f"wait for it or choose another --name") from None
            try:                 # its previous holder may have removed it between our open and flock
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
            else:
                os.close(fd)
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"satfmu pid {os.getpid()}\n".encode())
        return self

    def clear_earlier(self) -> None:
        """Remove the files of an earlier run of the same name (complete, partial, and temporary files a
        killed writer left), once this run has started: a run refused before it starts leaves them."""
        for partial in (False, True):
            for path in result_paths(self.out, self.stem, partial):
                path.unlink(missing_ok=True)
                for tmp in self.out.glob(glob.escape(f".{path.name}.") + "*.tmp"):
                    tmp.unlink(missing_ok=True)

    def __exit__(self, *exc) -> None:
        fd, self.fd = self.fd, None
        if fd is not None:
            self.path.unlink(missing_ok=True)
            os.close(fd)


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


def actuation_delay(info: dict, plant: str = PLANT, controller: str = CONTROLLER) -> int | None:
    """Steps d by which the plant applies the controller's outputs late under the master algorithm
    recorded in ``info`` (``master``, and for Gauss-Seidel the stepping order, the order of
    ``components``): 1 for Jacobi, 0 for Gauss-Seidel with the controller first, 1 with the plant
    first (module docstring). None when ``info`` does not say (a CSV read back, another master)."""
    master = info.get("master")
    if master == "jacobi":
        return 1
    if master == "gauss-seidel":
        order = list(info.get("components") or ())
        if plant in order and controller in order:
            return 0 if order.index(controller) < order.index(plant) else 1
    return None


def plan_rows(result: Result, plant: str = PLANT, controller: str = CONTROLLER) -> np.ndarray:
    """For the plant's rows 0 .. M-1, the row of the controller's outputs that holds the plan the
    plant's joints follow there (module docstring): with d = :func:`actuation_delay`, the plant is
    set at t_k from row k + 1 - d, the plan of t_max(k-d, 0), and extrapolates it by h, so its row
    j >= 1 follows the plan of t_max(j-d, 1), recorded in row max(j - d, 1) + CONTROLLER_OUTPUT_LAG;
    row 0 follows the plan of t_0 (row 0). That is row j + 1 - d except for Jacobi's row 1 (row 2).
    M: the plant rows whose plan is recorded (all of them under Jacobi, all but the last under
    Gauss-Seidel with the controller first). Raises ValueError if ``info`` does not name the master."""
    d = actuation_delay(result.info, plant, controller)
    if d is None:
        raise ValueError(f"the result's info does not say which master algorithm ran it (master = "
                         f"{result.info.get('master')!r}, components = {list(result.info.get('components') or ())}"
                         f"): the plant and the plan cannot be paired")
    n = len(result)
    rows = np.maximum(np.arange(n) - d, 1) + CONTROLLER_OUTPUT_LAG
    rows[:1] = 0
    return rows[rows < n]


def tracking_error(result: Result, actual: str, planned: str, n: int = 3,
                   rows: np.ndarray | None = None) -> np.ndarray:
    """``actual`` (a plant output) minus the controller's ``planned`` vector the plant follows at the
    same instant, for the plant's rows 0 .. M-1 (``rows``: default :func:`plan_rows`)."""
    rows = plan_rows(result) if rows is None else rows
    return result.vector(actual, n)[:len(rows)] - result.vector(planned, n)[rows]


#: the parts of the target position error, in the order of :func:`target_error_parts`, and their names
TARGET_ERROR_PARTS = ("base_translation", "base_rotation", "arm_tracking")
TARGET_ERROR_PART_LABELS = {"base_translation": "base translation", "base_rotation": "base rotation x lever arm",
                            "arm_tracking": "arm tracking"}


def target_error_parts(result: Result, plant: str = PLANT, controller: str = CONTROLLER,
                       base_desired: tuple | None = None) -> dict:
    """The target centroid's position error split by cause, per plant row 0 .. M-1 of :func:`plan_rows`
    (m, inertial axes).

    With the plant's base pose (r_b, R_b; ``base.r``, X-Y-Z ``base.euler``) and target centroid p_t
    (``target.r``), the plan the plant follows there p_d (``target_des.r``, paired as in
    :func:`tracking_error`), the desired base pose (r_d, R_d) the plan was made for, and the target's
    position relative to the base in base axes, actual rho = R_b^T (p_t - r_b) and planned
    rho_d = R_d^T (p_d - r_d):

        p_t - p_d = (r_b - r_d) + (R_b - R_d) rho_d + R_b (rho - rho_d)
                    base_translation  base_rotation   arm_tracking

    an identity (the parts sum to the total to round-off). rho depends on the joint angles only, so
    arm_tracking is what the joints do not follow of the plan (zero when they follow it and the
    pairing is right), the other two what the base's deviation from its desired pose does with the
    planned arm. ``base_desired``: (r_d, X-Y-Z Euler angles); default the plant's base pose at row 0:
    the controller's ``base_des.*`` start values are the base's initial pose of the same parameter
    set (``ControllerSettings.from_parameters``), which the result does not record.

    Returns ``time`` and, for ``total`` and each of :data:`TARGET_ERROR_PARTS`, an (rows, 3) array.
    """
    from satfmu.plant.rotations import euler_xyz_to_matrix

    p, c = f"{plant}.", f"{controller}."
    index = plan_rows(result, plant, controller)
    p_d = result.vector(c + "target_des.r")[index]
    rows = len(index)
    p_t = result.vector(p + "target.r")[:rows]
    r_b = result.vector(p + "base.r")[:rows]
    e_b = result.vector(p + "base.euler")[:rows]
    if base_desired is None:
        base_desired = (result.vector(p + "base.r")[0], result.vector(p + "base.euler")[0])
    r_d = np.asarray(base_desired[0], dtype=float)
    R_d = euler_xyz_to_matrix(np.asarray(base_desired[1], dtype=float))
    R_b = np.array([euler_xyz_to_matrix(e) for e in e_b]).reshape(rows, 3, 3)
    rho = np.einsum("kji,kj->ki", R_b, p_t - r_b)          # R_b^T (p_t - r_b), row by row
    rho_d = (p_d - r_d) @ R_d                                # R_d^T (p_d - r_d)
    parts = {"base_translation": r_b - r_d,
             "base_rotation": np.einsum("kij,kj->ki", R_b, rho_d) - rho_d @ R_d.T,
             "arm_tracking": np.einsum("kij,kj->ki", R_b, rho - rho_d)}
    return {"time": result.time[:rows], "total": p_t - p_d, **parts}


def compute_metrics(result: Result, plant: str = PLANT, controller: str = CONTROLLER) -> dict:
    """The case metrics: base deviation from its initial pose, target tracking error, actuator use.

    * ``base_pos_max_mm`` / ``base_att_max_deg``: per axis, the signed extreme of r(t) - r(0) and of
      the X-Y-Z Euler angles' change (wrapped);
    * ``target_pos_max_mm`` / ``target_att_max_deg``: per axis, the signed extreme of the plant's
      target centroid position (inertial x, y, z) and Z-Y-X Euler angles (psi, theta, phi, in that
      order) minus those of the plan its joints follow at that instant (:func:`tracking_error`);
    * ``target_error_parts``: ``<part>_mm`` for each of :data:`TARGET_ERROR_PARTS`, per axis the
      signed extreme of that part of the target position error (:func:`target_error_parts`);
      the target entries are left out when ``info`` does not name the master (:func:`actuation_delay`);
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
    rows = plan_rows(result, plant, controller) if actuation_delay(info, plant, controller) is not None else []
    if len(rows):
        if result.has_vector(p + "target.r") and result.has_vector(c + "target_des.r"):
            err = tracking_error(result, p + "target.r", c + "target_des.r", rows=rows)
            m["target_pos_max_mm"] = signed_max(err * 1e3)
            if result.has_vector(p + "base.r") and result.has_vector(p + "base.euler"):
                parts = target_error_parts(result, plant, controller)
                m["target_error_parts"] = {f"{k}_mm": signed_max(parts[k] * 1e3) for k in TARGET_ERROR_PARTS}
        if result.has_vector(p + "target.euler") and result.has_vector(c + "target_des.euler"):
            err = tracking_error(result, p + "target.euler", c + "target_des.euler", rows=rows)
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
