"""The C dynamics core (through plant/cdynamics.py) against the numpy reference and physics.

Both implementations evaluate the same physics in double precision along
different routes (C: one outward sweep summing inertial wrenches, affine
shortcut for the reaction at the solved acceleration, Schur-complement solve;
numpy: outward + inward recursion, np.linalg.solve), so they agree to round-off
(~1e-14 relative here); 1e-9 relative is the issue's tolerance and leaves
five orders of magnitude for round-off while any modelling slip (a missing
term, a wrong frame, a wrong body) is orders of magnitude larger.
"""
import ctypes
import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

from satfmu.plant import build_model, load_parameters
from satfmu.plant import kinematics as kin
from satfmu.plant import newton_euler as ne
from satfmu.plant.cdynamics import CoreModel, param_fields, to_sat_params
from satfmu.plant.parameters import ParameterError, reference_dict
from satfmu.plant.rotations import euler_xyz_to_matrix

RTOL = 1e-9


def close(c, n, rtol=RTOL):
    """Relative agreement scaled by the largest entry of the reference."""
    c, n = np.asarray(c), np.asarray(n)
    return np.max(np.abs(c - n)) <= rtol * np.max(np.abs(n))


def _general_params():
    """A parameter set that exercises every general path of the core: non-diagonal inertias
    and offset CoMs on Arm-b's identical bodies, non-zero a/d/theta_offset on its rows, a heavy
    Arm-b (so its terms are not hidden behind Arm-a's), and a perturbed target."""
    d = reference_dict()
    b = d["arm_b"]
    b["pitch_row"].update(a=0.004, d=0.003, theta_offset_deg=7.0, alpha_deg=80.0)
    b["yaw_row"].update(d=-0.002, theta_offset_deg=-5.0)
    b["cross"] = {"mass": 1.3, "com": [0.004, -0.003, 0.002],
                  "inertia": [[2e-3, 1e-4, -2e-4], [1e-4, 3e-3, 5e-5], [-2e-4, 5e-5, 2.5e-3]]}
    b["link"] = {"mass": 2.1, "com": [-0.03, 0.004, -0.002],
                 "inertia": [[4e-3, -3e-4, 2e-4], [-3e-4, 6e-3, 1e-4], [2e-4, 1e-4, 5e-3]]}
    b["camera"]["com"] = [0.05, 0.01, -0.02]
    d["target"]["mass"] = 460.0
    d["arm_a"]["links"][2]["com"] = [0.01, 0.72, -0.02]
    return load_parameters(d)


@pytest.fixture(scope="module", params=["reference", "general"])
def pair(request):
    params = load_parameters() if request.param == "reference" else _general_params()
    return build_model(params), CoreModel(params)


def _states(model, n, seed):
    rng = np.random.default_rng(seed)
    m = model.params.mission
    q0 = np.concatenate([m.arm_a_initial, m.arm_b_initial])
    for _ in range(n):
        yield dict(r=rng.uniform(-1, 1, 3), R=euler_xyz_to_matrix(rng.uniform(-np.pi, np.pi, 3)),
                   v=rng.uniform(-0.1, 0.1, 3), w=rng.uniform(-0.1, 0.1, 3),
                   q=q0 + rng.uniform(-0.4, 0.4, 17), qd=rng.uniform(-0.3, 0.3, 17),
                   qdd=rng.uniform(-0.3, 0.3, 17), wext=rng.uniform(-3, 3, 6), hw=rng.uniform(-30, 30, 3))


# ---------------------------------------------------------------- dynamics

def test_forward_dynamics_and_reaction_match_numpy(pair):
    model, core = pair
    for s in _states(model, 4, 1):
        acc_n = ne.base_forward_dynamics(model, s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["qdd"],
                                         s["wext"], s["hw"])
        acc_c = core.base_forward_dynamics(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["qdd"],
                                           s["wext"], s["hw"])
        assert close(acc_c, acc_n)
        base = ne.BaseMotion(s["r"], s["R"], s["v"], s["w"], acc_n[:3], acc_n[3:])
        W_n = ne.reaction_wrench(model, base, s["q"], s["qd"], s["qdd"])
        assert close(core.reaction_wrench(base, s["q"], s["qd"], s["qdd"]), W_n)
        # the reaction left by forward dynamics (affine shortcut W(0) - H_arms acc) is the same wrench
        assert close(core.last_reaction, W_n)
        assert close(core.last_H, ne.composite_inertia(model, s["R"], s["q"]))
        # and the solved acceleration balances the base (paper's base Newton-Euler equation)
        base_c = ne.BaseMotion(s["r"], s["R"], s["v"], s["w"], acc_c[:3], acc_c[3:])
        res = ne.base_wrench_residual(model, base_c, s["q"], s["qd"], s["qdd"], s["wext"], s["hw"])
        assert np.max(np.abs(res)) <= RTOL * np.max(np.abs(W_n) + np.abs(s["wext"]))


