"""The controller's measurement of the base state: white noise, bias and a delay in control periods.

The plant's outputs (base position r, X-Y-Z Euler angles, velocity v, angular velocity w; 12
numbers in the order of the controller's inputs) are the true state. The controller sees, at its
j-th control step (j = 0 at the first doStep after initialisation),

    m_j = x_j + b + s * n_j,        n_j ~ N(0, I) independent (white) from one step to the next,

with the bias b and the standard deviations s per component, and it uses the measurement of
``delay`` = k control periods ago, m_(j-k) (the first measurement m_0 before that: the sensor's
history starts at rest at its first reading). For the feedback loop a measurement delay of k
periods is the same as an actuation delay of k periods; the feedforward stays aligned with the
planned arm motion, which the controller knows in advance.

The noise is a stream seeded per run (``sensor.seed``): the same seed gives the same noise, bit
for bit. The generator is the C controller's (``satctl_rng_*`` in fmu_src/core/satctl.c), written
here in plain Python integers and ``math``, so that both give the same noise to the last bit:
xoshiro256++ (Blackman and Vigna), its 256-bit state seeded with four successive outputs of
splitmix64 from the seed, and standard normals by the Box-Muller transform in pairs,

    u1 = ((a >> 11) + 1) 2^-53 in (0, 1],   u2 = (b >> 11) 2^-53 in [0, 1),
    z0 = sqrt(-2 log u1) cos(2 pi u2),      z1 = sqrt(-2 log u1) sin(2 pi u2),

with a, b two successive 64-bit outputs. The stream's state (the four 64-bit words, as ints), the
next noise sample and the delay line are plain data (:meth:`Sensor.get_state`), so an FMU state
carries them.

A sensor with zero noise, zero bias and no delay is not used at all (:func:`sensor_for` returns
None): the controller then sees the plant's outputs exactly, as before these parameters existed.
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from ..errors import ParameterError

#: the measured quantities, in the order of the controller's 12 inputs (3 components each)
QUANTITIES = ("r", "euler", "v", "w")
N_MEASURED = 3 * len(QUANTITIES)


class SensorError(ParameterError):
    """A sensor parameter is out of range; the message names the FMU variable."""


_MASK64 = (1 << 64) - 1
_TWO_PI = 2.0 * math.pi
_2_POW_M53 = 2.0 ** -53


def _splitmix64(x: int) -> tuple[int, int]:
    """(next state, output) of splitmix64 (Steele, Lea, Flood)."""
    x = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return x, z ^ (z >> 31)


class Xoshiro256pp:
    """xoshiro256++ on Python ints, seeded by splitmix64; normals by Box-Muller in pairs (module docstring)."""
    __slots__ = ("s",)

    def __init__(self, seed: int = 0):
        x, s = int(seed) & _MASK64, []
        for _ in range(4):
            x, z = _splitmix64(x)
            s.append(z)
        self.s = s

    def next(self) -> int:
        """The next 64-bit output."""
        s0, s1, s2, s3 = self.s
        t = (s0 + s3) & _MASK64
        result = ((((t << 23) | (t >> 41)) & _MASK64) + s0) & _MASK64
        u = (s1 << 17) & _MASK64
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= u
        s3 = ((s3 << 45) | (s3 >> 19)) & _MASK64
        self.s = [s0, s1, s2, s3]
        return result

    def normals(self, n: int) -> list[float]:
        """n standard normal draws (pairs of one Box-Muller transform; an odd n drops the last pair's second)."""
        out = []
        for _ in range(0, n, 2):
            u1 = ((self.next() >> 11) + 1) * _2_POW_M53
            u2 = (self.next() >> 11) * _2_POW_M53
            r = math.sqrt(-2.0 * math.log(u1))
            a = _TWO_PI * u2
            out.append(r * math.cos(a))
            out.append(r * math.sin(a))
        return out[:n]

    def get_state(self) -> list[int]:
        return list(self.s)

    def set_state(self, state) -> None:
        s = list(state)
        if len(s) != 4 or any(isinstance(w, bool) or not isinstance(w, int) or not 0 <= w <= _MASK64 for w in s) \
                or not any(s):
            raise SensorError(f"sensor state: the random generator's state must be 4 integers in 0..2^64-1, "
                              f"not all zero, got {state!r}")
        self.s = s


class Sensor:
    """White noise + bias + a delay line of whole control periods on the 12 measured numbers.

    Parameters
    ----------
    std : array_like
        The noise's standard deviation of each of the 12 measured numbers.
    bias : array_like
        The bias of each of the 12 measured numbers.
    delay : int
        The delay in whole control periods.
    seed : int
        The noise stream's seed.
    """

    def __init__(self, std, bias, delay: int, seed: int):
        self.std = np.array(std, dtype=float).reshape(N_MEASURED)
        self.bias = np.array(bias, dtype=float).reshape(N_MEASURED)
        self.delay = int(delay)
        self.seed = int(seed)
        self.noisy = bool(np.any(self.std != 0.0))
        self.reset()

    def reset(self) -> None:
        """Back to the start of the run: a fresh noise stream from the seed, an empty delay line."""
        self._rng = Xoshiro256pp(self.seed)
        self._noise = self._draw()
        self._history: deque = deque(maxlen=self.delay)
        self.samples = 0

    def _draw(self) -> np.ndarray:
        return np.array(self._rng.normals(N_MEASURED)) if self.noisy else np.zeros(N_MEASURED)

    def measure(self, x: np.ndarray, commit: bool = True) -> np.ndarray:
        """The measurement the controller uses at this step, from the true state ``x`` (12 numbers).

        ``commit`` False gives the same value without advancing the sensor (the outputs an FMU
        shows during initialisation are those of its first step)."""
        m = x + self.bias + self.std * self._noise
        used = self._history[0] if self._history else m
        if commit:
            if self.delay:
                self._history.append(m)
            self._noise = self._draw()
            self.samples += 1
        return used

    # -- FMU state -------------------------------------------------------------------------

    def get_state(self) -> dict:
        return {"rng": self._rng.get_state(), "noise": self._noise.tolist(),
                "history": [m.tolist() for m in self._history], "samples": self.samples}

    def set_state(self, state: dict) -> None:
        history = [np.array(m, dtype=float) for m in state["history"]]
        noise = np.array(state["noise"], dtype=float)
        if noise.shape != (N_MEASURED,) or any(m.shape != (N_MEASURED,) for m in history) \
                or len(history) > self.delay:
            raise SensorError(f"sensor state does not fit this sensor (delay {self.delay}): "
                              f"{len(history)} delayed samples, noise of shape {noise.shape}")
        rng = Xoshiro256pp()
        rng.set_state(state["rng"])
        self._rng, self._noise, self.samples = rng, noise, int(state["samples"])
        self._history = deque(history, maxlen=self.delay)


def sensor_for(std, bias, delay: int, seed: int) -> Sensor | None:
    """The sensor of these settings, or None if it would change nothing (no noise, bias or delay).

    Parameters
    ----------
    std, bias : array_like
        The 12 measured numbers' noise standard deviations and biases.
    delay : int
        The delay in whole control periods.
    seed : int
        The noise stream's seed.

    Returns
    -------
    Sensor or None
        The sensor, None for a perfect one.
    """
    std, bias = np.asarray(std, dtype=float), np.asarray(bias, dtype=float)
    if not np.any(std != 0.0) and not np.any(bias != 0.0) and int(delay) == 0:
        return None
    return Sensor(std, bias, delay, seed)


class AccelerationEstimate:
    """The base's acceleration [a; alpha] (inertial) from the measured velocities [v; w]: the
    backward difference with the last committed step, low-pass filtered,

        raw = (rate_k - rate_(k-1)) / (t_k - t_(k-1)),   est_k = est_(k-1) + f (raw - est_(k-1)),
        f = dt / (tau + dt),

    starting at zero; the held estimate when there is no difference to take (the first step, or a
    step not after the last one). It lags the true acceleration by about half a period plus tau.

    Parameters
    ----------
    tau : float
        The low-pass filter's time constant (s).
    """

    def __init__(self, tau: float):
        self.tau = float(tau)
        self.reset()

    def reset(self) -> None:
        self.rate_prev = np.zeros(6)
        self.time_prev = 0.0
        self.accel = np.zeros(6)
        self.rates_held = False

    def estimate(self, t: float, rate: np.ndarray, commit: bool = True) -> np.ndarray:
        """The estimate at t from the measured [v; w] (6 numbers); ``commit`` stores them."""
        dt = t - self.time_prev
        if self.rates_held and dt > 0.0:
            f = dt / (self.tau + dt)
            accel = self.accel + f * ((np.asarray(rate, dtype=float) - self.rate_prev) / dt - self.accel)
        else:
            accel = self.accel.copy()
        if commit:
            self.accel = accel
            self.rate_prev = np.array(rate, dtype=float)
            self.time_prev = float(t)
            self.rates_held = True
        return accel
