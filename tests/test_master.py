"""The master on a system with a closed-form answer (the damped oscillator of ssp_helpers, split in a
spring FMU and a mass FMU): convergence order of Jacobi and Gauss-Seidel, transformations, bindings,
and what happens when an FMU breaks (message, partial results, reuse after the failure)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from satfmu.ssp import Master, MasterError, read_csv, read_ssp, run_system
from satfmu.ssp.master import LOOPS
from satfmu.ssp.system import Component, Connection, SystemDescription

from ssp_helpers import binding, exact_position, oscillator_system, ssd, synthetic_fmus, write_package


def _system(stop=5.0, step=0.01, factor_F=None):
    f = synthetic_fmus()
    cons = [Connection("mass", "x", "spring", "x"), Connection("mass", "v", "spring", "v"),
            Connection("spring", "F", "mass", "F", factor_F if factor_F is not None else 1.0)]
    return SystemDescription("osc", [Component("spring", "spring", f["spring"]), Component("mass", "mass", f["mass"])],
                             cons, 0.0, stop, step)


@pytest.fixture(scope="module", params=LOOPS)
def loop(request):
    """Every test here runs with both hot loops of the master: master_loop.c and the Python one."""
    return request.param


@pytest.fixture(autouse=True)
def _loop_for_run_system(loop, monkeypatch):
    monkeypatch.setenv("SATFMU_MASTER_LOOP", loop)


@pytest.fixture(scope="module")
def master(loop):
    with Master(_system(), loop=loop) as m:
        assert m.loop == loop
        yield m


def _error(master, algorithm, h, T=5.0):
    r = master.run(stop_time=T, step=h, algorithm=algorithm, progress=False)
    return np.max(np.abs(r["mass.x"] - exact_position(r.time))), r


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_both_algorithms_converge_to_the_exact_solution_at_first_order(master, algorithm):
    # zero-order hold of the coupling force (and, for Jacobi, one step of delay) makes both schemes
    # first order: halving h halves the error (ratio 2 within the O(h^2) remainder)
    e1, _ = _error(master, algorithm, 0.01)
    e2, _ = _error(master, algorithm, 0.005)
    e4, _ = _error(master, algorithm, 0.0025)
    assert e1 < 0.2
    assert 1.8 < e1 / e2 < 2.2 and 1.8 < e2 / e4 < 2.2


def test_jacobi_and_gauss_seidel_differ_by_o_h(master):
    diffs = []
    for h in (0.01, 0.005, 0.0025):
        _, j = _error(master, "jacobi", h)
        _, g = _error(master, "gauss-seidel", h)
        diffs.append(np.max(np.abs(j["mass.x"] - g["mass.x"])))
    assert 1.8 < diffs[0] / diffs[1] < 2.2 and 1.8 < diffs[1] / diffs[2] < 2.2


def test_a_connection_factor_is_applied_exactly(tmp_path):
    # halving k and c in the spring and doubling its force on the connection is the same physics;
    # scaling by 2 is exact in binary floating point, so the trajectories agree to the last bit
    plain = run_system(_system(stop=2.0), progress=False)
    sys2 = _system(stop=2.0, factor_F=2.0)
    r = run_system(sys2, parameters={"spring.k": 4.0, "spring.c": 0.2}, progress=False)
    assert np.array_equal(r["mass.x"], plain["mass.x"])


def test_bindings_of_a_package_reach_the_fmu(tmp_path):
    # the same stiffness set through an .ssv binding or as an override gives the same run
    files = {"SystemStructure.ssd": ssd(oscillator_system(spring_bindings=binding(inline={"k": 12.0})), stop=2.0)}
    system = read_ssp(write_package(tmp_path / "osc.ssp", files))
    via_ssp = run_system(system, progress=False)
    override = run_system(_system(stop=2.0), parameters={"spring.k": 12.0}, progress=False)
    assert np.array_equal(via_ssp["mass.x"], override["mass.x"])
    np.testing.assert_allclose(via_ssp["mass.x"], exact_position(via_ssp.time, k=12.0), atol=0.1)


def test_non_finite_output_stops_with_message_and_partial_csv(tmp_path, master):
    with pytest.raises(MasterError) as info:
        run_system(_system(stop=3.0), parameters={"mass.fail_time": 1.0}, out=tmp_path, stem="broken",
                   progress=False)
    err = info.value
    assert (err.component, err.variable, err.status) == ("mass", "x", "fmi2OK")
    assert err.time == pytest.approx(1.01)
    assert "mass.x = nan" in str(err) and "t = 1.01 s" in str(err)
    # the partial results: every step up to the failure, then the row holding the NaN
    r = read_csv(tmp_path / "broken.csv")
    assert r.columns == ["spring.F", "mass.x", "mass.v"]
    assert len(r) == 102 and r.time[-1] == pytest.approx(1.01)
    assert np.all(np.isfinite(r["mass.x"][:-1])) and np.isnan(r["mass.x"][-1])
    np.testing.assert_allclose(r["mass.x"][:-1], exact_position(r.time[:-1]), atol=0.05)
    metrics = json.loads((tmp_path / "broken_metrics.json").read_text())
    assert metrics["completed"] is False and "mass.x = nan" in metrics["error"]


def test_fmu_error_names_component_time_status_and_log(master):
    with pytest.raises(MasterError) as info:
        master.run(stop_time=3.0, parameters={"mass.error_time": 1.5}, algorithm="gauss-seidel", progress=False)
    err = info.value
    assert err.component == "mass" and err.time == pytest.approx(1.5)
    assert err.status == "fmi2Discard"          # pythonfmu reports a refused step as Discard
    assert "fmi2DoStep(t = 1.5 s, h = 0.01 s)" in str(err)
    assert "refuses to step past t = 1.5" in str(err)      # the FMU's own log message
    assert len(err.result) == 151 and np.all(np.isfinite(err.result.data))


def test_a_master_is_reusable_after_a_failure(master):
    _, first = _error(master, "jacobi", 0.01)
    with pytest.raises(MasterError):
        master.run(parameters={"mass.fail_time": 0.5}, progress=False)
    _, again = _error(master, "jacobi", 0.01)
    assert np.array_equal(first.data, again.data)


def test_bad_requests_are_clear_errors(master):
    with pytest.raises(MasterError, match="not a whole number of steps"):
        master.run(stop_time=1.0, step=0.03, progress=False)
    with pytest.raises(MasterError, match="unknown master algorithm"):
        master.run(algorithm="newton", progress=False)
    with pytest.raises(MasterError, match="has no variable 'stiffness'"):
        master.run(stop_time=0.1, parameters={"spring.stiffness": 1.0}, progress=False)
    with pytest.raises(MasterError, match="expected 'component.variable'"):
        master.run(stop_time=0.1, parameters={"k": 1.0}, progress=False)


def test_overrides_do_not_leak_into_the_next_run(master):
    _, plain = _error(master, "jacobi", 0.01)
    with pytest.raises(MasterError):
        master.run(parameters={"spring.k": 1.0, "spring.nothing": 2.0}, progress=False)
    master.run(stop_time=1.0, parameters={"spring.k": 3.0}, progress=False)
    _, again = _error(master, "jacobi", 0.01)
    assert np.array_equal(plain.data, again.data)


def test_fmi_accessors_follow_each_versions_type_names():
    from satfmu.ssp.fmi import accessor

    class Fake:
        def __getattr__(self, name):
            return name

    fmu = Fake()
    assert accessor(fmu, 2, "Real", "set") == "setReal"
    assert accessor(fmu, 2, "Enumeration", "get") == "getInteger"
    assert accessor(fmu, 3, "Enumeration", "set") == "setInt64"
    assert accessor(fmu, 3, "Float32", "get") == "getFloat32"
    assert accessor(fmu, 3, "UInt64", "set") == "setUInt64"
    with pytest.raises(KeyError):
        accessor(fmu, 2, "Float64", "get")


def test_an_unknown_loop_is_refused():
    with pytest.raises(MasterError, match="unknown master loop 'fortran'"):
        Master(_system(), loop="fortran")


def test_a_result_too_large_for_memory_is_refused_before_the_run(master, monkeypatch):
    """`run --step 1e-7` used to preallocate 671 GiB and die with MemoryError: the result's size is
    checked against SATFMU_MAX_RESULT_GB (4 GiB by default) first, with a message that says why."""
    with pytest.raises(MasterError, match=r"would hold .* GiB of results .* more than the limit of 4 GiB"):
        master.run(stop_time=60.0, step=1e-7, progress=False)
    monkeypatch.setenv("SATFMU_MAX_RESULT_GB", "5e-6")          # ~5 KiB: 101 rows of 3 doubles (2.4 KiB) pass
    assert master.run(stop_time=1.0, step=0.01, progress=False).completed
    with pytest.raises(MasterError, match="more than the limit"):
        master.run(stop_time=10.0, step=0.01, progress=False)
    monkeypatch.setenv("SATFMU_MAX_RESULT_GB", "lots")
    with pytest.raises(MasterError, match="SATFMU_MAX_RESULT_GB = 'lots'"):
        master.run(stop_time=1.0, step=0.01, progress=False)


def test_a_run_past_its_timeout_stops_with_the_steps_it_did(master):
    """timeout: checked between chunks of about a hundredth of the run; a 500 s run cannot end within
    0.05 s of wall time, so it stops with MasterTimeout and a partial result of whole steps; a bad
    timeout is refused before anything runs."""
    from satfmu.ssp.master import MasterTimeout

    with pytest.raises(MasterTimeout, match="did not finish within its timeout of 0.05 s") as info:
        master.run(stop_time=500.0, step=0.01, progress=False, timeout=0.05)
    r = info.value.result
    assert 1 < len(r) < 50001 and np.all(np.isfinite(r.data)) and r.info["completed"] is False
    assert master.run(stop_time=1.0, step=0.01, progress=False, timeout=60.0).completed
    with pytest.raises(MasterError, match="timeout = -1"):
        master.run(stop_time=1.0, step=0.01, progress=False, timeout=-1)


def test_components_whose_names_map_to_one_folder_get_their_own(loop):
    """"k x" and "k_x" used to be extracted into the same folder ("k_x"), the second FMU over the first:
    each component now has its own (numbered) folder, and the system runs as with plain names."""
    f = synthetic_fmus()
    cons = [Connection("k_x", "x", "k x", "x"), Connection("k_x", "v", "k x", "v"), Connection("k x", "F", "k_x", "F")]
    odd = SystemDescription("osc", [Component("k x", "spring", f["spring"]), Component("k_x", "mass", f["mass"])],
                            cons, 0.0, 1.0, 0.01)
    with Master(odd, loop=loop) as m:
        r = m.run(progress=False)
    plain = run_system(_system(stop=1.0), progress=False)
    assert np.array_equal(r["k_x.x"], plain["mass.x"])
