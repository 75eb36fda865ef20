"""Hardening (issue 13, rows 12 and 13): parameter files, campaign files, campaign.json and runs.csv.

Every decoding, type, range and structure problem is one message naming the file and the field,
never a traceback; the CLI prints it on one line and exits 2. Each test runs with TMPDIR set to a
fresh folder and leaves it empty.
"""
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from satfmu.analysis import montecarlo as mc
from satfmu.analysis.montecarlo import Campaign, CampaignError, RunsFile, read_description, read_runs
from satfmu.plant.parameters import MAX_FILE_BYTES, ParameterError, load_parameters, reference_dict
from test_parameters import _bad as bad


@pytest.fixture(autouse=True)
def fresh_tmpdir(tmp_path, monkeypatch):
    """TMPDIR (for this process and the subprocesses) is a fresh folder that must be empty afterwards."""
    tmp = tmp_path / "TMPDIR"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    yield tmp
    assert sorted(p.name for p in tmp.iterdir()) == []


@pytest.fixture
def files(tmp_path):
    d = tmp_path / "in"
    d.mkdir()
    return d


def _reference_text(**base_changes) -> str:
    d = reference_dict()
    d["base"].update(base_changes)
    return json.dumps(d, indent=1)


def _run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "satfmu.cli", *args], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "SATFMU_BUILD_DIR": str(cwd / "build")}, timeout=120)


def _one_line_error(proc: subprocess.CompletedProcess, prefix: str) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(prefix), lines[0]
    return lines[0]


# --------------------------------------------------------------------------
# parameter files (row 12)
# --------------------------------------------------------------------------

def _latin1(path: Path) -> str:
    path.write_bytes(_reference_text().replace("reference parameter set", "référence").encode("latin-1"))
    return r"line 2, column \d+: byte 0xe9 is not UTF-8"


def _utf16_bom(path: Path) -> str:
    path.write_bytes(_reference_text().encode("utf-16"))
    return "UTF-16 text .byte-order mark.; a parameter file is UTF-8"


def _utf16_no_bom(path: Path) -> str:
    path.write_bytes(_reference_text().encode("utf-16-le"))
    return "line 1, column 2: NUL byte: binary data or UTF-16/32 text"


def _huge_integer(path: Path) -> str:
    path.write_text(_reference_text().replace('"mass": 2000.0', '"mass": 1' + "0" * 400, 1))
    return r"base\.mass: integer of 401 digits is beyond the float range"


def _huger_integer(path: Path) -> str:   # past Python's 4300-digit limit of int()
    path.write_text(_reference_text().replace('"mass": 2000.0', '"mass": -' + "9" * 5000, 1))
    return r"base\.mass: integer of 5000 digits is beyond the float range"


def _deep_nesting(path: Path) -> str:
    path.write_text("[" * 100_000 + "]" * 100_000)
    return "arrays and objects nested deeper than 32 levels"


def _nesting_past_the_limit(path: Path) -> str:
    d = reference_dict()
    d["base"]["box_size"] = json.loads("[" * 40 + "]" * 40)
    path.write_text(json.dumps(d))
    return r"base\.box_size(\[0\]){31}: arrays and objects nested deeper than 32 levels"


def _duplicate_key(path: Path) -> str:
    path.write_text(_reference_text().replace('"mass": 2000.0', '"mass": 2000.0, "mass": 1.0', 1))
    return r"base\.mass: duplicate key"


def _duplicate_key_in_a_list(path: Path) -> str:
    path.write_text(_reference_text().replace('"mass": 22.0', '"mass": 22.0, "mass": 1.0', 1))
    return r"arm_a\.links\[0\]\.mass: duplicate key"


def _huge_mass(path: Path) -> str:
    path.write_text(_reference_text(mass=1e308))
    return r"base\.mass: mass 1e\+308 kg is outside the physical range 1e-06 \.\. 1e\+09 kg"


def _tiny_mass(path: Path) -> str:
    path.write_text(_reference_text(mass=1e-308))
    return r"base\.mass: mass 1e-308 kg is outside the physical range 1e-06 \.\. 1e\+09 kg"


def _huge_inertia(path: Path) -> str:
    path.write_text(_reference_text(inertia=[[1e300, 0, 0], [0, 1e300, 0], [0, 0, 1e300]]))
    return r"base\.inertia: inertia entry of magnitude 1e\+300 kg m\^2 is outside the physical range"


def _tiny_inertia(path: Path) -> str:
    path.write_text(_reference_text(inertia=[[1e-300, 0, 0], [0, 1e-300, 0], [0, 0, 1e-300]]))
    return r"base\.inertia: principal moment 1e-300 kg m\^2 is outside the physical range 1e-12 \.\. 1e\+15"


PARAMETER_CASES = {f.__name__[1:]: f for f in (
    _latin1, _utf16_bom, _utf16_no_bom, _huge_integer, _huger_integer, _deep_nesting, _nesting_past_the_limit,
    _duplicate_key, _duplicate_key_in_a_list, _huge_mass, _tiny_mass, _huge_inertia, _tiny_inertia)}


