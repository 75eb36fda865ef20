"""ctypes binding of the C dynamics core (``fmu_src/core/satdyn.c``).

The shared library is built on demand with the project's compiler helper
(:mod:`satfmu.fmu_src.cc`) into ``lib/libsatdyn.so`` of the build folder
(:func:`satfmu.fmu_src.build_dir`) and rebuilt when a source is newer; the
sources' folder is :data:`satfmu.fmu_src.CORE_DIR`.

:class:`CoreModel` holds one C model and its workspace. Its methods have the
signatures and results of the numpy reference (:mod:`satfmu.plant.newton_euler`,
:mod:`satfmu.plant.kinematics`) without the leading ``model`` argument, e.g.
``core.reaction_wrench(base, q, qd, qdd)`` == ``newton_euler.reaction_wrench(model, base, q, qd, qdd)``.
For hot loops (the controller's feedforward, inverse kinematics) every input
goes into preallocated buffers whose addresses are computed once, so a call
costs a few microseconds of Python on top of the C time.

:func:`param_fields` is the one mapping from a :class:`Parameters` set to the
C ``sat_params`` fields (by their C path, e.g. ``arm_a_link[6].inertia[8]``);
:func:`to_sat_params` fills the ctypes struct from it.

It is one module because it is one binding: the ctypes mirrors of the C structs, the library's
function signatures and :class:`CoreModel`'s calls change together with ``satdyn.h``.
"""
from __future__ import annotations

import ctypes
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..fmu_src import CORE_DIR, build_dir
from .kinematics import Pose
from .newton_euler import BaseMotion
from .parameters import ParameterError, Parameters, load_parameters

NA, NB = 7, 10
NQ = NA + NB
NB_SEG, NB_UJ = 5, 6

#: the dynamics core: the recursion (satdyn.c) and the model it runs on (satdyn_model.c), on the
#: algebra of spatial.h, the messages of core_msg.h, the parameter checks of core_check.h and the linkage
#: of core_api.h; the plant FMU compiles these
DYNAMICS_SOURCES = (CORE_DIR / "satdyn.c", CORE_DIR / "satdyn_model.c")
DYNAMICS_HEADERS = (CORE_DIR / "satdyn.h", CORE_DIR / "spatial.h", CORE_DIR / "core_msg.h", CORE_DIR / "core_check.h",
                    CORE_DIR / "core_api.h")
#: the dynamics core and the controller numerics on it (satctl), one shared library; the native
#: controller FMU compiles these, the pythonfmu controller FMU bundles them
CORE_SOURCES = (*DYNAMICS_SOURCES, CORE_DIR / "satctl.c")
CORE_HEADERS = (*DYNAMICS_HEADERS, CORE_DIR / "satctl.h", CORE_DIR / "ctl_law.h")
LIBRARY_NAME = "libsatdyn.so"


# --------------------------------------------------------------------------
# the C structs of satdyn.h that Python fills
# --------------------------------------------------------------------------

class SatBody(ctypes.Structure):
    _fields_ = [("mass", ctypes.c_double), ("com", ctypes.c_double * 3), ("inertia", ctypes.c_double * 9)]


class SatDH(ctypes.Structure):
    _fields_ = [("a", ctypes.c_double), ("alpha", ctypes.c_double), ("d", ctypes.c_double),
                ("theta_offset", ctypes.c_double)]


class SatParams(ctypes.Structure):
    """The C core's ``sat_params`` struct (satdyn.h), field for field; filled by :func:`to_sat_params`."""
    _fields_ = [
        ("base", SatBody),
        ("arm_a_mount_position", ctypes.c_double * 3),
        ("arm_a_mount_euler_xyz", ctypes.c_double * 3),
        ("arm_a_dh", SatDH * NA),
        ("arm_a_link", SatBody * NA),
        ("arm_b_mount_position", ctypes.c_double * 3),
        ("arm_b_mount_euler_xyz", ctypes.c_double * 3),
        ("arm_b_pitch_row", SatDH),
        ("arm_b_yaw_row", SatDH),
        ("arm_b_cross", SatBody),
        ("arm_b_link", SatBody),
        ("arm_b_camera", SatBody),
        ("monitoring_point", ctypes.c_double * 3),
        ("target", SatBody),
        ("target_centroid_in_frame7", ctypes.c_double * 3),
        ("target_euler_xyz_in_frame7", ctypes.c_double * 3),
    ]


