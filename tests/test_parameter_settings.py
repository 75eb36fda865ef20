"""Parameter values from the command line and from files (ssp/overrides.py, analysis/parameter_settings.py):
``--set`` and ``--params`` give the same run as the same value written into the package's .ssv, in our
master and in libcosim (which reads the package itself); every parameter set of the package has one
name, so Ecos applies the plant's values too (tests/test_ecos.py); the file forms agree with each other;
a bad file or name is one line naming it; the linear analysis takes the same settings through the
parameter set; and the commands build what they need in an empty build folder."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from satfmu.plant import load_parameters
from satfmu.plant.parameters import reference_dict
from satfmu.ssp import run_case
from satfmu.ssp.author import PARAMETER_SET
from satfmu.ssp.overrides import ParameterFileError, parameter_values, read_parameter_file

from ssp_helpers import with_parameter_value

STOP = 2.0
BASE = [f"plant.base.r[{i}]" for i in (1, 2, 3)] + [f"plant.base.euler[{i}]" for i in (1, 2, 3)]


def _trace(result) -> np.ndarray:
    return np.column_stack([result[n] for n in BASE])


def test_kp_through_set_is_kp_in_the_ssv(ssp, tmp_path):
    """The same value, once written into controller_ffpd.ssv and once given as --set: the master sets
    the same double on the same variable before initialisation, so the runs are the same bit for bit;
    and the gain does change the base's motion (by far more than round-off)."""
    edited = with_parameter_value(ssp, "resources/controller_ffpd.ssv", "gain.pos.kp_bar", 2.0, tmp_path / "kp.ssp")
    by_ssv = run_case("ffpd", ssp=edited, stop=STOP, progress=False)
    by_set = run_case("ffpd", ssp=ssp, stop=STOP, progress=False, parameters={"controller.gain.pos.kp_bar": "2"})
    nominal = run_case("ffpd", ssp=ssp, stop=STOP, progress=False)
    assert np.array_equal(by_ssv.data, by_set.data)
    assert by_set.metrics()["parameters"] == {"controller.gain.pos.kp_bar": 2.0}
    moved = np.max(np.abs(_trace(by_set) - _trace(nominal)), axis=0) / np.max(np.abs(_trace(nominal)), axis=0)
    assert np.max(moved) > 1e-3


_LIBCOSIM = """
import sys, numpy as np
from satfmu.ssp.libcosim import run_libcosim
r = run_libcosim(sys.argv[1], "SystemStructure.ssd", step=0.01, stop=float(sys.argv[2]), record=sys.argv[4:])
np.savez(sys.argv[3], time=r.time, data=r.data)
"""


def test_libcosim_applies_a_changed_plant_value_as_set_does(ssp, tmp_path):
    """libcosim (its own SSD/SSV parser) runs a package whose plant_nominal.ssv gives the base 2100 kg:
    the trace is our master's with --set plant.base.mass=2100 (same Jacobi scheme, same FMUs: round-off,
    tolerance 1e-9 of the deviation as in test_master_system.py), and not the nominal one (a 5 % heavier
    base moves the base's deviation by about 5 %, far above that tolerance)."""
    pytest.importorskip("libcosimpy")
    edited = with_parameter_value(ssp, "resources/plant_nominal.ssv", "base.mass", 2100.0, tmp_path / "m.ssp")
    out = tmp_path / "lc.npz"
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(edited), str(STOP), str(out), *BASE],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lc = np.load(out)["data"]
    ours = _trace(run_case("ffpd", ssp=ssp, stop=STOP, progress=False, parameters={"plant.base.mass": 2100}))
    nominal = _trace(run_case("ffpd", ssp=ssp, stop=STOP, progress=False))
    scale = np.max(np.abs(ours), axis=0)
    assert np.all(np.max(np.abs(lc - ours), axis=0) <= 1e-9 * scale)
    assert np.max(np.max(np.abs(lc - nominal), axis=0) / scale) > 1e-3


def test_every_parameter_set_of_the_package_has_one_name(ssp):
    """Ecos applies the sets of one name per run: all of ours carry PARAMETER_SET."""
    from lxml import etree

    with zipfile.ZipFile(ssp) as zf:
        names = {etree.fromstring(zf.read(n)).get("name") for n in zf.namelist() if n.endswith(".ssv")}
    assert names == {PARAMETER_SET}


