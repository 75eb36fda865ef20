"""Issue 13 (hardening), rows 5, 7, 11 and 14 (--name): `satfmu run` in fresh processes on the study
package, each test with TMPDIR a fresh folder that must be empty afterwards.

* 5: a run holds <out>/<name>.lock; a second run of the same name meanwhile is refused, the first's
  CSV is whole (results are written to a temporary name and renamed);
* 7: SIGTERM / SIGINT stop the run with 143 / 130, its partial rows in <name>.partial.csv, the earlier
  run's complete files of that name removed, no temporary folder left; after SIGKILL the next run
  sweeps the killed process's satfmu_*_pid<N>-* folders (and takes over its lock);
* 11: --out a file, under a file, read-only: refused before the run, one line, exit 2;
* 14: --name ../../x refused, nothing written outside --out.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest


SATFMU = str(Path(sys.executable).with_name("satfmu"))
LONG = "300"          # 30000 steps: a few seconds, long enough to be stopped in the loop


@pytest.fixture
def tmp(tmp_path):
    """The runs' TMPDIR: empty after the test."""
    d = tmp_path / "tmp"
    d.mkdir()
    yield d
    assert sorted(p.name for p in d.iterdir()) == []


def _cmd(ssp, out, name, stop="1"):
    return [SATFMU, "run", "--stop", stop, "--no-progress", "--ssp", str(ssp), "--out", str(out), "--name", name]


def _env(tmp):
    return {**os.environ, "TMPDIR": str(tmp), "PYTHONUNBUFFERED": "1"}


def _run(cmd, tmp, timeout=120):
    return subprocess.run(cmd, env=_env(tmp), capture_output=True, text=True, timeout=timeout)


