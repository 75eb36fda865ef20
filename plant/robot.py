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
        URDF limits (inf where not given); the dynamics do not enforce them.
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
