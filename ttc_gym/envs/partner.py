"""What the robot can know of its partner: the sensed hand's last seconds and the tray's
changes, summarised for the observation's ``partner_*`` elements.

Everything here comes from what a real cell senses: the hand tracker's readings (the same ones
the shield gets, noise and latency included), the tray (which compartments the person filled,
when), and the robot's own safety stops. Nothing comes from inside the human model.

The hand's position is sampled at 10 Hz into a 3 s ring (speeds from position differences over
0.1 s, which the tracker's velocity noise does not reach). At a decision :meth:`features` gives:

- ``partner_speed``: the hand's mean speed over the last second, m/s;
- ``partner_peak_speed``: its highest speed over the last 3 s, m/s (the person's reach speed:
  how fast the person gets to a compartment);
- ``partner_still``: how long the hand has been still (below 0.05 m/s), s / 3 s, capped at 1
  (a pause at rest, a wait beside the robot, a yield);
- ``partner_pace``: the compartments the person filled in the last 20 s, / 5, capped at 1;
- ``partner_since_stop``: time since the robot's last safety stop began, s / 10 s, capped at 1
  (a stopped person is cautious for a while after);
- ``partner_tcp_closing``: the hand's closing speed on the TCP over the last 0.5 s, m/s
  (positive: coming at the robot, negative: backing off);
- ``partner_closing_k`` for each compartment ``k``: the hand's closing speed on the point above
  compartment ``k`` over the last 0.5 s, m/s: the compartment it closes on fastest is its likely
  target (a reach to ``k`` closes on ``k`` at the hand's whole speed).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.coworker import HOVER_M

__all__ = ["PartnerHistory"]

SAMPLE_TICKS = 10  # one sample every 10 control ticks (10 Hz at the 100 Hz control rate)
RING = 31  # 3 s of samples at 10 Hz, plus the one they start from
STILL_MPS = 0.05  # a hand slower than this is still, m/s
STILL_CAP_S = 3.0
PACE_WINDOW_S = 20.0
PACE_FULL = 5.0  # fills in PACE_WINDOW_S shown as 1
STOP_CAP_S = 10.0
CLOSING_SAMPLES = 5  # closing speeds over the last 0.5 s


class PartnerHistory:
    """The partner's last seconds, updated every control tick (module docstring).

    Args:
        compartments: each compartment's centre, (n, 3) m.
        dt_s: the control period, s.
    """

    def __init__(self, compartments: NDArray[np.float64], dt_s: float):
        # where the hand places: HOVER_M above each compartment
        self.targets = np.asarray(compartments, dtype=np.float64) + (0.0, 0.0, HOVER_M)
        self.dt_s = float(dt_s)
        self.sample_dt_s = SAMPLE_TICKS * self.dt_s
        self.reset(np.zeros(3), 0.0)

    def reset(self, hand_m: NDArray[np.float64], time_s: float) -> None:
        """A new run with the hand sensed at ``hand_m`` at ``time_s``."""
        hand = [float(x) for x in hand_m]
        self._ring = deque([hand] * RING, maxlen=RING)  # oldest first
        self._tick = 0
        self._last = hand
        self._fills: list[float] = []
        self._stop_at = -math.inf
        self._was_stopped = False
        self._time = float(time_s)

    def update(self, hand_m: NDArray[np.float64], stopped: bool, time_s: float) -> None:
        """One control tick: the sensed hand (non-finite readings keep the last finite one),
        whether the robot is stopped, the time."""
        self._time = time_s
        if stopped and not self._was_stopped:
            self._stop_at = time_s
        self._was_stopped = stopped
        self._tick += 1
        if self._tick == SAMPLE_TICKS:
            self._tick = 0
            x, y, z = hand_m[0], hand_m[1], hand_m[2]
            if math.isfinite(x) and math.isfinite(y) and math.isfinite(z):
                self._last = [float(x), float(y), float(z)]
            self._ring.append(self._last)

    def filled(self, time_s: float) -> None:
        """The person filled a compartment at ``time_s``."""
        self._fills.append(time_s)

    def features(self, tcp_m: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """``(scalars, closing)``: the six scalars in the module docstring's order and the
        closing speed on each compartment (n,), all finite."""
        ring = np.array(self._ring)
        speeds = np.linalg.norm(np.diff(ring, axis=0), axis=1) / self.sample_dt_s  # (RING-1,)
        still = 0
        for s in speeds[::-1]:
            if s >= STILL_MPS:
                break
            still += 1
        now, then = ring[-1], ring[-1 - CLOSING_SAMPLES]
        span = CLOSING_SAMPLES * self.sample_dt_s
        d_now = np.linalg.norm(self.targets - now, axis=1)
        d_then = np.linalg.norm(self.targets - then, axis=1)
        tcp = np.asarray(tcp_m, dtype=np.float64)
        tcp_closing = (np.linalg.norm(tcp - then) - np.linalg.norm(tcp - now)) / span
        t = self._time
        self._fills = [f for f in self._fills if t - f < PACE_WINDOW_S]
        since_stop = t - self._stop_at
        scalars = np.array(
            [
                float(speeds[-10:].mean()),
                float(speeds.max()),
                min(still * self.sample_dt_s / STILL_CAP_S, 1.0),
                min(len(self._fills) / PACE_FULL, 1.0),
                min(since_stop / STOP_CAP_S, 1.0) if math.isfinite(since_stop) else 1.0,
                float(tcp_closing),
            ]
        )
        return scalars, (d_then - d_now) / span
