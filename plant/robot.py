"""A free-floating robot as a tree of rigid bodies: the description the general dynamics core
(``fmu_src/core/sattree.c``) runs on, whatever it came from (a URDF file, :mod:`satfmu.plant.urdf`;
the reference parameter set, :func:`from_parameters`).

Conventions (SI, radians; the same as URDF's, so that a URDF maps onto it one element to one field):

* ``links[0]`` is the floating base (the URDF's root link); its frame is the base frame the FMU's
  base state refers to. Every other link ``links[i]`` (i >= 1) is moved by ``joints[i - 1]``.
* Joints are in topological order: ``joints[k].parent < k + 1`` (a parent comes before its children).
* A joint's child frame at joint value q is ``parent frame * origin * motion(q)``: ``origin`` is the
  constant pose (``origin_R``, ``origin_p``) of the joint frame in the parent link's frame, and
  ``motion`` is a rotation by q about ``axis`` (revolute, continuous) or a translation by q along it
  (prismatic); ``axis`` is a unit vector in the joint (= child link) frame.
* A mimic joint follows another: q = multiplier * q_source + offset. Its source is always an
  independent joint (chains of mimics are resolved when the robot is built); it has no coordinate of
  its own. The independent joints, in the order of ``joints``, are the robot's joint coordinates.
* Each independent joint is either ``"prescribed"`` (q, qd, qdd are inputs) or ``"torque"`` (the
  generalized force is the input; q, qd are states of the forward dynamics). A mimic joint has the
  mode of its source.
* Fixed joints do not appear: the fixed child is merged into the link it hangs on (its mass and
  inertia added), and its frame is kept as a named :class:`Frame` on that link (a tool point, a camera,
  the captured target's centroid), so that poses of it can still be output.
* Link inertia: mass, CoM in the link frame, inertia about the CoM in the link frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kinematics import Pose, dh_transform
from .model import N_ARM_A, build_model, move_body
from .parameters import ParameterError, Parameters, check_inertia
from .rotations import quat_to_matrix, rot_z

#: the joint types of the core (URDF's "continuous" is a revolute joint without limits)
JOINT_TYPES = ("revolute", "continuous", "prismatic")
#: the modes of an independent joint
JOINT_MODES = ("prescribed", "torque")


@dataclass(frozen=True)
class Link:
    """A rigid body of the tree (fixed children already merged into it).

    Parameters
    ----------
    name : str
        The link's name (the URDF link's).
    mass : float
        Mass (kg), > 0.
    com : numpy.ndarray
        CoM in the link frame (m, 3).
    inertia : numpy.ndarray
        Inertia about the CoM in the link frame (kg m^2, 3x3, symmetric positive definite).
    """
    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Mimic:
    """A joint that follows another: q = multiplier * q_source + offset.

    Parameters
    ----------
    source : int
        Index into ``Robot.joints`` of the independent joint followed.
    multiplier : float
        Gain on the source's value (1 for Arm-b's passive rows).
    offset : float
        Offset (rad or m).
    """
    source: int
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Joint:
    """A moving joint: the link it moves, where it sits and how it moves.

    Parameters
    ----------
    name : str
        The joint's name (the URDF joint's); FMU variable names derive from it.
    type : str
        One of :data:`JOINT_TYPES`.
    parent : int
        Index into ``Robot.links`` of the parent link (the child is ``links[k + 1]`` for ``joints[k]``).
    origin_R : numpy.ndarray
        Rotation of the joint frame in the parent link frame (3x3).
    origin_p : numpy.ndarray
        Origin of the joint frame in the parent link frame (m, 3).
    axis : numpy.ndarray
        Unit axis in the joint frame (3).
    mimic : Mimic or None
        Set for a joint that follows another.
    mode : str
        One of :data:`JOINT_MODES` (a mimic joint's is its source's).
    lower, upper, effort, velocity : float
        URDF limits (inf where not given). The tree plant FMU clamps a torque-driven joint's force to
        its effort (``<joint>.tau_max``); position and velocity limits are not enforced.
    """
    name: str
    type: str
    parent: int
    origin_R: np.ndarray
    origin_p: np.ndarray
    axis: np.ndarray
    mimic: Mimic | None = None
    mode: str = "prescribed"
    lower: float = -np.inf
    upper: float = np.inf
    effort: float = np.inf
    velocity: float = np.inf


@dataclass(frozen=True)
class Frame:
    """A named frame fixed in a link (a merged fixed child, or a point of interest).

    Parameters
    ----------
    name : str
        The frame's name.
    link : int
        Index into ``Robot.links`` of the link it is fixed in.
    R : numpy.ndarray
        Its rotation in the link frame (3x3).
    p : numpy.ndarray
        Its origin in the link frame (m, 3).
    """
    name: str
    link: int
    R: np.ndarray
    p: np.ndarray


@dataclass(frozen=True)
class Robot:
    """A free-floating tree robot (see the module docstring for the conventions).

    Parameters
    ----------
    name : str
        The robot's name (the URDF robot's).
    links : tuple of Link
        ``links[0]`` the base, then one per joint.
    joints : tuple of Joint
        ``joints[k]`` moves ``links[k + 1]``, in topological order.
    frames : tuple of Frame
        Named frames fixed in links.
    """
    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    frames: tuple[Frame, ...] = field(default=())

    @property
    def independent(self) -> tuple[int, ...]:
        """Indices into ``joints`` of the independent (non-mimic) joints: the joint coordinates."""
        return tuple(k for k, j in enumerate(self.joints) if j.mimic is None)

    @property
    def n_q(self) -> int:
        """The number of joint coordinates (independent joints)."""
        return len(self.independent)

    @property
    def total_mass(self) -> float:
        """The mass of the whole robot (kg)."""
        return float(sum(link.mass for link in self.links))

    def coupling_matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """The map from joint coordinates to every joint's value: q_all = G @ q + g.

        Returns
        -------
        G : numpy.ndarray
            (len(joints), n_q).
        g : numpy.ndarray
            (len(joints),) the mimic offsets.
        """
        column = {k: c for c, k in enumerate(self.independent)}
        G = np.zeros((len(self.joints), self.n_q))
        g = np.zeros(len(self.joints))
        for k, joint in enumerate(self.joints):
            if joint.mimic is None:
                G[k, column[k]] = 1.0
            else:
                G[k, column[joint.mimic.source]] = joint.mimic.multiplier
                g[k] = joint.mimic.offset
        return G, g


class RobotError(ParameterError):
    """A robot description that breaks the conventions of :mod:`satfmu.plant.robot` (names the element)."""


def validate(robot: Robot) -> Robot:
    """Check a robot against the conventions of this module; return it unchanged.

    Parameters
    ----------
    robot : Robot
        The robot to check.

    Returns
    -------
    Robot
        ``robot`` itself.

    Raises
    ------
    RobotError
        On the first broken rule, naming the link, joint or frame: a name used twice, a joint whose
        parent does not come before it, an unknown type or mode, a non-unit axis, a mimic of a
        mimic or of an unknown joint, a mimic whose mode differs from its source's, crossed limits, a
        non-positive mass or a non-physical inertia, a frame on an unknown link.
    """
    if len(robot.links) != len(robot.joints) + 1:
        raise RobotError(f"robot {robot.name!r}: {len(robot.links)} links for {len(robot.joints)} joints "
                         "(expected one link per joint plus the base)")
    for kind, items in (("link", robot.links), ("joint", robot.joints)):
        seen: set[str] = set()
        for item in items:
            if item.name in seen:
                raise RobotError(f"{kind} {item.name!r}: name used twice")
            seen.add(item.name)
    link_names = {link.name for link in robot.links}
    frame_names: set[str] = set()
    for frame in robot.frames:
        if frame.name in link_names or frame.name in frame_names:
            raise RobotError(f"frame {frame.name!r}: name used twice (frames and links share one namespace, "
                             "as in URDF)")
        frame_names.add(frame.name)
    for link in robot.links:
        if not (np.isfinite(link.mass) and link.mass > 0.0):
            raise RobotError(f"link {link.name!r}: mass must be > 0, got {link.mass!r}")
        if not np.all(np.isfinite(link.com)):
            raise RobotError(f"link {link.name!r}: CoM must be finite, got {np.asarray(link.com).tolist()}")
        try:
            check_inertia(np.asarray(link.inertia, dtype=float).tolist(), f"link {link.name!r}")
        except ParameterError as exc:
            raise RobotError(str(exc)) from None
    for k, joint in enumerate(robot.joints):
        where = f"joint {joint.name!r}"
        if joint.type not in JOINT_TYPES:
            raise RobotError(f"{where}: type {joint.type!r} is not one of {', '.join(JOINT_TYPES)}")
        if not 0 <= joint.parent <= k:
            raise RobotError(f"{where}: parent link index {joint.parent} does not come before its child "
                             f"(link {k + 1}); joints must be in topological order")
        if joint.mode not in JOINT_MODES:
            raise RobotError(f"{where}: mode {joint.mode!r} is not one of {', '.join(JOINT_MODES)}")
        if not joint.lower <= joint.upper:
            raise RobotError(f"{where}: lower limit {joint.lower!r} is above the upper {joint.upper!r}")
        if abs(float(np.linalg.norm(joint.axis)) - 1.0) > 1e-12:
            raise RobotError(f"{where}: axis {np.asarray(joint.axis).tolist()} is not a unit vector")
        R = np.asarray(joint.origin_R, dtype=float)
        if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-12 or np.linalg.det(R) < 0.0:
            raise RobotError(f"{where}: origin_R is not a rotation matrix")
        if joint.mimic is not None:
            src = joint.mimic.source
            if not 0 <= src < len(robot.joints) or src == k:
                raise RobotError(f"{where}: mimic source index {src} is not another joint of the robot")
            source = robot.joints[src]
            if source.mimic is not None:
                raise RobotError(f"{where}: mimics {source.name!r}, itself a mimic (resolve the chain to "
                                 "its independent joint)")
            if joint.mode != source.mode:
                raise RobotError(f"{where}: mode {joint.mode!r} differs from its source {source.name!r}'s "
                                 f"({source.mode!r}); a mimic joint has its source's mode")
    for frame in robot.frames:
        if not 0 <= frame.link < len(robot.links):
            raise RobotError(f"frame {frame.name!r}: link index {frame.link} is not a link of the robot")
    return robot


def link_poses(robot: Robot, r: np.ndarray, R: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics: the pose of every link frame (the Python reference of the core's).

    Parameters
    ----------
    robot : Robot
        The robot.
    r : numpy.ndarray
        The base frame's origin (m, 3, inertial).
    R : numpy.ndarray
        The base attitude (3x3, base to inertial).
    q : numpy.ndarray
        The joint coordinates (``robot.n_q``, the independent joints in order).

    Returns
    -------
    Rs : numpy.ndarray
        (len(links), 3, 3) the links' attitudes.
    ps : numpy.ndarray
        (len(links), 3) their origins.
    """
    G, g = robot.coupling_matrix()
    values = G @ np.asarray(q, dtype=float) + g
    Rs = np.empty((len(robot.links), 3, 3))
    ps = np.empty((len(robot.links), 3))
    Rs[0], ps[0] = R, r
    for k, joint in enumerate(robot.joints):
        Rj = Rs[joint.parent] @ joint.origin_R
        pj = ps[joint.parent] + Rs[joint.parent] @ joint.origin_p
        axis = np.asarray(joint.axis, dtype=float)
        if joint.type == "prismatic":
            Rs[k + 1], ps[k + 1] = Rj, pj + Rj @ (values[k] * axis)
        else:
            half = 0.5 * values[k]   # the rotation by values[k] about axis, as a unit quaternion
            Rs[k + 1], ps[k + 1] = Rj @ quat_to_matrix(np.concatenate([[np.cos(half)], np.sin(half) * axis])), pj
    return Rs, ps