class SatBase(ctypes.Structure):
    """The C core's ``sat_base`` struct: base position r, rotation R (row-major), velocity v, angular velocity w."""
    _fields_ = [("r", ctypes.c_double * 3), ("R", ctypes.c_double * 9),
                ("v", ctypes.c_double * 3), ("w", ctypes.c_double * 3)]


# --------------------------------------------------------------------------
# Parameters -> sat_params
# --------------------------------------------------------------------------

def check_core_shape(params: Parameters) -> None:
    """Reject a parameter set whose structure the C core cannot represent (its arrays have fixed sizes:
    7 Arm-a joints, Arm-b of 5 segments x 6 universal joints).

    Parameters
    ----------
    params : Parameters
        The parameter set.

    Raises
    ------
    ParameterError
        When Arm-a has not 7 joints or Arm-b not 5 segments x 6 universal joints.
    """
    b = params.arm_b
    if (b.segments, b.joints_per_segment) != (NB_SEG, NB_UJ):
        raise ParameterError(f"arm_b: the C core is built for {NB_SEG} segments x {NB_UJ} universal joints, "
                             f"got {b.segments} x {b.joints_per_segment}")
    if len(params.arm_a.joints) != NA:
        raise ParameterError(f"arm_a.joints: the C core is built for {NA} joints, got {len(params.arm_a.joints)}")


def param_fields(params: Parameters) -> dict[str, float]:
    """Every scalar of ``sat_params`` by its C path (``"arm_a_link[6].inertia[8]"``), in struct order.

    The one mapping from the parameter set to the C core; angles in radians,
    matrices row-major. The arms must have the core's fixed shape (:func:`check_core_shape`).

    Parameters
    ----------
    params : Parameters
        The parameter set, of the core's shape.

    Returns
    -------
    dict of str to float
        Each scalar of ``sat_params`` by its C path.

    Raises
    ------
    ParameterError
        When the arms do not have the core's shape.
    """
    check_core_shape(params)
    b = params.arm_b
    out: dict[str, float] = {}

    def put(path: str, value) -> None:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            out[path] = float(arr)
        else:
            for i, x in enumerate(arr.ravel()):
                out[f"{path}[{i}]"] = float(x)

    def body(path: str, mass, com, inertia) -> None:
        put(f"{path}.mass", mass)
        put(f"{path}.com", com)
        put(f"{path}.inertia", inertia)

    def dh(path: str, row) -> None:
        for name in ("a", "alpha", "d", "theta_offset"):
            put(f"{path}.{name}", getattr(row, name))

    body("base", params.base.mass, np.zeros(3), params.base.inertia)
    a = params.arm_a
    put("arm_a_mount_position", a.mount_position)
    put("arm_a_mount_euler_xyz", a.mount_euler_xyz)
    for i, row in enumerate(a.joints):
        dh(f"arm_a_dh[{i}]", row)
    for i, link in enumerate(a.links):
        body(f"arm_a_link[{i}]", link.mass, link.com, link.inertia)
    put("arm_b_mount_position", b.mount_position)
    put("arm_b_mount_euler_xyz", b.mount_euler_xyz)
    dh("arm_b_pitch_row", b.pitch_row)
    dh("arm_b_yaw_row", b.yaw_row)
    for name in ("cross", "link", "camera"):
        x = getattr(b, name)
        body(f"arm_b_{name}", x.mass, x.com, x.inertia)
    put("monitoring_point", b.monitoring_point)
    t = params.target
    body("target", t.mass, np.zeros(3), t.inertia)
    put("target_centroid_in_frame7", t.centroid_in_frame7)
    put("target_euler_xyz_in_frame7", t.euler_xyz_in_frame7)
    return out


_TOKEN = re.compile(r"^(\w+)(?:\[(\d+)\])?$")


