"""Model summary: the reference model's headline numbers (``satfmu model``)."""
from __future__ import annotations

import numpy as np

from . import kinematics as kin
from . import newton_euler as ne
from .model import CombinedSystem
from .rotations import euler_zyx_to_matrix


def initial_joints(model: CombinedSystem) -> np.ndarray:
    m = model.params.mission
    return np.concatenate([m.arm_a_initial, m.arm_b_initial])


def wrist_reach(model: CombinedSystem, position, euler_zyx) -> float:
    """Shoulder-to-wrist distance Arm-a needs to hold the target at this pose (base at rest at the origin).

    The wrist centre is frame {7} moved back by d7 along z7 and the shoulder is the
    intersection of axes 1-2-3 (d1 along the mounting normal); both follow from the
    target pose alone, so this checks reachability without solving the IK.
    """
    joints = model.params.arm_a.joints
    R_7t, p_7t = model.target_in_frame7
    R_It = euler_zyx_to_matrix(euler_zyx)
    R_I7 = R_It @ R_7t.T
    p_7 = np.asarray(position) - R_I7 @ p_7t
    wrist = p_7 - joints[6].d * R_I7[:, 2]
    mount = model.arm_a
    shoulder = mount.mount_position + mount.mount_rotation[:, 2] * joints[0].d
    return float(np.linalg.norm(wrist - shoulder))


def summary(model: CombinedSystem) -> dict:
    """The facts of ``satfmu model`` about a model: masses, payload ratios, system CoM and composite inertia at t = 0, Arm-a's reach along the mission.

    Parameters
    ----------
    model : CombinedSystem
        The model.

    Returns
    -------
    dict
        ``mass_kg``, ``payload_ratio``, ``system_com_t0_in_base_m``, the composite inertia and its
        eigenvalues, ``arm_a_reach`` and the rest of the keys :func:`format_summary` reads.
    """
    p = model.params
    q0 = initial_joints(model)
    zero3, eye3 = np.zeros(3), np.eye(3)
    arm_a_mass, arm_b_mass = p.arm_a.mass, p.arm_b.mass
    H = ne.composite_inertia(model, eye3, q0)
    com = ne.center_of_mass(model, zero3, eye3, q0)
    M = model.total_mass
    H_com = H[3:, 3:] - M * (com @ com * eye3 - np.outer(com, com))
    reach_max = p.arm_a.joints[2].d + p.arm_a.joints[4].d
    tau = np.linspace(0.0, 1.0, 601)
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    m = p.mission
    path = [wrist_reach(model, m.target_initial_position + si * (m.target_final_position - m.target_initial_position),
                        m.target_initial_euler_zyx + si * (m.target_final_euler_zyx - m.target_initial_euler_zyx))
            for si in s]
    target = kin.target_pose_vector(model, zero3, eye3, q0)
    J = kin.arm_a_tip_jacobian(model, zero3, eye3, q0)
    return {
        "mass_kg": {"base": p.base.mass, "arm_a": arm_a_mass, "arm_b": arm_b_mass, "target": p.target.mass,
                    "total": M},
        "payload_ratio": {"target_to_base": p.target.mass / p.base.mass,
                          "target_to_robot": p.target.mass / (p.base.mass + arm_a_mass + arm_b_mass),
                          "target_to_total": p.target.mass / M},
        "system_com_t0_in_base_m": com.tolist(),
        "composite_inertia_t0_about_base_com": H.tolist(),
        "composite_inertia_t0_about_system_com_eigenvalues": np.linalg.eigvalsh(H_com).tolist(),
        "arm_a_reach": {"max_shoulder_to_wrist_m": reach_max,
                        "initial_m": path[0], "final_m": path[-1], "max_along_path_m": max(path),
                        "reachable": bool(max(path) < reach_max)},
        "target_from_initial_joints": {"position_error_m": float(np.linalg.norm(target[:3] - m.target_initial_position)),
                                       "euler_error_rad": float(np.max(np.abs(target[3:] - m.target_initial_euler_zyx)))},
        "arm_a_manipulability_t0": float(np.sqrt(np.linalg.det(J @ J.T))),
    }


