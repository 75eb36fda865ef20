"""Pinocchio as the independent reference for the general tree core (tests/test_tree_pinocchio.py).

A :class:`PinReference` wraps a Pinocchio model of a free-floating robot (a ``JointModelFreeFlyer``
root) and answers in the conventions of :mod:`satfmu.plant.robot` and the core: the base state is
the base frame's origin r (inertial), its attitude R (base to inertial), the origin's velocity v
and the angular velocity w (both inertial axes); the base acceleration is
``[classical acceleration of the origin; angular acceleration]`` in inertial axes; an external base
wrench is ``[F; T]`` with T about the base frame's origin, inertial axes; momentum is P and L about
the inertial origin.

Pinocchio's free flyer works in the base's local frame instead: q = [r, quaternion (x, y, z, w)],
nu = [R^T v, R^T w] (the body twist), its derivative nu_dot the spatial acceleration in the local
frame; external forces are given per joint in the joint's local frame. The conversions are
:meth:`PinReference.configuration`, :meth:`PinReference.velocity` and :func:`classical_base_acceleration`.

Mimic joints: Pinocchio's URDF mimic support refuses a mimic whose source comes later in its
depth-first order (tests/robots/prismatic_mimic.urdf), so the model is built without mimic joints
(every moving joint free) and the couplings q_all = G q + g are read from the URDF here, chains
resolved, and imposed by the velocity map T = diag(I6, G): the constrained dynamics are the
projection T^T (M T x_dd + nle - J^T f_ext) = [0; u] (d'Alembert: the coupling forces do no work).

Two ways to build one: :func:`from_urdf` (Pinocchio's URDF parser) and :func:`from_reference_parameters`
(the reference combined system built from the parameter set's D-H rows directly with Pinocchio's
joints and inertias, independently of :func:`satfmu.plant.robot.from_parameters`).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin


class PinReference:
    """A free-floating Pinocchio model with the joint couplings of the robot it stands for.

    Parameters
    ----------
    model : pinocchio.Model
        The model: joint 1 a free flyer carrying the base, every other joint one degree of freedom.
    mimics : dict
        Joint name -> (source name, multiplier, offset) for the mimic joints; a source may itself
        be a mimic (chains are resolved here).
    """

    def __init__(self, model: pin.Model, mimics: dict[str, tuple[str, float, float]], wheels: bool = True):
        model.gravity = pin.Motion.Zero()   # in orbit: no gravity field in the dynamics
        if wheels:
            _add_wheels(model)
        self.model = model
        self.data = model.createData()
        names = [model.names[i] for i in range(2, model.njoints)]
        resolved = {name: _resolve(name, mimics) for name in names}
        #: the independent joints' names, in Pinocchio's (depth-first) order: the coordinates q
        self.independent = [name for name in names if resolved[name][0] == name and name not in WHEELS]
        #: the virtual wheels' names (the last coordinates of the internal vector), or none
        self.wheels = list(WHEELS) if wheels else []
        column = {name: c for c, name in enumerate(self.independent + self.wheels)}
        #: the map from [q; wheel rates] to every joint's value, in Pinocchio's velocity order
        self.G = np.zeros((model.nv - 6, len(column)))
        self.g = np.zeros(model.nv - 6)
        for i in range(2, model.njoints):
            if model.joints[i].nv != 1:
                raise ValueError(f"joint {model.names[i]!r}: {model.joints[i].nv} degrees of freedom")
            source, multiplier, offset = resolved[model.names[i]]
            row = model.joints[i].idx_v - 6
            self.G[row, column[source]] = multiplier
            self.g[row] = offset
        #: the velocity map nu = T [base twist; qd; wheel rates]
        self.T = np.zeros((model.nv, 6 + len(column)))
        self.T[:6, :6] = np.eye(6)
        self.T[6:, 6:] = self.G

    @property
    def n_q(self) -> int:
        """The number of joint coordinates."""
        return len(self.independent)

    def _rates(self, qd: np.ndarray, h_wheels: np.ndarray | None) -> np.ndarray:
        """[qd; wheel rates]: a virtual wheel's axial inertia is 1 kg m^2, so its rate is its momentum."""
        wheels = np.zeros(len(self.wheels)) if h_wheels is None else np.asarray(h_wheels, dtype=float)
        if h_wheels is not None and not self.wheels:
            raise ValueError("h_wheels given to a reference built without wheels")
        return np.concatenate([np.asarray(qd, dtype=float), wheels])

    def configuration(self, r: np.ndarray, R: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector for base pose (r, R) and joint coordinates q (wheels at 0)."""
        values = self.G @ np.concatenate([q, np.zeros(len(self.wheels))]) + self.g
        config = np.empty(self.model.nq)
        config[:7] = pin.SE3ToXYZQUAT(pin.SE3(np.asarray(R, dtype=float), np.asarray(r, dtype=float)))
        for i in range(2, self.model.njoints):
            joint = self.model.joints[i]
            value = values[joint.idx_v - 6]
            if joint.nq == 2:   # a continuous joint (unbounded revolute): (cos q, sin q)
                config[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                config[joint.idx_q] = value
        return config

    def velocity(self, R: np.ndarray, v: np.ndarray, w: np.ndarray, qd: np.ndarray,
                 h_wheels: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio's velocity vector: the base twist in the base frame, then every joint's rate."""
        return self.T @ np.concatenate([R.T @ v, R.T @ w, self._rates(qd, h_wheels)])

    def _fext(self, R: np.ndarray, wrench: np.ndarray | None) -> list:
        """The external wrench [F; T] (inertial axes, T about the base origin) as Pinocchio's forces."""
        forces = [pin.Force.Zero() for _ in range(self.model.njoints)]
        if wrench is not None:
            forces[1] = pin.Force(R.T @ wrench[:3], R.T @ wrench[3:])
        return forces

    def forward_dynamics(self, r, R, v, w, q, qd, u, torque, wrench=None, h_wheels=None):
        """Base and joint accelerations, each joint prescribed or torque-driven.

        Parameters
        ----------
        r, R, v, w : numpy.ndarray
            The base state (module docstring).
        q, qd : numpy.ndarray
            The joint coordinates and rates (in ``self.independent`` order).
        u : numpy.ndarray
            Per joint: its acceleration if prescribed, its generalized force if torque-driven.
        torque : numpy.ndarray of bool
            Which joints are torque-driven.
        wrench : numpy.ndarray or None
            External wrench on the base [F; T].
        h_wheels : numpy.ndarray or None
            The wheels' spin momentum relative to the base (base frame), held constant: the
            virtual wheels turn at that rate with zero relative acceleration.

        Returns
        -------
        acc : numpy.ndarray
            The base acceleration [classical linear; angular], inertial axes.
        qdd : numpy.ndarray
            Every joint's acceleration (the prescribed ones are their inputs).
        nu_dot : numpy.ndarray
            Pinocchio's acceleration vector (for the self-checks).
        """
        n_w = len(self.wheels)
        torque = np.concatenate([np.asarray(torque, dtype=bool), np.zeros(n_w, dtype=bool)])
        u = np.concatenate([np.asarray(u, dtype=float), np.zeros(n_w)])
        config, nu = self.configuration(r, R, q), self.velocity(R, v, w, qd, h_wheels)
        known = np.concatenate([np.zeros(6), np.where(torque, 0.0, u)])
        bias = self.T.T @ pin.rnea(self.model, self.data, config, nu, self.T @ known, self._fext(R, wrench))
        unknown = np.concatenate([np.ones(6, dtype=bool), torque])
        M = pin.crba(self.model, self.data, config)
        M = np.triu(M) + np.triu(M, 1).T     # crba fills the upper triangle only
        A = (self.T.T @ M @ self.T)[np.ix_(unknown, unknown)]
        rhs = np.concatenate([np.zeros(6), u[torque]]) - bias[unknown]
        x_dd = known.copy()
        x_dd[unknown] = np.linalg.solve(A, rhs)
        nu_dot = self.T @ x_dd
        return classical_base_acceleration(R, nu[:6], x_dd[:6]), x_dd[6:6 + self.n_q], nu_dot

    def aba(self, r, R, v, w, q, qd, tau, wrench=None):
        """Pinocchio's articulated-body algorithm (every joint torque-driven).

        Only for a reference without mimic joints or wheels, where nu is the free coordinates' rate.

        Returns
        -------
        acc : numpy.ndarray
            The base acceleration [classical linear; angular], inertial axes.
        qdd : numpy.ndarray
            The joint accelerations.
        """
        if self.wheels or not np.array_equal(self.G, np.eye(self.n_q)):
            raise ValueError("aba: the reference has mimic joints or wheels")
        config, nu = self.configuration(r, R, q), self.velocity(R, v, w, qd)
        nu_dot = pin.aba(self.model, self.data, config, nu, np.concatenate([np.zeros(6), tau]),
                         self._fext(R, wrench))
        return classical_base_acceleration(R, nu[:6], nu_dot[:6]), nu_dot[6:]

    def momentum(self, r, R, v, w, q, qd, h_wheels=None):
        """Linear momentum P and angular momentum L about the inertial origin (inertial axes).

        The sum over the bodies of their spatial momenta moved to the world frame.
        """
        config, nu = self.configuration(r, R, q), self.velocity(R, v, w, qd, h_wheels)
        pin.forwardKinematics(self.model, self.data, config, nu)
        total = pin.Force.Zero()
        for i in range(1, self.model.njoints):
            total += self.data.oMi[i].act(self.model.inertias[i] * self.data.v[i])
        return total.linear.copy(), total.angular.copy()

    def centroidal_momentum(self, r, R, v, w, q, qd, h_wheels=None):
        """P and L about the inertial origin from Pinocchio's centroidal momentum (about the CoM), shifted."""
        config, nu = self.configuration(r, R, q), self.velocity(R, v, w, qd, h_wheels)
        hg = pin.computeCentroidalMomentum(self.model, self.data, config, nu)
        return hg.linear.copy(), hg.angular + np.cross(self.data.com[0], hg.linear)

    def momentum_rate(self, config, nu, nu_dot):
        """dP/dt and dL/dt (about the inertial origin) from Pinocchio's centroidal momentum rate."""
        pin.computeCentroidalMomentumTimeVariation(self.model, self.data, config, nu, nu_dot)
        dhg = self.data.dhg
        # L_O = L_G + c x P, and c_dot x P = c_dot x m c_dot = 0
        return dhg.linear.copy(), dhg.angular + np.cross(self.data.com[0], dhg.linear)

    def frame_pose(self, r, R, q, name):
        """(R, p) of the frame ``name`` in the inertial frame (``framesForwardKinematics``)."""
        pin.framesForwardKinematics(self.model, self.data, self.configuration(r, R, q))
        frame = self.data.oMf[self.model.getFrameId(name)]
        return frame.rotation.copy(), frame.translation.copy()

    def has_frame(self, name: str) -> bool:
        """Whether the model has a frame of that name."""
        return self.model.existFrame(name)


#: three virtual reaction wheels on the base's axes, 1 kg m^2 each (see :func:`_add_wheels`)
WHEELS = ("virtual_wheel_x", "virtual_wheel_y", "virtual_wheel_z")


def _add_wheels(model: pin.Model) -> None:
    """Three massless wheels spinning about the base axes, their axial inertia taken out of the base.

    The core takes the wheels' spin momentum h relative to the base as an input (their inertia is
    part of the base's); here a wheel is a joint: with axial inertia 1 kg m^2 its rate is its
    momentum, and the base's inertia is lowered by the identity so that the locked system is
    unchanged. The wheels' accelerations are prescribed zero (h held constant).
    """
    base = model.inertias[1]
    model.inertias[1] = pin.Inertia(base.mass, base.lever, base.inertia - np.eye(3))
    for name, joint, axis in zip(WHEELS, (pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ()), np.eye(3)):
        wheel = model.addJoint(1, joint, pin.SE3.Identity(), name)
        model.appendBodyToJoint(wheel, pin.Inertia(0.0, np.zeros(3), np.diag(axis)), pin.SE3.Identity())


def classical_base_acceleration(R: np.ndarray, twist: np.ndarray, nu_dot: np.ndarray) -> np.ndarray:
    """The free flyer's local spatial acceleration as the origin's classical acceleration, inertial axes.

    With p_dot = R v_l, w = R w_l: p_ddot = R (v_l_dot + w_l x v_l) and w_dot = R w_l_dot.

    Parameters
    ----------
    R : numpy.ndarray
        The base attitude.
    twist : numpy.ndarray
        The base's local twist [v_l; w_l].
    nu_dot : numpy.ndarray
        Its derivative [v_l_dot; w_l_dot].

    Returns
    -------
    numpy.ndarray
        [p_ddot; w_dot], inertial axes.
    """
    return np.concatenate([R @ (nu_dot[:3] + np.cross(twist[3:], twist[:3])), R @ nu_dot[3:]])


def _resolve(name: str, mimics: dict[str, tuple[str, float, float]]) -> tuple[str, float, float]:
    """A joint's independent source and the composed multiplier and offset (itself, 1, 0 if free)."""
    multiplier, offset, seen = 1.0, 0.0, {name}
    while name in mimics:
        name, m, o = mimics[name]
        if name in seen:
            raise ValueError(f"mimic loop through {name!r}")
        seen.add(name)
        # q = m_outer (m q_src + o) + o_outer
        multiplier, offset = multiplier * m, multiplier * o + offset
    return name, multiplier, offset


def urdf_mimics(path) -> dict[str, tuple[str, float, float]]:
    """The mimic tags of a URDF file: joint name -> (source name, multiplier, offset)."""
    mimics = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        tag = joint.find("mimic")
        if tag is not None:
            mimics[joint.get("name")] = (tag.get("joint"), float(tag.get("multiplier", 1.0)),
                                         float(tag.get("offset", 0.0)))
    return mimics


def from_urdf(path, wheels: bool = True) -> PinReference:
    """The Pinocchio reference of a URDF file on a free-floating base (mimic joints imposed by G).

    Parameters
    ----------
    path : str or pathlib.Path
        The URDF file.
    wheels : bool
        Whether to add the virtual wheels (:func:`_add_wheels`).

    Returns
    -------
    PinReference
        Its model (fixed joints become frames of Pinocchio's; every link and fixed joint has a frame).
    """
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return PinReference(model, urdf_mimics(path), wheels)


def _xyz(angles: np.ndarray) -> np.ndarray:
    """Rx(a) Ry(b) Rz(c) (X-Y-Z Euler, docs/reference-model.md §1), from Pinocchio's exponential map."""
    a, b, c = angles
    return pin.exp3(np.array([a, 0.0, 0.0])) @ pin.exp3(np.array([0.0, b, 0.0])) @ pin.exp3(np.array([0.0, 0.0, c]))


def _dh(row) -> pin.SE3:
    """The constant part Tz(d) Tx(a) Rx(alpha) of a standard D-H row."""
    return (pin.SE3(np.eye(3), np.array([0.0, 0.0, row.d])) * pin.SE3(np.eye(3), np.array([row.a, 0.0, 0.0]))
            * pin.SE3(pin.exp3(np.array([row.alpha, 0.0, 0.0])), np.zeros(3)))


def _rz(angle: float) -> pin.SE3:
    return pin.SE3(pin.exp3(np.array([0.0, 0.0, angle])), np.zeros(3))


def _inertia(body) -> pin.Inertia:
    return pin.Inertia(body.mass, np.asarray(body.com, dtype=float), np.asarray(body.inertia, dtype=float))


def from_reference_parameters(params, wheels: bool = True) -> PinReference:
    """The reference combined system (docs/reference-model.md) as a Pinocchio model, from its D-H rows.

    Each row i turns about z of frame {i-1}: its Pinocchio joint is a revolute-z joint placed at
    {i-1} Rz(offset_i) in the previous joint's frame, and the row's body (given in {i}) is appended
    to it through Tz(d) Tx(a) Rx(alpha). The target and the camera are appended to the last joint
    of their arm by Pinocchio (not merged by the project's code). Joint names follow
    :func:`satfmu.plant.robot.from_parameters` (``armA_joint<i>``, ``armB_s<s>_uj<j>_pitch/_yaw``);
    Arm-b's rows after a segment's first universal joint mimic it. Frames ``armA_tip``, ``target``,
    ``armB_tip`` and ``armB_monitoring`` as there.

    Parameters
    ----------
    params : satfmu.plant.parameters.Parameters
        The parameter set.
    wheels : bool
        Whether to add the virtual wheels (:func:`_add_wheels`).

    Returns
    -------
    PinReference
        The reference.
    """
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(base, _inertia(params.base.body()), pin.SE3.Identity())
    mimics = {}

    def chain(mount_position, mount_euler, rows):
        """rows: (joint name, D-H row, body); returns the last joint and its {n} frame."""
        parent, placement = base, pin.SE3(_xyz(mount_euler), np.asarray(mount_position, dtype=float))
        for name, row, body in rows:
            parent = model.addJoint(parent, pin.JointModelRZ(), placement * _rz(row.theta_offset), name)
            constant = _dh(row)
            model.appendBodyToJoint(parent, constant.act(_inertia(body)), pin.SE3.Identity())
            placement = constant
        return parent, placement

    a = params.arm_a
    last_a, frame7 = chain(a.mount_position, a.mount_euler_xyz,
                           [(f"armA_joint{i + 1}", row, body) for i, (row, body) in enumerate(zip(a.joints, a.links))])
    t = params.target
    target = frame7 * pin.SE3(_xyz(t.euler_xyz_in_frame7), np.asarray(t.centroid_in_frame7, dtype=float))
    model.appendBodyToJoint(last_a, target.act(_inertia(t.body())), pin.SE3.Identity())

    b = params.arm_b
    rows = []
    for s in range(1, b.segments + 1):
        for j in range(1, b.joints_per_segment + 1):
            for axis, row, body in (("pitch", b.pitch_row, b.cross), ("yaw", b.yaw_row, b.link)):
                name = f"armB_s{s}_uj{j}_{axis}"
                rows.append((name, row, body))
                if j > 1:
                    mimics[name] = (f"armB_s{s}_uj1_{axis}", 1.0, 0.0)
    last_b, tip_b = chain(b.mount_position, b.mount_euler_xyz, rows)
    model.appendBodyToJoint(last_b, tip_b.act(_inertia(b.camera)), pin.SE3.Identity())

    monitoring = tip_b * pin.SE3(np.eye(3), np.asarray(b.monitoring_point, dtype=float))
    for name, joint, placement in (("armA_tip", last_a, frame7), ("target", last_a, target),
                                   ("armB_tip", last_b, tip_b), ("armB_monitoring", last_b, monitoring)):
        model.addFrame(pin.Frame(name, joint, placement, pin.FrameType.OP_FRAME))
    return PinReference(model, mimics, wheels)
