"""Channel analysis on analytical plants (no FMU): margins, loop-at-a-time, sensitivity."""
import math

import control as ct
import numpy as np
import pytest
import scipy.linalg

from satfmu.analysis import channels as ch
from satfmu.analysis.sensitivity import PAPER_SENSITIVITY, analyse_sensitivity, normalised_sensitivity, sweep
from satfmu.plant import build_model
from satfmu.plant import newton_euler as ne


@pytest.fixture(scope="module")
def composite(params):
    """The locked composite inertia about the base CoM at t = 0 (numpy reference)."""
    m = params.mission
    return ne.composite_inertia(build_model(params), np.eye(3), np.concatenate([m.arm_a_initial, m.arm_b_initial]))


def hand_gain_margin(kp, kd, M, tau, T):
    """Phase crossover by bisection on the exact phase of (Kd s + Kp)/(M s^2) e^{-sT}/(tau s + 1) (Eq. 47-49)."""
    def excess(w):  # arg L + 180 deg, in rad
        return math.atan2(kd * w, kp) - math.atan(tau * w) - w * T

    lo, hi = 1.0, 1.0
    while excess(hi) > 0.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0.0 else (lo, mid)
    w = 0.5 * (lo + hi)
    mag = math.hypot(kp, kd * w) / (M * w * w) / math.hypot(1.0, tau * w)
    return 1.0 / mag, w


CASES = [  # (channel index, inertia key, lag, delay)
    (0, "m_b", 0.02, 0.01), (5, "J_zz", 0.05, 0.01), (0, "H", 0.02, 0.02), (3, "H", 0.05, 0.01), (5, "J_zz", 0.0, 0.01),
]


def _inertia(params, composite, i, key):
    return {"m_b": params.base.mass, "J_zz": params.base.inertia[2, 2], "H": composite[i, i]}[key]


@pytest.mark.parametrize("i,key,tau,T", CASES)
def test_gain_margin_matches_bisection_on_the_phase(params, composite, i, key, tau, T):
    """python-control (Pade order 6) and our crossover search agree with a bisection on the exact phase.

    The Pade approximant's phase error at w T <= 1.6 is below 1e-10 rad at order 6, far inside 1e-6.
    """
    Kp, Kd = ch.gain_matrices(params)
    M = _inertia(params, composite, i, key)
    asm = ch.LoopAssumptions(thruster_lag_s=tau, wheel_lag_s=tau, delay_s=T, pade_order=6)
    L = ch.decoupled_loop(Kp[i, i], Kd[i, i], M, tau, asm)
    gm_hand, w_hand = hand_gain_margin(Kp[i, i], Kd[i, i], M, tau, T)
    gm_ct, _, _, wpc_ct, _, _ = ct.stability_margins(L)
    ours = ch.loop_margins(L)
    for gm, wpc in ((gm_ct, wpc_ct), (ours["gain_margin"], ours["phase_crossover_rad_s"])):
        assert gm == pytest.approx(gm_hand, rel=1e-6)
        assert wpc == pytest.approx(w_hand, rel=1e-6)


@pytest.mark.parametrize("i,key,tau,T", CASES)
def test_margins_agree_with_python_control(params, composite, i, key, tau, T):
    """Our crossover search reproduces python-control's stability_margins and bandwidth on low-order loops."""
    Kp, Kd = ch.gain_matrices(params)
    asm = ch.LoopAssumptions(thruster_lag_s=tau, wheel_lag_s=tau, delay_s=T)
    L = ch.decoupled_loop(Kp[i, i], Kd[i, i], _inertia(params, composite, i, key), tau, asm)
    gm, pm, sm, wpc, wgc, _ = ct.stability_margins(L)
    ours = ch.loop_margins(L)
    assert ours["gain_margin"] == pytest.approx(gm, rel=1e-9)
    assert ours["phase_margin_deg"] == pytest.approx(pm, rel=1e-9)
    assert ours["phase_crossover_rad_s"] == pytest.approx(wpc, rel=1e-9)
    assert ours["gain_crossover_rad_s"] == pytest.approx(wgc, rel=1e-9)
    assert ours["delay_margin_s"] == pytest.approx(math.radians(pm) / wgc, rel=1e-9)
    assert ours["Ms"] == pytest.approx(1.0 / sm, rel=1e-6)       # ct's sm is located on a frequency grid
    assert ours["bandwidth_rad_s"] == pytest.approx(ct.bandwidth(ct.feedback(L, 1)), rel=1e-6)


