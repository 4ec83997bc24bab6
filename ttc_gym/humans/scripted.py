"""The taxonomy's cases (Fig. 1.2, (a) to (g)) played in the cell, relative to the robot.

Each time the robot starts a new straight segment of at least ``min_segment_m`` the hand is put
where the case says, relative to the TCP and the segment's direction (the case's +x axis is the
robot's direction of motion), and moves along the case's direction at a speed drawn from the
case's interval, with the chapter's velocity noise. After a safety stop the hand goes back to
its rest pose and the human resumes per its :class:`~.base.ResumePolicy`. It fills nothing.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.base import HumanModel, HumanStep, ResumePolicy, WorldView
from ttc_gym.humans.coworker import min_jerk
from ttc_gym.humans.taxonomy import SCENARIOS, scenario

__all__ = ["ScriptedCase"]


def _frame(direction: NDArray) -> NDArray:
    """Rotation whose x axis is ``direction`` (horizontal part), z up."""
    x = np.array([direction[0], direction[1], 0.0])
    n = np.linalg.norm(x)
    x = x / n if n > 1e-9 else np.array([1.0, 0.0, 0.0])
    z = np.array([0.0, 0.0, 1.0])
    return np.column_stack((x, np.cross(z, x), z))


class ScriptedCase(HumanModel):
    """One taxonomy case, replayed at each of the robot's segments (module docstring).

    Args:
        case: "A" to "G".
        noise_std_mps: velocity noise per axis, m/s (chapter: 0.1).
        min_segment_m: only segments this long re-anchor the hand, m.
        resume: the resume policy.
    """

    def __init__(
        self,
        case: str = "A",
        noise_std_mps: float = 0.1,
        min_segment_m: float = 0.15,
        resume: ResumePolicy | None = None,
    ):
        super().__init__(resume)
        if case not in SCENARIOS:
            raise ValueError(f"case must be one of {sorted(SCENARIOS)}, got {case!r}")
        self.case = scenario(case)
        if noise_std_mps < 0:
            raise ValueError(f"noise_std_mps must be >= 0, got {noise_std_mps!r}")
        self.noise_std_mps, self.min_segment_m = float(noise_std_mps), float(min_segment_m)

    def _reset(self) -> NDArray[np.float64]:
        self.pos = self.layout.rest.astype(np.float64).copy()
        self.vel = np.zeros(3)
        self._segment = -1
        self._retreat: tuple[NDArray, float, float] | None = None
        self._active = False
        return self.pos.copy()

    def anchor(self, world: WorldView) -> None:
        """Put the hand at the case's start for the robot's new segment."""
        r = _frame(world.segment_direction)
        self.pos = world.tcp_m + r @ np.asarray(self.case.human_start_m)
        speed = self.rng.uniform(*self.case.human_speed_range_mps)
        self.vel = speed * (r @ np.asarray(self.case.human_direction))
        self._active = True

    def step(self, world: WorldView) -> HumanStep:
        dt = self.dt_s
        if world.robot_stopped:
            if self._active:  # withdraw to rest
                d = float(np.linalg.norm(self.layout.rest - self.pos))
                self._retreat = (self.pos.copy(), max(1.875 * d / 0.4, dt), 0.0)
                self._active = False
            if self._retreat is not None:
                start, duration, t = self._retreat
                t += dt
                p, rate = min_jerk(start, self.layout.rest, t / duration)
                v = (self.layout.rest - start) * (rate / duration)
                self._retreat = (start, duration, t) if t < duration else None
                self.pos = p
                return HumanStep(p.copy(), v, -1, self.wants_resume(world))
            return HumanStep(self.pos.copy(), np.zeros(3), -1, self.wants_resume(world))
        if world.segment_index != self._segment and world.segment_length_m >= self.min_segment_m:
            self._segment = world.segment_index
            self.anchor(world)
        if not self._active:
            return HumanStep(self.pos.copy(), np.zeros(3), -1, False)
        v = self.vel + (self.rng.normal(0.0, self.noise_std_mps, 3) if self.noise_std_mps else 0.0)
        p = self.pos
        self.pos = p + v * dt
        return HumanStep(p.copy(), v, -1, False)
