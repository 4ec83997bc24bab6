"""The hand tracker between the human and the shield: what the shield sees of the hand.

A real cell tracks the hand with cameras or wearables that lag and jitter; the shield decides on
that reading, while contacts happen at the true hand. :class:`Tracker` models both: a latency of
whole control ticks (the reading is the hand of ``latency_ticks`` ticks ago) and zero-mean
Gaussian noise on the position (``noise_std_m`` per axis, drawn from the run's generator each
tick, after the human model's own draws). Velocities are passed through as delayed.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from ttc_gym.safety import _checks

__all__ = ["Tracker"]

Reading = tuple[NDArray[np.float64], NDArray[np.float64]]


class Tracker:
    """Latency and noise of the hand's reading.

    Args:
        noise_std_m: standard deviation of the position noise per axis, m, >= 0.
        latency_ticks: how many control ticks the reading lags, an integer >= 0.
    """

    def __init__(self, noise_std_m: float = 0.0, latency_ticks: int = 0):
        self.noise_std_m = _checks.non_negative("noise_std_m", noise_std_m)
        self.latency_ticks = _checks.integer("latency_ticks", latency_ticks, 0)
        self.rng: np.random.Generator | None = None
        self.reset(np.zeros(3), np.random.default_rng(0))

    def reset(self, hand_m: NDArray[np.float64], rng: np.random.Generator) -> Reading:
        """A new run: the hand at rest at ``hand_m`` for as long as the latency reaches back;
        noise drawn from ``rng``. Returns the first reading (no noise: the hand is at rest)."""
        self.rng = rng
        first = (np.asarray(hand_m, dtype=np.float64).copy(), np.zeros(3))
        self._history: deque[Reading] = deque(
            [first] * (self.latency_ticks + 1), maxlen=self.latency_ticks + 1
        )
        self.reading = first
        return first

    def read(self, position_m: NDArray[np.float64], velocity_mps: NDArray[np.float64]) -> Reading:
        """This tick's reading of the hand at ``position_m`` moving at ``velocity_mps``."""
        if self.latency_ticks:
            self._history.append((position_m, velocity_mps))
            p, v = self._history[0]
        else:
            p, v = position_m, velocity_mps
        if self.noise_std_m:
            p = p + self.rng.normal(0.0, self.noise_std_m, 3)
        self.reading = (p, v)
        return self.reading