def to_sat_params(params: Parameters) -> SatParams:
    """A filled ctypes ``sat_params`` (every field set from :func:`param_fields`).

    Parameters
    ----------
    params : Parameters
        As for :func:`param_fields`.

    Returns
    -------
    SatParams
        The struct, every double set.

    Raises
    ------
    ParameterError
        As :func:`param_fields` does.
    """
    p = SatParams()
    fields = param_fields(params)
    for path, value in fields.items():
        obj = p
        parts = path.split(".")
        for depth, part in enumerate(parts):
            name, index = _TOKEN.match(part).groups()
            if depth == len(parts) - 1:
                if index is None:
                    setattr(obj, name, value)
                else:
                    getattr(obj, name)[int(index)] = value
            else:
                obj = getattr(obj, name)
                if index is not None:
                    obj = obj[int(index)]
    n_scalars = ctypes.sizeof(SatParams) // ctypes.sizeof(ctypes.c_double)
    if len(fields) != n_scalars:
        raise AssertionError(f"param_fields gives {len(fields)} values for {n_scalars} doubles of sat_params")  # internal
    return p


# --------------------------------------------------------------------------
# building and loading the shared library
# --------------------------------------------------------------------------

def compile_core_library(output: Path, sources, headers, defines: dict, force: bool = False) -> Path:
    """Compile C core sources (of :data:`CORE_DIR`) into a shared library with hidden visibility but for the
    exported API, if the library is missing or older than a source or header; return its path.

    Parameters
    ----------
    output : Path
        The library to write.
    sources, headers : iterable of Path
        The C files compiled, and the headers they include (for the rebuild check).
    defines : dict
        Preprocessor definitions (``{"NAME": value or None}``), e.g. the API's export switch.
    force : bool
        Compile even when the library is up to date.

    Returns
    -------
    Path
        The library.
    """
    from satfmu.fmu_src.cc import compile_shared, needs_rebuild

    if force or needs_rebuild(output, (*sources, *headers)):
        compile_shared(sources, output, include_dirs=[CORE_DIR], defines=defines,
                       extra_flags=["-fvisibility=hidden"])
    return output


_c_double_p = ctypes.POINTER(ctypes.c_double)
_vp = ctypes.c_void_p
_SIGNATURES = {
    "sat_model_size": (ctypes.c_size_t, []),
    "sat_data_size": (ctypes.c_size_t, []),
    "sat_params_size": (ctypes.c_size_t, []),
    "sat_model_init": (ctypes.c_int, [_vp, _vp, ctypes.c_char_p, ctypes.c_size_t]),
    "sat_model_total_mass": (ctypes.c_double, [_vp]),
    "sat_forward_dynamics": (None, [_vp] * 9),
    "sat_reaction_wrench": (None, [_vp] * 8),
    "sat_composite_inertia": (None, [_vp] * 5),
    "sat_data_reaction": (_c_double_p, [_vp]),
    "sat_data_H": (_c_double_p, [_vp]),
    "sat_momentum": (None, [_vp] * 8),
    "sat_center_of_mass": (None, [_vp] * 5),
    "sat_target_pose": (None, [_vp] * 6),
    "sat_outputs": (None, [_vp] * 11),
    "sat_arm_a_tip": (None, [_vp] * 7),
    "sat_arm_b_monitoring": (None, [_vp] * 7),
}
_LIBS: dict[Path, ctypes.CDLL] = {}
_LOCK = threading.Lock()


