"""Deterministic builds (issue 13, row 16): two `satfmu build --force` runs give byte-identical FMUs and
.ssp (a campaign resumes only on the .ssp it started with); the instantiation tokens follow the FMUs'
content, not the clock; the build leaves nothing in the temporary folder."""
import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from satfmu.fmu_src.controller_fmu import build as pybuild
from satfmu.fmu_src.fmu_build import ZIP_DATE

ARTEFACTS = ["fmus/CombinedSystem.fmu", "fmus/CombinedSystem_fmi3.fmu", "fmus/BaseController.fmu",
             "fmus/BaseController_fmi3.fmu", "fmus/BaseControllerC.fmu", "fmus/BaseControllerC_fmi3.fmu",
             "ssp/Transposition.ssp"]
PYTHON_FMUS = {2: "fmus/BaseController.fmu", 3: "fmus/BaseController_fmi3.fmu"}


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """Two forced builds, each in its own process, into a/ and b/, with TMPDIR a fresh empty folder."""
    root = tmp_path_factory.mktemp("deterministic")
    tmpdir = root / "tmp"
    tmpdir.mkdir()
    env = dict(os.environ, TMPDIR=str(tmpdir), SATFMU_BUILD_DIR=str(root / "build_dir"))
    env.pop("SOURCE_DATE_EPOCH", None)
    for out in ("a", "b"):
        done = subprocess.run([sys.executable, "-c", "import sys; from satfmu.cli import main; sys.exit(main())",
                               "build", "--force", "--out", str(root / out)],
                              env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr
    return root


def _entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def test_two_forced_builds_are_byte_identical(builds):
    a, b = builds / "a", builds / "b"
    assert sorted(p.relative_to(a).as_posix() for p in a.rglob("*") if p.is_file() and p.suffix in (".fmu", ".ssp")) \
        == sorted(ARTEFACTS)
    for name in ARTEFACTS:
        da, db = (a / name).read_bytes(), (b / name).read_bytes()
        if da != db:
            ea, eb = _entries(a / name), _entries(b / name)
            differ = sorted(n for n in ea.keys() | eb.keys() if ea.get(n) != eb.get(n))
            pytest.fail(f"{name} differs between two builds; entries with different content: {differ or 'none'} "
                        "(else time stamps, modes or order)")


def test_build_leaves_no_temporary_file(builds):
    """Compiler, pythonfmu's builder and fmpy's validation clean up what they put into TMPDIR."""
    assert sorted(os.listdir(builds / "tmp")) == []


@pytest.mark.parametrize("version", [2, 3])
def test_python_fmu_archive_is_normalised(builds, version):
    """Sorted entries, the zip epoch, modes 0644 / 0755 (shared libraries), no compiled Python, a fixed
    generation date and the content token (a GUID, not pythonfmu's uuid1)."""
    path = builds / "a" / PYTHON_FMUS[version]
    with zipfile.ZipFile(path) as z:
        infos = z.infolist()
        files = {i.filename: z.read(i) for i in infos}
    names = [i.filename for i in infos]
    assert names == sorted(names)
    assert not [n for n in names if n.endswith(".pyc") or "__pycache__" in n]
    for i in infos:
        assert i.date_time == ZIP_DATE and i.create_system == 3, i.filename
        assert i.external_attr >> 16 == (0o755 if i.filename.endswith(".so") else 0o644), i.filename
    root = re.search(rb"<fmiModelDescription\b[^>]*>", files["modelDescription.xml"]).group().decode()
    token = re.search(rf'\s{pybuild.TOKEN_ATTRIBUTE[version]}="([^"]*)"', root).group(1)
    assert re.fullmatch(r"\{[0-9a-f]{8}-[0-9a-f]{4}-5[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}\}", token)
    assert token == pybuild.content_token(files, version)
    assert 'generationDateAndTime="1980-01-01T00:00:00Z"' in root


@pytest.mark.parametrize("version", [2, 3])
def test_python_fmu_token_follows_content(builds, version):
    """Another start value, variable or bundled file (the parameter set) gives another token; the
    generation date and the old token do not enter it."""
    files = _entries(builds / "a" / PYTHON_FMUS[version])
    token = pybuild.content_token(files, version)

    def changed(name, old: bytes, new: bytes):
        assert old in files[name]
        return pybuild.content_token({**files, name: files[name].replace(old, new, 1)}, version)

    md = files["modelDescription.xml"]
    start = re.search(rb'start="([^"]+)"', md).group()
    assert changed("modelDescription.xml", start, start[:-1] + b'1"') != token            # a start value
    assert changed("modelDescription.xml", b'name="base.r[1]"', b'name="base.p[1]"') != token   # the table
    params = next(n for n in files if n.endswith("/plant/reference_model.json"))
    mass = json.loads(files[params])["base"]["mass"]
    assert changed(params, f'"mass": {mass}'.encode(), f'"mass": {mass + 1}'.encode()) != token
    assert pybuild.content_token({**files, "resources/extra.txt": b""}, version) != token
    assert changed("modelDescription.xml", b'generationDateAndTime="1980-01-01T00:00:00Z"',
                   b'generationDateAndTime="2024-05-01T12:00:00Z"') == token
    assert changed("modelDescription.xml", token.encode(), b"{00000000-0000-0000-0000-000000000000}") == token


def test_generation_date(monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    assert pybuild.generation_date() == "1980-01-01T00:00:00Z"
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert pybuild.generation_date() == "2023-11-14T22:13:20Z"
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    with pytest.raises(pybuild.ControllerBuildError, match="SOURCE_DATE_EPOCH"):
        pybuild.generation_date()


def test_c_fmu_tokens_follow_parameter_set():
    """The native FMUs' tokens (a hash of their sources and variable table) change with a start value."""
    from satfmu.fmu_src.controller_c_fmu import build as cbuild, generate as cgen
    from satfmu.fmu_src.plant_fmu import build as pbuild, generate as pgen
    from satfmu.plant import load_parameters
    from satfmu.plant.parameters import REFERENCE_FILE

    data = json.loads(REFERENCE_FILE.read_text())
    ref = load_parameters(data)
    data["base"]["mass"] += 1.0
    other = load_parameters(data)
    for gen, salt in ((pgen, pbuild.source_salt()), (cgen, cbuild.source_salt())):
        assert gen.instantiation_token(ref, salt) == gen.instantiation_token(load_parameters(), salt)
        assert gen.instantiation_token(other, salt) != gen.instantiation_token(ref, salt)
        assert gen.instantiation_token(ref, salt + b"x") != gen.instantiation_token(ref, salt)