def _start(cmd, tmp):
    return subprocess.Popen(cmd, env=_env(tmp), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(cond, proc, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not cond():
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended before it got there"
        time.sleep(0.005)


def _in_loop(tmp, proc):
    """Wait until the master has extracted the FMUs, then a little: the run is stepping."""
    _wait_for(lambda: any(tmp.glob("satfmu_master_*")), proc)
    time.sleep(0.6)
    assert proc.poll() is None


def _lines(text):
    return [line for line in text.splitlines() if line.strip()]


def _whole_csv(path, rows):
    text = path.read_text().splitlines()
    header = text[0].split(",")
    assert header[0] == "time" and len(text) == rows + 1
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert table.shape == (rows, len(header))
    return table


# -- row 5: two runs of the same --out/--name ------------------------------------------------------

def test_a_second_run_of_the_same_name_is_refused_while_the_first_works(ssp, tmp, tmp_path):
    out = tmp_path / "out"
    first = _start(_cmd(ssp, out, "x", LONG), tmp)
    _wait_for(lambda: (out / "x.lock").exists(), first)
    first.send_signal(signal.SIGSTOP)             # holds the lock for as long as the second one needs
    try:
        second = _run(_cmd(ssp, out, "x"), tmp)
    finally:
        first.send_signal(signal.SIGCONT)
    o, e = first.communicate(timeout=120)
    assert second.returncode == 2 and _lines(second.stderr) == [_lines(second.stderr)[0]], second.stderr
    assert "another run" in second.stderr and f"pid {first.pid}" in second.stderr, second.stderr
    assert first.returncode == 0, e
    _whole_csv(out / "x.csv", 30001)
    assert json.loads((out / "x_metrics.json").read_text())["completed"] is True
    assert sorted(p.name for p in out.iterdir()) == ["x.csv", "x.units.json", "x_metrics.json"]


def test_two_runs_started_at_once_never_interleave(ssp, tmp, tmp_path):
    out = tmp_path / "out"
    runs = [_start(_cmd(ssp, out, "x", "20"), tmp) for _ in range(2)]
    done = [(p, *p.communicate(timeout=120)) for p in runs]
    codes = sorted(p.returncode for p, _, _ in done)
    assert codes in ([0, 0], [0, 2]), [(p.returncode, e) for p, _, e in done]
    for p, _, e in done:
        if p.returncode == 2:
            assert "another run" in e
    _whole_csv(out / "x.csv", 2001)
    assert sorted(p.name for p in out.iterdir()) == ["x.csv", "x.units.json", "x_metrics.json"]


# -- row 7: SIGTERM, SIGINT, SIGKILL ----------------------------------------------------------------

@pytest.mark.parametrize("sig, code, word", [(signal.SIGTERM, 143, "terminated"),
                                              (signal.SIGINT, 130, "interrupted")])
def test_a_stopped_run_writes_partial_results_and_leaves_no_temporary_folder(ssp, tmp, tmp_path, sig, code, word):
    out = tmp_path / "out"
    earlier = _run(_cmd(ssp, out, "x"), tmp)         # a complete run of the same name before
    assert earlier.returncode == 0 and (out / "x.csv").exists()
    proc = _start(_cmd(ssp, out, "x", LONG), tmp)
    _in_loop(tmp, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code and _lines(err) == [f"satfmu run: {word}"], (proc.returncode, err[-2000:])
    # its rows so far, under a name that says so; the earlier run's files of that name are gone
    assert sorted(p.name for p in out.iterdir()) == ["x.partial.csv", "x.partial.units.json", "x.partial_metrics.json"]
    metrics = json.loads((out / "x.partial_metrics.json").read_text())
    assert metrics["completed"] is False and metrics["interrupted"] is True
    table = np.loadtxt(out / "x.partial.csv", delimiter=",", skiprows=1, ndmin=2)
    assert 2 <= len(table) < 30001 and np.all(np.diff(table[:, 0]) > 0)
    assert metrics["end_time_s"] == pytest.approx(table[-1, 0])


def test_after_sigkill_the_next_run_sweeps_the_killed_runs_folders_and_lock(ssp, tmp, tmp_path):
    out = tmp_path / "out"
    assert _run(_cmd(ssp, out, "x"), tmp).returncode == 0
    proc = _start(_cmd(ssp, out, "x", LONG), tmp)
    _in_loop(tmp, proc)
    proc.kill()
    proc.communicate(timeout=60)
    left = sorted(p.name for p in tmp.iterdir())
    assert any(n.startswith(f"satfmu_master_pid{proc.pid}-") for n in left), left
    assert any(n.startswith(f"satfmu_ssp_pid{proc.pid}-") for n in left), left
    assert all(f"_pid{proc.pid}-" in n for n in left), left
    # the killed run had removed the earlier run's results: nothing of that name can pass for its own
    assert sorted(p.name for p in out.iterdir()) == ["x.lock"]
    # kept by the sweep: a live process's folder (this one's), another program's, a file
    live = tmp / f"satfmu_master_pid{os.getpid()}-abc123"
    other = tmp / "satfmu_test_12_abc"
    for d in (live, other):
        d.mkdir()
    (tmp / f"satfmu_ssp_pid{proc.pid}-file").write_text("")
    nxt = _run(_cmd(ssp, out, "x"), tmp)
    assert nxt.returncode == 0, nxt.stderr
    assert sorted(p.name for p in tmp.iterdir()) == sorted([live.name, other.name, f"satfmu_ssp_pid{proc.pid}-file"])
    assert sorted(p.name for p in out.iterdir()) == ["x.csv", "x.units.json", "x_metrics.json"]     # the lock taken over
    for p in tmp.iterdir():
        p.rmdir() if p.is_dir() else p.unlink()


# -- row 11: an unusable --out ------------------------------------------------------------------------

def _refused_before_the_run(proc, text):
    lines = _lines(proc.stderr)
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert lines[0].startswith("satfmu run: ") and text in lines[0], lines
    assert "written:" not in proc.stdout and "FF+PD" not in proc.stdout


def test_out_a_file_or_under_a_file_is_refused_before_the_run(ssp, tmp, tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep\n")
    _refused_before_the_run(_run(_cmd(ssp, f, "x", LONG), tmp), "not a directory")
    _refused_before_the_run(_run(_cmd(ssp, f / "sub", "x", LONG), tmp), "a parent is a file")
    assert f.read_text() == "keep\n"


def test_a_read_only_out_is_refused_before_the_run(ssp, tmp, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:                # permission bits do not stop root: make it immutable
        if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(ro)]).returncode:
            pytest.skip("root, and no chattr +i here")
        undo = ["chattr", "-i", str(ro)]
    else:
        ro.chmod(0o555)
        undo = ["chmod", "755", str(ro)]
    try:
        t0 = time.perf_counter()
        proc = _run(_cmd(ssp, ro, "x", "3000"), tmp)     # a run of minutes if it started
        assert time.perf_counter() - t0 < 30
        _refused_before_the_run(proc, "")
        assert "not writable" in proc.stderr or "cannot write" in proc.stderr, proc.stderr
        assert list(ro.iterdir()) == []
    finally:
        subprocess.run(undo, check=True)


# -- row 14: --name confined to --out -----------------------------------------------------------------

@pytest.mark.parametrize("name", ["../../x", "sub/x"])
def test_name_must_be_a_plain_file_name(ssp, tmp, tmp_path, name):
    out = tmp_path / "a" / "b" / "out"
    proc = _run(_cmd(ssp, out, name), tmp)
    assert proc.returncode == 2 and "plain file name" in proc.stderr, proc.stderr[-2000:]
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "a" / "x.csv").exists()
    assert not out.exists()


def test_set_changes_a_parameter_names_near_misses_and_a_refused_run_keeps_earlier_results(ssp, tmp_path, tmp):
    """`--set COMPONENT.VARIABLE=VALUE` reaches the FMU (another gain, another trace) and the metrics;
    a misspelt name is refused with the near names; a run refused before it starts (bad value, bad
    name) leaves the earlier results of its name as they were."""
    out = tmp_path / "out"
    base = subprocess.run(_cmd(ssp, out, "r"), capture_output=True, text=True, timeout=300, env=_env(tmp))
    assert base.returncode == 0, base.stderr[-2000:]
    before = (out / "r.csv").read_bytes()
    stiff = subprocess.run(_cmd(ssp, out, "s") + ["--set", "controller.gain.pos.kp_bar=6.76",
                                                  "--set", "plant.base.mass=2100"],
                           capture_output=True, text=True, timeout=300, env=_env(tmp))
    assert stiff.returncode == 0, stiff.stderr[-2000:]
    m = json.loads((out / "s_metrics.json").read_text())
    assert m["parameters"] == {"controller.gain.pos.kp_bar": 6.76, "plant.base.mass": 2100.0}   # as set
    assert (out / "s.csv").read_bytes() != before
    for bad, message in ((["--set", "controller.gain.pos.kp_ba=3"], "did you mean 'gain.pos.kp_bar'"),
                         (["--set", "contrller.method=2"], "did you mean 'controller'"),
                         (["--set", "controller.method=2.5"], "controller.method is Integer; 2.5 (override) is not a valid value")):
        refused = subprocess.run(_cmd(ssp, out, "r") + bad, capture_output=True, text=True, timeout=300,
                                 env=_env(tmp))
        assert refused.returncode == 2 and message in refused.stderr, refused.stderr[-2000:]
        assert len([line for line in refused.stderr.splitlines() if line.strip()]) == 1
        assert (out / "r.csv").read_bytes() == before          # nothing lost
    assert list(tmp.iterdir()) == []