# ---------------------------------------------------------------------------------------------
# the file forms
# ---------------------------------------------------------------------------------------------

def test_the_file_forms_give_the_same_values(tmp_path):
    flat = tmp_path / "flat.json"
    flat.write_text(json.dumps({"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2100}))
    nested = tmp_path / "nested.json"
    nested.write_text(json.dumps({"plant": {"base.mass": 2100}, "controller": {"gain.pos.kp_bar": 2.0}}))
    toml = tmp_path / "p.toml"
    toml.write_text('"plant.base.mass" = 2100\n[controller]\n"gain.pos.kp_bar" = 2.0\n')
    want = {"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2100}
    for f in (flat, nested, toml):
        assert read_parameter_file(f) == want, f
    # --set wins over the file, its text read as the number it spells
    assert parameter_values(flat, [("plant.base.mass", "2200"), ("controller.method", "2")]) == \
        {"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2200, "controller.method": 2}


def test_a_full_parameter_set_gives_the_variables_it_changes(tmp_path):
    """A parameter set in the shape of plant/reference_model.json: only the values that differ from the
    reference set, in the FMUs' variables (kp_bar = wn^2, kd_bar = 2 zeta wn: both move with wn)."""
    d = reference_dict()
    d["base"]["mass"] = 2100.0
    d["controller"]["position"]["wn"] = 1.5
    f = tmp_path / "set.json"
    f.write_text(json.dumps(d))
    zeta = d["controller"]["position"]["zeta"]
    assert read_parameter_file(f) == pytest.approx(
        {"plant.base.mass": 2100.0, "controller.gain.pos.kp_bar": 2.25, "controller.gain.pos.kd_bar": 2 * zeta * 1.5},
        rel=1e-15)
    d["base"]["mass"] = -1.0
    f.write_text(json.dumps(d))
    with pytest.raises(ParameterFileError, match=r"set\.json: base\.mass: must be > 0"):
        read_parameter_file(f)


@pytest.mark.parametrize("text, suffix, message", [
    ('{"plant": {"base": {"mass": 1}}}', ".json", r"plant\.base: expected a number, a boolean or a string, got dict"),
    ('{"plant": {"base.mass": [1, 2]}}', ".json", r"plant\.base\.mass: expected a number, a boolean or a string"),
    ('{"plant.base.mass": 1, "plant.base.mass": 2}', ".json", r'\["plant\.base\.mass"\]: duplicate key'),
    ('{"mass": 1}', ".json", r"'mass' is not COMPONENT\.VARIABLE"),
    ('[1, 2]', ".json", r"expected an object of COMPONENT\.VARIABLE = value entries, or a parameter set, got list"),
    ('[plant\n"base.mass" = ', ".toml", r"not valid TOML"),
])
def test_a_bad_parameter_file_is_one_line_naming_the_entry(tmp_path, text, suffix, message):
    f = tmp_path / f"bad{suffix}"
    f.write_text(text)
    with pytest.raises(ParameterFileError, match=message) as info:
        read_parameter_file(f)
    assert str(info.value).startswith(str(f)) and "\n" not in str(info.value)


# ---------------------------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------------------------

def _satfmu(*args, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "satfmu", *args], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})})


def test_run_with_params_and_set_records_the_values(ssp, tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"controller": {"gain.pos.kp_bar": 2.0}, "plant.base.mass": 2100}))
    proc = _satfmu("run", "--ssp", str(ssp), "--stop", "0.5", "--params", str(f), "--set", "plant.base.mass=2200",
                   "--out", str(tmp_path), "--name", "r", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    m = json.loads((tmp_path / "r_metrics.json").read_text())
    assert m["parameters"] == {"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2200.0}


def test_run_refuses_a_misspelt_variable_of_a_file_with_the_near_names(ssp, tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"plant": {"base.mas": 2100}}))
    proc = _satfmu("run", "--ssp", str(ssp), "--stop", "0.5", "--params", str(f), "--out", str(tmp_path),
                   "--no-progress")
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("satfmu run: component 'plant' has no variable 'base.mas' (set by override); "
                                   "did you mean 'base.mass' or 'target.mass' or 'base.quat[4]'?")