def test_reaction_of_arm_b_alone_matches_numpy(pair):
    """Base at rest, Arm-a still: the wrench comes from Arm-b's 60 rows only, and is compared on its own scale."""
    model, core = pair
    for s in _states(model, 3, 2):
        qd, qdd = s["qd"].copy(), s["qdd"].copy()
        qd[:7] = qdd[:7] = 0.0
        base = ne.BaseMotion(s["r"], s["R"])
        W_n = ne.reaction_wrench(model, base, s["q"], qd, qdd)
        assert np.max(np.abs(W_n)) > 0.0
        assert close(core.reaction_wrench(base, s["q"], qd, qdd), W_n)


def test_composite_inertia_matches_numpy(pair):
    model, core = pair
    for s in _states(model, 3, 3):
        assert close(core.composite_inertia(s["R"], s["q"]), ne.composite_inertia(model, s["R"], s["q"]))


def test_momentum_and_center_of_mass_match_numpy(pair):
    model, core = pair
    for s in _states(model, 3, 4):
        P_n, L_n = ne.momentum(model, s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        P_c, L_c = core.momentum(s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["hw"])
        assert close(P_c, P_n) and close(L_c, L_n)
        assert close(core.center_of_mass(s["r"], s["R"], s["q"]), ne.center_of_mass(model, s["r"], s["R"], s["q"]))
    assert core.total_mass == pytest.approx(model.total_mass, rel=1e-14)


# ---------------------------------------------------------------- kinematics for the IK

def test_kinematics_and_jacobians_match_numpy(pair):
    model, core = pair
    for s in _states(model, 3, 5):
        r, R, q = s["r"], s["R"], s["q"]
        tip, J_a = core.arm_a_tip_and_jacobian(r, R, q)
        ref = kin.arm_a_tip(model, r, R, q)
        assert np.allclose(tip.p, ref.p, rtol=0, atol=1e-12) and np.allclose(tip.R, ref.R, rtol=0, atol=1e-12)
        assert np.allclose(J_a, kin.arm_a_tip_jacobian(model, r, R, q), rtol=0, atol=1e-12)
        mon, J_b = core.monitoring_pose_and_jacobian(r, R, q)
        ref = kin.monitoring_pose(model, r, R, q)
        assert np.allclose(mon.p, ref.p, rtol=0, atol=1e-12) and np.allclose(mon.R, ref.R, rtol=0, atol=1e-12)
        assert np.allclose(J_b, kin.arm_b_tip_jacobian(model, r, R, q), rtol=0, atol=1e-12)
        tp, ref = core.target_pose(r, R, q), kin.target_pose(model, r, R, q)
        assert np.allclose(tp.p, ref.p, rtol=0, atol=1e-12) and np.allclose(tp.R, ref.R, rtol=0, atol=1e-12)


def test_arm_b_jacobian_is_the_derivative_of_the_monitoring_point():
    """Independent of kinematics.py: central differences of the C pose give the C Jacobian."""
    core = CoreModel()
    p = core.params.mission
    q = np.concatenate([p.arm_a_initial, p.arm_b_initial])
    r, R = np.array([0.1, -0.2, 0.3]), euler_xyz_to_matrix([0.2, -0.1, 0.4])
    J = core.arm_b_tip_jacobian(r, R, q)
    h = 1e-6
    for c in range(10):
        dq = np.zeros(17)
        dq[7 + c] = h
        plus, minus = core.monitoring_pose(r, R, q + dq), core.monitoring_pose(r, R, q - dq)
        # truncation error ~ h^2 |p'''| ~ 1e-12 m, round-off ~ 1e-16 / 1e-6 = 1e-10
        assert np.allclose((plus.p - minus.p) / (2 * h), J[:3, c], rtol=0, atol=1e-8)
        dR = (plus.R - minus.R) / (2 * h) @ core.monitoring_pose(r, R, q).R.T   # = skew(omega)
        assert np.allclose([dR[2, 1], dR[0, 2], dR[1, 0]], J[3:, c], rtol=0, atol=1e-8)


# ---------------------------------------------------------------- model / data

def test_model_and_data_are_plain_memory():
    """FMU state = memcpy: a byte copy of model and data into fresh buffers computes identically."""
    core = CoreModel()
    s = next(_states(build_model(), 1, 6))
    args = (s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["qdd"], s["wext"], s["hw"])
    first = core.base_forward_dynamics(*args)
    clone = CoreModel()
    ctypes.memmove(clone._model, core._model, len(core._model))
    ctypes.memmove(clone._data, core._data, len(core._data))
    assert np.array_equal(clone.base_forward_dynamics(*args), first)
    assert np.array_equal(clone.last_reaction, core.last_reaction)


def test_two_models_with_different_parameters_are_independent():
    ref, heavy = CoreModel(), CoreModel(_general_params())
    s = next(_states(build_model(), 1, 7))
    args = (s["r"], s["R"], s["v"], s["w"], s["q"], s["qd"], s["qdd"], s["wext"], s["hw"])
    a_ref = ref.base_forward_dynamics(*args)
    heavy.base_forward_dynamics(*args)
    assert np.array_equal(ref.base_forward_dynamics(*args), a_ref)


# ---------------------------------------------------------------- parameter validation

def _reject(edit):
    sp = to_sat_params(load_parameters())
    edit(sp)
    with pytest.raises(ParameterError) as info:
        CoreModel(sp)
    return str(info.value)


def test_sat_model_init_names_the_bad_field():
    def neg_mass(sp):
        sp.arm_a_link[3].mass = -1.0
    assert "arm_a_link[3].mass = -1: must be > 0" in _reject(neg_mass)

    def not_pd(sp):
        sp.base.inertia[0] = -5.0
    assert "base.inertia" in _reject(not_pd) and "positive definite" in _reject(not_pd)

    def triangle(sp):        # diag(1, 1, 3): positive definite but no rigid body has it
        sp.arm_b_cross.inertia[:] = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 3e-6]
    msg = _reject(triangle)
    assert "arm_b_cross.inertia" in msg and "triangle inequality" in msg

    def asym(sp):
        sp.target.inertia[1] = 5.0
    assert "target.inertia" in _reject(asym) and "symmetric" in _reject(asym)

    def nan(sp):
        sp.arm_a_dh[2].d = float("nan")
    assert "arm_a_dh[2].d = nan: must be finite" in _reject(nan)

    def inf(sp):
        sp.monitoring_point[1] = float("inf")
    assert "monitoring_point[1] = inf: must be finite" in _reject(inf)


