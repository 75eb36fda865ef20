"""Control laws, gains, feedforward and model uncertainty of the BaseController (docs/reference-model.md §8)."""
import numpy as np
import pytest

from satfmu.controller.base_controller import BaseController, ControllerSettings, SettingsError
from satfmu.controller.internal_model import InternalModel, UncertaintyError, scaled_parameters
from satfmu.controller.laws import BACKSTEPPING, PD, backstepping_gains, pd_gains, saturate
from satfmu.plant import build_model, load_parameters
from satfmu.plant.parameters import reference_dict
from satfmu.plant import newton_euler as ne
from satfmu.plant.rotations import euler_xyz_to_matrix


@pytest.fixture(scope="module")
def motion():
    """A base state and joint motion of moderate size (not at rest, not aligned)."""
    rng = np.random.default_rng(7)
    p = load_parameters()
    q = np.concatenate([p.mission.arm_a_initial, p.mission.arm_b_initial]) + rng.normal(0, 0.05, 17)
    return dict(r=rng.normal(0, 1e-3, 3), R=euler_xyz_to_matrix(rng.normal(0, 1e-2, 3)),
                v=rng.normal(0, 1e-3, 3), w=rng.normal(0, 1e-3, 3), q=q,
                qd=rng.normal(0, 0.02, 17), qdd=rng.normal(0, 0.01, 17))


def _raw_controller_and_base():
    """The parameter file's own numbers (not the loaded set's derived kp_bar, kd_bar): controller and base."""
    raw = reference_dict()
    return raw["controller"], float(raw["base"]["mass"]), np.array(raw["base"]["inertia"], dtype=float)


def test_gains_follow_the_rule_of_section_4_3_2(params):
    """Kp = m_b kp_bar, attitude Kp = kp_bar J_b with kp_bar = wn^2, kd_bar = 2 zeta wn (docs/reference-model.md
    §8.2): the base alone under the PD law, M e'' + Kd e' + Kp e = 0, has M^-1 Kp = wn^2 I and
    M^-1 Kd = 2 zeta wn I for the parameter file's wn and zeta (M = m_b I3, J_b)."""
    c = params.controller
    g = pd_gains(params.base.mass, params.base.inertia, c.position.kp_bar, c.position.kd_bar,
                 c.attitude.kp_bar, c.attitude.kd_bar)
    raw, m_b, J_b = _raw_controller_and_base()
    for (Kp, Kd), M, channel in (((g.Kp_p, g.Kd_p), m_b * np.eye(3), raw["position"]),
                                 ((g.Kp_o, g.Kd_o), J_b, raw["attitude"])):
        wn, zeta = channel["wn"], channel["zeta"]
        np.testing.assert_allclose(np.linalg.solve(M, Kp), wn ** 2 * np.eye(3), rtol=0, atol=1e-13 * wn ** 2)
        np.testing.assert_allclose(np.linalg.solve(M, Kd), 2 * zeta * wn * np.eye(3), rtol=0, atol=1e-13 * zeta * wn)
        np.testing.assert_array_equal(Kp, Kp.T)


def test_backstepping_equivalent_gains(params):
    """docs/reference-model.md §8.5: the two-step design per channel of M e'' = u, z1 = e, alpha = -c1 z1,
    z2 = de - alpha, u chosen so that dz2/dt = -c2 z2 - z1, i.e. u = M (-c2 z2 - z1 - c1 de), is the PD
    u = -Kp e - Kd de the code builds (kp_bar 3.035, kd_bar 3.49 in position, 1.154, 6.444 in attitude):
    evaluated on e = I (de = 0) it gives -Kp, on de = I (e = 0) -Kd, with the parameter file's c1, c2."""
    b = params.controller.backstepping
    g = backstepping_gains(params.base.mass, params.base.inertia, b.c1_p, b.c2_p, b.c1_o, b.c2_o)
    raw, m_b, J_b = _raw_controller_and_base()
    bs = raw["backstepping"]

    def design(M, c1, c2, e, de):
        z1 = e
        z2 = de - (-c1 * z1)
        return M @ (-c2 * z2 - z1 - c1 * de)

    I, Z = np.eye(3), np.zeros((3, 3))
    for (Kp, Kd), M, c1, c2 in (((g.Kp_p, g.Kd_p), m_b * I, bs["c1_p"], bs["c2_p"]),
                                ((g.Kp_o, g.Kd_o), J_b, bs["c1_o"], bs["c2_o"])):
        np.testing.assert_allclose(Kp, -design(M, c1, c2, I, Z), rtol=1e-14, atol=1e-14 * np.max(np.abs(Kp)))
        np.testing.assert_allclose(Kd, -design(M, c1, c2, Z, I), rtol=1e-14, atol=1e-14 * np.max(np.abs(Kd)))


