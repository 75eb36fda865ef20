"""ctypes binding of the general tree core (``fmu_src/core/sattree.c``, issue 16).

The shared library is built on demand with the project's compiler helper (:mod:`satfmu.fmu_src.cc`) into
``lib/libsattree.so`` of the build folder (:func:`satfmu.fmu_src.build_dir`) and rebuilt when a source is
newer, as :mod:`satfmu.plant.cdynamics` does for the reference core.

:class:`TreeDynamics` holds one C model built from a :class:`~satfmu.plant.robot.Robot` and its
workspace. Its calls take the base state as the core does: ``r`` the origin of the base (root link) frame,
``R`` base to inertial, ``v`` the velocity of that origin, ``w`` the angular velocity (inertial); joint
coordinates are the robot's independent joints in order (``robot.n_q``). See ``fmu_src/core/sattree.h``
for the conventions. :func:`reference_st_params` is the reference robot's description made in C (the
CombinedSystem plant FMU's route), :func:`to_st_params` any robot's made in Python.

It is one module because it is one binding: the ctypes mirrors of ``st_params``, the library's sources and
signatures and :class:`TreeDynamics`'s calls change together with ``sattree.h``.
"""
from __future__ import annotations

import ctypes
import re
from pathlib import Path

import numpy as np

from ..fmu_src import CORE_DIR
from .cdynamics import CoreLibrary, SatBase, SatParams, to_sat_params
from .parameters import ParameterError, Parameters, load_parameters
from .kinematics import Pose
from .robot import Robot

#: the tree core and the model it runs on; a plant FMU on the tree core compiles these
TREE_SOURCES = (CORE_DIR / "sattree.c", CORE_DIR / "sattree_model.c")
TREE_HEADERS = (CORE_DIR / "sattree.h", CORE_DIR / "spatial.h", CORE_DIR / "core_msg.h", CORE_DIR / "core_check.h",
                CORE_DIR / "core_api.h")
#: the reference robot (sat_params) as a tree description, on satdyn's model (its checks and lumped bodies);
#: compiled with the tree core (the headers are those beyond TREE_HEADERS)
REFERENCE_SOURCES = (CORE_DIR / "sattree_reference.c", CORE_DIR / "satdyn_model.c")
REFERENCE_HEADERS = (CORE_DIR / "sattree_reference.h", CORE_DIR / "satdyn.h")
LIBRARY_NAME = "libsattree.so"
#: the capacity of the library this module builds (sattree.h's defaults)
MAX_JOINTS, MAX_FRAMES = 128, 32
#: the core's joint types, modes and forward-dynamics methods (sattree.h)
TYPE_CODES = {"revolute": 0, "continuous": 0, "prismatic": 1}
MODE_CODES = {"prescribed": 0, "torque": 1}
METHOD_CODES = {"auto": 0, "rnea": 1, "aba": 2, "crba": 3}

_d3, _d9 = ctypes.c_double * 3, ctypes.c_double * 9


class StBody(ctypes.Structure):
    """``st_body``: mass, CoM and inertia about the CoM, in the link frame."""
    _fields_ = [("mass", ctypes.c_double), ("com", _d3), ("inertia", _d9)]


class StJoint(ctypes.Structure):
    """``st_joint_params``: one joint and the body of the link it moves."""
    _fields_ = [("parent", ctypes.c_int), ("type", ctypes.c_int), ("mode", ctypes.c_int),
                ("mimic_source", ctypes.c_int), ("mimic_multiplier", ctypes.c_double),
                ("mimic_offset", ctypes.c_double), ("origin_R", _d9), ("origin_p", _d3), ("axis", _d3),
                ("child", StBody)]


class StFrame(ctypes.Structure):
    """``st_frame_params``: a named frame fixed in a link."""
    _fields_ = [("link", ctypes.c_int), ("R", _d9), ("p", _d3)]