@dataclass(frozen=True)
class CoreLibrary:
    """A C core shared library of the build folder's ``lib/``: what it compiles and how it is loaded.

    Parameters
    ----------
    name : str
        The file name, e.g. ``"libsatdyn.so"``.
    sources, headers : tuple of Path
        :func:`compile_core_library`'s.
    defines : dict
        Its preprocessor definitions: the API's export switches, capacities.
    signatures : dict
        ``{function: (restype, argtypes)}``, declared on loading.
    size_function : str
        The library's function returning ``sizeof`` its parameter struct ...
    params_struct : type
        ... which must be that of the binding's ctypes copy.
    check : callable or None
        Called once with the newly loaded library (further struct checks); None: none.
    """
    name: str
    sources: tuple
    headers: tuple
    defines: dict
    signatures: dict
    size_function: str
    params_struct: type
    check: Callable[[ctypes.CDLL], None] | None = None

    def path(self) -> Path:
        """The library :meth:`build` writes by default (``lib/<name>`` of the build folder).

        Returns
        -------
        Path
            Its path.
        """
        return build_dir() / "lib" / self.name

    def build(self, output: str | Path | None = None, force: bool = False) -> Path:
        """Compile the library (if missing or older than its sources, see :func:`compile_core_library`).

        Parameters
        ----------
        output : str, Path or None
            The library to write; None: :meth:`path`.
        force : bool
            Compile even when the library is newer than its sources.

        Returns
        -------
        Path
            The library.
        """
        return compile_core_library(self.path() if output is None else Path(output), self.sources, self.headers,
                                    self.defines, force)

    def load(self, path: str | Path | None = None) -> ctypes.CDLL:
        """The loaded library (built first when ``path`` is None), cached per path.

        Parameters
        ----------
        path : str or Path, optional
            The shared library; default the one :meth:`build` builds.

        Returns
        -------
        ctypes.CDLL
            The library with its functions' signatures declared and its structs' sizes checked.
        """
        with _LOCK:
            path = (Path(path) if path is not None else self.build()).resolve()
            lib = _LIBS.get(path)
            if lib is None:
                lib = ctypes.CDLL(str(path))
                for name, (res, args) in self.signatures.items():
                    fn = getattr(lib, name)
                    fn.restype = res
                    fn.argtypes = args
                size, struct = getattr(lib, self.size_function)(), self.params_struct
                if size != ctypes.sizeof(struct):
                    raise RuntimeError(f"{path}: {struct.__name__} is {size} bytes in C but "  # internal
                                       f"{ctypes.sizeof(struct)} in the binding: the binding is out of date")
                if self.check is not None:
                    self.check(lib)
                _LIBS[path] = lib
            return lib


#: the dynamics core and satctl in one library: :func:`build_library` compiles it, :func:`load_library` loads it
LIBRARY = CoreLibrary(LIBRARY_NAME, CORE_SOURCES, CORE_HEADERS, {"SATDYN_BUILD_SHARED": None,
                      "SATCTL_BUILD_SHARED": None}, _SIGNATURES, "sat_params_size", SatParams)
library_path, build_library, load_library = LIBRARY.path, LIBRARY.build, LIBRARY.load


# --------------------------------------------------------------------------
# the model
# --------------------------------------------------------------------------

def _addr(a: np.ndarray) -> int:
    return a.ctypes.data