def test_pure_second_order_has_infinite_gain_margin(params):
    Kp, Kd = ch.gain_matrices(params)
    for i in range(6):
        entry = ch.decoupled_channel(Kp[i, i], Kd[i, i], 2000.0 if i < 3 else 1000.0, 0.0, None)
        assert math.isinf(entry["gain_margin"]) and math.isnan(entry["phase_crossover_rad_s"])
        assert "infinite" in entry["gain_margin_note"]
        assert 0.0 < entry["phase_margin_deg"] < 90.0 and entry["stable"]


def test_loop_at_a_time_on_a_decoupled_plant_equals_the_siso_channels(params, composite):
    """With a diagonal inertia and diagonal gains the MIMO machinery must give the six SISO loops."""
    H = np.diag(np.diag(composite))
    Kp, Kd = (np.diag(np.diag(K)) for K in ch.gain_matrices(params))
    asm = ch.LoopAssumptions.from_parameters(params)
    mimo = ch.mimo_loops(ch.BasePlant.rigid_body(H), Kp, Kd, asm)
    for i in range(6):
        siso = ch.loop_margins(ch.decoupled_loop(Kp[i, i], Kd[i, i], H[i, i], asm.lag(i), asm))
        multi = ch.loop_margins(mimo.loop(i))
        for key in ("gain_margin", "phase_crossover_rad_s", "phase_margin_deg", "gain_crossover_rad_s", "Ms", "Mt"):
            assert multi[key] == pytest.approx(siso[key], rel=1e-9), key


@pytest.mark.parametrize("model", ["pade", "zoh"])
def test_fast_loop_response_equals_the_state_space_loop(params, composite, model):
    """L_i from 6x6 frequency-response algebra equals the 54-state python-control loop (same mathematics)."""
    asm = ch.LoopAssumptions.from_parameters(params, delay_model=model)
    mimo = ch.mimo_loops(ch.BasePlant.rigid_body(composite), *ch.gain_matrices(params), asm)
    w = np.logspace(-2, 2.4, 40)
    for i in range(6):
        fast = mimo.loop(i)(w)
        ref = ch.as_response(mimo.loop_ss(i))(w)
        assert np.max(np.abs(fast - ref) / np.abs(ref)) < 1e-10