class StParams(ctypes.Structure):
    """``st_params``: the raw robot description the core's model is built from."""
    _fields_ = [("n_joints", ctypes.c_int), ("n_frames", ctypes.c_int), ("base", StBody),
                ("joint", StJoint * MAX_JOINTS), ("frame", StFrame * MAX_FRAMES)]


def _set_body(out: StBody, link) -> None:
    out.mass = float(link.mass)
    out.com[:] = np.asarray(link.com, dtype=float).ravel().tolist()
    out.inertia[:] = np.asarray(link.inertia, dtype=float).ravel().tolist()


def to_st_params(robot: Robot) -> StParams:
    """The ctypes ``st_params`` of a robot (every joint, link and frame).

    Parameters
    ----------
    robot : Robot
        The robot description.

    Returns
    -------
    StParams
        The filled struct.

    Raises
    ------
    ParameterError
        When the robot has more joints or frames than the library holds, or a joint type or mode the core
        does not know (naming the joint).
    """
    if len(robot.joints) > MAX_JOINTS or len(robot.frames) > MAX_FRAMES:
        raise ParameterError(f"robot {robot.name!r}: {len(robot.joints)} joints and {len(robot.frames)} frames; "
                             f"the tree core library holds at most {MAX_JOINTS} joints and {MAX_FRAMES} frames")
    if len(robot.links) != len(robot.joints) + 1:
        raise ParameterError(f"robot {robot.name!r}: {len(robot.links)} links for {len(robot.joints)} joints "
                             "(expected one link per joint plus the base)")
    p = StParams()
    p.n_joints, p.n_frames = len(robot.joints), len(robot.frames)
    _set_body(p.base, robot.links[0])
    for k, joint in enumerate(robot.joints):
        if joint.type not in TYPE_CODES or joint.mode not in MODE_CODES:
            raise ParameterError(f"joint {joint.name!r}: type {joint.type!r} / mode {joint.mode!r} not one of "
                                 f"{', '.join(TYPE_CODES)} / {', '.join(MODE_CODES)}")
        j = p.joint[k]
        j.parent, j.type, j.mode = int(joint.parent), TYPE_CODES[joint.type], MODE_CODES[joint.mode]
        if joint.mimic is None:
            j.mimic_source, j.mimic_multiplier, j.mimic_offset = -1, 1.0, 0.0
        else:
            j.mimic_source = int(joint.mimic.source)
            j.mimic_multiplier, j.mimic_offset = float(joint.mimic.multiplier), float(joint.mimic.offset)
        j.origin_R[:] = np.asarray(joint.origin_R, dtype=float).ravel().tolist()
        j.origin_p[:] = np.asarray(joint.origin_p, dtype=float).ravel().tolist()
        j.axis[:] = np.asarray(joint.axis, dtype=float).ravel().tolist()
        _set_body(j.child, robot.links[k + 1])
    for f, frame in enumerate(robot.frames):
        fr = p.frame[f]
        fr.link = int(frame.link)
        fr.R[:] = np.asarray(frame.R, dtype=float).ravel().tolist()
        fr.p[:] = np.asarray(frame.p, dtype=float).ravel().tolist()
    return p


_INDEXED = re.compile(r"\b(joint|link|frame)\[(\d+)\]")


def name_elements(robot: Robot, message: str) -> str:
    """A core message with its element indices (``joint[3]``, ``link[4]``, ``frame[0]``) replaced by names.

    Parameters
    ----------
    robot : Robot
        The robot the message is about.
    message : str
        The core's message.

    Returns
    -------
    str
        E.g. ``"joint 'armA_joint4'.axis = ..."``.
    """
    items = {"joint": robot.joints, "link": robot.links, "frame": robot.frames}

    def name(match: re.Match) -> str:
        kind, index = match.group(1), int(match.group(2))
        seq = items[kind]
        return f"{kind} {seq[index].name!r}" if index < len(seq) else match.group(0)

    return _INDEXED.sub(name, message)