class CoreModel:
    """One C model (built from a parameter set) and its workspace.

    Methods mirror the numpy reference; see the module docstring. Not
    thread-safe: give each thread its own CoreModel.

    Parameters
    ----------
    params : Parameters or SatParams, optional
        The parameter set (default the reference one), or a filled C struct.
    library : str or Path, optional
        The core library (:func:`load_library`).

    Raises
    ------
    ParameterError
        When the parameter set does not have the core's shape or the C core rejects it.
    """

    def __init__(self, params: Parameters | SatParams | None = None, library: str | Path | None = None):
        if isinstance(params, SatParams):       # raw C parameters (self.params is then None)
            self.params, self._sat_params = None, params
        else:
            self.params = load_parameters() if params is None else params
            self._sat_params = to_sat_params(self.params)
        self._lib = lib = load_library(library)
        self._model = ctypes.create_string_buffer(lib.sat_model_size())
        self._data = ctypes.create_string_buffer(lib.sat_data_size())
        msg = ctypes.create_string_buffer(512)
        if lib.sat_model_init(self._model, ctypes.byref(self._sat_params), msg, len(msg)) != 0:
            raise ParameterError(f"C core rejected the parameters: {msg.value.decode()}")
        self.total_mass = lib.sat_model_total_mass(self._model)

        # preallocated inputs and outputs, and their addresses
        self._base = SatBase()
        self._r = np.ctypeslib.as_array(self._base.r)
        self._R = np.ctypeslib.as_array(self._base.R).reshape(3, 3)
        self._v = np.ctypeslib.as_array(self._base.v)
        self._w = np.ctypeslib.as_array(self._base.w)
        self._q, self._qd, self._qdd = np.zeros(NQ), np.zeros(NQ), np.zeros(NQ)
        self._acc_in, self._wext, self._hw = np.zeros(6), np.zeros(6), np.zeros(3)
        self._out6, self._out3a, self._out3b, self._out3c = np.zeros(6), np.zeros(3), np.zeros(3), np.zeros(3)
        self._out9 = np.zeros((3, 3))
        self._H = np.zeros((6, 6))
        self._Ja, self._Jb = np.zeros((6, NA)), np.zeros((6, NB))
        m, d, b = ctypes.addressof(self._model), ctypes.addressof(self._data), ctypes.addressof(self._base)
        self._m, self._d, self._b = m, d, b
        A = _addr
        self._pq, self._pqd, self._pqdd = A(self._q), A(self._qd), A(self._qdd)
        self._pacc, self._pwext, self._phw = A(self._acc_in), A(self._wext), A(self._hw)
        self._pout6, self._pout3a, self._pout3b, self._pout9 = A(self._out6), A(self._out3a), A(self._out3b), A(self._out9)
        self._pout3c = A(self._out3c)
        self._pH, self._pJa, self._pJb = A(self._H), A(self._Ja), A(self._Jb)
        self._reaction = np.ctypeslib.as_array(lib.sat_data_reaction(d), shape=(6,))
        self._Hdata = np.ctypeslib.as_array(lib.sat_data_H(d), shape=(36,)).reshape(6, 6)

    @classmethod
    def from_system(cls, system, library: str | Path | None = None) -> "CoreModel":
        """The C model of a :class:`CombinedSystem` (built from the same parameter set)."""
        return cls(system.params, library)

    # ---------------------------------------------------------------- input staging
    def _set_pose(self, r, R) -> None:
        self._r[:] = r
        self._R[...] = R

    def _set_twist(self, v, w) -> None:
        self._v[:] = v
        self._w[:] = w

    # ---------------------------------------------------------------- dynamics
    def base_forward_dynamics(self, r_base, R_base, v_base, w_base, q, qd, qdd, wrench_ext,
                              h_wheels=None) -> np.ndarray:
        """Base acceleration [a_b; alpha_b]; afterwards :attr:`last_reaction` and :attr:`last_H` hold
        the arms' wrench at that acceleration and the composite inertia."""
        self._set_pose(r_base, R_base)
        self._set_twist(v_base, w_base)
        self._q[:] = q
        self._qd[:] = qd
        self._qdd[:] = qdd
        self._wext[:] = wrench_ext
        self._hw[:] = 0.0 if h_wheels is None else h_wheels
        self._lib.sat_forward_dynamics(self._m, self._d, self._b, self._pq, self._pqd, self._pqdd,
                                       self._pwext, self._phw, self._pout6)
        return self._out6.copy()

    @property
    def last_reaction(self) -> np.ndarray:
        """Reaction wrench of the arms at the acceleration of the last forward-dynamics call."""
        return self._reaction.copy()

    @property
    def last_H(self) -> np.ndarray:
        """Composite inertia of the last forward-dynamics call."""
        return self._Hdata.copy()

    def reaction_wrench_at(self, r_base, R_base, v_base, w_base, q, qd, qdd, acc=None, out=None) -> np.ndarray:
        """[F; T] both arms exert on the base (paper Eq. 20); base acceleration acc (default zero).

        The low-overhead form of :meth:`reaction_wrench`; writes into ``out`` if given.
        """
        self._set_pose(r_base, R_base)
        self._set_twist(v_base, w_base)
        self._q[:] = q
        self._qd[:] = qd
        self._qdd[:] = qdd
        if acc is None:
            self._acc_in[:] = 0.0
        else:
            self._acc_in[:] = acc
        self._lib.sat_reaction_wrench(self._m, self._d, self._b, self._pacc, self._pq, self._pqd, self._pqdd,
                                      self._pout6)
        if out is None:
            return self._out6.copy()
        out[:] = self._out6
        return out

    def reaction_wrench(self, base: BaseMotion, q, qd, qdd) -> np.ndarray:
        """As :func:`newton_euler.reaction_wrench`."""
        return self.reaction_wrench_at(base.r, base.R, base.v, base.w, q, qd, qdd,
                                       np.concatenate([base.a, base.alpha]))

    def composite_inertia(self, R_base, q) -> np.ndarray:
        """As :func:`newton_euler.composite_inertia` (6x6 about the base CoM, inertial axes)."""
        self._set_pose((0.0, 0.0, 0.0), R_base)
        self._q[:] = q
        self._lib.sat_composite_inertia(self._m, self._d, self._b, self._pq, self._pH)
        return self._H.copy()

    def momentum(self, r_base, R_base, v_base, w_base, q, qd, h_wheels=None):
        """As :func:`newton_euler.momentum`: (P, L about the inertial origin)."""
        self._set_pose(r_base, R_base)
        self._set_twist(v_base, w_base)
        self._q[:] = q
        self._qd[:] = qd
        self._hw[:] = 0.0 if h_wheels is None else h_wheels
        self._lib.sat_momentum(self._m, self._d, self._b, self._pq, self._pqd, self._phw, self._pout3a, self._pout3b)
        return self._out3a.copy(), self._out3b.copy()

    def center_of_mass(self, r_base, R_base, q) -> np.ndarray:
        self._set_pose(r_base, R_base)
        self._q[:] = q
        self._lib.sat_center_of_mass(self._m, self._d, self._b, self._pq, self._pout3a)
        return self._out3a.copy()

    def outputs(self, r_base, R_base, v_base, w_base, q, qd, h_wheels=None) -> tuple[Pose, np.ndarray, np.ndarray,
                                                                                    np.ndarray]:
        """``sat_outputs``: (target pose, P, L, system CoM) in one call, the same numbers as
        :meth:`target_pose`, :meth:`momentum` and :meth:`center_of_mass`."""
        self._set_pose(r_base, R_base)
        self._set_twist(v_base, w_base)
        self._q[:] = q
        self._qd[:] = qd
        self._hw[:] = 0.0 if h_wheels is None else h_wheels
        self._lib.sat_outputs(self._m, self._d, self._b, self._pq, self._pqd, self._phw, self._pout3a, self._pout9,
                              self._pout3b, self._pout3c, self._pout6)
        return (Pose(self._out9.copy(), self._out3a.copy()), self._out3b.copy(), self._out3c.copy(),
                self._out6[:3].copy())

    # ---------------------------------------------------------------- kinematics
    def target_pose(self, r_base, R_base, q) -> Pose:
        """As :func:`kinematics.target_pose`."""
        self._set_pose(r_base, R_base)
        self._q[:] = q
        self._lib.sat_target_pose(self._m, self._d, self._b, self._pq, self._pout3a, self._pout9)
        return Pose(self._out9.copy(), self._out3a.copy())

    def _frame_and_jacobian(self, call, J, pJ, r_base, R_base, q, jacobian: bool):
        """The pose a C call ``call`` writes, and the Jacobian it writes into ``J`` (``pJ``) when asked."""
        self._set_pose(r_base, R_base)
        self._q[:] = q
        call(self._m, self._d, self._b, self._pq, self._pout3a, self._pout9, pJ if jacobian else None)
        return Pose(self._out9.copy(), self._out3a.copy()), (J.copy() if jacobian else None)

    def arm_a_tip_and_jacobian(self, r_base, R_base, q, jacobian: bool = True) -> tuple[Pose, np.ndarray | None]:
        """Frame {7} pose and its 6x7 Jacobian in one call (for inverse kinematics)."""
        return self._frame_and_jacobian(self._lib.sat_arm_a_tip, self._Ja, self._pJa, r_base, R_base, q, jacobian)

    def monitoring_pose_and_jacobian(self, r_base, R_base, q, jacobian: bool = True) -> tuple[Pose, np.ndarray | None]:
        """Arm-b monitoring-point pose and its 6x10 Jacobian in one call (for inverse kinematics)."""
        return self._frame_and_jacobian(self._lib.sat_arm_b_monitoring, self._Jb, self._pJb, r_base, R_base, q,
                                        jacobian)

    def arm_a_tip(self, r_base, R_base, q) -> Pose:
        """As :func:`kinematics.arm_a_tip`."""
        return self.arm_a_tip_and_jacobian(r_base, R_base, q, jacobian=False)[0]

    def arm_a_tip_jacobian(self, r_base, R_base, q) -> np.ndarray:
        """As :func:`kinematics.arm_a_tip_jacobian`."""
        return self.arm_a_tip_and_jacobian(r_base, R_base, q)[1]

    def monitoring_pose(self, r_base, R_base, q) -> Pose:
        """As :func:`kinematics.monitoring_pose`."""
        return self.monitoring_pose_and_jacobian(r_base, R_base, q, jacobian=False)[0]

    def arm_b_tip_jacobian(self, r_base, R_base, q) -> np.ndarray:
        """As :func:`kinematics.arm_b_tip_jacobian`."""
        return self.monitoring_pose_and_jacobian(r_base, R_base, q)[1]
