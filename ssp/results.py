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

Files (docs/results.md): a run's series in one of :data:`FORMATS` - ``<stem>.csv`` with its units in the
sidecar ``<stem>.units.json`` (the CSV keeps one plain header line, which every CSV loader reads),
``<stem>.mat`` (MATLAB, one variable per signal, a ``units`` struct and the metrics) or ``<stem>.npz``
(compressed float64) - and always ``<stem>_metrics.json`` (docs/metrics.md). :func:`read_result` reads
each of them back.

It is one module because a Result, its files and its metrics share the column
names, the units and the alignment rule above (:meth:`Result.write` writes the metrics beside the
series); the metrics (from :func:`signed_max` on) are the seam should it be split.
"""
from __future__ import annotations

import fcntl
import glob
import json
import hashlib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import OutputError  # the error family's kind, raised (and re-exported) here
from .cases import CONTROLLER, PLANT

#: rows between a controller output's instant and the row it is recorded in (see module docstring)
CONTROLLER_OUTPUT_LAG = 1

#: the file formats of a run's time series (``satfmu run --format``), see :meth:`Result.write`
FORMATS = ("csv", "mat", "npz")
#: the unit of the time column
TIME_UNIT = "s"


@dataclass
class Result:
    """The recorded time series of one co-simulation; ``result["component.variable"]`` is a column.

    Parameters
    ----------
    time : ndarray
        (n,) the communication points t_k (row 0: after initialisation).
    columns : list of str
        The recorded outputs, ``component.variable``.
    data : ndarray
        (n, len(columns)) the values read at each t_k.
    info : dict
        What ran (master algorithm, component order, step, ...), read by the metrics.
    units : dict
        Column to unit as the FMU declares it (``""`` unknown).
    """
    time: np.ndarray                    # (n,)
    columns: list[str]
    data: np.ndarray                    # (n, len(columns))
    info: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)   # column -> unit as the FMU declares it ("" unknown)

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

    def select(self, channels) -> "Result":
        """The columns named in ``channels``: a column name, or a vector's name that takes all its elements
        (``plant.base.r`` is ``plant.base.r[1]`` .. ``[3]``), in the result's column order. KeyError for a
        name that matches no column."""
        channels = list(channels)
        keep = [c for c in self.columns if any(c == ch or c.startswith(ch + "[") for ch in channels)]
        missing = [ch for ch in channels if not any(c == ch or c.startswith(ch + "[") for c in keep)]
        if missing:
            raise KeyError(f"no recorded variable {', '.join(map(repr, missing))}")
        idx = [self._index[c] for c in keep]
        return Result(self.time, keep, self.data[:, idx], dict(self.info), {c: self.units.get(c, "") for c in keep})

    def column_units(self) -> dict:
        """``time`` and every column with its unit, in column order ("" where the FMU declares none)."""
        return {"time": TIME_UNIT, **{c: self.units.get(c, "") for c in self.columns}}

    def write_csv(self, path: str | Path) -> Path:
        """The time series as CSV (one header line: ``time``, then the column names) and its units in the
        sidecar :func:`units_path`, each written to a temporary name beside it and renamed: a reader sees
        the whole file or none."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        table = np.column_stack([self.time, self.data]) if len(self.time) else np.zeros((0, 1 + len(self.columns)))
        header = ",".join(["time"] + self.columns)
        with _replacing(path) as f:
            np.savetxt(f, table, delimiter=",", header=header, comments="", fmt="%.12g")
        with _replacing(units_path(path)) as f:
            f.write(json.dumps(self.column_units(), indent=1) + "\n")
        return path

    def write_npz(self, path: str | Path, metrics: dict | None = None) -> Path:
        """Compressed NumPy archive: ``time`` (n,), ``data`` (n, columns) float64, ``columns`` and ``units``
        (str arrays), ``metrics`` (the metrics JSON as a str); loads with ``allow_pickle=False``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with _replacing(path, binary=True) as f:
            np.savez_compressed(f, time=np.asarray(self.time, dtype=float), data=np.asarray(self.data, dtype=float),
                                columns=np.array(self.columns, dtype=str),
                                units=np.array([self.units.get(c, "") for c in self.columns], dtype=str),
                                metrics=np.array(_metrics_json(metrics or {})))
        return path

    def write_mat(self, path: str | Path, metrics: dict | None = None) -> Path:
        """MATLAB file (level 5, compressed): ``time`` and one variable per column under its
        :func:`matlab_names` name, ``columns`` (cell array: the column names, in order), ``signals`` (the
        variables' names, same order), ``units`` (struct: variable name -> unit) and ``metrics`` (struct)."""
        from scipy.io import savemat

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = matlab_names(self.columns)
        content = {"time": np.asarray(self.time, dtype=float).reshape(-1, 1)}
        for k, name in enumerate(names):
            content[name] = np.asarray(self.data[:, k], dtype=float).reshape(-1, 1)
        content["columns"] = np.array(self.columns, dtype=object).reshape(-1, 1)
        content["signals"] = np.array(names, dtype=object).reshape(-1, 1)
        content["units"] = {"time": TIME_UNIT, **{n: self.units.get(c, "") for n, c in zip(names, self.columns)}}
        content["metrics"] = _matlab_value(json.loads(_metrics_json(metrics or {})))
        with _replacing(path, binary=True) as f:
            savemat(f, content, do_compression=True, long_field_names=True, oned_as="column")
        return path

    def write(self, out_dir: str | Path, stem: str = "run", partial: bool = False, format: str = "csv",
              channels=None) -> tuple[Path | None, Path]:
        """The time series as ``<stem>.<format>`` (:data:`FORMATS`; csv with ``<stem>.units.json``) and
        ``<stem>_metrics.json`` in ``out_dir``; with ``partial`` (an interrupted run) ``<stem>.partial.*``.
        ``channels``: the columns to store (:meth:`select`; None: all, empty: no time series, the
        metrics only - they are computed from every column either way). Returns (series or None, metrics)."""
        series, js = result_paths(out_dir, stem, partial, format)
        metrics = self.metrics()
        text = _metrics_json(metrics)
        if channels is None or list(channels):
            part = self if channels is None else self.select(channels)
            if format == "csv":
                part.write_csv(series)
            elif format == "npz":
                part.write_npz(series, metrics)
            else:
                part.write_mat(series, metrics)
        else:
            series = None
        with _replacing(js) as f:
            f.write(text)
        return series, js


def _metrics_json(metrics: dict) -> str:
    return json.dumps(metrics, indent=2, allow_nan=False, default=_json_default) + "\n"


def matlab_names(columns) -> list[str]:
    """A MATLAB variable name per column: letters, digits and ``_`` (``plant.base.euler[1]`` ->
    ``plant_base_euler_1``), starting with a letter, at most 63 characters (longer ones cut and ended by
    a hash of the full name), unique (a repeat gets ``_2``, ``_3``, ...)."""
    out, seen = [], set()
    for col in columns:
        name = re.sub(r"[^A-Za-z0-9_]+", "_", str(col)).strip("_") or "x"
        if not name[0].isalpha():
            name = "x_" + name
        if len(name) > 63:
            name = name[:54] + "_" + hashlib.sha1(str(col).encode()).hexdigest()[:8]
        base, k = name, 1
        while name in seen:
            k += 1
            name = f"{base[:60 - len(str(k))]}_{k}"
        seen.add(name)
        out.append(name)
    return out


def _matlab_value(x):
    """JSON-like metrics as savemat takes them: dict -> struct (field names via :func:`matlab_names`),
    numbers and lists of numbers -> double arrays (None -> NaN), strings -> char, other lists -> cell."""
    if isinstance(x, dict):
        return dict(zip(matlab_names(x.keys()), (_matlab_value(v) for v in x.values())))
    if x is None:
        return math.nan
    if isinstance(x, list):
        if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in x) and x:
            return np.array([math.nan if v is None else float(v) for v in x])
        cell = np.empty((len(x), 1), dtype=object)
        for k, v in enumerate(x):
            cell[k, 0] = _matlab_value(v)
        return cell
    return x


