"""The parameter set: the one source of truth for every number of the model.

The reference set lives in ``reference_model.json`` beside this file (the
numbers of ``shared/design/reference-model.md``). :func:`load_parameters`
reads such a file (or an already-parsed dict) into frozen, typed objects and
validates every value on the way; a bad value raises :class:`ParameterError`
whose message names the field by its path in the file, e.g.
``arm_a.links[3].mass: must be > 0, got -1.0``.

Conventions: SI units. A file key ending in ``_deg`` is in degrees; the typed
object holds the same quantity in radians under the name without ``_deg``.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

REFERENCE_FILE = Path(__file__).with_name("reference_model.json")

#: relative tolerance of the inertia checks (symmetry, triangle inequality)
INERTIA_RTOL = 1e-9


class ParameterError(ValueError):
    """A parameter file has a missing, unknown or invalid value."""


# --------------------------------------------------------------------------
# field kinds: each checks and converts one JSON value
# --------------------------------------------------------------------------

def _finite(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{path}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{path}: must be finite, got {value!r}")
    return float(value)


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


def _check_inertia(value: Any, path: str) -> np.ndarray:
    inertia = _array(value, path, (3, 3))
    scale = float(np.max(np.abs(inertia)))
    if scale == 0.0 or np.max(np.abs(inertia - inertia.T)) > INERTIA_RTOL * scale:
        raise ParameterError(f"{path}: inertia tensor must be symmetric and non-zero, got {inertia.tolist()}")
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] <= 0.0:
        raise ParameterError(f"{path}: inertia tensor must be positive definite, eigenvalues {eig.tolist()}")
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
        unit = v / n  # normalise on load (reference-model.md §11.6)
        unit.setflags(write=False)
        return unit
    if kind == "inertia":
        return _check_inertia(value, path)
    if kind == "text":
        if not isinstance(value, str):
            raise ParameterError(f"{path}: expected text, got {value!r}")
        return value
    raise AssertionError(f"unknown field kind {kind}")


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
        raise ParameterError(f"{path + '.' if path else ''}{unknown[0]}: unknown key (expected one of {sorted(keys)})")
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
    """A rigid body: mass, CoM in its frame, inertia about the CoM in its frame."""
    mass: float = _param("positive")
    com: np.ndarray = _param("vec3")
    inertia: np.ndarray = _param("inertia")


@dataclass(frozen=True)
class DHRow:
    """One standard (distal) D-H row: T = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha)."""
    a: float = _param("number")
    alpha: float = _param("angle", "alpha_deg")
    d: float = _param("number")
    theta_offset: float = _param("angle", "theta_offset_deg")


@dataclass(frozen=True)
class ArmAJoint(DHRow):
    limit: float = _param("angle", "limit_deg")


@dataclass(frozen=True)
class Base:
    mass: float = _param("positive")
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
    """The 7-DoF non-offset discrete arm (reference model §3)."""
    mount_position: np.ndarray = _param("vec3")
    mount_euler_xyz: np.ndarray = _param("angles3", "mount_euler_xyz_deg")
    joints: tuple[ArmAJoint, ...] = _param([ArmAJoint, 7])
    links: tuple[Body, ...] = _param([Body, 7])

    @property
    def mass(self) -> float:
        return sum(link.mass for link in self.links)


@dataclass(frozen=True)
class ArmB:
    """The serpentine arm: segments x universal joints (pitch row, yaw row) (reference model §4)."""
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
    mass: float = _param("positive")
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
    position: np.ndarray = _param("vec3")
    direction: np.ndarray = _param("unit3")
    max_thrust: float = _param("positive")


@dataclass(frozen=True)
class Wheel:
    axis: np.ndarray = _param("unit3")
    inertia: float = _param("positive")
    max_torque: float = _param("positive")
    max_speed: float = _param("positive")
    initial_speed: float = _param("number")


@dataclass(frozen=True)
class ChannelTuning:
    """Nominal natural frequency and damping of one PD channel (reference model §8.2)."""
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
    """d(t) = d0 + d1 sin(2 pi t / period), at the base CoM, inertial axes (reference model §8.4)."""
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


def load_parameters(source: str | Path | dict | None = None) -> Parameters:
    """Load and validate a parameter set (path, parsed dict, or the reference set if None)."""
    if source is None:
        source = REFERENCE_FILE
    if isinstance(source, (str, Path)):
        path = Path(source)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise ParameterError(f"{path}: no such parameter file") from None
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{path}: not valid JSON ({exc})") from None
    else:
        data = source
    params = _build(Parameters, data, "")
    _check_cross_references(params)
    return params


def reference_dict() -> dict:
    """The reference parameter file as a plain dict (a fresh copy, safe to modify)."""
    return json.loads(REFERENCE_FILE.read_text())
