"""A campaign's folder: ``campaign.json`` and ``runs.csv``, its columns, writing it one row at a time,
reading it back and resuming from it.

**Output** (``satfmu montecarlo --out DIR``, default build/montecarlo): ``campaign.json`` (the
resolved campaign and the package's SHA-256: :meth:`Prepared.description`), ``runs.csv`` streamed
one row per run as results arrive (:class:`RunsFile`; the columns :data:`HEAD`, every drawn value,
the flattened metrics of ``satfmu run``, and last :data:`TAIL`, the wall time and the worker, the
only columns that are not reproducible), then ``summary.json``, ``summary.md`` and ``figures/``
(report.py). Running the same command again resumes: finished runs (ok or failed) are skipped, a
campaign with more runs extends the file; a different campaign or package in the same folder is
refused (:func:`check_folder`; ``--fresh`` starts over).
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from satfmu.plant.parameters import read_json_file

from .campaign import Campaign, CampaignError, short_repr
from .draws import Variable, draw_parameters, parameter_catalogue, resolve

# --------------------------------------------------------------------------
# the columns and rows of runs.csv
# --------------------------------------------------------------------------

#: metrics of a run (satfmu.ssp.results.compute_metrics) and their lengths (1 = scalar)
METRICS = (("base_pos_extreme_mm", 3), ("base_att_extreme_deg", 3), ("target_pos_extreme_mm", 3),
           ("target_att_extreme_deg", 3), ("peak_thrust_N", 1), ("peak_thrust_cmd_N", 1), ("thrust_saturation_share", 1),
           ("peak_wheel_torque_Nm", 1), ("peak_wheel_torque_cmd_Nm", 1), ("wheel_saturation_share", 1),
           ("thruster_impulse_Ns", 1), ("wheel_speed_extreme_rad_s", 4), ("end_time_s", 1))
#: scalar summaries: the largest of the three axes' largest magnitudes (docs/metrics.md)
ERRORS = {"base_pos_err_mm": "base_pos_absmax_mm", "base_att_err_deg": "base_att_absmax_deg",
          "target_pos_err_mm": "target_pos_absmax_mm", "target_att_err_deg": "target_att_absmax_deg"}
#: the first columns of runs.csv
HEAD = ("index", "method", "seed", "status", "error")
#: the last columns of runs.csv: not reproducible, left out of comparisons
TAIL = ("wall_time_s", "worker")


def metric_columns() -> list[str]:
    """The metric columns of runs.csv: the scalar errors (:data:`ERRORS`), then :data:`METRICS` flattened.

    Returns
    -------
    list of str
        Names; a vector metric of n values gives ``name[1]`` .. ``name[n]``.
    """
    cols = list(ERRORS)
    for name, n in METRICS:
        cols += [name] if n == 1 else [f"{name}[{i}]" for i in range(1, n + 1)]
    return cols


def flatten_metrics(m: dict) -> dict:
    """A run's metrics as the cells of :func:`metric_columns`.

    Parameters
    ----------
    m : dict
        The metrics of ``satfmu.ssp.results.compute_metrics`` (empty for a run that failed early).

    Returns
    -------
    dict
        Column -> value; None where the run has no value (an error whose axes are not all finite).
    """
    out = {}
    for name, n in METRICS:
        value = m.get(name)
        if n == 1:
            out[name] = value
        else:
            value = list(value) if isinstance(value, (list, tuple)) else [None] * n
            for i in range(n):
                out[f"{name}[{i + 1}]"] = value[i] if i < len(value) else None
    for err, src in ERRORS.items():
        value = m.get(src)
        finite = [abs(x) for x in (value or []) if x is not None and math.isfinite(x)]
        out[err] = max(finite) if finite and len(finite) == len(value) else None
    return out


def _cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ""
    return str(x).replace("\r", " ").replace("\n", " ")


def task_row(task: dict, status: str, error: str, metrics: dict, wall_time_s, worker) -> dict:
    """The row of runs.csv of a task (HEAD, the drawn values, the flattened metrics, TAIL).

    Parameters
    ----------
    task : dict
        :meth:`Prepared.task`'s task of the run.
    status : str
        ``ok``, ``failed`` or ``timeout``.
    error : str
        The error text ("" for ``ok``).
    metrics : dict
        The run's metrics (empty when it has none).
    wall_time_s : float or None
        Seconds the run took.
    worker : str or None
        ``host:pid`` of the process that ran it.

    Returns
    -------
    dict
        Column -> value.
    """
    return {"index": task["index"], "method": task["method"], "seed": task["seed"], "status": status,
            "error": error, **task["parameters"], **flatten_metrics(metrics), "wall_time_s": wall_time_s,
            "worker": worker}


def row_cells(row: dict, columns: list[str]) -> list[str]:
    """A row as runs.csv writes it, reproducible columns only (no wall time, no worker).

    Parameters
    ----------
    row : dict
        Column -> value (:func:`task_row`).
    columns : list of str
        The columns of runs.csv (:attr:`Prepared.columns`).

    Returns
    -------
    list of str
        The cells, in the order of ``columns`` without :data:`TAIL`.
    """
    return [_cell(row.get(c)) for c in columns if c not in TAIL]


# --------------------------------------------------------------------------
# the campaign's folder: campaign.json, runs.csv (streamed, resumable)
# --------------------------------------------------------------------------

class RunsFile:
    """``runs.csv``: the header, the finished (index, method) pairs, and appending one row at a time.

    An existing file is checked and resumed (a row cut short by a kill is dropped, it runs again);
    otherwise the file is created with its header.

    Parameters
    ----------
    path : Path
        The file.
    columns : list of str
        Its columns (:attr:`Prepared.columns`).

    Attributes
    ----------
    done : set of (int, str)
        The (index, method) pairs the file holds.

    Raises
    ------
    CampaignError
        For an existing file with other columns, a row of another length, an index that is not a
        whole number, binary or non-UTF-8 content.
    """

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        self.done: set[tuple[int, str]] = set()
        if self.path.exists() and self.path.stat().st_size:
            self._load()
        else:
            with self.path.open("w", newline="") as f:
                csv.writer(f).writerow(columns)
        self._file = self.path.open("a", newline="")
        self._writer = csv.writer(self._file)

    def _load(self) -> None:
        raw = self.path.read_bytes()
        rows = _csv_rows(self.path, raw, complete=True)   # checked before the file is touched
        if not rows or rows[0] != self.columns:
            raise CampaignError(f"{self.path}: its columns are not this campaign's (another campaign or "
                                f"package wrote it); use --fresh or another --out")
        for k, row in enumerate(rows[1:], start=2):
            if len(row) != len(self.columns):
                raise CampaignError(f"{self.path}, line {k}: {len(row)} fields, expected {len(self.columns)}")
            self.done.add((_run_index(self.path, k, row[0]), row[1]))
        if not raw.endswith(b"\n"):           # a row cut short by a kill: drop it, it will run again
            self.path.write_bytes(raw[:raw.rfind(b"\n") + 1])

    def append(self, row: dict) -> None:
        """Write one row (:func:`task_row`) and flush it to the file."""
        self._writer.writerow([_cell(row.get(c)) for c in self.columns])
        self._file.flush()
        self.done.add((int(row["index"]), row["method"]))

    def close(self) -> None:
        """Close the file."""
        self._file.close()


def read_runs(path: str | Path) -> list[dict]:
    """The rows of a runs.csv as dicts of strings.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    list of dict
        Column -> cell text, one dict a row, in the file's order.

    Raises
    ------
    CampaignError
        ``<file>, line <k>: <problem>`` for a file that cannot be read or is not a runs.csv: binary,
        not UTF-8, a row of another length, an index that is not a whole number.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the runs file ({exc.strerror or exc})") from None
    rows = _csv_rows(path, raw)
    if not rows:
        return []
    header, out = rows[0], []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise CampaignError(f"{path}, line {k}: {len(row)} fields, expected {len(header)}")
        record = dict(zip(header, row))
        if "index" in record:
            _run_index(path, k, record["index"])
        out.append(record)
    return out


