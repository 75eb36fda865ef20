"""Hostile SSP packages (issue 13, findings 2, 3, 4 and 14): each is refused by the reader and by
``satfmu validate`` with a message naming the member, component or connection and the limit, and
leaves nothing in the temporary folder it ran with (TMPDIR set to a fresh folder per test)."""
from __future__ import annotations

import gc
import re
import tempfile
import zipfile
from pathlib import Path

import pytest

from satfmu.ssp import reader
from satfmu.ssp.reader import PackageLimits, SSPError, read_ssp
from satfmu.ssp.validate import validate_path

from ssp_helpers import (MASS_CONNECTORS, SPRING_CONNECTORS, add_members, oscillator_system, ssd, ssv,
                         synthetic_fmus, write_package)


@pytest.fixture
def tmpdir_clean(tmp_path, monkeypatch):
    """TMPDIR (and tempfile's cached choice) set to an empty folder; asserted empty afterwards."""
    synthetic_fmus()                                  # built before, in the session's own folder
    folder = tmp_path / "TMPDIR"
    folder.mkdir()
    monkeypatch.setenv("TMPDIR", str(folder))
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    yield folder
    gc.collect()
    left = sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))
    assert left == [], f"left in TMPDIR: {left}"


def _pkg(tmp_path: Path, body: str, name: str = "osc.ssp", extra: dict | None = None) -> Path:
    return write_package(tmp_path / name, {"SystemStructure.ssd": ssd(body), **(extra or {})})


def _validate_fails(pkg: Path, *needles: str) -> str:
    [report] = validate_path(pkg, stop=0.05)
    text = report.text(max_problems=50)
    assert not report.ok, text
    for n in needles:
        assert n in text, text
    assert "Traceback" not in text
    return text


def _renamed(old: str, new: str) -> str:
    """The oscillator with component `old` renamed (its connections too)."""
    return (oscillator_system().replace(f'name="{old}"', f'name="{new}"')
            .replace(f'Element="{old}"', f'Element="{new}"'))


# -- row 2: names confined to the extraction folder ------------------------------------------------

@pytest.mark.parametrize("name", ["..", ".", "a/b", ""])
def test_component_names_that_leave_their_folder_are_refused(tmp_path, tmpdir_clean, name):
    # the master extracts each FMU into <its mkdtemp>/<name>: ".." was the parent, i.e. $TMPDIR
    pkg = _pkg(tmp_path, _renamed("mass", name))
    with pytest.raises(SSPError, match=f"Component name {name!r} is not allowed"):
        read_ssp(pkg, validate=False)
    _validate_fails(pkg, f"Component name {name!r} is not allowed")


def test_sub_system_named_dotdot_is_refused(tmp_path, tmpdir_clean):
    body = oscillator_system().replace('<ssd:System name="Oscillator">',
                                       '<ssd:System name="Oscillator"><ssd:Elements><ssd:System name="..">'
                                       '</ssd:System></ssd:Elements>', 1)
    body = body.replace("</ssd:Elements><ssd:Elements>", "")   # one Elements block
    pkg = _pkg(tmp_path, body)
    with pytest.raises(SSPError, match="System name '..' is not allowed"):
        read_ssp(pkg, validate=False)


@pytest.mark.parametrize("uri", ["../outside/SatfmuTestMass.fmu", "resources/../../outside/SatfmuTestMass.fmu"])
def test_relative_uri_outside_the_package_is_refused(tmp_path, tmpdir_clean, uri):
    pkg = _pkg(tmp_path, oscillator_system().replace("resources/SatfmuTestMass.fmu", uri))
    with pytest.raises(SSPError, match=r"component 'mass'.*points outside the package"):
        read_ssp(pkg)
    _validate_fails(pkg, "points outside the package")