def check_stem(stem: str) -> str:
    """A file name stem for the results: a plain name, so that they stay in the output directory.

    Parameters
    ----------
    stem : str
        The proposed stem.

    Returns
    -------
    str
        `stem`, unchanged.

    Raises
    ------
    OutputError
        When `stem` is empty, ``.`` or ``..``, or holds a path separator or a NUL.
    """
    bad = not stem or stem in (".", "..") or "\0" in stem or any(
        sep and sep in stem for sep in ("/", os.sep, os.altsep))
    if bad:
        raise OutputError(f"{stem!r}: the results' name must be a plain file name (no directory, not "
                          f"'.' or '..'): they go into the output directory")
    return stem


def result_paths(out_dir: str | Path, stem: str, partial: bool = False, format: str = "csv") -> tuple[Path, Path]:
    """The time series (``<stem>.<format>``) and metrics files of ``stem`` in ``out_dir``
    (``<stem>.partial.*`` for an interrupted run).

    Parameters
    ----------
    out_dir : str or Path
        The output directory.
    stem : str
        The results' file name stem (:func:`check_stem`).
    partial : bool, optional
        The names of an interrupted run's files (default False).
    format : str, optional
        The time series' format, one of :data:`FORMATS` (default ``"csv"``).

    Returns
    -------
    tuple of Path
        The time series' path and the metrics file's path.

    Raises
    ------
    OutputError
        When `format` is unknown or `stem` is not a plain file name.
    """
    if format not in FORMATS:
        raise OutputError(f"unknown results format {format!r} (choose {', '.join(FORMATS)})")
    base = check_stem(stem) + (".partial" if partial else "")
    return Path(out_dir) / f"{base}.{format}", Path(out_dir) / f"{base}_metrics.json"


