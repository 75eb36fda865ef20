"""The parameter set: the one source of truth for every number of the model.

The reference set lives in ``reference_model.json`` beside this file (the
numbers explained in ``docs/reference-model.md``). :func:`load_parameters`
reads such a file (or an already-parsed dict) into frozen, typed objects and
validates every value on the way; a bad value raises :class:`ParameterError`
whose message names the field by its path in the file, e.g.
``arm_a.links[3].mass: must be > 0, got -1.0``.

Conventions: SI units. A file key ending in ``_deg`` is in degrees; the typed
object holds the same quantity in radians under the name without ``_deg``.

It is one module because the field kinds, the typed dataclasses declared with
them and the checks that name a bad value by its path in the file are one schema. The bounded,
strict JSON reading (:func:`read_text_file`, :func:`parse_json`, :func:`check_tree`,
:func:`read_json_file`, shared with the Monte Carlo campaign files) is the part that could stand
alone.
"""
from __future__ import annotations

import codecs
import dataclasses
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..docstrings import parameters_from
from ..errors import ParameterError  # the error family's kind, raised (and re-exported) here

REFERENCE_FILE = Path(__file__).with_name("reference_model.json")

#: relative tolerance of the inertia checks (symmetry, triangle inequality)
INERTIA_RTOL = 1e-9

#: physical range of every mass, kg: from a 1 mg part (the reference's smallest, a serpentine cross,
#: is 20 g) to 1e9 kg, far beyond any spacecraft (the ISS is 4.2e5 kg). Outside it the composite
#: inertia loses its digits (1e-308 kg divides by zero in `satfmu analyze`, 1e308 kg overflows).
MASS_RANGE = (1e-6, 1e9)
#: physical range of every principal moment of inertia (and of a wheel's axial inertia), kg m^2: a
#: 1 mg body with a 1 mm radius of gyration (1e-12; the reference's smallest is 2e-6) to a 1e9 kg
#: body with a 1 km radius of gyration (1e15).
INERTIA_RANGE = (1e-12, 1e15)

#: the largest parameter or campaign file read, bytes (the reference set is ~12 kB): a device such
#: as /dev/zero or a wrong file is refused after this many bytes, never read to its end
MAX_FILE_BYTES = 4 * 2**20
#: the deepest nesting of arrays and objects in a file (the reference set nests 4 deep)
MAX_NESTING = 32


# --------------------------------------------------------------------------
# field kinds: each checks and converts one JSON value
# --------------------------------------------------------------------------