def _csv_rows(path: Path, raw: bytes, complete: bool = False) -> list[list[str]]:
    """The rows of a runs.csv's bytes (``complete``: only the lines that end in a newline; the rest is a row
    cut short); CampaignError for binary (anywhere) or non-UTF-8 content, malformed CSV."""
    hint = "not a runs.csv; use --fresh or another --out"
    nul = raw.find(b"\0")
    if nul >= 0:
        raise CampaignError(f"{path}, line {raw.count(NEWLINE, 0, nul) + 1}: NUL byte: binary data, {hint}")
    if complete:
        raw = raw[:raw.rfind(NEWLINE) + 1]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CampaignError(f"{path}, line {raw.count(NEWLINE, 0, exc.start) + 1}: byte 0x{raw[exc.start]:02x} "
                            f"is not UTF-8, {hint}") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return list(reader)
    except csv.Error as exc:
        raise CampaignError(f"{path}, line {reader.line_num}: {exc}, {hint}") from None


NEWLINE = b"\n"


def _run_index(path: Path, line: int, cell: str) -> int:
    if not (cell.isascii() and cell.isdigit() and len(cell) <= 18):
        raise CampaignError(f"{path}, line {line}: index: {short_repr(cell)} is not a run index (a whole number "
                            f">= 0); use --fresh or another --out")
    return int(cell)


# --------------------------------------------------------------------------
# the campaign resolved against its package: what the folder holds and each run's task
# --------------------------------------------------------------------------

