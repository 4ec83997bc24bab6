"""What an episode of ``TrayCollab-v0`` measures, tick by tick: time moving and stopped, stops,
separations, contacts; and the totals of one step. All in simulated time (no wall clock)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ttc_gym.sim.cell import Tick

__all__ = ["EpisodeMetrics", "StepTotals"]


@dataclass
class StepTotals:
    """What happened during one ``step`` (one decision), for its reward, cost and info."""

    stops: int = 0
    """Safety stops issued."""
    resumed: bool = False
    """A stop was resolved by the human's resume command."""
    min_separation_m: float = math.inf
    """The closest the hand came to any robot sphere, m."""
    contacts_moving: int = 0
    """Contacts that began while the robot moved."""


class EpisodeMetrics:
    """Running totals of an episode."""

    def __init__(self) -> None:
        self.time_moving_s = 0.0
        self.time_stopped_s = 0.0
        self.n_stops = 0
        self.targets_filled_robot = 0
        self.targets_filled_human = 0
        self.episode_min_separation_m = math.inf
        self.min_separation_moving_m = math.inf  # over the ticks the TCP moved
        self.contacts_moving = 0
        self.contacts_stopped = 0
        self.episode_cost = 0.0
        self.in_contact = False

    def record(self, t: Tick, moving: bool, dt_s: float, step: StepTotals) -> None:
        """One control tick: ``moving`` when the TCP was faster than the env's threshold. A
        contact is counted once, at its onset, as moving or stopped."""
        if t.stopped:
            self.time_stopped_s += dt_s
        if moving:
            self.time_moving_s += dt_s
        if t.event == "stop_issued":
            self.n_stops += 1
            step.stops += 1
        elif t.event == "resumed":
            step.resumed = True
        sep = t.separation_m
        if moving and sep < self.min_separation_moving_m:
            self.min_separation_moving_m = sep
        if sep < step.min_separation_m:
            step.min_separation_m = sep
        if sep <= 0.0:
            if not self.in_contact:
                if moving:
                    self.contacts_moving += 1
                    step.contacts_moving += 1
                else:
                    self.contacts_stopped += 1
            self.in_contact = True
        else:
            self.in_contact = False

    def end_step(self, step: StepTotals) -> float:
        """Fold a step into the episode; returns the step's cost (contacts while moving)."""
        cost = float(step.contacts_moving)
        self.episode_cost += cost
        if step.min_separation_m < self.episode_min_separation_m:
            self.episode_min_separation_m = step.min_separation_m
        return cost

    def as_info(self) -> dict[str, float | int]:
        return {
            "time_moving_s": self.time_moving_s,
            "time_stopped_s": self.time_stopped_s,
            "n_stops": self.n_stops,
            "targets_filled_robot": self.targets_filled_robot,
            "targets_filled_human": self.targets_filled_human,
            "episode_min_separation_m": self.episode_min_separation_m,
            "min_separation_moving_m": self.min_separation_moving_m,
            "contacts_moving": self.contacts_moving,
            "contacts_stopped": self.contacts_stopped,
            "episode_cost": self.episode_cost,
        }