def format_summary(s: dict) -> str:
    """The text ``satfmu model`` prints for a :func:`summary`.

    Parameters
    ----------
    s : dict
        :func:`summary`'s result.

    Returns
    -------
    str
        The lines of the text.
    """
    mass, ratio, reach = s["mass_kg"], s["payload_ratio"], s["arm_a_reach"]
    H = np.array(s["composite_inertia_t0_about_base_com"])
    lines = [
        "satfmu reference model: DSHDASR + captured target satellite",
        f"  masses (kg): base {mass['base']:.1f}, Arm-a {mass['arm_a']:.1f}, Arm-b {mass['arm_b']:.1f}, "
        f"target {mass['target']:.1f}, total {mass['total']:.1f}",
        f"  payload ratio: target/base {100 * ratio['target_to_base']:.1f} %, "
        f"target/robot {100 * ratio['target_to_robot']:.1f} %, target/total {100 * ratio['target_to_total']:.1f} %",
        "  system CoM at t = 0, base frame (m): [" + ", ".join(f"{x:.4f}" for x in s["system_com_t0_in_base_m"]) + "]",
        "  locked composite inertia about the base CoM at t = 0, [a; alpha] -> [F; T] (SI):",
    ]
    lines += ["    [" + " ".join(f"{(x if abs(x) >= 5e-3 else 0.0):10.2f}" for x in row) + " ]" for row in H]
    eig = s["composite_inertia_t0_about_system_com_eigenvalues"]
    lines += [
        "  principal inertia about the system CoM at t = 0 (kg m^2): " + ", ".join(f"{x:.1f}" for x in eig),
        f"  Arm-a reach: shoulder-to-wrist {reach['initial_m']:.3f} m at t = 0, {reach['final_m']:.3f} m at tf, "
        f"max {reach['max_along_path_m']:.3f} m of {reach['max_shoulder_to_wrist_m']:.3f} m -> "
        + ("reachable" if reach["reachable"] else "NOT reachable"),
        f"  target from the initial joint angles: position error {s['target_from_initial_joints']['position_error_m']:.2e} m, "
        f"angle error {s['target_from_initial_joints']['euler_error_rad']:.2e} rad",
        f"  Arm-a manipulability at t = 0: {s['arm_a_manipulability_t0']:.3f}",
    ]
    return "\n".join(lines)


def robot_summary(robot) -> dict:
    """The facts ``satfmu model --from-urdf`` prints about a :class:`~satfmu.plant.robot.Robot`.

    Parameters
    ----------
    robot : Robot
        The robot (from :func:`satfmu.plant.urdf.load_urdf`).

    Returns
    -------
    dict
        ``name``, ``mass_kg`` (per link and total), ``com_at_zero_in_base_m`` (the whole robot's CoM at
        q = 0), ``joints`` (count per type, and how many are mimics), ``coordinates`` (name and mode of
        each independent joint, in order) and ``frames``.
    """
    from .robot import link_poses

    Rs, ps = link_poses(robot, np.zeros(3), np.eye(3), np.zeros(robot.n_q))
    com = sum(link.mass * (p + R @ link.com) for link, R, p in zip(robot.links, Rs, ps)) / robot.total_mass
    types: dict[str, int] = {}
    for joint in robot.joints:
        types[joint.type] = types.get(joint.type, 0) + 1
    return {
        "name": robot.name,
        "mass_kg": {"links": {link.name: link.mass for link in robot.links}, "total": robot.total_mass},
        "com_at_zero_in_base_m": com.tolist(),
        "joints": {"by_type": types, "mimic": len(robot.joints) - robot.n_q},
        "coordinates": [{"joint": robot.joints[k].name, "type": robot.joints[k].type, "mode": robot.joints[k].mode}
                        for k in robot.independent],
        "frames": [frame.name for frame in robot.frames],
    }


def format_robot_summary(s: dict) -> str:
    """The text ``satfmu model --from-urdf`` prints for a :func:`robot_summary`.

    Parameters
    ----------
    s : dict
        :func:`robot_summary`'s result.

    Returns
    -------
    str
        The lines of the text.
    """
    masses = s["mass_kg"]["links"]
    n_joints = sum(s["joints"]["by_type"].values())
    lines = [
        f"robot {s['name']}: {len(masses)} links (fixed joints merged), {n_joints} moving joints "
        f"({', '.join(f'{n} {t}' for t, n in sorted(s['joints']['by_type'].items()))}; {s['joints']['mimic']} mimic), "
        f"{len(s['coordinates'])} joint coordinates",
        f"  total mass {s['mass_kg']['total']:.6g} kg; CoM at q = 0 in the base frame (m): ["
        + ", ".join(f"{x:.4f}" for x in s["com_at_zero_in_base_m"]) + "]",
        "  link masses (kg): " + ", ".join(f"{name} {m:.6g}" for name, m in masses.items()),
        "  joint coordinates: " + ", ".join(f"{c['joint']} ({c['type']}, {c['mode']})" for c in s["coordinates"]),
        "  frames: " + (", ".join(s["frames"]) or "none"),
    ]
    return "\n".join(lines)
