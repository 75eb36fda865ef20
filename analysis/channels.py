"""The six base channels and their stability margins (paper Section 4.4, Eq. 36-37 and 45-49).

Each base channel (x, y, z position; roll, pitch, yaw attitude) is the loop

    L(s) = (Kd s + Kp) * 1/(tau s + 1) * e^{-sT} * G(s)

with the controller's linear part (the PD gains of the reference model,
Kp = m_b kp_bar and Kp_o = kp_bar J_b, docs/reference-model.md §8.2), a first-order actuator lag
(thrusters tau_t for force, reaction wheels tau_w for torque), the delay of one
control period T and the plant G. The delay is either a Pade approximant of
configurable order ("pade") or the sampled-data loop itself ("zoh": plant and
lag discretised with a zero-order hold at T, the law evaluated on the samples,
exactly as the co-simulation master executes it; a hold acts like a delay of
about T/2).

Plants:
* the paper's pure second-order channel 1/(M s^2) (Eq. 36-37), M = m_b or
  J_b,ii; its phase -180 deg + atan(Kd w / Kp) never reaches -180 deg, so its
  gain margin is infinite: a finite margin needs the lag and the delay;
* the linearised plant (:class:`BasePlant`, 12 states: pose and rate of the
  base; from the FMU or from a rigid body), analysed loop-at-a-time: channel i
  is broken at its actuator input while the other five loops stay closed.

Margins (paper Eq. 47-49, gain and phase margins, delay margin, Ms, Mt,
bandwidth) are those of any SISO loop: :mod:`.margins` (re-exported here).

(About 470 lines, one module: the loop assumptions, the plant, the loops, their
closed-loop modes and the channel entries built from them are one model; split,
each part would only be read with the others.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from satfmu.controller.laws import pd_gains
from satfmu.plant.parameters import Parameters

from ..errors import AnalysisError  # the error family's kind, raised (and re-exported) here
from ..docstrings import parameters_from
from .margins import LoopResponse, as_response, loop_margins  # re-exported: ch.loop_margins

CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
POSITION, ATTITUDE = CHANNELS[:3], CHANNELS[3:]
DELAY_MODELS = ("pade", "zoh")


@dataclass(frozen=True)
class LoopAssumptions:
    """What the channel loops add to the plant: actuator lags and the control-period delay.

    Parameters
    ----------
    thruster_lag_s : float, optional
        First-order lag of the thrusters (s, >= 0; default 0.02).
    wheel_lag_s : float, optional
        First-order lag of the wheels (s, >= 0; default 0.05).
    delay_s : float, optional
        The control-period delay (s, >= 0; default 0.01).
    delay_model : str, optional
        How the delay is modelled, one of :data:`DELAY_MODELS` (default ``"pade"``).
    pade_order : int, optional
        Order of the Pade approximation, 1..10 (default 6).

    Raises
    ------
    AnalysisError
        When a value is out of its range, or the ``zoh`` model has no delay.
    """
    thruster_lag_s: float = 0.02
    wheel_lag_s: float = 0.05
    delay_s: float = 0.01
    delay_model: str = "pade"
    pade_order: int = 6

    def __post_init__(self):
        for name in ("thruster_lag_s", "wheel_lag_s", "delay_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise AnalysisError(f"{name}: must be a finite number >= 0, got {value!r}")
        if self.delay_model not in DELAY_MODELS:
            raise AnalysisError(f"delay_model: must be one of {DELAY_MODELS}, got {self.delay_model!r}")
        if self.delay_model == "zoh" and self.delay_s <= 0.0:
            raise AnalysisError(f"delay_s: the zoh model needs a sample period > 0, got {self.delay_s!r}")
        if isinstance(self.pade_order, bool) or not isinstance(self.pade_order, int) or not 1 <= self.pade_order <= 10:
            raise AnalysisError(f"pade_order: must be a whole number in 1..10, got {self.pade_order!r}")

    @classmethod
    def from_parameters(cls, params: Parameters, **overrides) -> "LoopAssumptions":
        """Defaults with the delay set to the controller's control period."""
        return cls(**{"delay_s": params.controller.control_period, **overrides})

    def lag(self, channel: int) -> float:
        """Actuator time constant of channel index 0..5 (thrusters for force, wheels for torque)."""
        return self.thruster_lag_s if channel < 3 else self.wheel_lag_s

    @property
    def discrete(self) -> bool:
        return self.delay_model == "zoh"

    def as_dict(self) -> dict:
        d = {"thruster_lag_s": self.thruster_lag_s, "wheel_lag_s": self.wheel_lag_s,
             "delay_s": self.delay_s, "delay_model": self.delay_model}
        if self.delay_model == "pade":
            d["pade_order"] = self.pade_order
        return d


