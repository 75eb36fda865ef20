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
for bit. The stream's state, the next noise sample and the delay line are plain data
(:meth:`Sensor.get_state`), so an FMU state carries them.

A sensor with zero noise, zero bias and no delay is not used at all (:func:`sensor_for` returns
None): the controller then sees the plant's outputs exactly, as before these parameters existed.
"""
from __future__ import annotations

from collections import deque

import numpy as np

#: the measured quantities, in the order of the controller's 12 inputs (3 components each)
QUANTITIES = ("r", "euler", "v", "w")
N_MEASURED = 3 * len(QUANTITIES)


class SensorError(ValueError):
    """A sensor parameter is out of range; the message names the FMU variable."""


class Sensor:
    """White noise + bias + a delay line of whole control periods on the 12 measured numbers."""

    def __init__(self, std, bias, delay: int, seed: int):
        self.std = np.array(std, dtype=float).reshape(N_MEASURED)
        self.bias = np.array(bias, dtype=float).reshape(N_MEASURED)
        self.delay = int(delay)
        self.seed = int(seed)
        self.noisy = bool(np.any(self.std != 0.0))
        self.reset()

    def reset(self) -> None:
        """Back to the start of the run: a fresh noise stream from the seed, an empty delay line."""
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        self._noise = self._draw()
        self._history: deque = deque(maxlen=self.delay)
        self.samples = 0

    def _draw(self) -> np.ndarray:
        return self._rng.standard_normal(N_MEASURED) if self.noisy else np.zeros(N_MEASURED)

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
        return {"rng": self._rng.bit_generator.state, "noise": self._noise.tolist(),
                "history": [m.tolist() for m in self._history], "samples": self.samples}

    def set_state(self, state: dict) -> None:
        history = [np.array(m, dtype=float) for m in state["history"]]
        noise = np.array(state["noise"], dtype=float)
        if noise.shape != (N_MEASURED,) or any(m.shape != (N_MEASURED,) for m in history) \
                or len(history) > self.delay:
            raise SensorError(f"sensor state does not fit this sensor (delay {self.delay}): "
                              f"{len(history)} delayed samples, noise of shape {noise.shape}")
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = state["rng"]
        self._rng, self._noise, self.samples = rng, noise, int(state["samples"])
        self._history = deque(history, maxlen=self.delay)


def sensor_for(std, bias, delay: int, seed: int) -> Sensor | None:
    """The sensor of these settings, or None if it would change nothing (no noise, bias or delay)."""
    std, bias = np.asarray(std, dtype=float), np.asarray(bias, dtype=float)
    if not np.any(std != 0.0) and not np.any(bias != 0.0) and int(delay) == 0:
        return None
    return Sensor(std, bias, delay, seed)