def _finite(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{path}: expected a number, got {_short(value)}")
    if isinstance(value, int) and not _fits_float(value):
        raise ParameterError(f"{path}: integer of {_digits(value)} digits is beyond the float range "
                             f"(|x| <= {sys.float_info.max:.3g})")
    if not math.isfinite(value):
        raise ParameterError(f"{path}: must be finite, got {value!r}")
    return float(value)


def _fits_float(value: int) -> bool:
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _digits(value: int) -> int:
    """The number of decimal digits of ``value`` (estimated past 4000: str() refuses 4300 digits)."""
    if abs(value).bit_length() < 13000:
        return len(str(abs(value)))
    return math.floor(abs(value).bit_length() * math.log10(2)) + 1


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters: an error message stays one readable line."""
    if isinstance(value, int) and not isinstance(value, bool) and not _fits_float(value):
        return f"an integer of {_digits(value)} digits"
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + " ..."


def _in_range(x: float, path: str, what: str, unit: str, lo_hi: tuple[float, float]) -> None:
    lo, hi = lo_hi
    if not lo <= x <= hi:
        raise ParameterError(f"{path}: {what} {x:.6g} {unit} is outside the physical range {lo:g} .. {hi:g} {unit}")


def _array(value: Any, path: str, shape: tuple[int, ...]) -> np.ndarray:
    def depth_check(v: Any, dims: tuple[int, ...], p: str) -> None:
        if not dims:
            _finite(v, p)
            return
        if not isinstance(v, list) or len(v) != dims[0]:
            n = len(v) if isinstance(v, list) else type(v).__name__
            raise ParameterError(f"{p}: expected shape {shape}, got {n} where {dims[0]} entries were expected")
        for i, item in enumerate(v):
            depth_check(item, dims[1:], f"{p}[{i}]")

    depth_check(value, shape, path)
    arr = np.array(value, dtype=float)
    arr.setflags(write=False)
    return arr


def check_inertia(value: Any, path: str) -> np.ndarray:
    """A physical inertia tensor, or a ParameterError naming it.

    Parameters
    ----------
    value : array_like
        The 3x3 tensor (kg m^2).
    path : str
        What it is, for the message (``arm_a.links[3].inertia``, ``link 'bus' <inertial>``).

    Returns
    -------
    numpy.ndarray
        The tensor, as floats.

    Raises
    ------
    ParameterError
        Unless it is symmetric, non-zero, positive definite, its principal moments in range and obeying
        the triangle inequality.
    """
    inertia = _array(value, path, (3, 3))
    scale = float(np.max(np.abs(inertia)))
    if scale == 0.0 or np.max(np.abs(inertia - inertia.T)) > INERTIA_RTOL * scale:
        raise ParameterError(f"{path}: inertia tensor must be symmetric and non-zero, got {inertia.tolist()}")
    if scale > INERTIA_RANGE[1]:   # before the eigenvalues: entries near the float range overflow them
        _in_range(scale, path, "inertia entry of magnitude", "kg m^2", INERTIA_RANGE)
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] <= 0.0:
        raise ParameterError(f"{path}: inertia tensor must be positive definite, eigenvalues {eig.tolist()}")
    for e in (eig[0], eig[2]):
        _in_range(float(e), path, "principal moment", "kg m^2", INERTIA_RANGE)
    # principal moments of a physical body: each at most the sum of the other two
    if eig[2] > (eig[0] + eig[1]) * (1.0 + INERTIA_RTOL):
        raise ParameterError(
            f"{path}: principal moments {eig.tolist()} break the triangle inequality "
            f"({eig[2]:.6g} > {eig[0]:.6g} + {eig[1]:.6g}): no rigid body has this inertia")
    return inertia


def _convert_pairs(value: Any, path: str) -> dict[str, tuple[int, int]]:
    if not isinstance(value, dict):
        raise ParameterError(f"{path}: expected an object with keys x, y, z")
    if set(value) != {"x", "y", "z"}:
        bad = sorted(set(value) ^ {"x", "y", "z"})[0]
        raise ParameterError(f"{path}.{bad}: {'unknown' if bad in value else 'missing'} key (expected x, y, z)")
    out = {}
    for axis, ids in value.items():
        ok = isinstance(ids, list) and len(ids) == 2 and all(
            isinstance(i, int) and not isinstance(i, bool) for i in ids)
        if not ok:
            raise ParameterError(f"{path}.{axis}: expected two thruster ids, got {ids!r}")
        out[axis] = (ids[0], ids[1])
    return out


def _convert(kind: str, value: Any, path: str) -> Any:
    if kind == "pairs":
        return _convert_pairs(value, path)
    if kind == "number":
        return _finite(value, path)
    if kind in ("positive", "nonnegative"):
        x = _finite(value, path)
        if (kind == "positive" and x <= 0.0) or (kind == "nonnegative" and x < 0.0):
            raise ParameterError(f"{path}: must be {'>' if kind == 'positive' else '>='} 0, got {x!r}")
        return x
    if kind in ("mass", "moment"):   # a positive number within its physical range
        x = _convert("positive", value, path)
        if kind == "mass":
            _in_range(x, path, "mass", "kg", MASS_RANGE)
        else:
            _in_range(x, path, "moment of inertia", "kg m^2", INERTIA_RANGE)
        return x
    if kind == "angle":
        return math.radians(_finite(value, path))
    if kind == "count":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ParameterError(f"{path}: expected a positive whole number, got {value!r}")
        return value
    if kind == "vec3":
        return _array(value, path, (3,))
    if kind == "angles3":
        return np.radians(_array(value, path, (3,)))
    if kind == "angles":
        if not isinstance(value, list) or not value:
            raise ParameterError(f"{path}: expected a non-empty list of angles, got {value!r}")
        return np.radians(_array(value, path, (len(value),)))
    if kind == "unit3":
        v = _array(value, path, (3,))
        n = float(np.linalg.norm(v))
        if n < 0.5:  # a printed unit vector is never this short: it is a mistake, not rounding
            raise ParameterError(f"{path}: expected a unit direction, got {v.tolist()} (norm {n:.6g})")
        unit = v / n  # normalise on load (docs/reference-model.md §11.6)
        unit.setflags(write=False)
        return unit
    if kind == "inertia":
        return check_inertia(value, path)
    if kind == "text":
        if not isinstance(value, str):
            raise ParameterError(f"{path}: expected text, got {value!r}")
        return value
    raise AssertionError(f"unknown field kind {kind}")  # internal


def _param(kind: str, key: str | None = None) -> Any:
    """A dataclass field read from JSON key ``key`` (default: the field name) as ``kind``."""
    return field(metadata={"kind": kind, "key": key})


def _build(cls: type, obj: Any, path: str) -> Any:
    if not isinstance(obj, dict):
        raise ParameterError(f"{path or 'parameters'}: expected an object, got {type(obj).__name__}")
    fields = dataclasses.fields(cls)
    keys = {f.metadata.get("key") or f.name: f for f in fields}
    unknown = sorted(set(obj) - set(keys))
    if unknown:
        raise ParameterError(f"{_field_path(path, unknown[0])}: unknown key (expected one of {sorted(keys)})")
    values = {}
    for key, f in keys.items():
        sub = f"{path}.{key}" if path else key
        if key not in obj:
            raise ParameterError(f"{sub}: missing key")
        kind = f.metadata["kind"]
        value = obj[key]
        if isinstance(kind, type):          # nested object
            values[f.name] = _build(kind, value, sub)
        elif isinstance(kind, list):        # list of nested objects: [cls] or [cls, exact_length]
            item_cls = kind[0]
            if not isinstance(value, list) or not value or (len(kind) > 1 and len(value) != kind[1]):
                want = f"{kind[1]} entries" if len(kind) > 1 else "a non-empty list"
                got = f"{len(value)} entries" if isinstance(value, list) else type(value).__name__
                raise ParameterError(f"{sub}: expected {want}, got {got}")
            values[f.name] = tuple(_build(item_cls, v, f"{sub}[{i}]") for i, v in enumerate(value))
        else:
            values[f.name] = _convert(kind, value, sub)
    instance = cls(**values)
    check = getattr(instance, "_check", None)
    if check is not None:
        check(path)
    return instance


# --------------------------------------------------------------------------
# the typed parameter set
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Body:
    """A rigid body: mass, CoM in its frame, inertia about the CoM in its frame.

    Parameters
    ----------
    mass : float
        Mass (kg).
    com : numpy.ndarray
        CoM in the body's frame (m, 3).
    inertia : numpy.ndarray
        Inertia about the CoM in the body's frame (kg m^2, 3x3).
    """
    mass: float = _param("mass")
    com: np.ndarray = _param("vec3")
    inertia: np.ndarray = _param("inertia")


@dataclass(frozen=True)
class DHRow:
    """One standard (distal) D-H row: T = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).

    Parameters
    ----------
    a : float
        Link length (m).
    alpha : float
        Link twist (rad; ``alpha_deg`` in the file).
    d : float
        Link offset (m).
    theta_offset : float
        Joint angle offset (rad; ``theta_offset_deg`` in the file).
    """
    a: float = _param("number")
    alpha: float = _param("angle", "alpha_deg")
    d: float = _param("number")
    theta_offset: float = _param("angle", "theta_offset_deg")


@dataclass(frozen=True)
class ArmAJoint(DHRow):
    limit: float = _param("angle", "limit_deg")


@dataclass(frozen=True)
class Base:
    mass: float = _param("mass")
    inertia: np.ndarray = _param("inertia")
    box_size: np.ndarray = _param("vec3")
    initial_position: np.ndarray = _param("vec3")
    initial_euler_xyz: np.ndarray = _param("angles3", "initial_euler_xyz_deg")
    initial_velocity: np.ndarray = _param("vec3")
    initial_angular_velocity: np.ndarray = _param("vec3")

    def body(self) -> Body:
        return Body(self.mass, np.zeros(3), self.inertia)


@dataclass(frozen=True)
class ArmA:
    """The 7-DoF non-offset discrete arm (docs/reference-model.md §3)."""
    mount_position: np.ndarray = _param("vec3")
    mount_euler_xyz: np.ndarray = _param("angles3", "mount_euler_xyz_deg")
    joints: tuple[ArmAJoint, ...] = _param([ArmAJoint, 7])
    links: tuple[Body, ...] = _param([Body, 7])

    @property
    def mass(self) -> float:
        return sum(link.mass for link in self.links)


@dataclass(frozen=True)
class ArmB:
    """The serpentine arm: segments x universal joints (pitch row, yaw row) (docs/reference-model.md §4)."""
    mount_position: np.ndarray = _param("vec3")
    mount_euler_xyz: np.ndarray = _param("angles3", "mount_euler_xyz_deg")
    segments: int = _param("count")
    joints_per_segment: int = _param("count")
    pitch_row: DHRow = _param(DHRow)
    yaw_row: DHRow = _param(DHRow)
    joint_limit: float = _param("angle", "joint_limit_deg")
    cross: Body = _param(Body)
    link: Body = _param(Body)
    camera: Body = _param(Body)
    monitoring_point: np.ndarray = _param("vec3")

    @property
    def n_active(self) -> int:
        return 2 * self.segments

    @property
    def n_rows(self) -> int:
        return 2 * self.segments * self.joints_per_segment

    @property
    def mass(self) -> float:
        """Crosses and links of every universal joint, plus the camera."""
        return self.segments * self.joints_per_segment * (self.cross.mass + self.link.mass) + self.camera.mass


@dataclass(frozen=True)
class Target:
    mass: float = _param("mass")
    inertia: np.ndarray = _param("inertia")
    box_size: np.ndarray = _param("vec3")
    centroid_in_frame7: np.ndarray = _param("vec3")
    euler_xyz_in_frame7: np.ndarray = _param("angles3", "euler_xyz_in_frame7_deg")
    monitoring_frame_position: np.ndarray = _param("vec3")
    monitoring_frame_euler_zyx: np.ndarray = _param("angles3", "monitoring_frame_euler_zyx_deg")

    def body(self) -> Body:
        return Body(self.mass, np.zeros(3), self.inertia)


@dataclass(frozen=True)
class Mission:
    tf: float = _param("positive")
    target_initial_position: np.ndarray = _param("vec3")
    target_initial_euler_zyx: np.ndarray = _param("angles3", "target_initial_euler_zyx_deg")
    target_final_position: np.ndarray = _param("vec3")
    target_final_euler_zyx: np.ndarray = _param("angles3", "target_final_euler_zyx_deg")
    arm_a_initial: np.ndarray = _param("angles", "arm_a_initial_deg")
    arm_b_initial: np.ndarray = _param("angles", "arm_b_initial_deg")


@dataclass(frozen=True)
class Thruster:
    """A thruster on the base (docs/reference-model.md §7.1).

    Parameters
    ----------
    position : numpy.ndarray
        Its position in the base frame (m, 3).
    direction : numpy.ndarray
        The unit direction of the force it exerts on the base, base frame (normalised on load).
    max_thrust : float
        Its maximum thrust (N).
    """
    position: np.ndarray = _param("vec3")
    direction: np.ndarray = _param("unit3")
    max_thrust: float = _param("positive")


@dataclass(frozen=True)
class Wheel:
    """A reaction wheel in the base (docs/reference-model.md §7.2).

    Parameters
    ----------
    axis : numpy.ndarray
        Its unit spin axis in the base frame (normalised on load).
    inertia : float
        Its spin inertia (kg m^2).
    max_torque : float
        Its motor torque limit (N m).
    max_speed : float
        Its speed limit (rad/s).
    initial_speed : float
        Its spin rate relative to the base at the start (rad/s).
    """
    axis: np.ndarray = _param("unit3")
    inertia: float = _param("moment")
    max_torque: float = _param("positive")
    max_speed: float = _param("positive")
    initial_speed: float = _param("number")


@dataclass(frozen=True)
class ChannelTuning:
    """Nominal natural frequency and damping of one PD channel (docs/reference-model.md §8.2)."""
    wn: float = _param("positive")
    zeta: float = _param("positive")

    @property
    def kp_bar(self) -> float:
        return self.wn ** 2

    @property
    def kd_bar(self) -> float:
        return 2.0 * self.zeta * self.wn


@dataclass(frozen=True)
class Backstepping:
    c1_p: float = _param("positive")
    c2_p: float = _param("positive")
    c1_o: float = _param("positive")
    c2_o: float = _param("positive")


@dataclass(frozen=True)
class Controller:
    control_period: float = _param("positive")
    position: ChannelTuning = _param(ChannelTuning)
    attitude: ChannelTuning = _param(ChannelTuning)
    ff_limit_force: float = _param("positive")
    ff_limit_torque: float = _param("positive")
    backstepping: Backstepping = _param(Backstepping)


@dataclass(frozen=True)
class Disturbance:
    """d(t) = d0 + d1 sin(2 pi t / period), at the base CoM, inertial axes (docs/reference-model.md §8.4).

    Parameters
    ----------
    period : float
        The period of the sine (s).
    force_d0, force_d1 : numpy.ndarray
        The force's constant part and sine amplitude (N, 3).
    torque_d0, torque_d1 : numpy.ndarray
        The torque's constant part and sine amplitude (N m, 3).
    """
    period: float = _param("positive")
    force_d0: np.ndarray = _param("vec3")
    force_d1: np.ndarray = _param("vec3")
    torque_d0: np.ndarray = _param("vec3")
    torque_d1: np.ndarray = _param("vec3")

    def wrench(self, t: float) -> np.ndarray:
        s = math.sin(2.0 * math.pi * t / self.period)
        return np.concatenate([self.force_d0 + self.force_d1 * s, self.torque_d0 + self.torque_d1 * s])


@dataclass(frozen=True)
class Parameters:
    """A validated parameter set: every number of the model, typed and frozen (read by :func:`load_parameters`).

    Parameters
    ----------
    description : str
        Free text naming the set.
    base : Base
        The base body (mass, inertia, initial pose and rates).
    arm_a : ArmA
        Arm-a: the 7-DoF manipulator's DH rows, joint limits and links.
    arm_b : ArmB
        Arm-b: the serpentine arm's segments and monitoring point.
    target : Target
        The captured satellite held by Arm-a.
    mission : Mission
        The transposition's duration, path and initial joint angles (radians).
    thrusters : tuple of Thruster
        The base's thrusters.
    thruster_pairs : dict
        Thruster ids (1-based) by axis.
    wheels : tuple of Wheel
        The four reaction wheels (three orthogonal and a backup).
    controller : Controller
        The controller's reference tuning.
    disturbance : Disturbance
        The disturbance wrench at the base.
    """
    description: str = _param("text")
    base: Base = _param(Base)
    arm_a: ArmA = _param(ArmA)
    arm_b: ArmB = _param(ArmB)
    target: Target = _param(Target)
    mission: Mission = _param(Mission)
    thrusters: tuple[Thruster, ...] = _param([Thruster])
    thruster_pairs: dict = _param("pairs")
    wheels: tuple[Wheel, ...] = _param([Wheel])
    controller: Controller = _param(Controller)
    disturbance: Disturbance = _param(Disturbance)

    def _check(self, path: str) -> None:
        if len(self.mission.arm_a_initial) != len(self.arm_a.joints):
            raise ParameterError(f"mission.arm_a_initial_deg: expected {len(self.arm_a.joints)} angles, "
                                 f"got {len(self.mission.arm_a_initial)}")
        if len(self.mission.arm_b_initial) != self.arm_b.n_active:
            raise ParameterError(f"mission.arm_b_initial_deg: expected {self.arm_b.n_active} angles "
                                 f"(pitch, yaw per segment), got {len(self.mission.arm_b_initial)}")

    @property
    def total_mass(self) -> float:
        return self.base.mass + self.arm_a.mass + self.arm_b.mass + self.target.mass


def _check_cross_references(p: Parameters) -> None:
    n = len(p.thrusters)
    for axis, ids in p.thruster_pairs.items():
        for i in ids:
            if not 1 <= i <= n:
                raise ParameterError(f"thruster_pairs.{axis}: thruster id {i} is not in 1..{n}")
    if len(p.wheels) != 4:
        raise ParameterError(f"wheels: expected 4 reaction wheels (3 orthogonal + 1 backup), got {len(p.wheels)}")


# --------------------------------------------------------------------------
# reading a file: bounded, UTF-8, strict JSON (also the Monte Carlo campaign files)
# --------------------------------------------------------------------------

#: the arguments of the strict readers, described once
READER_ARGUMENTS = {
    "path": ("str or Path", "The file."),
    "what": ("str", 'What the file is, for the messages (``"parameter file"``).'),
    "text": ("str", "The JSON text."),
    "where": ("str", "Where it comes from, the messages' prefix."),
    "error": ("type of Exception, optional", "The exception class raised (default :class:`ParameterError`)."),
}
_reader = parameters_from(READER_ARGUMENTS)


@_reader
def read_text_file(path: str | Path, what: str, error: type[Exception] = ParameterError) -> str:
    """The text of ``path`` as UTF-8 (a UTF-8 byte-order mark is dropped), at most :data:`MAX_FILE_BYTES`.

    Every problem raises ``error("<path>: <problem>")``: missing, a directory, unreadable, too large,
    binary (NUL bytes), UTF-16/32 or another encoding than UTF-8 (with the line and column).

    Returns
    -------
    str
        The file's text.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a directory, not a {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(f"{path}: larger than {MAX_FILE_BYTES // 2**20} MiB, not a {what}")
    for bom, name in ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
                      (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16")):
        if data.startswith(bom):
            raise error(f"{path}: {name} text (byte-order mark); a {what} is UTF-8: save it as UTF-8")
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    nul = data.find(b"\0")
    if nul >= 0:
        line, col = _line_col(data, nul)
        raise error(f"{path}: line {line}, column {col}: NUL byte: binary data or UTF-16/32 text, not a "
                    f"UTF-8 {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, col = _line_col(data, exc.start)
        raise error(f"{path}: line {line}, column {col}: byte 0x{data[exc.start]:02x} is not UTF-8 (Latin-1 or "
                    f"another encoding?); a {what} is UTF-8: save it as UTF-8") from None


def _line_col(data: bytes, offset: int) -> tuple[int, int]:
    line_start = data.rfind(b"\n", 0, offset) + 1
    return data.count(b"\n", 0, offset) + 1, offset - line_start + 1


class _Duplicated(dict):
    """An object of the file that gives a key more than once (refused with its path by :func:`check_tree`)."""
    duplicate: str = ""


def _pairs(pairs: list) -> dict:
    d = {}
    for key, value in pairs:
        if key in d:
            d = _Duplicated(d)
            d.duplicate = key
        d[key] = value
    return d


def _field_path(parent: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{parent}[{key}]"
    plain = key.isidentifier()
    return (f"{parent}.{key}" if parent else key) if plain else f"{parent}[{json.dumps(key)}]"


def check_tree(value: Any, error: type[Exception] = ParameterError, path: str = "", depth: int = 0) -> None:
    """Refuse what :func:`json.loads` lets through: a key given twice, an integer beyond the float range,
    nesting deeper than :data:`MAX_NESTING`; ``error("<field>: <problem>")``.

    Parameters
    ----------
    value : Any
        A parsed JSON value (:func:`parse_json`'s hooks mark duplicates and huge integers).
    error : type of Exception, optional
        The exception class raised (default :class:`ParameterError`).
    path : str, optional
        The field path of `value`, for the messages (default the top level).
    depth : int, optional
        The nesting depth of `value` (default 0).
    """
    where = path or "the top level"
    if depth > MAX_NESTING:
        raise error(f"{where}: arrays and objects nested deeper than {MAX_NESTING} levels")
    if isinstance(value, dict):
        if isinstance(value, _Duplicated):
            raise error(f"{_field_path(path, value.duplicate)}: duplicate key (each key is given once)")
        for key, item in value.items():
            check_tree(item, error, _field_path(path, key), depth + 1)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            check_tree(item, error, _field_path(path, i), depth + 1)
    elif isinstance(value, _HugeInt) or (isinstance(value, int) and not _fits_float(value)):
        digits = value.digits if isinstance(value, _HugeInt) else _digits(value)
        raise error(f"{where}: integer of {digits} digits is beyond the float range "
                    f"(|x| <= {sys.float_info.max:.3g})")


class _HugeInt:
    """An integer of the file past the float range, kept as its digit count (refused by :func:`check_tree`)."""
    def __init__(self, digits: int):
        self.digits = digits


def _parse_int(text: str) -> int | _HugeInt:
    if len(text) > 320:   # past the float range (309 digits); int() refuses more than 4300 digits
        return _HugeInt(len(text.lstrip("-")))
    return int(text)


@_reader
def parse_json(text: str, where: str, error: type[Exception] = ParameterError) -> Any:
    """Strict JSON: duplicate keys, integers beyond the float range and deep nesting refused, the
    message ``<where>: <field>: <problem>``.

    Returns
    -------
    Any
        The parsed value.
    """
    try:
        data = json.loads(text, object_pairs_hook=_pairs, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise error(f"{where}: not valid JSON ({exc})") from None
    except RecursionError:
        raise error(f"{where}: arrays and objects nested deeper than {MAX_NESTING} levels") from None
    return _checked(data, where, error)


def _checked(data, where: str, error: type[Exception]):
    """``data`` once :func:`check_tree` accepts it; its message prefixed with ``where`` otherwise."""
    try:
        check_tree(data, error)
    except error as exc:
        raise error(f"{where}: {exc}") from None
    return data


@_reader
def read_json_file(path: str | Path, what: str, error: type[Exception] = ParameterError) -> Any:
    """:func:`read_text_file` then :func:`parse_json`.

    Returns
    -------
    Any
        The parsed value.
    """
    return parse_json(read_text_file(path, what, error), str(path), error)


@_reader
def read_data_file(path: str | Path, what: str, error: type[Exception] = ParameterError) -> Any:
    """A JSON file, or a TOML file when its name ends in ``.toml``, read as strictly as
    :func:`read_json_file` (bounded, UTF-8, duplicate keys and deep nesting refused); the parameter
    files of ``--params`` and the Monte Carlo campaign files.

    Returns
    -------
    Any
        The parsed value.

    Raises
    ------
    ParameterError
        (or ``error``) ``<file>: <problem>`` for a file that cannot be read or is not valid JSON or TOML.
    """
    import tomllib

    path = Path(path)
    if path.suffix.lower() != ".toml":
        return read_json_file(path, what, error)
    text = read_text_file(path, what, error)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{path}: not valid TOML: arrays and tables nested too deep") from None
    return _checked(data, str(path), error)


def load_parameters(source: str | Path | dict | None = None) -> Parameters:
    """Load and validate a parameter set (path, parsed dict, or the reference set if None).

    Parameters
    ----------
    source : str, Path, dict or None
        A parameter file (JSON), an already-parsed dict of one, or None for the reference set
        (``reference_model.json`` beside this module).

    Returns
    -------
    Parameters
        The validated, typed parameter set (angles in radians).

    Raises
    ------
    ParameterError
        A file's problems (reading, encoding, JSON, a duplicate key, a bad value) as
        ``"<file>: <field>: <problem>"``; a dict's as ``"<field>: <problem>"``.
    """
    if source is None:
        source = REFERENCE_FILE
    if isinstance(source, (str, Path)):
        path = Path(source)
        data = read_json_file(path, "parameter file")
        try:
            return _validate(data)
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None
    return _validate(source)


def _validate(data: Any) -> Parameters:
    params = _build(Parameters, data, "")
    _check_cross_references(params)
    return params


def reference_dict() -> dict:
    """The reference parameter file as a plain dict (a fresh copy, safe to modify).

    Returns
    -------
    dict
        The parsed ``reference_model.json``.
    """
    return json.loads(REFERENCE_FILE.read_text())