def units_path(csv: str | Path) -> Path:
    """The units sidecar of a CSV time series: ``<stem>.units.json`` beside ``<stem>.csv``.

    Parameters
    ----------
    csv : str or Path
        The CSV time series.

    Returns
    -------
    Path
        The sidecar's path (not checked to exist).
    """
    csv = Path(csv)
    return csv.with_name(csv.stem + ".units.json")


class _replacing:
    """A file (text, or ``binary``) written under a temporary name in the same directory, renamed to ``path`` when
    complete; removed if writing fails."""

    def __init__(self, path: Path, binary: bool = False):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.mode = "wb" if binary else "w"

    def __enter__(self):
        self.f = open(self.tmp, self.mode)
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
    (file removed) on exit; a lock file a killed run left is taken over.

    Parameters
    ----------
    out_dir : str or Path
        The output directory the results go into.
    stem : str
        The results' file name stem, a plain name (:func:`check_stem`).

    Raises
    ------
    OutputError
        When `stem` is not a plain file name; on entering, when the directory cannot be written or
        another process holds the lock.
    """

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
            for fmt in FORMATS:
                series, js = result_paths(self.out, self.stem, partial, fmt)
                for path in (series, js, units_path(series)) if fmt == "csv" else (series,):
                    path.unlink(missing_ok=True)
                    for tmp in self.out.glob(glob.escape(f".{path.name}.") + "*.tmp"):
                        tmp.unlink(missing_ok=True)

    def __exit__(self, *exc) -> None:
        fd, self.fd = self.fd, None
        if fd is not None:
            self.path.unlink(missing_ok=True)
            os.close(fd)


def read_csv(path: str | Path) -> Result:
    """A CSV written by :meth:`Result.write_csv`, back as a Result (no info), with the units of its
    sidecar :func:`units_path` when it is there.

    Parameters
    ----------
    path : str or Path
        The CSV file.

    Returns
    -------
    Result
        Its series, with the sidecar's units (``info`` empty).

    Raises
    ------
    ValueError
        The file's first column is not ``time``.
    """
    path = Path(path)
    with path.open() as f:
        header = f.readline().strip().split(",")
    if not header or header[0] != "time":
        raise ValueError(f"{path}: not a satfmu time series (first column must be 'time')")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if table.size == 0:
        table = np.zeros((0, len(header)))
    units = {}
    if units_path(path).exists():
        units = json.loads(units_path(path).read_text())
        units.pop("time", None)
    return Result(table[:, 0], header[1:], table[:, 1:], units=units)


def read_result(path: str | Path) -> Result:
    """A time series written by :meth:`Result.write` in any of :data:`FORMATS` (by its suffix), back as a
    Result with its units (no info; the metrics are in ``<stem>_metrics.json``)."""
    path = Path(path)
    kind = path.suffix.lstrip(".")
    if kind == "csv":
        return read_csv(path)
    if kind == "npz":
        with np.load(path, allow_pickle=False) as z:
            columns = [str(c) for c in z["columns"]]
            return Result(z["time"], columns, z["data"].reshape(len(z["time"]), len(columns)),
                          units=dict(zip(columns, (str(u) for u in z["units"]))))
    if kind == "mat":
        from scipy.io import loadmat

        mat = loadmat(path, simplify_cells=True)
        columns, signals = (list(np.atleast_1d(mat[k])) for k in ("columns", "signals"))
        time = np.atleast_1d(np.asarray(mat["time"], dtype=float)).ravel()
        data = np.column_stack([np.atleast_1d(mat[s]).ravel() for s in signals]) if signals else np.zeros((len(time), 0))
        return Result(time, [str(c) for c in columns], data,
                      units={str(c): str(mat["units"].get(s, "")) for c, s in zip(columns, signals)})
    raise ValueError(f"{path}: not a satfmu time series ({', '.join('.' + f for f in FORMATS)})")


def output_units(system) -> dict:
    """``component.variable`` -> unit of every output of a system description's FMUs, as their
    modelDescriptions declare it (the variable's own unit, else its declared type's; "" for none).

    Parameters
    ----------
    system : SystemDescription
        The system whose components' FMUs are read.

    Returns
    -------
    dict of str to str
        The unit of each output, ``""`` where none is declared.
    """
    from fmpy import read_model_description

    units = {}
    for comp in system.components:
        md = read_model_description(str(comp.path))
        for v in md.modelVariables:
            if v.causality == "output":
                unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
                units[f"{comp.name}.{v.name}"] = unit or ""
    return units


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {x!r}")  # internal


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


def extremes(quantity: str, unit: str, x: np.ndarray) -> dict:
    """``<quantity>_absmax_<unit>``: per column the largest magnitude (>= 0), and
    ``<quantity>_extreme_<unit>``: the signed value there (:func:`signed_max`); NaNs ignored."""
    extreme = signed_max(x)
    return {f"{quantity}_absmax_{unit}": [None if v is None else abs(v) for v in extreme],
            f"{quantity}_extreme_{unit}": extreme}


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Into [-pi, pi).

    Parameters
    ----------
    a : array_like
        Angles (rad).

    Returns
    -------
    numpy.ndarray
        The same angles wrapped into [-pi, pi).
    """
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
    Gauss-Seidel with the controller first). Raises ValueError if ``info`` does not name the master.

    Parameters
    ----------
    result : Result
        A co-simulation's result, its ``info`` naming the master and the components.
    plant : str, optional
        The plant component's name (default ``PLANT``).
    controller : str, optional
        The controller component's name (default ``CONTROLLER``).

    Returns
    -------
    numpy.ndarray
        The controller row for each plant row 0 .. M-1 (integers).

    Raises
    ------
    ValueError
        When the result's ``info`` does not name the master algorithm.
    """
    d = actuation_delay(result.info, plant, controller)
    if d is None:
        raise ValueError(f"the result's info does not say which master algorithm ran it (master = "  # internal
                         f"{result.info.get('master')!r}, components = {list(result.info.get('components') or ())}"
                         f"): the plant and the plan cannot be paired")
    n = len(result)
    rows = np.maximum(np.arange(n) - d, 1) + CONTROLLER_OUTPUT_LAG
    rows[:1] = 0
    return rows[rows < n]


def tracking_error(result: Result, actual: str, planned: str, n: int = 3,
                   rows: np.ndarray | None = None) -> np.ndarray:
    """``actual`` (a plant output) minus the controller's ``planned`` vector the plant follows at the
    same instant, for the plant's rows 0 .. M-1 (``rows``: default :func:`plan_rows`).

    Parameters
    ----------
    result : Result
        A co-simulation's result.
    actual : str
        The plant output's name (``component.variable``, a vector of `n`).
    planned : str
        The controller output's name holding the plan.
    n : int, optional
        The vectors' length (default 3).
    rows : numpy.ndarray, optional
        The controller row for each plant row; default :func:`plan_rows` of `result`.

    Returns
    -------
    numpy.ndarray
        The (M, n) error.
    """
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

    Parameters
    ----------
    result : Result
        A co-simulation's result.
    plant : str, optional
        The plant component's name (default ``PLANT``).
    controller : str, optional
        The controller component's name (default ``CONTROLLER``).
    base_desired : tuple, optional
        The desired base pose (r_d, X-Y-Z Euler angles); default the plant's base pose at row 0.

    Returns
    -------
    dict
        ``time`` (M,) and ``total`` and each of :data:`TARGET_ERROR_PARTS` as (M, 3) arrays (m).

    Raises
    ------
    ValueError
        When the result's ``info`` does not name the master algorithm (:func:`plan_rows`).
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


def applied_pairs(result: Result, commanded: list[str], applied: list[str], plant: str = PLANT,
                  controller: str = CONTROLLER) -> tuple[np.ndarray, np.ndarray] | None:
    """Per communication step k (rows), the actuator commands the plant was given for [t_k, t_(k+1)] and
    the values it applied over that step: the plant reads its inputs at t_k from the controller's row
    k + 1 - d (d = :func:`actuation_delay`) and records what it applied at the step's end, row k + 1
    (``fmu_src/plant_fmu/model.c`` evaluates the step's end with the step's inputs). None when ``info``
    does not name the master or the result has no step."""
    d = actuation_delay(result.info, plant, controller)
    n = len(result)
    if d is None or n < 2:
        return None
    cmd = np.column_stack([result[c] for c in commanded])[1 - d:n - d]
    app = np.column_stack([result[a] for a in applied])[1:]
    return cmd, app


def saturation(cmd: np.ndarray, app: np.ndarray, working: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """The share of the steps (rows) in which the plant applied something else than the command on any
    actuator (``working``: False where an actuator does not count, a failed wheel), and the mask of the
    saturated entries. Steps with a non-finite value (a run cut short) are left out of the share."""
    sat = np.abs(app - cmd) > 1e-9 * np.maximum(1.0, np.abs(cmd))
    if working is not None:
        sat &= working
    valid = np.all(np.isfinite(cmd) & np.isfinite(app), axis=1)
    share = float(np.mean(np.any(sat[valid], axis=1))) if valid.any() else 0.0
    return share, sat


#: the actuators whose commands the plant limits, per kind: the controller's command and the plant's applied
#: value (patterns of the variable names; a command pairs with the applied value of its name plus ``_applied``),
#: the peaks' key and unit (None: no peaks, a robot's joint forces mix N.m and N), the saturation share's key and
#: what the warning calls the applied value
SATURATING = (
    ("thrusters", r"thruster\.F\[\d+\]", r"thruster\.F_applied\[\d+\]", "peak_thrust", "N",
     "thrust_saturation_share", "thrust"),
    ("wheels", r"wheel\.tau\[\d+\]", r"wheel\.tau_applied\[\d+\]", "peak_wheel_torque", "Nm",
     "wheel_saturation_share", "wheel torque"),
    ("joints", r"[A-Za-z_]\w*\.tau", r"[A-Za-z_]\w*\.tau_applied", None, None, "joint_torque_saturation_share",
     "joint torque"))


def _saturation_warning(kind: str, share: float, cmd: np.ndarray, app: np.ndarray, sat: np.ndarray,
                        what: str, unit: str) -> str:
    """One line: how often ``kind`` saturated and to what the plant limited the value (``what``, in ``unit``)."""
    low = sat & (np.abs(app) < np.abs(cmd))
    limit = np.max(np.abs(app[low])) if low.any() else None
    text = f"{kind} saturated during {100.0 * share:.3g} % of the run"
    if limit is not None and limit > 0:
        text += (f"; the applied {what} is limited to {limit:.4g} {unit} "
                 f"(commanded up to {np.nanmax(np.abs(cmd)):.4g} {unit})")
    elif limit is not None:
        text += "; the plant applied 0 there (a negative thrust or a wheel at its speed limit)"
    return text


def compute_metrics(result: Result, plant: str = PLANT, controller: str = CONTROLLER) -> dict:
    """The case metrics: base deviation from its initial pose, target tracking error, actuator use
    (docs/metrics.md, the glossary of every key).

    * ``base_pos_absmax_mm`` / ``base_pos_extreme_mm`` and ``base_att_absmax_deg`` /
      ``base_att_extreme_deg``: per axis, the largest magnitude and the signed value there
      (:func:`extremes`) of r(t) - r(0) and of the X-Y-Z Euler angles' change (wrapped);
    * ``target_pos_*_mm`` / ``target_att_*_deg`` (absmax, extreme): of the plant's target centroid
      position (inertial x, y, z) and Z-Y-X Euler angles (psi, theta, phi, in that order) minus those
      of the plan its joints follow at that instant (:func:`tracking_error`);
    * ``target_error_parts``: ``<part>_absmax_mm`` and ``<part>_extreme_mm`` for each of
      :data:`TARGET_ERROR_PARTS` (:func:`target_error_parts`); the target entries are left out when
      ``info`` does not name the master (:func:`actuation_delay`);
    * ``peak_thrust_cmd_N``: the largest single thruster command; ``peak_thrust_N``: the largest thrust
      the plant applied (``thruster.F_applied``, the command clamped to [0, Fmax]);
      ``peak_wheel_torque_cmd_Nm`` / ``peak_wheel_torque_Nm``: the largest wheel motor torque magnitude
      commanded / applied (``wheel.tau_applied``: clamped to +-tau_max, 0 at the speed limit or after a
      wheel failure); ``thruster_impulse_Ns``: the integral of the sum of the applied thrusts (held over
      each communication step);
    * ``thrust_saturation_share`` / ``wheel_saturation_share``: the share of the communication steps in
      which the plant applied another value than commanded to any thruster / working wheel
      (:func:`applied_pairs`, :func:`saturation`); ``joint_torque_saturation_share``: the same for a tree
      robot's torque joints (``<joint>.tau`` against ``<joint>.tau_applied``, clamped to +-tau_max);
      ``warnings``: one line for each share > 0 (:data:`SATURATING`);
    * ``wheel_speed_absmax_rad_s`` / ``wheel_speed_extreme_rad_s``: per wheel.

    Parameters
    ----------
    result : Result
        The run's series.
    plant, controller : str
        The names of the plant and controller components.

    Returns
    -------
    dict
        The metrics by the keys above (JSON-serialisable).
    """
    m: dict = {}
    info = dict(result.info)
    n = len(result)
    p, c = f"{plant}.", f"{controller}."
    if n and result.has_vector(p + "base.r"):
        r = result.vector(p + "base.r")
        m.update(extremes("base_pos", "mm", (r - r[0]) * 1e3))
    if n and result.has_vector(p + "base.euler"):
        e = result.vector(p + "base.euler")
        m.update(extremes("base_att", "deg", np.degrees(wrap_angle(e - e[0]))))
    rows = plan_rows(result, plant, controller) if actuation_delay(info, plant, controller) is not None else []
    if len(rows):
        if result.has_vector(p + "target.r") and result.has_vector(c + "target_des.r"):
            err = tracking_error(result, p + "target.r", c + "target_des.r", rows=rows)
            m.update(extremes("target_pos", "mm", err * 1e3))
            if result.has_vector(p + "base.r") and result.has_vector(p + "base.euler"):
                parts = target_error_parts(result, plant, controller)
                m["target_error_parts"] = {key: v for k in TARGET_ERROR_PARTS
                                           for key, v in extremes(k, "mm", parts[k] * 1e3).items()}
        if result.has_vector(p + "target.euler") and result.has_vector(c + "target_des.euler"):
            err = tracking_error(result, p + "target.euler", c + "target_des.euler", rows=rows)
            m.update(extremes("target_att", "deg", np.degrees(wrap_angle(err))))
    warnings = []
    for kind, cmd_name, app_name, key, unit, share_key, what in SATURATING:
        commanded = [name for name in result.columns if name.startswith(c) and re.fullmatch(cmd_name, name[len(c):])]
        applied = [name for name in result.columns if name.startswith(p) and re.fullmatch(app_name, name[len(p):])]
        size = (lambda x: x) if kind == "thrusters" else np.abs      # thrust: the largest push; torque: |tau|
        if n and commanded and key:
            x = np.column_stack([result[name] for name in commanded])
            m[f"{key}_cmd_{unit}"] = _clean(np.nanmax(size(x))) if np.isfinite(x).any() else None
        if n and applied and key:
            x = np.column_stack([result[name] for name in applied])
            m[f"{key}_{unit}"] = _clean(np.nanmax(size(x))) if np.isfinite(x).any() else None
            if kind == "thrusters":
                total = np.nan_to_num(x.sum(axis=1))
                m["thruster_impulse_Ns"] = float(np.sum(total[1:] * np.diff(result.time))) if n > 1 else 0.0
        paired = [c + "".join(name[len(p):].rpartition("_applied")[::2]) for name in applied]  # tau_applied -> tau
        pairs = applied_pairs(result, paired, applied, plant, controller) \
            if applied and all(name in result for name in paired) else None
        if pairs is not None:
            cmd, app = pairs
            ok = [f"{p}wheel.ok[{k + 1}]" for k in range(len(applied))]
            working = (np.column_stack([result[o] for o in ok])[1:] != 0.0) \
                if kind == "wheels" and all(o in result for o in ok) else None
            m[share_key], sat = saturation(cmd, app, working)
            if m[share_key] > 0:
                units = {result.units.get(name, "") for name in applied}
                shown = {"N": "N", "Nm": "N.m"}.get(unit) or (units.pop() if len(units) == 1 else "") or "N.m or N"
                warnings.append(_saturation_warning(kind, m[share_key], cmd, app, sat, what, shown))
    speeds = [name for name in result.columns if name.startswith(p + "wheel.speed[")]
    if n and speeds:
        m.update(extremes("wheel_speed", "rad_s", np.column_stack([result[name] for name in speeds])))
    m["warnings"] = warnings
    for key in ("wall_time_s", "step_s", "master", "fmi_version"):
        m[key] = info.pop(key, None)
    m["end_time_s"] = float(result.time[-1]) if n else None
    m.update(info)
    return m