def frame_pose(robot: Robot, r: np.ndarray, R: np.ndarray, q: np.ndarray, name: str) -> Pose:
    """The inertial pose of a link or a named frame at joint coordinates q.

    Parameters
    ----------
    robot : Robot
        The robot.
    r, R : numpy.ndarray
        The base pose (origin, m; attitude, base to inertial).
    q : numpy.ndarray
        The joint coordinates (``robot.n_q``).
    name : str
        A link's or a :class:`Frame`'s name.

    Returns
    -------
    Pose
        The frame's rotation R (frame to inertial) and origin p (inertial); unpacks as ``R, p``.

    Raises
    ------
    RobotError
        If no link or frame has that name.
    """
    Rs, ps = link_poses(robot, r, R, q)
    for i, link in enumerate(robot.links):
        if link.name == name:
            return Pose(Rs[i], ps[i])
    for frame in robot.frames:
        if frame.name == name:
            return Pose(Rs[frame.link] @ frame.R, ps[frame.link] + Rs[frame.link] @ frame.p)
    raise RobotError(f"robot {robot.name!r}: no link or frame named {name!r}")


def from_parameters(params: Parameters | None = None) -> Robot:
    """The reference combined system (docs/reference-model.md) as a :class:`Robot`.

    Built from :func:`satfmu.plant.model.build_model` (the target merged into Arm-a's link 7 and the
    camera into Arm-b's last link, Eq. 18-19). Each standard D-H row T = Rz(q + off) Tz(d) Tx(a)
    Rx(alpha) becomes a joint in URDF form: link frame L_i = {i-1} Rz(q_i + off_i), so the joint's
    origin is C_{i-1} Rz(off_i) with C = Tz(d) Tx(a) Rx(alpha) of the previous row (the chain's mount
    for the first), its axis z, and body i (given in {i} = L_i C_i) is expressed in L_i.

    Joints: ``armA_joint1..7``, then Arm-b's rows in chain order, ``armB_s<s>_uj<j>_pitch`` and
    ``_yaw`` (links ``armA_link<i>``, ``armB_s<s>_uj<j>_cross`` and ``_link``). In each segment the
    first universal joint's pitch and yaw rows are independent and every other row mimics them
    (multiplier 1, offset 0), so the joint coordinates are the reference's active joints,
    q = [qa1..qa7, p1, y1, ..., p5, y5] (docs/reference-model.md §4.1). Every joint is prescribed.
    Frames: ``armA_tip`` (Arm-a's frame {7}), ``target`` (the target's centroid frame),
    ``armB_tip`` (Arm-b's last D-H frame) and ``armB_monitoring`` (the camera's optical centre,
    x = optical axis).

    Parameters
    ----------
    params : Parameters or None
        The parameter set, as :func:`~satfmu.plant.model.build_model` takes it.

    Returns
    -------
    Robot
        The robot, with ``n_q`` = 7 + 2 x segments.
    """
    model = build_model(params)
    links = [Link("base", model.base.mass, np.asarray(model.base.com, dtype=float), np.asarray(model.base.inertia))]
    joints: list[Joint] = []
    frames: list[Frame] = []
    arm_b = model.params.arm_b

    def add_chain(chain, names, limits, sources):
        # C: the constant part of the previous row (the mount for the first row), parent: its link
        R_C, p_C, parent = np.asarray(chain.mount_rotation, dtype=float), np.asarray(chain.mount_position), 0
        for row, (joint_name, link_name), limit, source in zip(chain.rows, names, limits, sources):
            origin_R = R_C @ rot_z(row.dh.theta_offset)
            mimic = None if source is None else Mimic(source)
            joints.append(Joint(joint_name, "revolute", parent, origin_R, np.array(p_C, dtype=float),
                                np.array([0.0, 0.0, 1.0]), mimic, "prescribed", -limit, limit))
            R_C, p_C = dh_transform(0.0, row.dh.a, row.dh.alpha, row.dh.d, 0.0)
            body = move_body(row.body, R_C, p_C)
            links.append(Link(link_name, body.mass, body.com, body.inertia))
            parent = len(links) - 1
        return R_C, p_C

    a_names = [(f"armA_joint{i}", f"armA_link{i}") for i in range(1, N_ARM_A + 1)]
    R_C, p_C = add_chain(model.arm_a, a_names, [j.limit for j in model.params.arm_a.joints], [None] * N_ARM_A)
    R_7t, p_7t = model.target_in_frame7
    frames += [Frame("armA_tip", N_ARM_A, R_C, p_C), Frame("target", N_ARM_A, R_C @ R_7t, p_C + R_C @ p_7t)]

    b_names, sources = [], []
    for s in range(1, arm_b.segments + 1):
        first = len(joints) + len(b_names)   # the index of this segment's first pitch joint
        for j in range(1, arm_b.joints_per_segment + 1):
            for axis_name, body_name, offset in (("pitch", "cross", 0), ("yaw", "link", 1)):
                b_names.append((f"armB_s{s}_uj{j}_{axis_name}", f"armB_s{s}_uj{j}_{body_name}"))
                sources.append(None if j == 1 else first + offset)
    R_C, p_C = add_chain(model.arm_b, b_names, [arm_b.joint_limit] * arm_b.n_rows, sources)
    last = len(links) - 1
    frames += [Frame("armB_tip", last, R_C, p_C),
               Frame("armB_monitoring", last, R_C, p_C + R_C @ model.monitoring_point)]
    return validate(Robot("satfmu_reference", tuple(links), tuple(joints), tuple(frames)))