@pytest.mark.parametrize("case", PARAMETER_CASES)
def test_a_bad_parameter_file_is_one_message_naming_file_and_field(case, files):
    path = files / f"{case}.json"
    expected = PARAMETER_CASES[case](path)
    with pytest.raises(ParameterError, match=f"^{path}: {expected}") as info:
        load_parameters(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("case", PARAMETER_CASES)
def test_satfmu_model_prints_the_bad_parameter_file_on_one_line_and_exits_2(case, files):
    path = files / f"{case}.json"
    PARAMETER_CASES[case](path)
    _one_line_error(_run_cli("model", "--params", str(path), cwd=files), f"satfmu model: {path}: ")


def test_satfmu_analyze_refuses_a_tiny_mass_before_dividing_by_it(files):
    # today: ZeroDivisionError in the analysis of a base of 1e-308 kg
    path = files / "tiny.json"
    _tiny_mass(path)
    line = _one_line_error(_run_cli("analyze", "--params", str(path), "--out", str(files / "out"), cwd=files),
                           f"satfmu analyze: {path}: base.mass: mass 1e-308 kg is outside")
    assert "physical range" in line


def test_a_directory_is_not_a_parameter_file(files):
    with pytest.raises(ParameterError, match=f"^{files}: is a directory, not a parameter file$"):
        load_parameters(files)
    _one_line_error(_run_cli("model", "--params", str(files), cwd=files),
                    f"satfmu model: {files}: is a directory")


def test_dev_zero_is_refused_after_the_size_limit(files):
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=f"^/dev/zero: larger than {MAX_FILE_BYTES // 2**20} MiB"):
        load_parameters("/dev/zero")
    assert time.perf_counter() - t0 < 10
    _one_line_error(_run_cli("model", "--params", "/dev/zero", cwd=files), "satfmu model: /dev/zero: larger than")


def test_a_utf8_byte_order_mark_is_accepted(files):
    path = files / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + _reference_text().encode())
    assert load_parameters(path).base.mass == 2000.0


def test_parsed_dict_values_beyond_the_float_range_and_physical_ranges_are_named():
    assert bad(lambda d: d["base"].update(mass=10 ** 5000)).startswith(
        "base.mass: integer of 5001 digits is beyond the float range")
    assert bad(lambda d: d["arm_b"]["cross"].update(mass=1e-7)) == \
        "arm_b.cross.mass: mass 1e-07 kg is outside the physical range 1e-06 .. 1e+09 kg"
    assert bad(lambda d: d["target"].update(mass=2e9)).startswith("target.mass: mass 2e+09 kg is outside")
    assert bad(lambda d: d["wheels"][1].update(inertia=1e-300)).startswith(
        "wheels[1].inertia: moment of inertia 1e-300 kg m^2 is outside the physical range 1e-12 .. 1e+15")
    msg = bad(lambda d: d["mission"].update(tf="x" * 10_000))
    assert len(msg) < 200


# --------------------------------------------------------------------------
# campaign files, campaign.json, runs.csv (row 13)
# --------------------------------------------------------------------------

