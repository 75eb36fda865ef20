"""URDF in and out: a URDF file as a :class:`~satfmu.plant.robot.Robot`, and a Robot as a URDF file.

Reading uses yourdfpy: it is maintained, parses with lxml, and builds its data classes without
loading meshes or a trimesh scene graph (``load_meshes=False``, ``build_scene_graph=False``), which
is all the dynamics need; urdf_parser_py reports most problems as printed warnings and carries on,
and urchin (the urdfpy fork) loads the meshes unless told to defer them. yourdfpy's own reader falls back
to a recovering XML parser (and only logs) on broken XML, so the file is first parsed strictly here,
and what the dynamics do not use (visual, collision, material, transmission, gazebo elements) is
dropped before yourdfpy reads it, so that a broken mesh reference cannot stop a load.

What :func:`load_urdf` makes of a URDF:

* the root link is the floating base; revolute, continuous and prismatic joints move links;
  floating and planar joints are refused (unsupported);
* a fixed joint's child is merged into the link it hangs on (masses and inertias combined exactly,
  :func:`satfmu.plant.model.merge_bodies`, the paper's Eq. 18-19), recursively, and its frame is kept
  as a :class:`~satfmu.plant.robot.Frame` named after the child link; a moving joint hanging on a
  fixed child gets the composed origin;
* a link moved by a joint must have mass, its own ``<inertial>`` or a fixed child's; a massless
  link on a moving joint (a massless leaf, or an intermediate link of a gimbal) is refused, since
  the dynamics core gives every moving link a mass; a massless fixed child is a frame;
* the ``<inertial>`` origin (xyz, rpy) is honoured: the CoM is its xyz, the inertia is turned from
  the rpy frame into the link frame;
* a mimic joint follows an independent joint: chains of mimics are resolved (multipliers and
  offsets composed), loops refused;
* joints are ordered parents first, otherwise in the file's order;
* limits: a missing or +-1.7976931348623157e308 (the largest double) bound is infinite.

:func:`to_urdf_string` writes every link with an ``<inertial>`` at its CoM (rpy 0, full inertia),
every joint with origin xyz/rpy, axis, limit and mimic, and every frame as a massless link on a
fixed joint named ``<frame>_frame``, so that reading it back restores the robot (with lxml directly:
yourdfpy's writer drops ``<mimic>``, and floats are written with ``repr``, exactly). Infinite limits are
written as the largest double (URDF parsers such as urdfdom require finite effort and velocity). The
joint modes are not part of URDF: :func:`load_urdf` takes them as an argument. Reading and writing
are one module because each is the other's inverse on the same conventions (frames as massless links
on fixed joints, infinity as the largest double), which are then stated once.
"""
from __future__ import annotations

import heapq
import io
import math
import sys
from pathlib import Path

import numpy as np
from lxml import etree

from satfmu.errors import OutputError

from .model import merge_bodies, move_body
from .parameters import Body, ParameterError, check_inertia, read_text_file
from .robot import JOINT_MODES, JOINT_TYPES, Frame, Joint, Link, Mimic, Robot, RobotError, validate
from .rotations import matrix_to_rpy