def test_reference_model_margins_and_poles(params, composite):
    """docs/reference-model.md §8.2 (35.6 / 30.3 dB base-only and 37.7 / 49.5 dB composite, one 10 ms delay, no
    lag; closed-loop poles of H e'' + Kd e' + Kp e = 0 between 0.138 and 4.05 rad/s, zeta >= 0.88), each derived
    here: the margins by bisection on the exact phase (no Pade), the poles as the eigenvalues of the pencil
    ([0, E; -Kp, -Kd], [E, 0; 0, H]) with scipy (not the closed-loop state space)."""
    Kp, Kd = ch.gain_matrices(params)
    # the loops' gains are §8.2's rule on the base alone: M_b^-1 Kp = wn^2 E, M_b^-1 Kd = 2 zeta wn E per channel
    c, M_b = params.controller, np.zeros((6, 6))
    M_b[:3, :3], M_b[3:, 3:] = params.base.mass * np.eye(3), params.base.inertia
    for K, rule in ((Kp, lambda g: g.wn ** 2), (Kd, lambda g: 2 * g.zeta * g.wn)):
        want = np.diag([rule(c.position)] * 3 + [rule(c.attitude)] * 3)
        np.testing.assert_allclose(np.linalg.solve(M_b, K), want, rtol=0, atol=1e-13 * np.max(want))
    asm = ch.LoopAssumptions(thruster_lag_s=0.0, wheel_lag_s=0.0, delay_s=0.01)
    for tag, i, M in (("x", 0, params.base.mass), ("yaw", 5, params.base.inertia[2, 2]),
                      ("x_c", 0, composite[0, 0]), ("yaw_c", 5, composite[5, 5])):
        gm = ch.loop_margins(ch.decoupled_loop(Kp[i, i], Kd[i, i], M, 0.0, asm))["gain_margin_db"]
        # measured 3.2e-10 dB apart (the order-6 Pade delay against the exact phase); 1e-8 dB is 30 times that
        assert gm == pytest.approx(20 * math.log10(hand_gain_margin(Kp[i, i], Kd[i, i], M, 0.0, 0.01)[0]),
                                   abs=1e-8), tag
    res = ch.analyse_channels(ch.BasePlant.rigid_body(composite), params, ch.LoopAssumptions.from_parameters(params))
    pure = res["closed_loop"]["pure_second_order"]
    Z, E = np.zeros((6, 6)), np.eye(6)
    poles = scipy.linalg.eigvals(np.block([[Z, E], [-Kp, -Kd]]), np.block([[E, Z], [Z, composite]]))
    pairs = poles[poles.imag > 1e-9 * np.abs(poles)]
    # measured 5e-14 relative at most (two eigenvalue routes); 1e-12 is 20 times that
    assert pure["slowest_rad_s"] == pytest.approx(np.abs(poles).min(), rel=1e-12)
    assert pure["fastest_rad_s"] == pytest.approx(np.abs(poles).max(), rel=1e-12)
    assert pure["min_zeta_complex"] == pytest.approx(np.min(-pairs.real / np.abs(pairs)), rel=1e-12)
    assert res["closed_loop"]["stable"]
    for name, entry in res["channels"].items():
        assert math.isfinite(entry["gain_margin"]) and entry["gain_margin_db"] > 20.0, name
        assert entry["stable"] and entry["Ms"] < 1.5


def test_zoh_loop_is_close_to_a_half_period_delay(params):
    """A zero-order hold lags like a delay of T/2: the phase margin (at w T ~ 0.03) agrees to 0.01 deg; the
    gain margin (at w T ~ 1, where the hold's sinc magnitude, -0.3 dB, and aliasing enter) to 0.5 dB."""
    Kp, Kd = ch.gain_matrices(params)
    for i, M, tau in ((0, params.base.mass, 0.02), (5, params.base.inertia[2, 2], 0.05)):
        z = ch.loop_margins(ch.decoupled_loop(Kp[i, i], Kd[i, i], M, tau, ch.LoopAssumptions(delay_model="zoh")))
        h = ch.loop_margins(ch.decoupled_loop(Kp[i, i], Kd[i, i], M, tau, ch.LoopAssumptions(delay_s=0.005)))
        assert z["phase_margin_deg"] == pytest.approx(h["phase_margin_deg"], abs=0.01)
        assert z["gain_margin_db"] == pytest.approx(h["gain_margin_db"], abs=0.5)


def test_dominant_mode_definitions():
    z, w, kind = ch.dominant_mode([-1 + 1j, -1 - 1j, -50])
    assert (z, w, kind) == (pytest.approx(1 / math.sqrt(2)), pytest.approx(math.sqrt(2)), "complex pair")
    z, w, kind = ch.dominant_mode([-0.5, -8.0, -50.0])
    assert (z, w, kind) == (pytest.approx(8.5 / (2 * 2.0)), pytest.approx(2.0), "two real poles")
    assert ch.dominant_mode([-0.1, -9 + 1j, -9 - 1j])[:2] == (None, None)


@pytest.fixture(scope="module")
def sensitivity(params):
    return analyse_sensitivity(params, ch.LoopAssumptions.from_parameters(params))


@pytest.mark.parametrize("group", ["position", "attitude"])
def test_normalised_sensitivities_match_the_paper(sensitivity, group):
    """Eq. 50-55: (M/zeta) dzeta/dM = (M/wn) dwn/dM = -1/2, here from python-control's closed-loop poles.
    The numbers are central differences of pole positions in ln M, measured within 1.2e-12 of -1/2:
    tolerance 1e-9."""
    s = sensitivity[group]
    assert s["dzeta_rel"] == pytest.approx(PAPER_SENSITIVITY, rel=1e-9)
    assert s["dwn_rel"] == pytest.approx(PAPER_SENSITIVITY, rel=1e-9)
    # +10 % mass (inertia) lowers both by about 5 % (exactly 1 - 1.1^-1/2 = 4.65 %)
    assert s["plus10pct_change_zeta"] == pytest.approx(1.1 ** -0.5 - 1.0, rel=1e-9)
    pure = s["curves"]["pure_second_order"]
    np.testing.assert_allclose(pure["zeta"] / s["zeta0"], (1.0 + pure["delta"]) ** -0.5, rtol=1e-9)
    np.testing.assert_allclose(pure["wn"] / s["wn0_rad_s"], (1.0 + pure["delta"]) ** -0.5, rtol=1e-9)