CAMPAIGN_CASES = {
    "not_json": (b'{"runs": 1,', "not valid JSON"),
    "latin1": ('{"runs": 1, "methods": ["pd"], "seed": 0} // é'.encode("latin-1"),
               r"line 1, column \d+: byte 0xe9 is not UTF-8"),
    "utf16": ('{"runs": 1}'.encode("utf-16"), "UTF-16 text"),
    "binary": (b"\x00\x01\x02garbage", "line 1, column 1: NUL byte"),
    "duplicate_key": (b'{"runs": 1, "runs": 2}', "runs: duplicate key"),
    "duplicate_parameter": (b'{"parameters": {"plant.dist.period": 30, "plant.dist.period": 40}}',
                            r'parameters\["plant.dist.period"\]: duplicate key'),
    "huge_integer": (b'{"seed": 1' + b"0" * 400 + b"}", "seed: integer of 401 digits is beyond the float range"),
    "deep": (b'{"parameters": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "arrays and objects nested deeper than 32 levels"),
    "unhashable_method": (b'{"methods": [["pd"]]}', r"methods = \[\['pd'\]\]: expected distinct names"),
    "unhashable_dist": (b'{"parameters": {"plant.dist.period": {"dist": [], "std": 1}}}', r"parameters\['plant.dist.period'\]: \"dist\" = \[\]"),
    "integers_past_int64": (b'{"parameters": {"controller.sensor.delay": {"dist": "integers", "low": 0, '
                            b'"high": 100000000000000000000}}}', r"parameters\['controller.sensor.delay'\]: integers low = 0, high = an integer beyond"),
    "runs_past_the_limit": (b'{"runs": 1000000000000}', r"runs = 1000000000000: expected a whole number >= 1 \(at most 1e\+07\)"),
}


@pytest.mark.parametrize("case", CAMPAIGN_CASES)
def test_a_bad_campaign_file_is_one_message_naming_file_and_field(case, files):
    data, expected = CAMPAIGN_CASES[case]
    path = files / f"{case}.json"
    path.write_bytes(data)
    with pytest.raises(CampaignError, match=f"^{path}: {expected}") as info:
        Campaign.from_file(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("case", CAMPAIGN_CASES)
def test_satfmu_montecarlo_prints_the_bad_campaign_file_on_one_line_and_exits_2(case, files):
    data, _ = CAMPAIGN_CASES[case]
    path = files / f"{case}.json"
    path.write_bytes(data)
    _one_line_error(_run_cli("montecarlo", "--campaign", str(path), "--runs", "1", "--workers", "0",
                             "--out", str(files / "out"), "--ssp", str(files / "absent.ssp"), cwd=files),
                    f"satfmu montecarlo: {path}: ")


def test_campaign_file_directory_dev_zero_and_toml_problems_are_named(files):
    with pytest.raises(CampaignError, match=f"^{files}: is a directory, not a campaign file$"):
        Campaign.from_file(files)
    with pytest.raises(CampaignError, match="^/dev/zero: larger than"):
        Campaign.from_file("/dev/zero")
    toml = files / "c.toml"
    toml.write_bytes(b"runs = 1\nruns = 2\n")   # tomllib refuses a key given twice
    with pytest.raises(CampaignError, match=f"^{toml}: not valid TOML"):
        Campaign.from_file(toml)
    toml.write_bytes(b"x = " + b"[" * 100_000 + b"]" * 100_000 + b"\n")
    with pytest.raises(CampaignError, match=f"^{toml}: not valid TOML"):
        Campaign.from_file(toml)
    toml.write_bytes("seed = 1 # é\n".encode("latin-1"))
    with pytest.raises(CampaignError, match=f"^{toml}: line 1, column 12: byte 0xe9 is not UTF-8"):
        Campaign.from_file(toml)


def _prepared() -> mc.Prepared:
    return mc.Prepared(Campaign.from_dict({"runs": 2, "methods": ["pd"]}), Path("x.ssp"), "0" * 64, [])


@pytest.mark.parametrize("content, expected", [
    (b"\x00\xff\xfe binary", "line 1, column 1: NUL byte"),
    (b'{"campaign": ', "not valid JSON"),
    (b"[1, 2]", 'expected an object with "campaign" and "ssp_sha256"'),
    (b'{"ssp_sha256": "00"}', "campaign: missing"),
    (b'{"campaign": {"runs": 1}, "ssp_sha256": 7}', "ssp_sha256: expected text"),
    (b'{"campaign": {"runs": "many"}, "ssp_sha256": "00"}', "campaign: runs = 'many': expected a whole number"),
    (b'{"campaign": {"methods": [{}]}, "ssp_sha256": "00"}', r"campaign: methods = \[\{\}\]: expected distinct"),
    (b'{"campaign": {}, "campaign": {}, "ssp_sha256": "00"}', "campaign: duplicate key"),
])
def test_a_corrupt_campaign_json_in_the_output_folder_is_named(files, content, expected):
    (files / "campaign.json").write_bytes(content)
    (files / "runs.csv").write_text("index,method\n")
    with pytest.raises(CampaignError, match=f"^{files / 'campaign.json'}: {expected}.*use --fresh") as info:
        mc.check_folder(files, _prepared(), fresh=False)
    assert "\n" not in str(info.value)
    assert (files / "campaign.json").read_bytes() == content      # not overwritten by the refused resume
    with pytest.raises(CampaignError, match=expected):
        read_description(files / "campaign.json")


COLUMNS = ["index", "method", "x"]


@pytest.mark.parametrize("content, expected", [
    (b"index,method,x\n0,pd,0.1\n\x00\x00\x00\x00", "line 3: NUL byte: binary data"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "line 3: NUL byte"),
    (b"index,method,x\n0,pd,\xe9\n", "line 2: byte 0xe9 is not UTF-8"),
    (b"index,method,x\n1.5,pd,0.1\n", "line 2: index: '1.5' is not a run index"),
    (b"index,method,x\nzero,pd,0.1\n", "line 2: index: 'zero' is not a run index"),
    (b"index,method,x\n-1,pd,0.1\n", "line 2: index: '-1' is not a run index"),
    (b"index,method,x\n" + b"9" * 5000 + b",pd,0.1\n", "line 2: index: '9999.* is not a run index"),
    (b'index,method,x\n0,pd,"' + b"y" * 200_000 + b'"\n', "line 2: field larger than field limit"),
])
def test_a_corrupt_runs_csv_is_named_and_left_as_it_is(files, content, expected):
    path = files / "runs.csv"
    path.write_bytes(content + b"0,pd,0.2")    # and a row cut short: it is not dropped from a refused file
    with pytest.raises(CampaignError, match=f"^{path}, {expected}") as info:
        RunsFile(path, COLUMNS)
    assert "\n" not in str(info.value)
    assert path.read_bytes() == content + b"0,pd,0.2"
    with pytest.raises(CampaignError, match=f"^{path}, {expected}"):
        read_runs(path)


def test_read_runs_names_a_row_of_another_length(files):
    path = files / "runs.csv"
    path.write_text("index,method,x\n0,pd\n")
    with pytest.raises(CampaignError, match=f"^{path}, line 2: 2 fields, expected 3$"):
        read_runs(path)