# --------------------------------------------------------------------------
# the library
# --------------------------------------------------------------------------

_vp = ctypes.c_void_p
_SIGNATURES = {
    "st_model_size": (ctypes.c_size_t, []),
    "st_data_size": (ctypes.c_size_t, []),
    "st_params_size": (ctypes.c_size_t, []),
    "st_model_init": (ctypes.c_int, [_vp, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "st_model_n_q": (ctypes.c_int, [_vp]),
    "st_model_total_mass": (ctypes.c_double, [_vp]),
    "st_forward_dynamics_method": (ctypes.c_int, [_vp] * 10 + [ctypes.c_int]),
    "st_data_reaction": (ctypes.POINTER(ctypes.c_double), [_vp]),
    "st_data_H": (ctypes.POINTER(ctypes.c_double), [_vp]),
    "st_momentum": (None, [_vp] * 8),
    "st_center_of_mass": (None, [_vp] * 5),
    "st_frame_pose": (ctypes.c_int, [_vp] * 4 + [ctypes.c_int, _vp, _vp]),
    "st_frame_jacobian": (ctypes.c_int, [_vp] * 4 + [ctypes.c_int, _vp, _vp, _vp]),
    "st_outputs": (ctypes.c_int, [_vp] * 9 + [ctypes.c_int, _vp, _vp, _vp]),
    "st_reaction_wrench": (None, [_vp] * 8),
}


#: the tree core (and the reference robot's conversion) in one library of MAX_JOINTS, MAX_FRAMES
LIBRARY = CoreLibrary(LIBRARY_NAME, (*TREE_SOURCES, *REFERENCE_SOURCES), (*TREE_HEADERS, *REFERENCE_HEADERS),
                      {"SATTREE_BUILD_SHARED": None, "ST_MAX_JOINTS": MAX_JOINTS, "ST_MAX_FRAMES": MAX_FRAMES},
                      _SIGNATURES, "st_params_size", StParams)
library_path, build_library, load_library = LIBRARY.path, LIBRARY.build, LIBRARY.load


def reference_st_params(params: Parameters | SatParams | None = None, library: str | Path | None = None) -> StParams:
    """The reference robot's ``st_params`` as the C conversion makes it (``st_params_from_reference``,
    ``fmu_src/core/sattree_reference.h``): what ``to_st_params(from_parameters(params))`` gives, in C.

    Parameters
    ----------
    params : Parameters, SatParams or None
        The parameter set (None: the reference set), or a filled C ``sat_params``.
    library : str or Path, optional
        The core library (:func:`load_library`).

    Returns
    -------
    StParams
        The reference robot's 67 joints and 4 frames (``armA_tip``, ``target``, ``armB_tip``,
        ``armB_monitoring``), as :func:`satfmu.plant.robot.from_parameters` orders them.

    Raises
    ------
    ParameterError
        When the C core rejects the parameters (the message names the ``sat_params`` field).
    """
    convert = load_library(library).st_params_from_reference   # not in a library of TREE_SOURCES alone
    convert.restype, convert.argtypes = ctypes.c_int, [_vp, _vp, ctypes.c_char_p, ctypes.c_size_t]
    out, msg = StParams(), ctypes.create_string_buffer(512)
    sat = params if isinstance(params, SatParams) else to_sat_params(load_parameters() if params is None else params)
    if convert(ctypes.byref(sat), ctypes.byref(out), msg, len(msg)) != 0:
        raise ParameterError(f"C core rejected the parameters: {msg.value.decode()}")
    return out


# --------------------------------------------------------------------------
# the model
# --------------------------------------------------------------------------

class TreeDynamics:
    """One C tree model (built from a robot) and its workspace. Not thread-safe.

    Parameters
    ----------
    robot : Robot
        The robot description.
    library : str or Path, optional
        The core library (:func:`load_library`).

    Raises
    ------
    ParameterError
        When the core rejects the description (the message names the joint, link or frame).

    Attributes
    ----------
    robot : Robot
        The description.
    n_q : int
        The number of joint coordinates.
    total_mass : float
        The robot's mass (kg).
    """

    _A = ctypes.c_void_p    # an address argument of the core's calls

    def __init__(self, robot: Robot, library: str | Path | None = None):
        self.robot = robot
        self._params = to_st_params(robot)
        self._lib = lib = load_library(library)
        self._model = ctypes.create_string_buffer(lib.st_model_size())
        self._data = ctypes.create_string_buffer(lib.st_data_size())
        msg = ctypes.create_string_buffer(512)
        if lib.st_model_init(self._model, ctypes.byref(self._params), msg, len(msg)) != 0:
            raise ParameterError(f"robot {robot.name!r}: {name_elements(robot, msg.value.decode())}")
        self.n_q = int(lib.st_model_n_q(self._model))
        self.total_mass = float(lib.st_model_total_mass(self._model))
        n = max(self.n_q, 1)
        self._base = SatBase()          # st_base has sat_base's layout
        self._r = np.ctypeslib.as_array(self._base.r)
        self._R = np.ctypeslib.as_array(self._base.R).reshape(3, 3)
        self._v = np.ctypeslib.as_array(self._base.v)
        self._w = np.ctypeslib.as_array(self._base.w)
        self._q, self._qd, self._u, self._qdd = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        self._wext, self._hw, self._acc = np.zeros(6), np.zeros(3), np.zeros(6)
        self._p3, self._P3, self._R9 = np.zeros(3), np.zeros(3), np.zeros((3, 3))
        m, d, b = ctypes.addressof(self._model), ctypes.addressof(self._data), ctypes.addressof(self._base)
        self._m, self._d, self._b = m, d, b
        self._reaction = np.ctypeslib.as_array(lib.st_data_reaction(d), shape=(6,))
        self._H = np.ctypeslib.as_array(lib.st_data_H(d), shape=(36,)).reshape(6, 6)
        names = [link.name for link in robot.links] + [frame.name for frame in robot.frames]
        self._frame_index = {}
        for i, name in enumerate(names):
            self._frame_index.setdefault(name, i)

    def _stage(self, r, R, v=None, w=None, q=None, qd=None, h_wheels=None) -> None:
        self._r[:] = r
        self._R[...] = R
        self._v[:] = 0.0 if v is None else v
        self._w[:] = 0.0 if w is None else w
        if self.n_q:
            self._q[:] = q
            self._qd[:] = 0.0 if qd is None else qd
        self._hw[:] = 0.0 if h_wheels is None else h_wheels

    def forward_dynamics(self, r, R, v, w, q, qd, u, wrench_ext=None, h_wheels=None,
                         method: str = "auto") -> tuple[np.ndarray, np.ndarray]:
        """Base and joint accelerations; afterwards :attr:`last_reaction` and :attr:`last_H` are set.

        Parameters
        ----------
        r, R, v, w : array_like
            The base state (origin of the base frame, attitude, velocity of that origin, angular velocity).
        q, qd : array_like
            Joint coordinates and rates (``n_q``).
        u : array_like
            Per coordinate: its acceleration (prescribed) or its generalized force (torque joint).
        wrench_ext : array_like, optional
            [F; T] on the base, T about the base frame origin, inertial (default zero).
        h_wheels : array_like, optional
            Wheel spin momentum relative to the base, base frame (default zero).
        method : str
            ``"auto"``, ``"rnea"`` (all prescribed), ``"aba"`` or ``"crba"``.

        Returns
        -------
        acc : numpy.ndarray
            [a; alpha] of the base frame origin (6, inertial).
        qdd : numpy.ndarray
            Every coordinate's acceleration (``n_q``).

        Raises
        ------
        ValueError
            When the method is unknown or does not apply to the robot.
        """
        self._stage(r, R, v, w, q, qd, h_wheels)
        if self.n_q:
            self._u[:] = u
        self._wext[:] = 0.0 if wrench_ext is None else wrench_ext
        if method not in METHOD_CODES:
            raise ValueError(f"method {method!r}: not one of {', '.join(METHOD_CODES)}")
        A = self._A
        rc = self._lib.st_forward_dynamics_method(
            self._m, self._d, self._b, A(self._q.ctypes.data), A(self._qd.ctypes.data), A(self._u.ctypes.data),
            A(self._wext.ctypes.data), A(self._hw.ctypes.data), A(self._acc.ctypes.data),
            A(self._qdd.ctypes.data), METHOD_CODES[method])
        if rc != 0:
            raise ValueError(f"method {method!r} does not apply to robot {self.robot.name!r} "
                             "(rnea: a torque joint; aba: a torque joint with mimic followers)")
        return self._acc.copy(), self._qdd[:self.n_q].copy()

    @property
    def last_reaction(self) -> np.ndarray:
        """The joints' wrench [F; T] on the base (about its frame origin) of the last forward dynamics."""
        return self._reaction.copy()

    @property
    def last_H(self) -> np.ndarray:
        """The composite inertia (6x6, about the base frame origin) of the last forward dynamics."""
        return self._H.copy()

    def reaction_wrench(self, r, R, v, w, q, qd, qdd, acc=None) -> np.ndarray:
        """The joints' wrench [F; T] on the base (about its frame origin, inertial) for a given base motion.

        Parameters
        ----------
        r, R, v, w : array_like
            The base state.
        q, qd, qdd : array_like
            Joint coordinates, rates and accelerations (every coordinate's, a torque joint's too).
        acc : array_like, optional
            [a; alpha] of the base frame origin (default zero).

        Returns
        -------
        numpy.ndarray
            (6,) the wrench (``st_reaction_wrench``).
        """
        self._stage(r, R, v, w, q, qd)
        if self.n_q:
            self._u[:] = qdd
        self._acc[:] = 0.0 if acc is None else acc
        out, A = np.zeros(6), self._A
        self._lib.st_reaction_wrench(self._m, self._d, self._b, A(self._acc.ctypes.data), A(self._q.ctypes.data),
                                     A(self._qd.ctypes.data), A(self._u.ctypes.data), A(out.ctypes.data))
        return out

    def momentum(self, r, R, v, w, q, qd, h_wheels=None) -> tuple[np.ndarray, np.ndarray]:
        """Total linear momentum and angular momentum about the inertial origin (wheels included).

        Parameters
        ----------
        r, R, v, w : array_like
            The base state.
        q, qd : array_like
            Joint coordinates and rates.
        h_wheels : array_like, optional
            Wheel spin momentum relative to the base, base frame.

        Returns
        -------
        tuple of numpy.ndarray
            (P, L).
        """
        self._stage(r, R, v, w, q, qd, h_wheels)
        A = self._A
        self._lib.st_momentum(self._m, self._d, self._b, A(self._q.ctypes.data), A(self._qd.ctypes.data),
                              A(self._hw.ctypes.data), A(self._P3.ctypes.data), A(self._p3.ctypes.data))
        return self._P3.copy(), self._p3.copy()

    def outputs(self, r, R, v, w, q, qd, h_wheels=None, frames=()) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                           list[Pose]]:
        """:meth:`momentum`, :meth:`center_of_mass` and :meth:`frame_pose` of some frames in one kinematics pass
        (``st_outputs``, what the plant FMUs output), bit for bit the separate calls.

        Parameters
        ----------
        r, R, v, w, q, qd, h_wheels : array_like
            As :meth:`momentum`: the base state, the joint coordinates and rates, the wheels' spin momentum.
        frames : sequence of str
            Links' or named frames' names.

        Returns
        -------
        tuple
            (P, L, com, the frames' poses).

        Raises
        ------
        KeyError
            If the robot has no link or frame of one of the names.
        """
        index = [self._index(name) for name in frames]
        self._stage(r, R, v, w, q, qd, h_wheels)
        n = len(index)
        idx, p, Rs = (ctypes.c_int * max(n, 1))(*index), np.zeros((max(n, 1), 3)), np.zeros((max(n, 1), 3, 3))
        P, L, com = np.zeros(3), np.zeros(3), np.zeros(3)
        A = self._A
        self._lib.st_outputs(self._m, self._d, self._b, A(self._q.ctypes.data), A(self._qd.ctypes.data),
                             A(self._hw.ctypes.data), A(P.ctypes.data), A(L.ctypes.data), A(com.ctypes.data), n, idx,
                             A(p.ctypes.data), A(Rs.ctypes.data))
        return P, L, com, [Pose(Rs[f], p[f]) for f in range(n)]

    def center_of_mass(self, r, R, q) -> np.ndarray:
        """The system centre of mass (inertial).

        Parameters
        ----------
        r, R, q : array_like
            The base pose and the joint coordinates (as :meth:`frame_pose`'s).

        Returns
        -------
        numpy.ndarray
            (3,).
        """
        self._stage(r, R, q=q)
        A = self._A
        self._lib.st_center_of_mass(self._m, self._d, self._b, A(self._q.ctypes.data), A(self._p3.ctypes.data))
        return self._p3.copy()

    def frame_pose(self, r, R, q, name: str) -> Pose:
        """The inertial pose of a link frame or a named frame.

        Parameters
        ----------
        r, R : array_like
            The base pose.
        q : array_like
            Joint coordinates.
        name : str
            A link's or a named frame's name.

        Returns
        -------
        Pose
            The frame's rotation R (frame to inertial) and origin p, as :func:`satfmu.plant.robot.frame_pose`
            gives them; unpacks as ``R, p``.

        Raises
        ------
        KeyError
            If the robot has no link or frame of that name.
        """
        self._lib.st_frame_pose(self._m, self._d, self._b, self._A(self._q.ctypes.data), self._frame(r, R, q, name),
                                self._A(self._p3.ctypes.data), self._A(self._R9.ctypes.data))
        return Pose(self._R9.reshape(3, 3).copy(), self._p3.copy())

    def _index(self, name: str) -> int:
        """The core's index of a link or named frame (KeyError naming it when the robot has none)."""
        index = self._frame_index.get(name)
        if index is None:
            raise KeyError(f"robot {self.robot.name!r}: no link or frame named {name!r}")
        return index

    def _frame(self, r, R, q, name: str) -> int:
        index = self._index(name)
        self._stage(r, R, q=q)
        return index

    def frame_jacobian(self, r, R, q, name: str) -> tuple[Pose, np.ndarray]:
        """A frame's pose and geometric Jacobian, base held fixed.

        Parameters
        ----------
        r, R, q, name : array_like, array_like, array_like, str
            As :meth:`frame_pose`: the base pose, the joint coordinates, a link's or a named frame's name.

        Returns
        -------
        pose : Pose
            As :meth:`frame_pose`.
        J : numpy.ndarray
            (6, ``n_q``): rows the linear velocity of the frame's origin and its angular velocity (inertial),
            columns the joint coordinates (a mimic joint's column added, times its multiplier, to its source's).

        Raises
        ------
        KeyError
            If the robot has no link or frame of that name.
        """
        J = np.zeros((6, max(self.n_q, 1)))
        self._lib.st_frame_jacobian(self._m, self._d, self._b, self._A(self._q.ctypes.data), self._frame(r, R, q, name),
                                    self._A(self._p3.ctypes.data), self._A(self._R9.ctypes.data),
                                    self._A(J.ctypes.data))
        return Pose(self._R9.reshape(3, 3).copy(), self._p3.copy()), J[:, :self.n_q]