def test_limiter_clips_each_axis():
    out = np.empty(3)
    saturate(np.array([5.0, -0.5, -9.0]), np.full(3, -4.0), np.full(3, 4.0), out)
    np.testing.assert_array_equal(out, [4.0, -0.5, -4.0])


def test_feedforward_is_the_numpy_reaction_wrench(params, motion):
    """The C core's Newton-Euler (the FF path) against the independent numpy reference."""
    ff = InternalModel(params).feedforward(motion["r"], motion["R"], motion["v"], motion["w"],
                                           motion["q"], motion["qd"], motion["qdd"]).copy()
    base = ne.BaseMotion(motion["r"], motion["R"], motion["v"], motion["w"])
    ref = ne.reaction_wrench(build_model(params), base, motion["q"], motion["qd"], motion["qdd"])
    np.testing.assert_allclose(ff, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("u", [0.02, 0.05, 0.10, 0.15, -0.05, -0.5])
def test_uncertainty_scales_the_feedforward_exactly(params, motion, u):
    """Newton-Euler is linear in the inertial parameters: (1 + u) times every mass and inertia gives
    (1 + u) times the reaction wrench (u > 0: the model overestimates, u < 0: it underestimates)."""
    args = [motion[k] for k in ("r", "R", "v", "w", "q", "qd", "qdd")]
    ff0 = InternalModel(params, 0.0).feedforward(*args).copy()
    ffu = InternalModel(params, u).feedforward(*args).copy()
    np.testing.assert_allclose(ffu, (1.0 + u) * ff0, rtol=1e-12, atol=1e-15)
    scaled = scaled_parameters(params, 1.0 + u)
    assert scaled.target.mass == pytest.approx((1 + u) * params.target.mass, rel=1e-15)
    np.testing.assert_array_equal(scaled.arm_a.links[3].com, params.arm_a.links[3].com)


def test_bad_uncertainty_is_rejected(params):
    with pytest.raises(UncertaintyError, match=r"model.uncertainty = -1.0: must be in \(-1, 1\)"):
        InternalModel(params, -1.0)
    with pytest.raises(SettingsError, match="model.uncertainty"):
        BaseController(ControllerSettings.from_parameters(uncertainty=float("nan")))


def test_unknown_method_is_rejected():
    with pytest.raises(SettingsError, match=r"method = 4: unknown control law; choose 1 \(FF\+PD\)"):
        BaseController(ControllerSettings.from_parameters(method=4))


def test_one_step_of_each_law(params):
    """The commanded wrench at a deviated, moving base: -sat(ff) - K e - D de, ff only for FF+PD."""
    r, euler = np.array([1e-4, -2e-4, 5e-5]), np.array([1e-4, 2e-4, -3e-4])
    v, w = np.array([1e-5, 0.0, -2e-5]), np.array([0.0, 1e-5, 2e-5])
    t = 12.65                                         # the feedforward's peak
    out = {}
    for method in (1, PD, BACKSTEPPING):
        c = BaseController(ControllerSettings.from_parameters(params, method=method))
        c.initialize()
        o = c.step(t, r, euler, v, w)
        out[method] = (o.cmd_F.copy(), o.cmd_T.copy(), o.ff_F.copy(), o.ff_T.copy(), c.gains)
    F1, T1, ffF, ffT, g = out[1]
    F2, T2, zF, zT, _ = out[PD]
    assert not zF.any() and not zT.any()
    np.testing.assert_allclose(F2, -g.Kp_p @ r - g.Kd_p @ v, rtol=1e-14)
    np.testing.assert_allclose(T2, -g.Kp_o @ euler - g.Kd_o @ w, rtol=1e-14)
    np.testing.assert_allclose(F1, F2 - ffF, rtol=1e-14)
    np.testing.assert_allclose(T1, T2 - ffT, rtol=1e-14)
    # the feedforward (its peak, docs/reference-model.md §9.4: 1.73 N m about z) is the numpy reaction wrench
    # at the measured base and the plan's joints at t (measured 4e-16 of it)
    q, qd, qdd = np.empty(17), np.empty(17), np.empty(17)
    c.plan.joints_at(t, q, qd, qdd)
    ref = ne.reaction_wrench(build_model(params), ne.BaseMotion(r, euler_xyz_to_matrix(euler), v, w), q, qd, qdd)
    np.testing.assert_allclose(np.concatenate([ffF, ffT]), ref, rtol=0, atol=1e-13 * np.max(np.abs(ref)))
    F3, T3, _, _, gb = out[BACKSTEPPING]
    np.testing.assert_allclose(F3, -gb.Kp_p @ r - gb.Kd_p @ v, rtol=1e-14)
    # a tight limiter clips the feedforward (Eq. 30)
    c = BaseController(ControllerSettings.from_parameters(params, ff_limit_torque=0.5))
    c.initialize()
    o = c.step(t, r, euler, v, w)
    np.testing.assert_array_equal(o.ff_T, np.clip(ffT, -0.5, 0.5))