def test_sensitivity_on_the_composite_channels_is_also_minus_one_half(params, composite):
    """The -1/2 does not depend on the nominal inertia: each channel of the real plant gives it too."""
    Kp, Kd = ch.gain_matrices(params)
    for i in range(6):
        dz, dw = normalised_sensitivity(Kp[i, i], Kd[i, i], composite[i, i], 0.0, None)
        assert dz == pytest.approx(-0.5, rel=0.01) and dw == pytest.approx(-0.5, rel=0.01)


def test_lag_moves_the_position_sensitivity_away_from_one_half(params):
    """With the 20 ms thruster lag the critically damped position pair is no longer the whole closed loop:
    its sensitivity differs from -1/2 by more than the 1e-8 of the pure model (physics, not round-off)."""
    Kp, Kd = ch.gain_matrices(params)
    asm = ch.LoopAssumptions.from_parameters(params)
    dz, dw = normalised_sensitivity(Kp[0, 0], Kd[0, 0], params.base.mass, asm.lag(0), asm)
    assert abs(dz + 0.5) > 1e-3 and abs(dw + 0.5) > 1e-3
    assert -0.7 < dz < -0.5 and -0.7 < dw < -0.5


def test_bad_assumptions_are_rejected(params):
    with pytest.raises(ch.AnalysisError, match="thruster_lag_s"):
        ch.LoopAssumptions(thruster_lag_s=-0.01)
    with pytest.raises(ch.AnalysisError, match="delay_model"):
        ch.LoopAssumptions(delay_model="exact")
    with pytest.raises(ch.AnalysisError, match="pade_order"):
        ch.LoopAssumptions(pade_order=0)
    with pytest.raises(ch.AnalysisError, match="sample period"):
        ch.LoopAssumptions(delay_model="zoh", delay_s=0.0)
    with pytest.raises(ch.AnalysisError, match="M > 0"):
        ch.decoupled_loop(1.0, 1.0, -1.0, 0.0, None)
    with pytest.raises(ch.AnalysisError, match="BasePlant.B"):
        ch.BasePlant(np.zeros((12, 12)), np.zeros((12, 5)), np.eye(12), np.zeros((12, 6)))
    with pytest.raises(ch.AnalysisError, match="deltas"):
        sweep(1.0, 1.0, 1.0, 0.0, None, deltas=[-1.5])


def test_our_margins_are_python_controls_on_the_frequency_response_of_every_channel(params, composite):
    """The six loop-at-a-time channels of the full composite-inertia plant (PD law, lags, Pade delay)
    against python-control's stability_margins on ct.frd of the same loop on a 20000-point grid: it
    interpolates between samples, we refine on the exact response, so the two differ by the grid's
    interpolation error, measured 1.7e-13 (1.6e-9 at 2000 points); tolerance 1e-11."""
    Kp, Kd = ch.gain_matrices(params)
    asm = ch.LoopAssumptions.from_parameters(params)
    mimo = ch.mimo_loops(ch.BasePlant.rigid_body(composite), Kp, Kd, asm)
    w = np.logspace(-3, 4, 20000)
    for i in range(6):
        L = mimo.loop(i)
        ours = ch.loop_margins(L)
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(ct.frd(L(w), w))
        assert gm == pytest.approx(ours["gain_margin"], rel=1e-11)
        assert pm == pytest.approx(ours["phase_margin_deg"], rel=1e-11)
        assert wpc == pytest.approx(ours["phase_crossover_rad_s"], rel=1e-11)
        assert wgc == pytest.approx(ours["gain_crossover_rad_s"], rel=1e-11)
