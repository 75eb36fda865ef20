"""The combined system as a kinematic tree, built from the parameter set.

The tree is the base with two serial chains mounted on it:

* Arm-a: 7 revolute D-H rows; the grasped target is merged into link 7
  (the paper's equivalent-inertia equations, Eq. 18-19);
* Arm-b: 5 segments x 6 universal joints = 60 revolute D-H rows (pitch, yaw,
  pitch, yaw, ...); every row of segment i takes the angle of that segment's
  active pitch or yaw joint (passive joints mirror the active one); the camera
  is merged into the last link.

Active joint vector (17): q = [q_a1..q_a7, p1, y1, ..., p5, y5].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .parameters import Body, DHRow, Parameters, load_parameters
from .rotations import euler_xyz_to_matrix, skew

N_ARM_A = 7


def merge_bodies(b1: Body, b2: Body, R_12: np.ndarray, p_12: np.ndarray) -> Body:
    """Lump body 2 into body 1 (the paper's Eq. 18-19).

    Body 2's frame sits at p_12 with rotation R_12 in body 1's frame. The result
    is expressed in body 1's frame: total mass, combined CoM, and the inertia
    about the combined CoM (rotation of I_2 plus the parallel-axis terms).

    Parameters
    ----------
    b1, b2 : Body
        The two bodies, each in its own frame.
    R_12 : numpy.ndarray
        Body 2's frame's rotation in body 1's frame (3x3).
    p_12 : numpy.ndarray
        Body 2's frame's origin in body 1's frame (m, 3).

    Returns
    -------
    Body
        The lumped body, in body 1's frame.
    """
    m = b1.mass + b2.mass
    c1 = b1.com
    c2 = p_12 + R_12 @ b2.com
    c = (b1.mass * c1 + b2.mass * c2) / m                      # Eq. 18
    I2 = R_12 @ b2.inertia @ R_12.T

    def shift(mass, d):  # parallel-axis term: m (|d|^2 E - d d^T)
        return mass * (d @ d * np.eye(3) - np.outer(d, d))

    inertia = b1.inertia + shift(b1.mass, c1 - c) + I2 + shift(b2.mass, c2 - c)   # Eq. 19
    return Body(m, c, 0.5 * (inertia + inertia.T))


def move_body(body: Body, R: np.ndarray, p: np.ndarray) -> Body:
    """A body expressed in another frame, in which its own frame sits at p with rotation R.

    Parameters
    ----------
    body : Body
        The body, in its own frame.
    R : numpy.ndarray
        Its frame's rotation in the new frame (3x3).
    p : numpy.ndarray
        Its frame's origin in the new frame (m, 3).

    Returns
    -------
    Body
        The same mass; CoM p + R com; inertia R I R^T (symmetrised), both in the new frame.
    """
    inertia = R @ body.inertia @ R.T
    return Body(body.mass, p + R @ body.com, 0.5 * (inertia + inertia.T))


@dataclass(frozen=True)
class Row:
    """One revolute row of a chain: standard D-H constants, the active joint it follows, its body."""
    dh: DHRow
    active: int          # index into the 17-vector of active joints
    body: Body           # CoM and inertia in this row's frame {i}


@dataclass(frozen=True)
class Chain:
    """One kinematic chain (an arm) mounted on the base: its mount and its D-H rows.

    Parameters
    ----------
    name : str
        ``"arm_a"`` or ``"arm_b"``.
    mount_position : numpy.ndarray
        The origin of the chain's frame {0} in the base frame (m).
    mount_rotation : numpy.ndarray
        R_base,mount (3x3).
    rows : tuple of Row
        The D-H rows, base to tip.
    """
    name: str
    mount_position: np.ndarray   # origin of the chain's frame {0} in the base frame
    mount_rotation: np.ndarray   # R_base,mount
    rows: tuple[Row, ...]

    @property
    def active_indices(self) -> list[int]:
        return sorted({row.active for row in self.rows})


@dataclass(frozen=True)
class CombinedSystem:
    """The constant part of the model: base, two chains, target and wheel data (made by :func:`build_model`).

    Parameters
    ----------
    params : Parameters
        The parameter set the model was built from.
    base : Body
        The base body.
    arm_a : Chain
        Arm-a's seven rows; its last body carries the captured target.
    arm_b : Chain
        Arm-b's rows (pitch and yaw per joint of each segment); its last body carries the camera.
    target_in_frame7 : tuple of ndarray
        ``(R_7t, p_7t)``: the target frame's orientation and centroid in Arm-a's frame 7.
    monitoring_point : ndarray
        Arm-b's monitoring point in its last frame.
    wheel_axes : ndarray
        (4, 3) unit axes of the reaction wheels in the base frame.
    wheel_inertia : ndarray
        (4,) the wheels' axial inertias.
    """
    params: Parameters
    base: Body
    arm_a: Chain
    arm_b: Chain
    target_in_frame7: tuple[np.ndarray, np.ndarray]  # (R_7t, p_7t)
    monitoring_point: np.ndarray                      # in Arm-b's last frame
    wheel_axes: np.ndarray                            # (4, 3) unit axes in the base frame
    wheel_inertia: np.ndarray                         # (4,)

    @property
    def chains(self) -> tuple[Chain, Chain]:
        return (self.arm_a, self.arm_b)

    @property
    def n_q(self) -> int:
        return N_ARM_A + self.params.arm_b.n_active

    @property
    def total_mass(self) -> float:
        return self.base.mass + sum(row.body.mass for chain in self.chains for row in chain.rows)

    def coupling_matrix(self) -> np.ndarray:
        """C (60 x 10): Arm-b row angles = C @ q_b (docs/reference-model.md §4.1)."""
        rows = self.arm_b.rows
        C = np.zeros((len(rows), self.params.arm_b.n_active))
        for i, row in enumerate(rows):
            C[i, row.active - N_ARM_A] = 1.0
        return C


def build_model(params: Parameters | None = None) -> CombinedSystem:
    """Build the kinematic tree of the combined system from a parameter set.

    Parameters
    ----------
    params : Parameters or None
        The parameter set; None loads the reference set.

    Returns
    -------
    CombinedSystem
        The model: the target merged into Arm-a's last link, the camera into Arm-b's.
    """
    if params is None:
        params = load_parameters()
    a, b, t = params.arm_a, params.arm_b, params.target

    R_7t = euler_xyz_to_matrix(t.euler_xyz_in_frame7)
    p_7t = t.centroid_in_frame7
    arm_a_bodies = list(a.links)
    arm_a_bodies[-1] = merge_bodies(a.links[-1], t.body(), R_7t, p_7t)
    arm_a = Chain("arm_a", a.mount_position, euler_xyz_to_matrix(a.mount_euler_xyz),
                  tuple(Row(j, i, body) for i, (j, body) in enumerate(zip(a.joints, arm_a_bodies))))

    rows = []
    for seg in range(b.segments):
        for _ in range(b.joints_per_segment):
            rows.append(Row(b.pitch_row, N_ARM_A + 2 * seg, b.cross))
            rows.append(Row(b.yaw_row, N_ARM_A + 2 * seg + 1, b.link))
    last = rows[-1]
    rows[-1] = Row(last.dh, last.active, merge_bodies(last.body, b.camera, np.eye(3), np.zeros(3)))
    arm_b = Chain("arm_b", b.mount_position, euler_xyz_to_matrix(b.mount_euler_xyz), tuple(rows))

    axes = np.array([w.axis for w in params.wheels])
    inertia = np.array([w.inertia for w in params.wheels])
    return CombinedSystem(params, params.base.body(), arm_a, arm_b, (R_7t, p_7t),
                          b.monitoring_point, axes, inertia)


def spatial_inertia_about(body_mass: float, com: np.ndarray, inertia_com: np.ndarray) -> np.ndarray:
    """6x6 spatial inertia of a body about a reference point (all vectors inertial).

    Maps [a_ref; alpha] to [F; tau_ref] for a rigid motion: F = m (a_ref + alpha x c) and
    tau_ref = c x F + I_c alpha (velocity terms aside), with c the CoM relative to the point.

    Parameters
    ----------
    body_mass : float
        The body's mass (kg).
    com : numpy.ndarray
        c, the CoM relative to the reference point (m).
    inertia_com : numpy.ndarray
        I_c, the inertia about the CoM (3x3, inertial axes).

    Returns
    -------
    numpy.ndarray
        The 6x6 spatial inertia.
    """
    S = skew(com)
    M = np.zeros((6, 6))
    M[:3, :3] = body_mass * np.eye(3)
    M[:3, 3:] = -body_mass * S
    M[3:, :3] = body_mass * S
    M[3:, 3:] = inertia_com - body_mass * S @ S
    return M
