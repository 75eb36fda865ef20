"""Running a campaign: the per-run task on a worker, the executors (a Dask LocalCluster, an existing
scheduler, or this process), timeouts and interrupts, and :func:`run_campaign` / :func:`replay`.

**Execution** on ``dask.distributed``: a LocalCluster with one single-threaded worker process per
core by default (``--workers N``), or an existing cluster (``--scheduler ADDRESS``). The .ssp is
sent to the workers once (scattered bytes, checked by SHA-256), so workers need satfmu installed but
not the build folder. Each worker process unpacks the package once (:func:`package_copy`) and keeps
one :class:`satfmu.ssp.Master` (FMU instances reused with reset across runs: creating thousands of
instances in one process is a known failure mode of fmpy). ``--workers 0`` runs in this process
without Dask. A run that fails (an FMU error, a rejected parameter, a worker that dies) is a row
with ``status = failed``, its error text and its parameters; a run that outruns ``run_timeout`` has
``status = timeout``; the campaign goes on.
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import signal
import socket
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterable

from satfmu.ssp.cases import CONTROLLER, METHODS

from .campaign import Campaign, CampaignError
from .report import write_report
from .runs import Prepared, RunsFile, check_folder, prepare, task_row

# --------------------------------------------------------------------------
# one run, on a worker (or in this process)
# --------------------------------------------------------------------------

_WORKER_LOCK = threading.Lock()
_PACKAGES: dict[str, Path] = {}                   # sha256 -> the .ssp on this machine
_MASTERS: dict[tuple, Any] = {}                   # (sha256, fmi, controller, thread) -> Master


def package_copy(sha: str, data: bytes | str) -> Path:
    """The package on this machine: the given path, or the scattered bytes written to a file of this
    process's own private folder (``mkdtemp``, mode 0700, removed when the process exits, swept by the
    next satfmu process if this one is killed), checked against the campaign's SHA-256 before it is
    used: no other user or process can substitute it. Written once per process and package.

    Parameters
    ----------
    sha : str
        The package's SHA-256 (hex).
    data : bytes or str
        The package's bytes (scattered by Dask), or its path on this machine.

    Returns
    -------
    Path
        The package to read.

    Raises
    ------
    RuntimeError
        When the bytes, or the file written from them, do not have the SHA-256 ``sha``.
    """
    with _WORKER_LOCK:
        path = _PACKAGES.get(sha)
        if path is not None and path.is_file():
            return path
        if isinstance(data, str):
            path = Path(data)
        else:
            if hashlib.sha256(data).hexdigest() != sha:
                raise RuntimeError(f"the SSP package received by this worker does not match its SHA-256 {sha}")  # internal
            from satfmu.ssp.master import private_tmp

            folder = private_tmp("montecarlo")      # 0700, named after this process: swept if it is killed
            atexit.register(shutil.rmtree, folder, ignore_errors=True)
            path = folder / f"{sha[:16]}.ssp"
            path.write_bytes(data)
            if hashlib.sha256(path.read_bytes()).hexdigest() != sha:
                raise RuntimeError(f"{path}: the package written does not read back with its SHA-256 {sha}")  # internal
        _PACKAGES[sha] = path
        return path


def worker_master(sha: str, data: bytes | str, fmi: int, controller: str):
    """This process's (and thread's) Master of the package, created once: its FMUs are unpacked once and
    their instances reused with reset by every run.

    Parameters
    ----------
    sha, data
        As for :func:`package_copy`.
    fmi : int
        The FMI version of the FMUs (2 or 3).
    controller : str
        The controller FMU (``c`` or ``python``).

    Returns
    -------
    satfmu.ssp.Master
    """
    from satfmu.ssp import Master, load_case

    key = (sha, fmi, controller, threading.get_ident())
    master = _MASTERS.get(key)
    if master is None:
        master = Master(load_case("ffpd", fmi=fmi, ssp=package_copy(sha, data), controller=controller))
        _MASTERS[key] = master
    return master


def run_task(sha: str, data: bytes | str, task: dict) -> dict:
    """One co-simulation of a campaign, on a worker or in this process.

    Parameters
    ----------
    sha, data
        As for :func:`package_copy`.
    task : dict
        ``Prepared.task``'s task, with ``"timeout"`` (seconds or None).

    Returns
    -------
    dict
        The row of runs.csv (runs.py ``task_row``): status ``ok``, ``failed`` with the error text (it
        never raises for a failed run), or ``timeout`` when it outran ``task["timeout"]`` seconds.
    """
    from satfmu.ssp.master import MasterError, MasterTimeout

    t0 = time.perf_counter()
    metrics, status, error = {}, "ok", ""
    try:
        master = worker_master(sha, data, task["fmi"], task["controller"])
        parameters = {f"{CONTROLLER}.method": METHODS[task["method"]], **task["parameters"]}
        try:
            result = master.run(stop_time=task["stop"], step=task["step"], algorithm=task["master"],
                                parameters=parameters, progress=False, timeout=task.get("timeout"))
            metrics = result.metrics()
        except MasterError as err:
            status, error = ("timeout" if isinstance(err, MasterTimeout) else "failed"), str(err)
            if err.result is not None and len(err.result):
                metrics = err.result.metrics()
    except Exception as exc:                  # anything else is recorded too: the campaign goes on
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    return task_row(task, status, error, metrics, time.perf_counter() - t0,
                    f"{socket.gethostname()}:{os.getpid()}")


# --------------------------------------------------------------------------
# executors: Dask (LocalCluster or an existing scheduler), or this process
# --------------------------------------------------------------------------

class _Pressed:
    """Ctrl-C (SIGINT) and SIGTERM noticed while a run in this process was going: whatever the run made
    of it (an FMU may turn an interrupt into a failed call), that run is not a result. Installed in
    the main thread only; the previous handlers are restored on exit."""

    def __init__(self):
        self.signals: list[int] = []
        self.previous: dict = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                previous = signal.getsignal(sig)
                signal.signal(sig, self._handle)
                self.previous[sig] = previous
            except ValueError:           # not the main thread: nothing to install
                pass
        return self

    def _handle(self, signum, frame):
        self.signals.append(signum)
        previous = self.previous.get(signum)
        if callable(previous):
            previous(signum, frame)      # the host's (Python's default SIGINT handler raises KeyboardInterrupt)
        if signum == signal.SIGTERM:
            raise SystemExit(128 + signal.SIGTERM)
        raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        for sig, previous in self.previous.items():
            signal.signal(sig, previous)


def _run_local(prepared: Prepared, tasks: Iterable[dict], on_row: Callable) -> None:
    with _Pressed() as pressed:
        for task in tasks:
            row = run_task(prepared.sha, str(prepared.ssp), task)
            if pressed.signals:          # interrupted inside the run: not recorded, resume runs it again
                raise KeyboardInterrupt
            on_row(row)


def _failed_row(task: dict, exc: BaseException) -> dict:
    return task_row(task, "failed", f"{type(exc).__name__}: {exc}", {}, None, None)


def _run_dask(prepared: Prepared, tasks: Iterable[dict], on_row: Callable, client) -> None:
    from distributed import as_completed

    data = client.scatter(prepared.ssp.read_bytes(), broadcast=True, hash=False)
    workers = max(1, sum(client.nthreads().values()))
    window = max(16, 4 * workers)                  # tasks in flight: a big campaign never floods the scheduler
    pending = iter(tasks)
    by_future = {}

    def submit(task):
        fut = client.submit(run_task, prepared.sha, data, task, pure=False,
                            key=f"satfmu-montecarlo-{task['method']}-{task['index']}-{os.urandom(4).hex()}")
        by_future[fut] = task
        return fut

    queue = as_completed([submit(t) for _, t in zip(range(window), pending)])
    try:
        for fut in queue:
            task = by_future.pop(fut)
            try:
                row = fut.result()
            except Exception as exc:             # a worker died (KilledWorker) or the task could not run
                row = _failed_row(task, exc)
            on_row(row)
            nxt = next(pending, None)
            if nxt is not None:
                queue.add(submit(nxt))
    finally:
        for fut in list(by_future):
            fut.cancel()


class Cluster:
    """A Dask client: on an existing scheduler, or on a LocalCluster of single-threaded worker processes.

    Parameters
    ----------
    scheduler : str or None
        The address of an existing scheduler (``tcp://host:8786``); None: a LocalCluster.
    workers : int or None
        The LocalCluster's worker processes (None or 0: one per core).

    Attributes
    ----------
    client : distributed.Client
    cluster : distributed.LocalCluster or None
        The LocalCluster this object started (None on an existing scheduler).
    """

    def __init__(self, scheduler: str | None, workers: int | None):
        import logging

        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)

    def close(self) -> None:
        """Close the client, and the LocalCluster if this object started one."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_campaign(campaign: Campaign, out: str | Path, *, ssp: str | Path | None = None, workers: int | None = None,
                 scheduler: str | None = None, client=None, fresh: bool = False, progress: bool = True,
                 report: bool = True, run_timeout: float | None = None) -> dict:
    """Run (or resume) a campaign into ``out``: campaign.json, runs.csv, and the report.

    Runs are drawn as they are submitted, so the first rows come at once however many runs the
    campaign has; the runs already in ``out/runs.csv`` are skipped.

    Parameters
    ----------
    campaign : Campaign
    out : str or Path
        The campaign's folder.
    ssp : str or Path, optional
        The SSP package (default: the build folder's).
    workers : int, optional
        LocalCluster worker processes (default: one per core); 0 runs in this process, without Dask.
    scheduler : str, optional
        The address of an existing Dask scheduler.
    client : distributed.Client, optional
        An existing client (kept open); it takes precedence over ``scheduler`` and ``workers``.
    fresh : bool
        Discard the runs already in ``out``.
    progress : bool
        Show a progress bar.
    report : bool
        Write summary.json, summary.md and figures/ at the end (report.py).
    run_timeout : float, optional
        Wall-clock seconds per run; a run that outruns it is recorded with status ``timeout`` (a
        resource limit of this invocation, not part of the campaign).

    Returns
    -------
    dict
        ``executed``, ``failed``, ``skipped`` (runs already done), ``rows`` (in runs.csv),
        ``elapsed_s``, ``summary`` (the summary, or None without ``report``) and ``out``.

    Raises
    ------
    CampaignError
        For an invalid ``run_timeout``, a folder that holds another campaign, a campaign that does
        not fit the package.
    FileNotFoundError
        When there is no package.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM; the finished rows are in runs.csv and running again resumes.
    """
    if run_timeout is not None and not (isinstance(run_timeout, (int, float)) and run_timeout > 0):
        raise CampaignError(f"run timeout = {run_timeout!r}: must be a number of seconds > 0")
    from tqdm import tqdm

    from satfmu.ssp.run import default_ssp

    t0 = time.perf_counter()
    out = Path(out)
    prepared = prepare(campaign, ssp if ssp is not None else default_ssp())
    check_folder(out, prepared, fresh)
    runs = RunsFile(out / "runs.csv", prepared.columns)
    total = campaign.runs * len(campaign.methods)
    methods = set(campaign.methods)
    done = sum(1 for i, m in runs.done if i < campaign.runs and m in methods)
    todo = ((i, m) for i in range(campaign.runs) for m in campaign.methods if (i, m) not in runs.done)
    counts = {"executed": 0, "failed": 0, "skipped": done}
    bar = tqdm(total=total, initial=counts["skipped"], unit="run", desc="monte carlo", disable=not progress,
               smoothing=0.1)

    def on_row(row: dict) -> None:
        runs.append(row)
        counts["executed"] += 1
        counts["failed"] += row["status"] != "ok"
        bar.update(1)
        if counts["failed"]:
            bar.set_postfix_str(f"{counts['failed']} failed")

    cluster = None
    try:
        tasks = ({**prepared.task(i, m), "timeout": run_timeout} for i, m in todo)   # drawn as they go
        if done < total:
            if client is None and workers == 0 and scheduler is None:
                _run_local(prepared, tasks, on_row)
            else:
                if client is None:
                    cluster = Cluster(scheduler, workers)
                _run_dask(prepared, tasks, on_row, client or cluster.client)
    finally:
        bar.close()
        runs.close()
        if cluster is not None:
            cluster.close()
    summary = write_report(out, prepared) if report else None
    return {**counts, "rows": len(runs.done), "elapsed_s": time.perf_counter() - t0, "summary": summary,
            "out": out}


def replay(campaign: Campaign, index: int, method: str, ssp: str | Path | None = None,
           prepared: Prepared | None = None) -> dict:
    """Run ``index`` of the campaign alone, in this process: the row it has in runs.csv.

    Parameters
    ----------
    campaign : Campaign
    index : int
        The run.
    method : str
        One of the campaign's methods.
    ssp : str or Path, optional
        The SSP package (default: the build folder's).
    prepared : Prepared, optional
        The campaign already resolved against ``ssp`` (else it is resolved here).

    Returns
    -------
    dict
        The row (:func:`run_task`).

    Raises
    ------
    CampaignError
        For a method not in the campaign or a negative index.
    """
    from satfmu.ssp.run import default_ssp

    if method not in campaign.methods:
        raise CampaignError(f"method {method!r} is not one of the campaign's ({', '.join(campaign.methods)})")
    if not 0 <= index:
        raise CampaignError(f"run index {index}: must be >= 0")
    if prepared is None:
        prepared = prepare(campaign, ssp if ssp is not None else default_ssp())
    return run_task(prepared.sha, str(prepared.ssp), prepared.task(index, method))