def test_relative_uri_out_of_a_package_directory_is_refused(tmp_path, tmpdir_clean):
    # an existing FMU next to the package folder: it was loaded and run
    folder = tmp_path / "pkg"
    with zipfile.ZipFile(_pkg(tmp_path, oscillator_system())) as zf:
        zf.extractall(folder)
    (tmp_path / "SatfmuTestMass.fmu").write_bytes(synthetic_fmus()["mass"].read_bytes())
    (folder / "SystemStructure.ssd").write_text(ssd(oscillator_system().replace("resources/SatfmuTestMass.fmu",
                                                                               "../SatfmuTestMass.fmu")))
    with pytest.raises(SSPError, match=r"component 'mass': '\.\./SatfmuTestMass\.fmu' points outside the package"):
        read_ssp(folder)
    _validate_fails(folder, "points outside the package")
    assert read_ssp(folder, allow_external=True).component("mass").path == tmp_path / "SatfmuTestMass.fmu"


def test_binding_source_outside_the_package_is_refused(tmp_path, tmpdir_clean):
    (tmp_path / "secret.ssv").write_text(ssv("s", {"k": 1.0}))
    body = oscillator_system(spring_bindings='<ssd:ParameterBinding source="../../secret.ssv"/>')
    with pytest.raises(SSPError, match=r"'\.\./\.\./secret\.ssv' points outside the package"):
        read_ssp(_pkg(tmp_path, body), validate=False)


def test_member_names_outside_the_folder_are_refused(tmp_path, tmpdir_clean):
    pkg = add_members(_pkg(tmp_path, oscillator_system()), {"../evil.txt": b"x"})
    with pytest.raises(SSPError, match=r"member '\.\./evil\.txt' would be extracted outside"):
        read_ssp(pkg)
    _validate_fails(pkg, "'../evil.txt' would be extracted outside")
    assert not (tmp_path / "evil.txt").exists()


# -- row 3: size, ratio and count limits; one extraction per command ------------------------------

@pytest.fixture(scope="module")
def gib_bomb(tmp_path_factory):
    """A ~1 MB package whose one extra member expands to 1 GiB."""
    path = _pkg(tmp_path_factory.mktemp("bomb"), oscillator_system(), "bomb.ssp")
    return add_members(path, {"resources/filler.bin": 2**30})


def test_gib_bomb_is_refused_before_anything_is_extracted(gib_bomb, tmpdir_clean):
    assert gib_bomb.stat().st_size < 8 * 2**20
    msg = r"member 'resources/filler\.bin' expands to 1\.0 GiB, more than the per-member limit of 256\.0 MiB"
    with pytest.raises(SSPError, match=msg):
        read_ssp(gib_bomb)
    _validate_fails(gib_bomb, "resources/filler.bin", "per-member limit", reader.LIMITS_ENV)


def test_ssv_bomb_is_refused_by_the_ratio_limit(tmp_path, tmpdir_clean):
    # 8 MiB of zeros deflate to ~8 kB: under the size limits, far over the ratio
    pkg = add_members(_pkg(tmp_path, oscillator_system()), {"resources/bomb.ssv": 8 * 2**20})
    with pytest.raises(SSPError, match=r"member 'resources/bomb\.ssv' expands \d+-fold .* compression-ratio "
                                       r"limit of 100"):
        read_ssp(pkg)
    _validate_fails(pkg, "resources/bomb.ssv", "compression-ratio limit")


def test_xml_document_limit(tmp_path, tmpdir_clean, monkeypatch):
    monkeypatch.setenv(reader.LIMITS_ENV, "xml=1K")
    pkg = _pkg(tmp_path, oscillator_system())
    with pytest.raises(SSPError, match=r"XML document 'SystemStructure\.ssd' expands to 1\.\d KiB, more than the "
                                       r"limit of 1\.0 KiB"):
        read_ssp(pkg)
    _validate_fails(pkg, "XML document 'SystemStructure.ssd'")


def test_total_and_member_count_limits_and_raising_them(tmp_path, tmpdir_clean, monkeypatch):
    pkg = _pkg(tmp_path, oscillator_system())
    with pytest.raises(SSPError, match=r"expand to more than the limit of 100\.0 KiB in all \(raise it with "
                                       r"SATFMU_SSP_LIMITS\)"):
        read_ssp(pkg, limits=PackageLimits(total=100 * 2**10))
    monkeypatch.setenv(reader.LIMITS_ENV, "members=2")
    with pytest.raises(SSPError, match="3 members, more than the limit of 2"):
        read_ssp(pkg)
    monkeypatch.setenv(reader.LIMITS_ENV, "members=100, total=1G, ratio=500, member=300MiB")
    assert PackageLimits.from_env() == PackageLimits(total=2**30, member=300 * 2**20, ratio=500.0, members=100)
    assert len(read_ssp(pkg).components) == 2
    monkeypatch.setenv(reader.LIMITS_ENV, "size=5")
    with pytest.raises(SSPError, match="SATFMU_SSP_LIMITS='size=5': expected"):
        read_ssp(pkg)


