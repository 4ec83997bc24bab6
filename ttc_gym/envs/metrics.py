"""What an episode of ``TrayCollab-v0`` measures, tick by tick: time moving and stopped, stops,
separations, contacts of the hand and of the arm, the fluency of the team; and the totals of one
step. All in simulated time (no wall clock).

**Fluency** (Hoffman, "Evaluating Fluency in Human-Robot Collaboration", IEEE THMS 49(3) 2019,
the four objective metrics, as fractions of the time so far): the robot is *active* while it
carries out a fill decision and no safety stop holds it; the person while it reaches, picks or
places (not while it pauses at rest, waits or withdraws). ``robot_idle_frac`` and
``human_idle_frac`` are the time each is not active; ``concurrent_activity_frac`` the time both
are; ``functional_delay_s`` the time neither is (Hoffman's delay between one agent's end and the
other's start, summed: in this concurrent task, the team's idle gaps); ``human_wait_s`` the time
the person was slowed, paused or sent back by the robot (comfort, a path blocked, a stop).
Lasota and Shah (Human Factors 57(1) 2015) measured these on a real team: with human-aware motion
planning, 19.9 % more concurrent motion, 2.96 % less human idle time, 17.3 % less robot idle time
and 15.1 % more separation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ttc_gym.sim.cell import Tick

__all__ = ["CONTACT_RELEASE_M", "EpisodeMetrics", "StepTotals"]

# a contact ends once the gap exceeds this, m: three times the standard deviation (3 mm) of the
# simulated hand's tremor about its path, so the tremor alone cannot end and restart a contact
CONTACT_RELEASE_M = 0.01


@dataclass
class Fluency:
    """Hoffman's objective fluency metrics over some span of ticks (module docstring)."""

    total_s: float = 0.0
    robot_idle_s: float = 0.0
    human_idle_s: float = 0.0
    concurrent_s: float = 0.0
    functional_delay_s: float = 0.0
    human_wait_s: float = 0.0

    def record(self, robot_active: bool, human_active: bool, human_waiting: bool, dt_s: float):
        """One tick of ``dt_s`` in which each agent was active or not."""
        self.total_s += dt_s
        if robot_active:
            if human_active:
                self.concurrent_s += dt_s
            else:
                self.human_idle_s += dt_s
        else:
            self.robot_idle_s += dt_s
            if not human_active:
                self.human_idle_s += dt_s
                self.functional_delay_s += dt_s
        if human_waiting:
            self.human_wait_s += dt_s

    def as_info(self) -> dict[str, float]:
        t = self.total_s or math.inf
        return {
            "robot_idle_frac": self.robot_idle_s / t,
            "human_idle_frac": self.human_idle_s / t,
            "concurrent_activity_frac": self.concurrent_s / t,
            "functional_delay_s": self.functional_delay_s,
            "human_wait_s": self.human_wait_s,
        }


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
    """Contacts of the person (hand or arm) that began while the robot moved."""
    fluency: Fluency = field(default_factory=Fluency)
    """The step's fluency metrics."""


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
        self.arm_contacts_moving = 0
        self.arm_contacts_stopped = 0
        self.arm_in_contact = False
        self.episode_min_separation_person_m = math.inf  # hand or arm
        self.n_startles = 0
        self.n_lapses = 0
        self.fluency = Fluency()

    def record_team(
        self, robot_active: bool, human_active: bool, human_waiting: bool, event: str,
        dt_s: float, step: StepTotals,
    ) -> None:  # fmt: skip
        """What each agent did this tick, for the fluency metrics; ``event`` the human's."""
        self.fluency.record(robot_active, human_active, human_waiting, dt_s)
        step.fluency.record(robot_active, human_active, human_waiting, dt_s)
        if event == "startle":
            self.n_startles += 1
        elif event == "lapse":
            self.n_lapses += 1

    def record(self, t: Tick, moving: bool, dt_s: float, step: StepTotals) -> None:
        """One control tick: ``moving`` when the TCP was faster than the env's threshold. A
        contact (of the hand, or of the arm) is counted once, at its onset, as moving or
        stopped."""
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
        self.in_contact = self._contact(sep, self.in_contact, moving, step, "contacts")
        arm = t.arm_separation_m
        person = sep if sep < arm else arm
        if person < self.episode_min_separation_person_m:
            self.episode_min_separation_person_m = person
        self.arm_in_contact = self._contact(arm, self.arm_in_contact, moving, step, "arm_contacts")

    def _contact(self, sep: float, was: bool, moving: bool, step: StepTotals, kind: str) -> bool:
        """Count a contact of the hand (``kind`` "contacts") or the arm ("arm_contacts") at its
        onset, as moving (also the step's, for its cost) or stopped; returns whether in contact.
        A contact begins at a separation <= 0 and ends only once the gap exceeds
        ``CONTACT_RELEASE_M``: a hand resting against the robot, its tremor taking it a few
        millimetres off and back, makes one contact, not one per tick it touches again."""
        if sep > (CONTACT_RELEASE_M if was else 0.0):
            return False
        if not was:
            if moving:
                setattr(self, f"{kind}_moving", getattr(self, f"{kind}_moving") + 1)
                step.contacts_moving += 1
            else:
                setattr(self, f"{kind}_stopped", getattr(self, f"{kind}_stopped") + 1)
        return True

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
            "arm_contacts_moving": self.arm_contacts_moving,
            "arm_contacts_stopped": self.arm_contacts_stopped,
            "episode_min_separation_person_m": self.episode_min_separation_person_m,
            "n_startles": self.n_startles,
            "n_lapses": self.n_lapses,
            **self.fluency.as_info(),
        }