@dataclass
class Prepared:
    """A campaign resolved against a package, ready to run (:func:`prepare`).

    Parameters
    ----------
    campaign : Campaign
    ssp : Path
        The SSP package.
    sha : str
        The package's SHA-256 (hex).
    variables : list of Variable
        The parameters the campaign sets (draws.py ``resolve``).
    """
    campaign: Campaign
    ssp: Path
    sha: str
    variables: list[Variable]

    @property
    def columns(self) -> list[str]:
        """The columns of runs.csv."""
        return list(HEAD) + self.drawn + metric_columns() + list(TAIL)

    def task(self, index: int, method: str) -> dict:
        """What a worker needs to run ``index`` under ``method``: the settings and the drawn parameters.

        Parameters
        ----------
        index : int
            The run.
        method : str
            The controller.

        Returns
        -------
        dict
            index, method, seed, stop, step, master, fmi, controller and parameters
            (``component.variable`` -> value).
        """
        c = self.campaign
        drawn = draw_parameters(self.variables, c.seed, index)
        return {"index": index, "method": method, "seed": c.seed, "stop": c.stop, "step": c.step,
                "master": c.master, "fmi": c.fmi, "controller": c.controller, "parameters": drawn}

    @property
    def drawn(self) -> list[str]:
        """Names of the variables that vary from run to run (the rest are fixed values)."""
        return [v.name for v in self.variables if v.spec.dist is not None]

    def description(self) -> dict:
        """The content of campaign.json: the campaign, the package and its SHA-256, every variable."""
        return {"campaign": self.campaign.to_dict(), "ssp": str(self.ssp), "ssp_sha256": self.sha,
                "variables": {v.name: {"type": v.type, "nominal": v.nominal, "spec": v.spec.describe(),
                                       "drawn": v.spec.dist is not None} for v in self.variables}}


def prepare(campaign: Campaign, ssp: str | Path) -> Prepared:
    """Resolve a campaign against a package.

    Parameters
    ----------
    campaign : Campaign
    ssp : str or Path
        The SSP package.

    Returns
    -------
    Prepared

    Raises
    ------
    FileNotFoundError
        When there is no package at ``ssp``.
    CampaignError
        When the campaign's parameters do not fit the package's (draws.py ``resolve``).
    """
    from satfmu.ssp import load_case

    ssp = Path(ssp)
    if not ssp.is_file():
        raise FileNotFoundError(f"{ssp}: no SSP package (run `satfmu build` first)")
    sha = hashlib.sha256(ssp.read_bytes()).hexdigest()
    system = load_case("ffpd", fmi=campaign.fmi, ssp=ssp, controller=campaign.controller)
    return Prepared(campaign, ssp, sha, resolve(campaign, parameter_catalogue(system)))


def read_description(path: Path) -> dict:
    """A campaign folder's ``campaign.json``: an object with a valid "campaign" table and the package's
    "ssp_sha256" text.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    dict
        Its content.

    Raises
    ------
    CampaignError
        ``<file>: <field>: <problem>`` with the way out (``--fresh`` or another ``--out``).
    """
    hint = "use --fresh to start over or another --out"
    try:
        d = read_json_file(path, "campaign description", CampaignError)
    except CampaignError as exc:
        raise CampaignError(f"{exc}; {hint}") from None
    if not isinstance(d, dict):
        raise CampaignError(f"{path}: expected an object with \"campaign\" and \"ssp_sha256\"; {hint}")
    if not isinstance(d.get("campaign"), dict):
        raise CampaignError(f"{path}: campaign: {'missing' if 'campaign' not in d else 'expected a table'}; {hint}")
    if not isinstance(d.get("ssp_sha256"), str):
        raise CampaignError(f"{path}: ssp_sha256: {'missing' if 'ssp_sha256' not in d else 'expected text'}; "
                            f"{hint}")
    try:
        Campaign.from_dict(d["campaign"], f"{path}: campaign")
    except CampaignError as exc:
        raise CampaignError(f"{exc}; {hint}") from None
    return d


def check_folder(out: Path, prepared: Prepared, fresh: bool) -> None:
    """Make ``out`` the folder of this campaign: created, or resumed when it holds the same campaign on the
    same package (any number of runs), or emptied of its results with ``fresh``; then campaign.json written.

    Parameters
    ----------
    out : Path
        The campaign's folder.
    prepared : Prepared
        The campaign resolved against its package.
    fresh : bool
        Discard runs.csv and the summaries already there.

    Raises
    ------
    CampaignError
        When the folder holds another campaign or a campaign of another package, or a broken campaign.json.
    """
    out.mkdir(parents=True, exist_ok=True)
    desc_path, runs_path = out / "campaign.json", out / "runs.csv"
    if fresh:
        for p in (runs_path, out / "summary.json", out / "summary.md"):
            p.unlink(missing_ok=True)
    elif desc_path.exists() and runs_path.exists():
        old = read_description(desc_path)
        old_campaign = Campaign.from_dict(old["campaign"]).identity()   # checked by read_description
        if old_campaign != prepared.campaign.identity():
            raise CampaignError(f"{out} holds another campaign ({desc_path}); use --fresh to replace it or "
                                f"another --out")
        if old["ssp_sha256"] != prepared.sha:
            raise CampaignError(f"{out}: the campaign there ran another SSP package (SHA-256 "
                                f"{old['ssp_sha256'][:12]}, now {prepared.sha[:12]}: FMUs rebuilt?); "
                                f"use --fresh to start over or another --out")
    desc_path.write_text(json.dumps(prepared.description(), indent=2, default=str) + "\n")
