"""The BaseController in closed loop with the plant model, without FMUs.

The plant is the free-floating combined system with prescribed joint motion
(base forward dynamics of the C core or of the independent numpy reference),
the actuators summed straight from the layout, attitude as a quaternion,
classical RK4.
"""
import numpy as np
import pytest

from satfmu.controller.base_controller import BaseController, ControllerSettings
from satfmu.plant import build_model, load_parameters
from satfmu.plant import newton_euler as ne
from satfmu.plant.cdynamics import CoreModel
from satfmu.plant.rotations import matrix_to_euler_xyz, quat_derivative, quat_to_matrix


class ClosedLoop:
    """Base state x = [r, quaternion, v, w, h_wheels] driven by a controller.

    continuous=True: the controller is evaluated at every RK4 stage, the plant's
    joints follow the controller's joint outputs at that instant (a continuous-time
    loop: what the feedforward is meant to cancel, it sees exactly).
    continuous=False: sampled control as in the co-simulation: outputs computed at
    the step's start and held, the joints extrapolated with constant acceleration.
    """

    def __init__(self, controller, plant="c", disturbance=False):
        p = controller.params
        self.controller = controller
        self.params = p
        self.dirs = np.array([t.direction for t in p.thrusters])
        self.levers = np.cross(np.array([t.position for t in p.thrusters]), self.dirs)
        self.axes = np.array([w.axis for w in p.wheels])
        self.disturbance = disturbance
        if plant == "c":
            core = CoreModel(p)
            self.forward = core.base_forward_dynamics
        else:
            model = build_model(p)
            self.forward = lambda *a: ne.base_forward_dynamics(model, *a)

    def commands(self, t, x):
        R = quat_to_matrix(x[3:7])
        o = self.controller.step(t, x[:3], matrix_to_euler_xyz(R), x[7:10], x[10:13])
        return o.thrust.copy(), o.wheel_tau.copy(), o.q.copy(), o.qd.copy(), o.qdd.copy()

    def derivative(self, t, x, u):
        thrust, wheel_tau, q, qd, qdd = u
        R = quat_to_matrix(x[3:7])
        F0 = thrust @ self.dirs
        T0 = thrust @ self.levers - wheel_tau @ self.axes
        W = np.concatenate([R @ F0, R @ T0])
        if self.disturbance:
            W = W + self.params.disturbance.wrench(t)
        acc = self.forward(x[:3], R, x[7:10], x[10:13], q, qd, qdd, W, x[13:16])
        return np.concatenate([x[7:10], quat_derivative(x[3:7], x[10:13]), acc, wheel_tau @ self.axes])

    def run(self, t0, t1, h, continuous=True):
        """Max |deviation| of [r; X-Y-Z Euler] over the run (signed value of the largest magnitude)."""
        x = np.zeros(16)
        x[3] = 1.0
        worst = np.zeros(6)
        for k in range(int(round((t1 - t0) / h))):
            t = t0 + k * h
            if continuous:
                def f(tt, xx):
                    return self.derivative(tt, xx, self.commands(tt, xx))
            else:
                thrust, wheel_tau, q, qd, qdd = self.commands(t, x)

                def f(tt, xx):
                    s = tt - t
                    return self.derivative(tt, xx, (thrust, wheel_tau, q + qd * s + 0.5 * qdd * s * s,
                                                    qd + qdd * s, qdd))
            k1 = f(t, x)
            k2 = f(t + h / 2, x + h / 2 * k1)
            k3 = f(t + h / 2, x + h / 2 * k2)
            k4 = f(t + h, x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[3:7] /= np.linalg.norm(x[3:7])
            e = np.concatenate([x[:3], matrix_to_euler_xyz(quat_to_matrix(x[3:7]))])
            bigger = np.abs(e) > np.abs(worst)
            worst[bigger] = e[bigger]
        return worst


def controller(**settings):
    c = BaseController(ControllerSettings.from_parameters(load_parameters(), **settings))
    c.initialize()
    return c


def test_feedforward_cancels_the_coupling_c_plant():
    """Perfect model, no disturbance: FF+PD keeps the base still to round-off through the
    feedforward's peak (t = 12.65 s); PD alone lets the arms push the base by ~0.1 mm."""
    ffpd = ClosedLoop(controller(method=1)).run(0.0, 20.0, 0.05)
    pd = ClosedLoop(controller(method=2)).run(0.0, 20.0, 0.05)
    assert np.max(np.abs(ffpd)) < 1e-12, ffpd
    assert np.all(np.abs(pd[:3]) > 3e-5), pd          # metres
    assert np.all(np.abs(pd[3:]) > 1e-4), pd          # radians


def test_feedforward_cancels_the_coupling_numpy_plant():
    """The same against the independent numpy Newton-Euler plant (short window at the peak):
    the C core's feedforward cancels what the numpy model says the arms do."""
    ffpd = ClosedLoop(controller(method=1), plant="numpy").run(12.0, 13.0, 0.05)
    pd = ClosedLoop(controller(method=2), plant="numpy").run(12.0, 13.0, 0.05)
    assert np.max(np.abs(ffpd)) < 1e-12, ffpd
    assert np.min(np.abs(pd)) > 1e-7, pd


def predicted(method: int) -> tuple[list, list]:
    """The linearised prediction of this design (docs/reference-model.md §9.5), max base deviations in mm
    and degrees, as analysis/paper_reference.json records it (the one copy the paper's tables use too)."""
    from satfmu.analysis.paper import reference_values

    pred = reference_values()["prediction"]["table4"][{1: "ffpd", 2: "pd", 3: "backstepping"}[method]]
    return pred["base_pos_mm"], pred["base_att_deg"]


@pytest.mark.parametrize("method", [1, 2, 3])
def test_sampled_loop_with_disturbance_matches_the_reference_prediction(method):
    """The full mission at the 10 ms control period with the reference disturbance. The reference
    model predicts these maxima with a linearised model (docs/reference-model.md §9.5); its §8.1 says
    that feeding the measured (instead of the desired) base motion to the feedforward changes them by
    up to 10 %."""
    worst = ClosedLoop(controller(method=method), disturbance=True).run(0.0, 60.0, 0.01, continuous=False)
    pos_mm, att_deg = np.abs(worst[:3]) * 1e3, np.degrees(np.abs(worst[3:]))
    want_pos, want_att = predicted(method)
    np.testing.assert_allclose(pos_mm, want_pos, rtol=0.10)
    np.testing.assert_allclose(att_deg, want_att, rtol=0.10)