def test_run_in_an_empty_build_folder_builds_what_it_needs(tmp_path):
    """A fresh clone: no FMU, no package; `satfmu run --stop 5` builds them (into $SATFMU_BUILD_DIR) and runs."""
    build = tmp_path / "build"
    proc = _satfmu("run", "--stop", "5", "--no-progress", env={"SATFMU_BUILD_DIR": str(build)}, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (build / "ssp" / "Transposition.ssp").is_file()
    m = json.loads((build / "runs" / "ffpd_c_jacobi_fmi2_metrics.json").read_text())
    assert m["end_time_s"] == pytest.approx(5.0)


# ---------------------------------------------------------------------------------------------
# the linear analysis: the settings expressed in the parameter set
# ---------------------------------------------------------------------------------------------

def test_analysis_settings_move_the_numbers_of_the_set_that_generate_them():
    """kp_bar = wn^2 and kd_bar = 2 zeta wn: setting kp_bar alone moves wn and zeta so that kd_bar keeps its
    value; the base mass is its own number; the method is not part of the set (ignored)."""
    from satfmu.analysis.parameter_settings import apply_settings

    ref = load_parameters()
    data, ignored = apply_settings(reference_dict(), {"controller.gain.pos.kp_bar": 2.0, "plant.base.mass": 2100,
                                                      "controller.method": 2})
    p = load_parameters(data)
    assert ignored == ["controller.method"]
    assert p.base.mass == pytest.approx(2100.0, rel=1e-12)
    assert p.controller.position.kp_bar == pytest.approx(2.0, rel=1e-12)
    assert p.controller.position.kd_bar == pytest.approx(ref.controller.position.kd_bar, rel=1e-12)
    assert p.controller.attitude == ref.controller.attitude


@pytest.mark.parametrize("settings, message", [
    ({"plant.thruster.u[1,1]": 0.5}, r"cannot take this value without changing plant\.thruster\.u\[1,2\], "
                                     r"plant\.thruster\.u\[1,3\]"),
    ({"plant.base.mass": -1}, r"not a valid parameter set with this value \(base\.mass: must be > 0"),
    ({"plant.base.mas": 1}, r"no such variable of the plant or the controller FMU; did you mean 'plant\.base\.mass'"),
])
def test_analysis_settings_the_set_cannot_take_are_refused(settings, message):
    from satfmu.analysis.channels import AnalysisError
    from satfmu.analysis.parameter_settings import apply_settings

    with pytest.raises(AnalysisError, match=message):
        apply_settings(reference_dict(), settings)


def test_the_analysis_gives_the_plant_fmu_the_values_of_its_parameter_set(plant_fmus):
    """The plant FMU the analysis linearises takes every parameter from the analysis's parameter set; for
    the reference set these are exactly the FMU's own start values (so the report does not move)."""
    from fmpy import read_model_description

    from satfmu.analysis.plant_fmu import plant_parameter_values

    md = read_model_description(str(plant_fmus[2]))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    values = plant_parameter_values(load_parameters())
    assert set(values) == set(starts)
    for name, value in values.items():
        start = starts[name]
        if isinstance(value, bool):
            assert str(start).lower() == str(value).lower(), name
        else:
            assert float(start) == float(value), name


def test_an_underestimating_internal_model_runs_under_its_own_name(ssp, tmp_path):
    """--uncertainty takes (-1, 1): -0.05 runs as ffpd_um05 (no hyphen in a name), the controller's model
    5 % light; 1 or more is refused by the option with the range."""
    proc = _satfmu("run", "--ssp", str(ssp), "--stop", "0.5", "--uncertainty", "-0.05", "--out", str(tmp_path),
                   "--no-progress")
    assert proc.returncode == 0, proc.stderr
    m = json.loads((tmp_path / "ffpd_um05_c_jacobi_fmi2_metrics.json").read_text())
    assert m["uncertainty"] == -0.05 and m["case"] == "ffpd_um05"
    bad = _satfmu("run", "--ssp", str(ssp), "--uncertainty", "1", "--no-progress")
    assert bad.returncode == 2 and "model.uncertainty = 1.0: must be in (-1, 1)" in bad.stderr


def test_a_parameter_file_nested_deeper_than_the_toml_parser_goes_is_one_line(tmp_path):
    """The parameter and campaign files share one reader (plant/parameters.py read_data_file): a TOML
    file nested past the parser's recursion limit is refused with its name, not a RecursionError."""
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(ParameterFileError, match="not valid TOML: arrays and tables nested too deep") as info:
        read_parameter_file(f)
    assert str(info.value).startswith(str(f)) and "\n" not in str(info.value)
