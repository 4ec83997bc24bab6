"""The two-sphere simulator for falsification: a shielded robot against a batch of hand motions.

As Evaluation I's simulator (:mod:`~ttc_gym.sim.two_spheres`), vectorised over runs at 100 Hz,
with what a worst-case search needs that the chapter's does not model:

- the hand follows a :class:`~ttc_gym.humans.adversary.HandMotion` (a velocity change at its
  switch time, within its acceleration, never above 2.0 m/s);
- the robot **brakes**: it does not stop at once but decelerates at ``nominal / stopping_time_s``
  (the cell's arm reaches rest within ``stopping_time_s``, 0.25 s by default) and, under a
  speed-scaling shield, follows the published speed within the same acceleration. While it still
  moves (faster than ``moving_threshold_mps``, the env's 0.01 m/s) the separation counts;
- the shield sees the hand ``sensor_latency_s`` late (the env's ``sensor_latency_s``); a
  stop-only shield sees the robot's actual velocity, a scaling one its velocity at nominal speed
  (as in the cell);
- a table ``table_below_m`` under the robot, if given: the hand slides on it, never through;
- Algorithm 1 latches the stop: no resume within the horizon (the person would give it).

The robot's sphere starts at the origin moving along +x at ``nominal_speed_mps`` (the taxonomy's
frame). :func:`simulate_motions` returns per run the minimum surface separation while the robot
moved and the robot's speed at the first contact while it moved (0 without one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.adversary import HORIZON_S, HandDynamics, HandMotion, HandMotionSpace
from ttc_gym.safety import BatchSafetyMonitor, Shield, _checks

__all__ = ["AdversaryConfig", "MotionResult", "simulate_motions"]


@dataclass(frozen=True)
class AdversaryConfig:
    """The robot's side of a falsification run (defaults: the env's)."""

    nominal_speed_mps: float = 0.2
    stopping_time_s: float = 0.25
    moving_threshold_mps: float = 0.01
    sensor_latency_s: float = 0.0
    radius_m: float = 0.05
    dt_s: float = 0.01
    horizon_s: float = HORIZON_S
    table_below_m: float = np.inf
    """How far below the robot's centre a table's top is, m (the hand cannot pass through it;
    inf: no table, the chapter's free space). The cell's TCP works 0.10 m above its table."""

    def __post_init__(self) -> None:
        for name in ("nominal_speed_mps", "stopping_time_s", "radius_m", "dt_s", "horizon_s"):
            _checks.positive(name, getattr(self, name))
        _checks.non_negative("moving_threshold_mps", self.moving_threshold_mps)
        _checks.non_negative("sensor_latency_s", self.sensor_latency_s)
        if not (self.table_below_m > self.radius_m):
            raise ValueError(
                f"table_below_m must be > radius_m ({self.radius_m}: the hand fits under the "
                f"robot; inf: no table), got {self.table_below_m!r}"
            )

    @property
    def floor_z_m(self) -> float:
        """The lowest the hand's centre goes, in the robot's frame (-inf without a table)."""
        return -self.table_below_m + self.radius_m

    @property
    def latency_ticks(self) -> int:
        return round(self.sensor_latency_s / self.dt_s)


class MotionResult(NamedTuple):
    """Per run, arrays of shape (n,)."""

    min_separation_moving_m: NDArray[np.float64]
    """The smallest surface gap while the robot moved (negative: the spheres overlap)."""
    contact_speed_mps: NDArray[np.float64]
    """The robot's speed at the first tick of contact while it moved; 0 without contact."""
    stop_time_s: NDArray[np.float64]
    """When the stop was issued (the horizon if never)."""
    robot_path: NDArray[np.float64] | None = None
    """(ticks, 3) robot centres of run ``record``; None unless recorded."""
    hand_path: NDArray[np.float64] | None = None
    """(ticks, 3) hand centres of run ``record``."""


def simulate_motions(
    shield: Shield, motions: HandMotion, cfg: AdversaryConfig, record: int | None = None
) -> MotionResult:
    """Run every motion of the batch against ``shield`` (Algorithm 1 around it)."""
    n = len(motions.start_gap_m)
    rsum = 2.0 * cfg.radius_m
    direction = np.array([1.0, 0.0, 0.0])
    p_r = np.zeros((n, 3))
    speed = np.full(n, cfg.nominal_speed_mps)  # the robot's actual speed
    p_h, v_h = HandMotionSpace.hand_start(motions, p_r, rsum)
    hand = HandDynamics(motions, p_h, v_h, cfg.floor_z_m)
    p_h, v_h = hand.p, hand.v  # lifted onto the table if it started under it
    monitor = BatchSafetyMonitor(shield, n=n, nominal_speed_mps=cfg.nominal_speed_mps)
    accel_r = cfg.nominal_speed_mps / cfg.stopping_time_s
    lag = cfg.latency_ticks
    seen = [(p_h, v_h)] * (lag + 1)  # what the sensor reports, oldest first (never mutated:
    # every tick rebinds p_h and v_h to new arrays)
    v_nominal = np.broadcast_to(direction * cfg.nominal_speed_mps, (n, 3))
    min_sep = np.full(n, np.inf)
    contact_speed = np.zeros(n)
    stop_time = np.full(n, cfg.horizon_s)
    rec_r, rec_h = [], []
    for k in range(round(cfg.horizon_s / cfg.dt_s)):
        t = k * cfg.dt_s
        # the separation of this tick, while the robot moves
        gap = np.linalg.norm(p_r - p_h, axis=1) - rsum
        moving = speed > cfg.moving_threshold_mps
        np.minimum(min_sep, np.where(moving, gap, np.inf), out=min_sep)
        first = moving & (gap <= 0.0) & (contact_speed == 0.0)
        contact_speed[first] = speed[first]
        if record is not None:
            rec_r.append(p_r[record].copy())
            rec_h.append(p_h[record].copy())
        # the shield: the sensed hand, the robot's velocity (at nominal for a scaling shield)
        ph_seen, vh_seen = seen[0]
        v_r = v_nominal if shield.scales else direction * speed[:, None]
        out = monitor.step(p_r, v_r, ph_seen, vh_seen)
        stop_time = np.where(out.stop_issued & (stop_time == cfg.horizon_s), t, stop_time)
        wanted = np.where(monitor.stopped, 0.0, out.speed_mps)
        speed = speed + np.clip(wanted - speed, -accel_r * cfg.dt_s, accel_r * cfg.dt_s)
        p_r = p_r + direction * (speed * cfg.dt_s)[:, None]
        # the hand: its switch, then toward the target velocity within its acceleration
        p_h, v_h = hand.step(t, p_r, cfg.dt_s)
        seen = [*seen[1:], (p_h, v_h)]
    return MotionResult(
        min_sep,
        contact_speed,
        stop_time,
        None if record is None else np.array(rec_r),
        None if record is None else np.array(rec_h),
    )