def test_param_fields_cover_the_struct_and_the_shape_is_checked():
    fields = param_fields(load_parameters())
    assert len(fields) * 8 == ctypes.sizeof(to_sat_params(load_parameters()))
    assert fields["arm_a_link[6].mass"] == 20.0 and fields["target.mass"] == 400.0
    d = reference_dict()
    d["arm_b"]["segments"] = 4
    d["mission"]["arm_b_initial_deg"] = d["mission"]["arm_b_initial_deg"][:8]
    with pytest.raises(ParameterError, match="5 segments x 6"):
        CoreModel(load_parameters(d))


# ---------------------------------------------------------------- the compiler helper

def test_compiler_helper_reports_errors_clearly(tmp_path, monkeypatch):
    from satfmu.fmu_src import cc

    bad = tmp_path / "bad.c"
    bad.write_text("int f(void) { return undeclared; }\n")
    with pytest.raises(cc.CompilerError, match="undeclared"):
        cc.compile_shared([bad], tmp_path / "libbad.so")
    assert not (tmp_path / "libbad.so").exists()
    unused = tmp_path / "warn.c"        # a warning is an error under -Werror
    unused.write_text("int f(void) { int x; return 0; }\n")
    with pytest.raises(cc.CompilerError, match="unused"):
        cc.compile_shared([unused], tmp_path / "libwarn.so")
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(cc.CompilerError, match="not an executable"):
        cc.find_compiler()


def test_needs_rebuild_follows_modification_times(tmp_path):
    import os

    from satfmu.fmu_src.cc import needs_rebuild

    src, out = tmp_path / "a.c", tmp_path / "liba.so"
    src.write_text("")
    assert needs_rebuild(out, [src])
    out.write_text("")
    os.utime(src, ns=(1_000_000_000, 1_000_000_000))
    os.utime(out, ns=(2_000_000_000, 2_000_000_000))
    assert not needs_rebuild(out, [src])
    os.utime(src, ns=(3_000_000_000, 3_000_000_000))
    assert needs_rebuild(out, [src])


# ---------------------------------------------------------------- memory safety

@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_core_is_clean_under_valgrind_memcheck():
    """Every core function on random states with an uninitialised sat_data, plus a rejected parameter set:
    no invalid access, no read of uninitialised memory, no leak (the benchmark's C driver)."""
    spec = importlib.util.spec_from_file_location(
        "bench_dynamics", Path(__file__).resolve().parents[1] / "bench" / "bench_dynamics.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    model = build_model()
    status, summary = bench.memcheck(model, bench.random_states(model, np.random.default_rng(8)), calls=8, loops=2)
    assert status == 0, "\n".join(summary)
    assert any("ERROR SUMMARY: 0 errors" in line for line in summary)
