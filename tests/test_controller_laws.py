"""Control laws, gains, feedforward and model uncertainty of the BaseController (docs/reference-model.md §8)."""
import numpy as np
import pytest

from satfmu.controller.base_controller import BaseController, ControllerSettings, SettingsError
from satfmu.controller.internal_model import InternalModel, UncertaintyError, scaled_parameters
from satfmu.controller.laws import BACKSTEPPING, PD, backstepping_gains, pd_gains, saturate
from satfmu.plant import build_model, load_parameters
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


def test_gains_follow_the_rule_of_section_4_3_2(params):
    """Kp = m_b kp_bar, attitude Kp = kp_bar J_b; the table of docs/reference-model.md §8.2."""
    c = params.controller
    g = pd_gains(params.base.mass, params.base.inertia, c.position.kp_bar, c.position.kd_bar,
                 c.attitude.kp_bar, c.attitude.kd_bar)
    np.testing.assert_allclose(g.Kp_p, 3380.0 * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(g.Kd_p, 5200.0 * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(g.Kp_o, [[774.4, -7.68, 5.12], [-7.68, 761.6, -3.84], [5.12, -3.84, 691.2]], rtol=1e-12)
    np.testing.assert_allclose(g.Kd_o, [[5808, -57.6, 38.4], [-57.6, 5712, -28.8], [38.4, -28.8, 5184]], rtol=1e-12)


def test_backstepping_equivalent_gains(params):
    """docs/reference-model.md §8.5: u = -M[(1 + c1 c2) e + (c1 + c2) de] is a PD with kp_bar = 3.035,
    kd_bar = 3.49 (position) and 1.154, 6.444 (attitude)."""
    b = params.controller.backstepping
    g = backstepping_gains(params.base.mass, params.base.inertia, b.c1_p, b.c2_p, b.c1_o, b.c2_o)
    m, J = params.base.mass, params.base.inertia
    np.testing.assert_allclose(g.Kp_p, m * 3.035 * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(g.Kd_p, m * 3.49 * np.eye(3), rtol=1e-12)
    np.testing.assert_allclose(g.Kp_o, 1.15408 * J, rtol=1e-12)
    np.testing.assert_allclose(g.Kd_o, 6.444 * J, rtol=1e-12)
    # the two-step design: z1 = e, alpha = -c1 z1, z2 = de - alpha; u chosen so that
    # dz2/dt = -c2 z2 - z1, i.e. u = M (-c2 z2 - z1 - c1 de) (with M e'' = u)
    e, de = np.array([1e-4, -2e-4, 3e-5]), np.array([-1e-5, 4e-6, 2e-5])
    z1 = e
    z2 = de - (-b.c1_p * z1)
    u = m * (-b.c2_p * z2 - z1 - b.c1_p * de)
    np.testing.assert_allclose(-g.Kp_p @ e - g.Kd_p @ de, u, rtol=1e-12)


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
    # the reference model's feedforward peaks (docs/reference-model.md §9.4): 0.31/0.36/0.23 N and 0.25/0.82/1.73 N m
    assert np.max(np.abs(ffT)) == pytest.approx(1.73, abs=0.01)
    F3, T3, _, _, gb = out[BACKSTEPPING]
    np.testing.assert_allclose(F3, -gb.Kp_p @ r - gb.Kd_p @ v, rtol=1e-14)
    # a tight limiter clips the feedforward (Eq. 30)
    c = BaseController(ControllerSettings.from_parameters(params, ff_limit_torque=0.5))
    c.initialize()
    o = c.step(t, r, euler, v, w)
    np.testing.assert_array_equal(o.ff_T, np.clip(ffT, -0.5, 0.5))