#: how an infinite limit is written (and, with inf, read): the largest double
UNLIMITED = sys.float_info.max
#: the child elements the dynamics use; the others are dropped before parsing
_USED = {"link": ("inertial",), "joint": ("parent", "child", "origin", "axis", "limit", "mimic")}
#: numeric attributes checked before yourdfpy reads them: tag -> (attribute, count, required)
_NUMBERS = {
    "origin": (("xyz", 3, False), ("rpy", 3, False)),
    "axis": (("xyz", 3, False),),
    "mass": (("value", 1, True),),
    "inertia": tuple((a, 1, True) for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
    "limit": tuple((a, 1, False) for a in ("lower", "upper", "effort", "velocity")),
    "mimic": (("multiplier", 1, False), ("offset", 1, False)),
}
_UNSUPPORTED = ("floating", "planar")


class UrdfError(ParameterError):
    """A URDF file that cannot be read as a robot: the message names the file and the element."""


def _check_numbers(element, where: str, path: Path) -> None:
    for attribute, count, required in _NUMBERS.get(element.tag, ()):
        text = element.get(attribute)
        if text is None:
            if required:
                raise UrdfError(f"{path}: {where} <{element.tag}>: no {attribute} attribute")
            continue
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            values = []
        finite = element.tag == "limit" or all(math.isfinite(v) for v in values)
        if len(values) != count or not finite:
            raise UrdfError(f"{path}: {where} <{element.tag}> {attribute}={text!r}: expected {count} finite "
                            f"number{'s' if count > 1 else ''}")


def _prepare(root, path: Path) -> None:
    """Check the elements yourdfpy would trip on (naming them) and drop what the dynamics ignore."""
    if root.tag != "robot":
        raise UrdfError(f"{path}: the root element is <{root.tag}>, not <robot>")
    if not root.get("name"):
        raise UrdfError(f"{path}: <robot> has no name attribute")
    for child in list(root):
        if child.tag not in _USED:
            root.remove(child)
            continue
        name = child.get("name")
        if not name:
            raise UrdfError(f"{path}: a <{child.tag}> has no name attribute (line {child.sourceline})")
        where = f"{child.tag} {name!r}"
        for sub in list(child):
            if sub.tag not in _USED[child.tag]:
                child.remove(sub)
        if child.tag == "joint":
            if not child.get("type"):
                raise UrdfError(f"{path}: {where}: no type attribute")
            for end in ("parent", "child"):
                sub = child.find(end)
                if sub is None or not sub.get("link"):
                    raise UrdfError(f"{path}: {where}: no <{end} link=...>")
            mimic = child.find("mimic")
            if mimic is not None and not mimic.get("joint"):
                raise UrdfError(f"{path}: {where} <mimic>: no joint attribute")
        else:
            inertial = child.find("inertial")
            for part in ("mass", "inertia") if inertial is not None else ():
                if inertial.find(part) is None:
                    raise UrdfError(f"{path}: {where} <inertial>: no <{part}>")
        for element in child.iter():
            _check_numbers(element, where, path)


def _parse(text: str, path: Path):
    import yourdfpy   # imported here: the tree core and the CLI load without it

    try:
        root = etree.fromstring(text.encode("utf-8"), etree.XMLParser(remove_blank_text=True,
                                                                      resolve_entities=False))
    except etree.XMLSyntaxError as exc:
        raise UrdfError(f"{path}: not valid XML: {exc.msg}") from None
    _prepare(root, path)
    try:
        return yourdfpy.URDF.load(io.BytesIO(etree.tostring(root)), build_scene_graph=False,
                                  build_collision_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False).robot
    except Exception as exc:   # yourdfpy raises what its parsing steps raise; ours is one kind
        raise UrdfError(f"{path}: yourdfpy cannot read it: {type(exc).__name__}: {exc}") from None


def _inertial_body(link, path: Path) -> Body | None:
    """The link's declared mass properties in its own frame, or None for a massless link."""
    inertial = link.inertial
    if inertial is None:
        return None
    where = f"link {link.name!r} <inertial>"
    mass = float(inertial.mass)
    inertia = np.asarray(inertial.inertia, dtype=float)
    if mass < 0.0:
        raise UrdfError(f"{path}: {where}: mass {mass!r} is negative")
    if mass == 0.0:
        if np.any(inertia != 0.0):
            raise UrdfError(f"{path}: {where}: mass 0 with a non-zero inertia is not a physical body")
        return None
    try:
        check_inertia(inertia.tolist(), f"{path}: {where}")
    except ParameterError as exc:
        raise UrdfError(str(exc)) from None
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    return move_body(Body(mass, np.zeros(3), inertia), origin[:3, :3], origin[:3, 3])


def _add_body(acc: Body | None, body: Body | None, R: np.ndarray, p: np.ndarray) -> Body | None:
    """Merge ``body`` (its frame at (R, p) in acc's frame) into ``acc``; None is a massless body."""
    if body is None:
        return acc
    if acc is None:
        return move_body(body, R, p)
    return merge_bodies(acc, body, R, p)


def _tree(urdf, path: Path):
    """The root's name and, per link, the joint that has it as child (refusing non-trees)."""
    links = {}
    for link in urdf.links:
        if link.name in links:
            raise UrdfError(f"{path}: link {link.name!r}: defined twice")
        links[link.name] = link
    parent_joint, joint_names = {}, set()
    for joint in urdf.joints:
        if joint.name in joint_names:
            raise UrdfError(f"{path}: joint {joint.name!r}: defined twice")
        joint_names.add(joint.name)
        for end in (joint.parent, joint.child):
            if end not in links:
                raise UrdfError(f"{path}: joint {joint.name!r}: link {end!r} is not defined")
        if joint.child in parent_joint:
            raise UrdfError(f"{path}: link {joint.child!r} has two parents (joints "
                            f"{parent_joint[joint.child].name!r} and {joint.name!r}); a URDF is a tree")
        parent_joint[joint.child] = joint
    roots = [name for name in links if name not in parent_joint]
    if not roots:
        raise UrdfError(f"{path}: no root link: every link is a joint's child, so the joints form a cycle")
    if len(roots) > 1:
        raise UrdfError(f"{path}: several root links ({', '.join(map(repr, roots))}); a URDF robot is one tree")
    return roots[0], links, parent_joint


def _resolve_mimics(urdf_joints, index: dict[str, int], path: Path) -> dict[str, tuple[int, float, float]]:
    """Per mimic joint: its independent source's index and the composed multiplier and offset."""
    by_name = {j.name: j for j in urdf_joints}
    resolved = {}
    for joint in urdf_joints:
        if joint.mimic is None or joint.name not in index:
            continue
        multiplier, offset, chain, current = 1.0, 0.0, [joint.name], joint
        while current.mimic is not None:
            source = current.mimic.joint
            if source not in by_name:
                raise UrdfError(f"{path}: joint {current.name!r} <mimic>: joint {source!r} is not defined")
            if source not in index:
                raise UrdfError(f"{path}: joint {current.name!r} <mimic>: joint {source!r} is fixed; "
                                "a mimic follows a moving joint")
            if source in chain:
                raise UrdfError(f"{path}: joint {joint.name!r} <mimic>: mimic loop "
                                f"{' -> '.join(chain + [source])}")
            m, o = float(current.mimic.multiplier), float(current.mimic.offset)
            multiplier, offset = multiplier * m, multiplier * o + offset
            chain.append(source)
            current = by_name[source]
        resolved[joint.name] = (index[current.name], multiplier, offset)
    return resolved


def _limits(joint) -> tuple[float, float, float, float]:
    def value(x, default):
        if x is None:
            return default
        x = float(x)
        return math.copysign(math.inf, x) if abs(x) >= UNLIMITED else x

    limit = joint.limit
    if limit is None:
        return -math.inf, math.inf, math.inf, math.inf
    lower, upper = (-math.inf, math.inf) if joint.type == "continuous" else \
        (value(limit.lower, -math.inf), value(limit.upper, math.inf))
    return lower, upper, value(limit.effort, math.inf), value(limit.velocity, math.inf)


def _check_modes(modes: dict[str, str], default_mode: str, urdf_joints, path: Path) -> None:
    by_name = {j.name: j for j in urdf_joints}
    for name, mode in [("default_mode", default_mode)] + sorted(modes.items()):
        if mode not in JOINT_MODES:
            raise UrdfError(f"{path}: mode of {name!r}: {mode!r} is not one of {', '.join(JOINT_MODES)}")
    for name in modes:
        joint = by_name.get(name)
        if joint is None:
            raise UrdfError(f"{path}: modes: no joint named {name!r}")
        if joint.type == "fixed":
            raise UrdfError(f"{path}: modes: joint {name!r} is fixed: it has no mode")
        if joint.mimic is not None:
            raise UrdfError(f"{path}: modes: joint {name!r} mimics {joint.mimic.joint!r} and has its "
                            "source's mode; set the mode of the independent joint")


def load_urdf(path: str | Path, modes: dict[str, str] | None = None, default_mode: str = "prescribed") -> Robot:
    """Read a URDF file as a :class:`~satfmu.plant.robot.Robot` (see the module docstring for the rules).

    Parameters
    ----------
    path : str or Path
        The URDF file.
    modes : dict of str to str, optional
        Joint name -> ``"prescribed"`` or ``"torque"``, for independent moving joints only.
    default_mode : str, optional
        The mode of every independent joint not in ``modes`` (default ``"prescribed"``).

    Returns
    -------
    Robot
        The robot, fixed joints merged, mimics resolved, validated.

    Raises
    ------
    UrdfError
        On an unreadable or invalid file, naming the element: invalid XML, no or several roots, a
        cycle, a link with two parents, a moving link without mass, a non-physical inertia, an
        unsupported or unknown joint type, a zero axis, a mimic loop or a mimic of an unknown joint,
        an unknown mode or a mode for a joint that cannot have one.
    """
    path = Path(path)
    urdf = _parse(read_text_file(path, "URDF file", UrdfError), path)
    modes = dict(modes or {})
    _check_modes(modes, default_mode, urdf.joints, path)
    root, links, _ = _tree(urdf, path)
    for joint in urdf.joints:
        if joint.type in _UNSUPPORTED:
            raise UrdfError(f"{path}: joint {joint.name!r}: type {joint.type!r} is not supported (the root "
                            "is the free-floating base; joints are revolute, continuous, prismatic or fixed)")
        if joint.type != "fixed" and joint.type not in JOINT_TYPES:
            raise UrdfError(f"{path}: joint {joint.name!r}: unknown type {joint.type!r}")

    # walk parents first, otherwise in file order: (owner link index, pose in the owner's frame) per URDF link
    order = {id(j): n for n, j in enumerate(urdf.joints)}
    children: dict[str, list] = {}
    for joint in urdf.joints:
        children.setdefault(joint.parent, []).append(joint)
    placed = {root: (0, np.eye(3), np.zeros(3))}
    bodies = [_inertial_body(links[root], path)]
    moving, frames, heap = [], [], [(order[id(j)], j.name, j) for j in children.get(root, [])]
    heapq.heapify(heap)
    while heap:
        _, _, joint = heapq.heappop(heap)
        owner, R_p, p_p = placed[joint.parent]
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        R_o, p_o = R_p @ origin[:3, :3], p_p + R_p @ origin[:3, 3]
        body = _inertial_body(links[joint.child], path)
        if joint.type == "fixed":
            placed[joint.child] = (owner, R_o, p_o)
            frames.append(Frame(joint.child, owner, R_o, p_o))
            bodies[owner] = _add_body(bodies[owner], body, R_o, p_o)
        else:
            placed[joint.child] = (len(bodies), np.eye(3), np.zeros(3))
            moving.append((joint, owner, R_o, p_o))
            bodies.append(body)
        for child in children.get(joint.child, []):
            heapq.heappush(heap, (order[id(child)], child.name, child))
    cycle = [name for name in links if name not in placed]
    if cycle:
        raise UrdfError(f"{path}: links {', '.join(map(repr, cycle))} form a cycle (not reachable from the "
                        f"root {root!r})")

    index = {joint.name: k for k, (joint, *_) in enumerate(moving)}
    mimics = _resolve_mimics(urdf.joints, index, path)
    robot_links, robot_joints = [], []
    names = [root] + [joint.child for joint, *_ in moving]
    for i, (name, body) in enumerate(zip(names, bodies)):
        if body is None:
            what = "the root" if i == 0 else f"moved by joint {moving[i - 1][0].name!r}"
            raise UrdfError(f"{path}: link {name!r} ({what}): no mass (no <inertial>, and no fixed child has "
                            "one); give it an <inertial> or attach it by a fixed joint")
        robot_links.append(Link(name, float(body.mass), np.asarray(body.com, dtype=float), body.inertia))
    for joint, owner, R_o, p_o in moving:
        axis = np.asarray(joint.axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise UrdfError(f"{path}: joint {joint.name!r} <axis>: the axis is zero")
        mimic = None
        if joint.name in mimics:
            source, multiplier, offset = mimics[joint.name]
            mimic = Mimic(source, multiplier, offset)
        source_name = moving[mimic.source][0].name if mimic else joint.name
        lower, upper, effort, velocity = _limits(joint)
        robot_joints.append(Joint(joint.name, joint.type, owner, R_o, p_o, axis / norm, mimic,
                                  modes.get(source_name, default_mode), lower, upper, effort, velocity))
    try:
        return validate(Robot(urdf.name, tuple(robot_links), tuple(robot_joints), tuple(frames)))
    except RobotError as exc:
        raise UrdfError(f"{path}: {exc}") from None


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def _finite(x: float) -> float:
    return math.copysign(UNLIMITED, x) if math.isinf(x) else float(x)


def to_urdf_string(robot: Robot) -> str:
    """The robot as URDF text (see the module docstring for what is written).

    Parameters
    ----------
    robot : Robot
        The robot (validated first).

    Returns
    -------
    str
        The URDF document.

    Raises
    ------
    UrdfError
        If the robot breaks the conventions (:func:`satfmu.plant.robot.validate`) or a frame's fixed
        joint name, ``<frame>_frame``, is already a joint's.
    """
    try:
        validate(robot)
    except RobotError as exc:
        raise UrdfError(f"robot {robot.name!r} cannot be written as URDF: {exc}") from None
    root = etree.Element("robot", name=robot.name)
    E = etree.SubElement
    for link in robot.links:
        inertial = E(E(root, "link", name=link.name), "inertial")
        E(inertial, "origin", xyz=_numbers(link.com), rpy="0 0 0")
        E(inertial, "mass", value=repr(float(link.mass)))
        I = np.asarray(link.inertia, dtype=float)
        E(inertial, "inertia", ixx=repr(float(I[0, 0])), ixy=repr(float(I[0, 1])), ixz=repr(float(I[0, 2])),
          iyy=repr(float(I[1, 1])), iyz=repr(float(I[1, 2])), izz=repr(float(I[2, 2])))
    for frame in robot.frames:
        E(root, "link", name=frame.name)

    def joint_element(name, type_, parent, child, R, p):
        element = E(root, "joint", name=name, type=type_)
        E(element, "parent", link=parent)
        E(element, "child", link=child)
        E(element, "origin", xyz=_numbers(p), rpy=_numbers(matrix_to_rpy(np.asarray(R, dtype=float))))
        return element

    for k, joint in enumerate(robot.joints):
        element = joint_element(joint.name, joint.type, robot.links[joint.parent].name, robot.links[k + 1].name,
                                joint.origin_R, joint.origin_p)
        E(element, "axis", xyz=_numbers(joint.axis))
        limit = {"effort": repr(_finite(joint.effort)), "velocity": repr(_finite(joint.velocity))}
        if joint.type != "continuous":
            limit = {"lower": repr(_finite(joint.lower)), "upper": repr(_finite(joint.upper)), **limit}
        E(element, "limit", **limit)
        if joint.mimic is not None:
            E(element, "mimic", joint=robot.joints[joint.mimic.source].name,
              multiplier=repr(float(joint.mimic.multiplier)), offset=repr(float(joint.mimic.offset)))
    joint_names = {joint.name for joint in robot.joints}
    for frame in robot.frames:
        name = f"{frame.name}_frame"
        if name in joint_names:
            raise UrdfError(f"frame {frame.name!r}: its fixed joint's name {name!r} is already a joint's")
        joint_element(name, "fixed", robot.links[frame.link].name, frame.name, frame.R, frame.p)
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="utf-8").decode("utf-8")


def write_urdf(robot: Robot, path: str | Path) -> Path:
    """Write the robot as a URDF file.

    Parameters
    ----------
    robot : Robot
        The robot.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    UrdfError
        As :func:`to_urdf_string`.
    OutputError
        If the file cannot be written.
    """
    path = Path(path)
    text = to_urdf_string(robot)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the URDF file ({exc.strerror or exc})") from None
    return path
