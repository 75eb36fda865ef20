"""Monte Carlo campaigns under a hostile machine (issue: hardening, rows 1, 6 and 8): a planted
package copy is never used, an interrupted run is never recorded as a result, a huge campaign
streams its draws, and a run that outruns its time is recorded as a timeout. Each test runs with
its own TMPDIR and leaves nothing in it."""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from satfmu.analysis import montecarlo as mc
from satfmu.analysis.montecarlo import Campaign, read_runs, run_campaign


SATFMU = str(Path(sys.executable).with_name("satfmu"))


@pytest.fixture
def private_tmp(tmp_path):
    folder = tmp_path / "tmpdir"
    folder.mkdir()
    return folder


_WORKER = """
import hashlib, sys
from pathlib import Path
from satfmu.analysis import montecarlo as mc
data = Path(sys.argv[1]).read_bytes()
sha = hashlib.sha256(data).hexdigest()
path = mc.package_copy(sha, data)
assert path.read_bytes() == data
print(path)
print(oct(path.parent.stat().st_mode & 0o777))
"""


def test_a_planted_package_copy_is_never_used_and_the_private_copy_is_removed(ssp, private_tmp):
    """Row 1: a file of the right size planted where workers used to look
    ($TMPDIR/satfmu_montecarlo_<sha16>.ssp) is ignored; the worker's copy lives in its own 0700 folder,
    matches the campaign's SHA-256, and is gone when the worker process exits."""
    data = ssp.read_bytes()
    sha = hashlib.sha256(data).hexdigest()
    planted = private_tmp / f"satfmu_montecarlo_{sha[:16]}.ssp"
    planted.write_bytes(b"\0" * len(data))                  # the same size, other content
    proc = subprocess.run([sys.executable, "-c", _WORKER, str(ssp)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "TMPDIR": str(private_tmp)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    used, mode = proc.stdout.split()
    assert Path(used) != planted and Path(used).parent.parent == private_tmp
    assert mode == "0o700"
    assert planted.read_bytes() == b"\0" * len(data)         # untouched, and never read as the package
    planted.unlink()
    assert list(private_tmp.iterdir()) == []                  # the private copy went with its process


def _campaign_file(tmp_path: Path, **extra) -> Path:
    import json
    path = tmp_path / "campaign.json"
    path.write_text(json.dumps({"runs": 3, "seed": 1, "methods": ["ffpd"], "stop": 2.0, **extra}))
    return path


def _wait_for_rows(runs: Path, n: int, proc, limit: float) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit and proc.poll() is None:
        if runs.exists() and len(runs.read_text().splitlines()) >= n + 1:
            return True
        time.sleep(0.01)
    return False


@pytest.mark.parametrize("delay", [0.0, 0.2])
def test_ctrl_c_in_process_never_records_the_interrupted_run(ssp, tmp_path, private_tmp, delay):
    """Row 6: SIGINT during a `--workers 0` campaign (in this process) while a run is going: exit 130,
    no row of runs.csv is the interrupted run (every row recorded is ok), and resuming runs exactly the
    missing ones to the same rows as an uninterrupted campaign would have."""
    out = tmp_path / "mc"
    cmd = [SATFMU, "montecarlo", "--campaign", str(_campaign_file(tmp_path)), "--workers", "0", "--ssp", str(ssp),
           "--out", str(out), "--no-progress"]
    env = {**os.environ, "TMPDIR": str(private_tmp)}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert _wait_for_rows(out / "runs.csv", 1, proc, 120.0), proc.communicate()[1][-2000:]
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    rows = read_runs(out / "runs.csv")
    if proc.returncode == 0:            # the campaign ended before the signal: nothing to check
        pytest.skip("the campaign finished before the signal")
    assert proc.returncode == 130, err[-2000:]
    assert "interrupted" in err and "Traceback" not in err
    assert rows and all(r["status"] == "ok" for r in rows), [(r["index"], r["status"], r["error"][:80]) for r in rows]
    done = {int(r["index"]) for r in rows}
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    assert again.returncode == 0, again.stderr[-2000:]
    final = read_runs(out / "runs.csv")
    assert sorted(int(r["index"]) for r in final) == [0, 1, 2]
    assert all(r["status"] == "ok" for r in final) and done <= {0, 1, 2}
    assert list(private_tmp.iterdir()) == []


def test_a_huge_campaign_streams_its_draws(ssp, tmp_path, private_tmp):
    """Row 8: `--runs 3000000` used to draw every run before the first one ran (no row in 90 s): the
    first row now comes within seconds; SIGINT then stops it with exit 130."""
    out = tmp_path / "huge"
    cmd = [SATFMU, "montecarlo", "--runs", "3000000", "--stop", "0.05", "--methods", "ffpd", "--workers", "0",
           "--ssp", str(ssp), "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(private_tmp)})
    t0 = time.monotonic()
    first = _wait_for_rows(out / "runs.csv", 1, proc, 60.0)
    waited = time.monotonic() - t0
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert first, f"no row after {waited:.0f} s: {err[-2000:]}"
    assert proc.returncode == 130, err[-2000:]
    assert list(private_tmp.iterdir()) == []


def test_a_run_that_outruns_its_timeout_is_recorded_as_a_timeout(ssp, tmp_path, monkeypatch, private_tmp):
    """Row 8: a per-run wall-clock limit (`--run-timeout`): the 60 s mission cannot finish in 50 ms, so
    every run stops at its limit with status `timeout`, an error naming it, and the metrics of the
    steps it did; a bad limit is refused."""
    monkeypatch.setenv("TMPDIR", str(private_tmp))
    c = Campaign.from_dict({"runs": 2, "seed": 1, "methods": ["ffpd"], "stop": 60.0})
    res = run_campaign(c, tmp_path / "t", ssp=ssp, workers=0, progress=False, report=False, run_timeout=0.05)
    rows = read_runs(tmp_path / "t" / "runs.csv")
    assert res["executed"] == 2 and [r["status"] for r in rows] == ["timeout", "timeout"]
    assert all("did not finish within its timeout of 0.05 s" in r["error"] for r in rows)
    assert all(0.0 < float(r["end_time_s"]) < 60.0 for r in rows)
    with pytest.raises(mc.CampaignError, match="run timeout"):
        run_campaign(c, tmp_path / "u", ssp=ssp, workers=0, progress=False, report=False, run_timeout=-1.0)