def test_fmu_inside_the_package_is_held_to_the_limits(tmp_path, tmpdir_clean):
    # the master extracts the FMUs again: a bomb inside an FMU is refused by the reader
    fmu = tmp_path / "SatfmuTestMass.fmu"
    fmu.write_bytes(synthetic_fmus()["mass"].read_bytes())
    add_members(fmu, {"resources/filler.bin": 300 * 2**20})
    pkg = _pkg(tmp_path, oscillator_system())
    with zipfile.ZipFile(pkg, "a") as zf:
        zf.write(fmu, "resources/Bomb.fmu")
    body = oscillator_system().replace("resources/SatfmuTestMass.fmu", "resources/Bomb.fmu")
    pkg = add_members(_pkg(tmp_path, body, "b.ssp"), {"resources/Bomb.fmu": fmu.read_bytes()})
    with pytest.raises(SSPError, match=r"component 'mass': FMU 'resources/Bomb\.fmu': member "
                                       r"'resources/filler\.bin' expands to 300\.0 MiB"):
        read_ssp(pkg)


def test_validate_extracts_a_package_once_for_all_variants(tmp_path, tmpdir_clean, monkeypatch):
    files = {"SystemStructure.ssd": ssd(oscillator_system()), "b.ssd": ssd(oscillator_system()),
             "c.ssd": ssd(_renamed("mass", ".."))}
    pkg = write_package(tmp_path / "three.ssp", files)
    made = []
    real = reader.tempfile.mkdtemp

    def counting(*a, **kw):
        if kw.get("prefix") == "satfmu_ssp_":
            made.append(kw["prefix"])
        return real(*a, **kw)

    monkeypatch.setattr(reader.tempfile, "mkdtemp", counting)
    text = _validate_fails(pkg, "c.ssd: c.ssd: Component name '..' is not allowed")
    assert "variants read and wired (2 of 3)" in text
    assert made == ["satfmu_ssp_"]
    # within one command, the descriptions read from a package share its extraction
    a, b = read_ssp(pkg), read_ssp(pkg, "b.ssd")
    assert a.workdir is b.workdir and made == ["satfmu_ssp_"] * 2


# -- row 4: connection direction and endpoint kinds ----------------------------------------------

@pytest.mark.parametrize("start, end, what", [
    (("spring", "F"), ("mass", "x"), "both ends are data sources (outputs): spring.F is output, mass.x is output"),
    (("mass", "F"), ("spring", "x"), "both ends are data sinks (inputs): mass.F is input, spring.x is input"),
])
def test_connection_joining_two_outputs_or_two_inputs_is_an_error(tmp_path, tmpdir_clean, start, end, what):
    # was: silently dropped, mass.F left unconnected (the mass coasts), validate said OK
    body = oscillator_system().replace(
        '<ssd:Connection startElement="spring" startConnector="F" endElement="mass" endConnector="F">',
        f'<ssd:Connection startElement="{start[0]}" startConnector="{start[1]}" endElement="{end[0]}" '
        f'endConnector="{end[1]}">')
    pkg = _pkg(tmp_path, body)
    with pytest.raises(SSPError, match=re.escape(f"connection {start[0]}.{start[1]} -> {end[0]}.{end[1]}: {what}")):
        read_ssp(pkg)
    _validate_fails(pkg, what)