def pd_gain_matrix(params: Parameters) -> np.ndarray:
    """6x12 G of the PD law, [F; T] = -G [e_p; e_o; de_p; de_o] (docs/reference-model.md §8.2).

    Parameters
    ----------
    params : Parameters
        The parameter set: base mass and inertia, the controller's normalised gains.

    Returns
    -------
    numpy.ndarray
        The 6x12 gain matrix G.
    """
    c = params.controller
    return pd_gains(params.base.mass, params.base.inertia, c.position.kp_bar, c.position.kd_bar,
                    c.attitude.kp_bar, c.attitude.kd_bar).matrix()


def gain_matrices(params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """6x6 Kp and Kd of the PD law on e = [e_p; e_o] (:func:`pd_gain_matrix` split).

    Parameters
    ----------
    params : Parameters
        The parameter set (:func:`pd_gain_matrix`).

    Returns
    -------
    tuple of numpy.ndarray
        The 6x6 Kp and the 6x6 Kd.
    """
    G = pd_gain_matrix(params)
    return G[:, :6].copy(), G[:, 6:].copy()


# --------------------------------------------------------------------------
# plants
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class BasePlant:
    """Linear base dynamics seen by the channels.

    State z = [pose(6); rate(6)] with pose = [r; attitude], input the wrench
    [F; T] at the base CoM (inertial axes), outputs y = [pose(6); rate(6)]:
    dz/dt = A z + B w, y = C z + D w.

    Parameters
    ----------
    A, C : numpy.ndarray
        12x12 state and output matrices.
    B, D : numpy.ndarray
        12x6 input and feedthrough matrices.
    source : str, optional
        Where the model comes from, for the report (default ``""``).

    Raises
    ------
    AnalysisError
        When a matrix is not finite or not of its shape.
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    source: str = ""

    def __post_init__(self):
        shapes = {"A": (12, 12), "B": (12, 6), "C": (12, 12), "D": (12, 6)}
        for name, shape in shapes.items():
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise AnalysisError(f"BasePlant.{name}: expected a finite {shape} matrix, got shape {value.shape}")
            object.__setattr__(self, name, value)

    @classmethod
    def rigid_body(cls, H: np.ndarray, source: str = "rigid body") -> "BasePlant":
        """The composite rigid body: d(rate)/dt = H^-1 w (H the 6x6 inertia about the base CoM)."""
        H = np.asarray(H, dtype=float)
        A = np.zeros((12, 12))
        A[:6, 6:] = np.eye(6)
        B = np.zeros((12, 6))
        B[6:, :] = np.linalg.inv(H)
        return cls(A, B, np.eye(12), np.zeros((12, 6)), source)

    @property
    def inverse_inertia(self) -> np.ndarray:
        """d(rate)/dt per unit wrench: H^-1 for a rigid body."""
        return self.C[6:] @ self.B

    @property
    def inertia(self) -> np.ndarray:
        """The 6x6 inertia the base channels see (locked composite body about the base CoM)."""
        return np.linalg.inv(self.inverse_inertia)

    def ss(self) -> ct.StateSpace:
        return ct.ss(self.A, self.B, self.C, self.D)


#: the first arguments of the channel analyses, described once
_plant_first = parameters_from({"plant": ("BasePlant", "The linear base dynamics."),
                                "Kp": ("ndarray, shape (6, 6)", "The PD law's stiffness gains."),
                                "Kd": ("ndarray, shape (6, 6)", "The PD law's damping gains.")})


@_plant_first
def decoupling(plant: BasePlant, Kp: np.ndarray, Kd: np.ndarray) -> dict:
    """How far the base channels are from six decoupled double integrators.

    N = D^-1/2 H^-1 D^-1/2 with D = diag(H^-1) is the dimensionless inverse
    inertia (1 on the diagonal); its off-diagonal part measures the coupling
    in each block (1 would be complete coupling). The plant's own stiffness
    and damping (d acc / d pose, d acc / d rate: zero for a body at rest) are
    compared with what the PD law adds, H^-1 Kp and H^-1 Kd.

    Parameters
    ----------

    Returns
    -------
    dict
        The definition, the off-diagonal norms of N by block, N itself, the system CoM's offset from
        the base CoM and the relative stiffness and damping.
    """
    Minv = plant.inverse_inertia
    d = 1.0 / np.sqrt(np.abs(np.diag(Minv)))
    N = d[:, None] * Minv * d[None, :]
    off = N - np.diag(np.diag(N))
    blocks = {"position_position": off[:3, :3], "attitude_attitude": off[3:, 3:], "position_attitude": off[:3, 3:]}
    A21, A22 = plant.A[6:, :6], plant.A[6:, 6:]
    return {
        "definition": "N = D^-1/2 H^-1 D^-1/2, D = diag(H^-1): dimensionless inverse inertia of the linear model; "
                      "off-diagonal norm relative to the diagonal; plant stiffness and damping relative to the "
                      "PD law's H^-1 Kp and H^-1 Kd (2-norms)",
        "offdiag_rel_frobenius": float(np.linalg.norm(off) / np.linalg.norm(np.diag(N))),
        "max_abs_offdiag": {k: float(np.max(np.abs(v))) for k, v in blocks.items()},
        "normalised_inverse_inertia": N.tolist(),
        "com_offset_m": _com_offset(plant.inertia).tolist(),
        "stiffness_rel": float(np.linalg.norm(A21, 2) / np.linalg.norm(Minv @ Kp, 2)),
        "damping_rel": float(np.linalg.norm(A22, 2) / np.linalg.norm(Minv @ Kd, 2)),
    }


def _com_offset(H: np.ndarray) -> np.ndarray:
    """System CoM relative to the base CoM from the spatial inertia: H[3:, :3] = M skew(c)."""
    S = H[3:, :3] / H[0, 0]
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


# --------------------------------------------------------------------------
# loops
# --------------------------------------------------------------------------

def _lag_tf(tau: float) -> ct.TransferFunction:
    """First-order actuator lag 1 / (tau s + 1) (1 for tau = 0)."""
    return ct.tf([1.0], [tau, 1.0]) if tau > 0.0 else ct.tf([1.0], [1.0])


def _lag_delay_tf(tau: float, asm: LoopAssumptions) -> ct.TransferFunction:
    """Actuator lag times the Pade delay (continuous models only)."""
    lag = _lag_tf(tau)
    if asm.delay_s > 0.0:
        lag = lag * ct.tf(*ct.pade(asm.delay_s, asm.pade_order))
    return lag


def decoupled_loop(kp: float, kd: float, inertia: float, tau: float, asm: LoopAssumptions | None):
    """SISO loop of one decoupled channel: (Kd s + Kp)/(M s^2), then lag and delay (None: pure, Eq. 36-37).

    Parameters
    ----------
    kp, kd : float
        The channel's proportional and derivative gains, > 0.
    inertia : float
        The channel's mass or moment of inertia M, > 0.
    tau : float
        The channel's actuator lag (s).
    asm : LoopAssumptions or None
        Lag and delay added to the loop; None for the pure loop.

    Returns
    -------
    control.TransferFunction or control.StateSpace
        The open loop L (continuous, or discrete for the sampled-data delay model).

    Raises
    ------
    AnalysisError
        When `kp`, `kd` or `inertia` is not positive.
    """
    if inertia <= 0.0 or kp <= 0.0 or kd <= 0.0:
        raise AnalysisError(f"channel needs Kp, Kd, M > 0, got Kp={kp!r}, Kd={kd!r}, M={inertia!r}")
    if asm is None:
        return ct.tf([kd, kp], [inertia, 0.0, 0.0])
    if not asm.discrete:
        return ct.tf([kd, kp], [inertia, 0.0, 0.0]) * _lag_delay_tf(tau, asm)
    # sampled-data loop: u_k = -(Kp e_k + Kd de_k), held over one period
    plant = _second_order_with_lag(np.array([[1.0 / inertia]]), [tau])
    Pd = ct.c2d(plant, asm.delay_s, "zoh")
    return ct.ss(Pd.A, Pd.B, np.array([[kp, kd]]) @ Pd.C, 0.0, asm.delay_s)


def _second_order_with_lag(Minv: np.ndarray, taus) -> ct.StateSpace:
    """n double integrators driven through first-order lags: outputs [pose(n); rate(n)]."""
    n = Minv.shape[0]
    plant = ct.ss(np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, 2 * n))]]),
                  np.vstack([np.zeros((n, n)), Minv]), np.eye(2 * n), np.zeros((2 * n, n)))
    return plant * _actuators(taus, None)


def _actuators(taus, asm: LoopAssumptions | None) -> ct.StateSpace:
    """Diagonal actuator block: each channel's lag, and (continuous models) the Pade delay."""
    blocks = []
    for tau in taus:
        sys = _lag_tf(tau) if asm is None or asm.discrete else _lag_delay_tf(tau, asm)
        blocks.append(ct.ss(sys))
    return ct.append(*blocks)


def _tf_values(sys: ct.TransferFunction, s: np.ndarray) -> np.ndarray:
    num, den = sys.num[0][0], sys.den[0][0]
    return np.polyval(num, s) / np.polyval(den, s)


def _ss_response(sys: ct.StateSpace, s: np.ndarray) -> np.ndarray:
    """C (sI - A)^-1 B + D for every s: array (len(s), outputs, inputs), batched solves."""
    n = sys.A.shape[0]
    X = np.linalg.solve(s[:, None, None] * np.eye(n) - sys.A, np.broadcast_to(sys.B, (len(s),) + sys.B.shape))
    return sys.C @ X + sys.D


@dataclass
class MimoLoop:
    """The six channels of the full linear plant with the PD law, lags and delay, closed together.

    G = [Kp Kd] * plant * actuators maps the actuator commands to the
    controller's output, and the law closes u = -G u. Loop i is broken at
    its actuator input while the other five stay closed:
    L_i = G_ii - G_ir (I + G_rr)^-1 G_ri (r: the other five channels).
    """
    open_loop: ct.StateSpace          # G as one state space (for the closed-loop poles and the loops' ss)
    plant: ct.StateSpace              # continuous plant, or discretised plant with lags (zoh)
    K: np.ndarray                     # [Kp Kd], 6 x 12
    actuators: list                   # per channel: lag (and Pade) transfer function; empty for zoh
    dt: float | None
    closed_loop_poles: np.ndarray

    def open_loop_response(self, w: np.ndarray) -> np.ndarray:
        """G at the frequencies w (rad/s): (len(w), 6, 6)."""
        w = np.asarray(w, dtype=float)
        if self.dt is None:
            s = 1j * w
            G = self.K @ _ss_response(self.plant, s)
            if self.actuators:
                G = G * np.stack([_tf_values(a, s) for a in self.actuators], axis=-1)[:, None, :]
            return G
        return self.K @ _ss_response(self.plant, np.exp(1j * w * self.dt))

    def loop_response(self, i: int, w) -> np.ndarray:
        G = self.open_loop_response(np.atleast_1d(np.asarray(w, dtype=float)))
        r = [j for j in range(6) if j != i]
        Grr = G[:, r][:, :, r]
        X = np.linalg.solve(np.eye(5) + Grr, G[:, r, i][:, :, None])[:, :, 0]
        return G[:, i, i] - np.einsum("nk,nk->n", G[:, i, r], X)

    def loop(self, i: int) -> LoopResponse:
        """L_i as a frequency response (fast: 12-state plant and 6x6 algebra per frequency)."""
        return LoopResponse(lambda w: self.loop_response(i, w), self.dt)

    def loop_ss(self, i: int) -> ct.StateSpace:
        """L_i as one state space (G has no feedthrough: closing the others is A - B_r C_r)."""
        G = self.open_loop
        r = [j for j in range(6) if j != i]
        return ct.ss(G.A - G.B[:, r] @ G.C[r, :], G.B[:, [i]], G.C[[i], :], np.zeros((1, 1)), G.dt)

    @property
    def loops(self) -> list:
        return [self.loop(i) for i in range(6)]


@_plant_first
def mimo_loops(plant: BasePlant, Kp: np.ndarray, Kd: np.ndarray, asm: LoopAssumptions | None) -> MimoLoop:
    """The loop-at-a-time model of the full plant (asm None: pure second order, no lag, no delay).

    Parameters
    ----------
    asm : LoopAssumptions or None
        The actuator lags and the delay (discrete: the delay as a zero-order hold period).

    Returns
    -------
    MimoLoop
        The loop and its closed-loop poles (continuous time).

    Raises
    ------
    AnalysisError
        When the loop has a direct feedthrough.
    """
    taus = [asm.lag(i) if asm is not None else 0.0 for i in range(6)]
    K = np.hstack([Kp, Kd])
    Kss = ct.ss(np.zeros((0, 0)), np.zeros((0, 12)), np.zeros((6, 0)), K)
    P = plant.ss()
    if asm is not None and asm.discrete:
        Pd = ct.c2d(P * _actuators(taus, None), asm.delay_s, "zoh")
        G, actuators, dt, base = Kss * Pd, [], asm.delay_s, Pd
    else:
        actuators = [_lag_delay_tf(t, asm) if asm is not None else ct.tf([1.0], [1.0]) for t in taus]
        G = Kss * P * _actuators(taus, asm) if asm is not None else Kss * P
        dt, base = None, P
    if np.max(np.abs(G.D)) != 0.0:
        raise AnalysisError("the loop has a direct feedthrough; the channels need a strictly proper plant")
    poles = np.linalg.eigvals(G.A - G.B @ G.C)
    if dt is not None:
        poles = np.log(poles.astype(complex)) / dt
    return MimoLoop(G, base, K, actuators, dt, poles)


# --------------------------------------------------------------------------
# closed-loop modes and the channels' entries
# --------------------------------------------------------------------------

def pair_zeta_wn(p1: complex, p2: complex) -> tuple[float, float]:
    """zeta and wn of s^2 + 2 zeta wn s + wn^2 = (s - p1)(s - p2): a complex pair or two real poles.

    Parameters
    ----------
    p1, p2 : complex
        The two poles.

    Returns
    -------
    tuple of float
        (zeta, wn).

    Raises
    ------
    AnalysisError
        When the poles are neither a complex conjugate pair nor both real.
    """
    if abs(p1.imag) > 0.0 or abs(p2.imag) > 0.0:
        if not np.isclose(p1, np.conj(p2), rtol=1e-9, atol=0.0):
            raise AnalysisError(f"poles {p1} and {p2} are neither a complex pair nor both real")
    prod = (p1 * p2).real
    wn = math.sqrt(prod)
    return -(p1 + p2).real / (2.0 * wn), wn


#: a pole whose imaginary part is below this fraction of its modulus counts as real
REAL_POLE_RTOL = 1e-9


def _is_real(p: complex) -> bool:
    return abs(p.imag) <= REAL_POLE_RTOL * abs(p)


def dominant_mode(poles) -> tuple[float | None, float | None, str]:
    """(zeta, wn, kind) of the slowest second-order mode of a closed loop.

    The slowest pole decides: a complex pair is the mode; a real pole makes a
    mode with the next real pole (an overdamped pair, zeta >= 1, as in the
    paper's attitude design); a real pole followed by a complex pair is no
    second-order mode (None, None).

    Parameters
    ----------
    poles : array_like
        The closed loop's poles (s-plane).

    Returns
    -------
    tuple
        (zeta, wn, kind): the damping ratio and natural frequency (rad/s), or None, None, and a
        description of the mode.

    Raises
    ------
    AnalysisError
        When fewer than two poles are given.
    """
    p = sorted((complex(x) for x in np.asarray(poles, dtype=complex)), key=abs)
    if len(p) < 2:
        raise AnalysisError(f"a second-order mode needs two poles, got {p}")
    if not _is_real(p[0]):
        z, wn = pair_zeta_wn(p[0], p[0].conjugate())
        return z, wn, "complex pair"
    if _is_real(p[1]):
        z, wn = pair_zeta_wn(complex(p[0].real), complex(p[1].real))
        return z, wn, "two real poles"
    return None, None, "none: a real pole, then a complex pair"


def modes(poles, below: float) -> list:
    """zeta and wn of every closed-loop mode slower than `below` rad/s (python-control's damp convention)."""
    out = []
    for p in sorted((complex(x) for x in np.asarray(poles, dtype=complex)), key=abs):
        if abs(p) >= below or p.imag < -REAL_POLE_RTOL * abs(p):
            continue
        out.append({"pole": [p.real, p.imag], "wn_rad_s": abs(p), "zeta": -p.real / abs(p)})
    return out


def closed_loop_poles(L) -> np.ndarray:
    """Poles of L/(1+L) in the s-plane (discrete poles mapped by s = ln z / T).

    Parameters
    ----------
    L : control.LTI
        The open loop, continuous or discrete.

    Returns
    -------
    numpy.ndarray
        The closed loop's poles (complex, s-plane).
    """
    poles = ct.feedback(L, 1).poles()
    if L.isdtime(strict=True):
        poles = np.log(poles.astype(complex)) / L.dt
    return np.asarray(poles, dtype=complex)


def channel_entry(L, pure_poles, poles, below: float) -> dict:
    """Margins of a loop; zeta and wn of the pure second-order channel; the modes with lag and delay."""
    out = loop_margins(L)
    z, wn, _ = dominant_mode(pure_poles)
    zd, wnd, kind = dominant_mode(poles)
    out.update({"zeta": z, "wn_rad_s": wn,
                "dominant_mode_with_actuators": {"zeta": zd, "wn_rad_s": wnd, "kind": kind},
                "modes_with_actuators": modes(poles, below),
                "poles": [[float(p.real), float(p.imag)] for p in sorted(poles, key=abs)],
                "stable": bool(np.all(np.asarray(poles).real < 0.0))})
    return out


def _rigid_body_limit(asm: LoopAssumptions | None) -> float:
    """Modes slower than every actuator lag and the delay are the rigid-body modes (the rest: lag, Pade)."""
    if asm is None:
        return math.inf
    slowest = max(asm.thruster_lag_s, asm.wheel_lag_s, asm.delay_s)
    return 1.0 / slowest if slowest > 0.0 else math.inf


def decoupled_channel(kp: float, kd: float, inertia: float, tau: float, asm: LoopAssumptions | None) -> dict:
    """Everything about one decoupled channel (with lag and delay, or pure if asm is None)."""
    pure = decoupled_loop(kp, kd, inertia, tau, None)
    L = decoupled_loop(kp, kd, inertia, tau, asm)
    entry = channel_entry(L, closed_loop_poles(pure), closed_loop_poles(L), _rigid_body_limit(asm))
    entry["inertia"] = inertia
    if asm is None:
        entry["gain_margin_note"] = ("infinite: the phase of (Kd s + Kp)/(M s^2) is -180 deg + atan(Kd w/Kp) "
                                     "> -180 deg at every w > 0, so it never crosses -180 deg")
    return entry


@_plant_first
def analyse_channels(plant: BasePlant, params: Parameters, asm: LoopAssumptions) -> dict:
    """The six channels: loop-at-a-time on the full plant, plus the decoupled variants.

    Top level of each channel: margins of the linear plant's loop i with the
    other five closed (lags and delay included); zeta and wn of the decoupled
    channel M_ii s^2 + Kd_ii s + Kp_ii (Eq. 36-37) with M_ii the plant's
    locked inertia, and of its dominant pair with lags and delay.
    Variants: the paper's base-only channel (m_b, J_b,ii) with and without the
    actuators, the plant's diagonal as six decoupled channels, and the pure
    second-order channel (infinite gain margin).

    Parameters
    ----------
    params : Parameters
        The parameter set (the gains and the base's mass and inertia).
    asm : LoopAssumptions
        The actuator lags and the delay.

    Returns
    -------
    dict
        ``channels`` (one entry per channel), ``closed_loop`` (the closed loop's modes) and ``mimo``.
    """
    Kp, Kd = gain_matrices(params)
    H = plant.inertia
    J_b = params.base.inertia
    base_only = [params.base.mass] * 3 + [float(J_b[k, k]) for k in range(3)]
    mimo = mimo_loops(plant, Kp, Kd, asm)
    mimo_pure = mimo_loops(plant, Kp, Kd, None)
    out = {}
    for i, name in enumerate(CHANNELS):
        kp, kd, tau = Kp[i, i], Kd[i, i], asm.lag(i)
        pure = decoupled_loop(kp, kd, H[i, i], tau, None)
        L_dec = decoupled_loop(kp, kd, H[i, i], tau, asm)
        entry = channel_entry(mimo.loop(i), closed_loop_poles(pure), closed_loop_poles(L_dec), _rigid_body_limit(asm))
        entry.update({
            "model": "linear plant, loop-at-a-time (other five loops closed), actuator lag and delay",
            "inertia": float(H[i, i]),
            "inertia_at_crossover": float(1.0 / plant.inverse_inertia[i, i]),
            "Kp": float(kp), "Kd": float(kd), "actuator_lag_s": tau,
            "variants": {
                "base_only": decoupled_channel(kp, kd, base_only[i], tau, asm),
                "base_only_delay_only": decoupled_channel(kp, kd, base_only[i], 0.0, asm),
                "plant_diagonal": decoupled_channel(kp, kd, float(H[i, i]), tau, asm),
                "plant_diagonal_delay_only": decoupled_channel(kp, kd, float(H[i, i]), 0.0, asm),
                "pure_second_order": decoupled_channel(kp, kd, float(H[i, i]), tau, None),
            },
        })
        out[name] = entry
    closed = {
        "poles_with_actuators": _pole_list(mimo.closed_loop_poles),
        "poles_pure_second_order": _pole_list(mimo_pure.closed_loop_poles),
        "stable": bool(np.all(mimo.closed_loop_poles.real < 0.0)),
    }
    w_fast = _rigid_body_limit(asm)
    closed["rigid_body_modes_below_rad_s"] = w_fast
    for key, poles in (("pure_second_order", mimo_pure.closed_loop_poles), ("with_actuators", mimo.closed_loop_poles)):
        modes = poles[np.abs(poles) < w_fast]
        complex_pairs = modes[modes.imag > 1e-9 * np.abs(modes)]
        mags = np.abs(modes)
        closed[key] = {"slowest_rad_s": float(mags.min()), "fastest_rad_s": float(mags.max()),
                       "min_zeta_complex": float(np.min(-complex_pairs.real / np.abs(complex_pairs)))
                       if len(complex_pairs) else None}
    return {"channels": out, "closed_loop": closed, "mimo": mimo}


def _pole_list(poles) -> list:
    return [[float(p.real), float(p.imag)] for p in sorted(np.asarray(poles, dtype=complex), key=abs)]


__all__ = ["CHANNELS", "POSITION", "ATTITUDE", "AnalysisError", "LoopAssumptions", "BasePlant", "MimoLoop",
           "gain_matrices", "pd_gain_matrix", "decoupling", "decoupled_loop", "mimo_loops", "loop_margins",
           "pair_zeta_wn", "dominant_mode", "modes", "closed_loop_poles", "decoupled_channel", "analyse_channels",
           "LoopResponse", "as_response"]