def test_sub_system_input_fed_from_inside_is_an_error(tmp_path, tmpdir_clean):
    # inside a sub-system, its input connector is a source: joining it to a component output is wrong
    sub = ('<ssd:System name="sub"><ssd:Connectors><ssd:Connector name="xin" kind="input"><ssc:Real/>'
           '</ssd:Connector></ssd:Connectors><ssd:Elements><ssd:Component name="spring" '
           'source="resources/SatfmuTestSpring.fmu">' + SPRING_CONNECTORS + '</ssd:Component></ssd:Elements>'
           '<ssd:Connections><ssd:Connection startElement="spring" startConnector="F" endConnector="xin"/>'
           '</ssd:Connections></ssd:System>')
    mass = '<ssd:Component name="mass" source="resources/SatfmuTestMass.fmu">' + MASS_CONNECTORS + '</ssd:Component>'
    body = f'<ssd:System name="top"><ssd:Elements>{sub}{mass}</ssd:Elements></ssd:System>'
    with pytest.raises(SSPError, match=r"connection sub\.spring\.F -> sub\.xin: both ends are data sources .*"
                                       r"sub\.xin is input \(the system's own\)"):
        read_ssp(_pkg(tmp_path, body))


# -- row 14: connector types and kinds against the FMU; file: URIs outside the package ------------

@pytest.mark.parametrize("old, new, message", [
    # the mass's input F typed Integer: the FMU's F is Real
    ('<ssd:Connector name="F" kind="input"><ssc:Real/>', '<ssd:Connector name="F" kind="input"><ssc:Integer/>',
     "component 'mass': connector 'F' is typed Integer, the FMU's variable 'F' is Real"),
    # the spring's parameter k declared an output (unconnected)
    ('<ssd:Connector name="F" kind="output">', '<ssd:Connector name="k" kind="output"><ssc:Real/></ssd:Connector>'
                                               '<ssd:Connector name="F" kind="output">',
     "component 'spring': connector 'k' is of kind output, the FMU's variable 'k' has causality parameter"),
])
def test_connector_type_and_kind_must_match_the_fmu_variable(tmp_path, tmpdir_clean, old, new, message):
    pkg = _pkg(tmp_path, oscillator_system().replace(old, new, 1))
    with pytest.raises(SSPError, match=re.escape(message)):
        read_ssp(pkg)
    _validate_fails(pkg, message)


def test_connected_connector_the_fmu_lacks_is_an_error(tmp_path, tmpdir_clean):
    body = oscillator_system().replace('name="v" kind="output"', 'name="w" kind="output"').replace(
        'startElement="mass" startConnector="v"', 'startElement="mass" startConnector="w"')
    with pytest.raises(SSPError, match="connector 'w' is connected but SatfmuTestMass.fmu has no variable 'w'"):
        read_ssp(_pkg(tmp_path, body))


def test_file_uri_outside_the_package_needs_an_opt_in(tmp_path, tmpdir_clean, monkeypatch):
    outside = tmp_path / "elsewhere" / "SatfmuTestMass.fmu"
    outside.parent.mkdir()
    outside.write_bytes(synthetic_fmus()["mass"].read_bytes())
    pkg = _pkg(tmp_path, oscillator_system().replace("resources/SatfmuTestMass.fmu", outside.as_uri()))
    with pytest.raises(SSPError, match=r"component 'mass': 'file:.*' points outside the package .* refused unless "
                                       r"external files are allowed .*SATFMU_SSP_ALLOW_EXTERNAL=1"):
        read_ssp(pkg)
    _validate_fails(pkg, "points outside the package")
    assert read_ssp(pkg, allow_external=True).component("mass").path == outside
    monkeypatch.setenv(reader.ALLOW_EXTERNAL_ENV, "1")
    assert read_ssp(pkg).component("mass").path == outside


def test_a_file_uri_inside_the_package_directory_is_fine(tmp_path, tmpdir_clean):
    # an extracted package (a directory) may name its own FMUs by file: URI
    pkg = _pkg(tmp_path, oscillator_system())
    folder = tmp_path / "extracted"
    with zipfile.ZipFile(pkg) as zf:
        zf.extractall(folder)
    own = (folder / "resources" / "SatfmuTestMass.fmu").resolve()
    (folder / "SystemStructure.ssd").write_text(ssd(oscillator_system().replace("resources/SatfmuTestMass.fmu",
                                                                               own.as_uri())))
    assert read_ssp(folder).component("mass").path == own
