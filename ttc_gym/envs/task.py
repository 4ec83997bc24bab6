"""The tray-filling task: who fills which compartment, the tray's state, the reward.

Interaction levels (the chapter's Fig. 1.5, from nearly no crossing paths to many), on a tray
whose rows run away from the robot and whose columns run from the robot's feeder side (-y) to
the human's (+y):

- ``"low"``: the robot owns the columns on its feeder's side, the human the others; their
  paths do not cross.
- ``"medium"``: the outer quarter of columns on each side is owned, the middle ones are shared
  (either may fill them).
- ``"high"``: every compartment is shared, and the co-worker sometimes goes for the very
  compartment the robot is heading for (``steal_probability``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.base import OWNER_EITHER, OWNER_HUMAN, OWNER_ROBOT

__all__ = [
    "INTERACTIONS",
    "MAX_EPISODE_S",
    "MIN_EPISODE_S",
    "STEAL_PROBABILITY",
    "RewardWeights",
    "Tray",
    "check_max_episode_s",
    "owners",
    "reward_terms",
]

INTERACTIONS = ("low", "medium", "high")
MIN_EPISODE_S = 0.01
"""The shortest episode, s: one 100 Hz control tick."""
MAX_EPISODE_S = 86_400.0
"""The longest episode, s: a day of simulated time."""


def check_max_episode_s(value: float, name: str = "max_episode_s") -> float:
    """An episode's time limit in [:data:`MIN_EPISODE_S`, :data:`MAX_EPISODE_S`] s."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (MIN_EPISODE_S <= value <= MAX_EPISODE_S)
    ):
        raise ValueError(
            f"{name} must be a number of seconds in [{MIN_EPISODE_S}, {MAX_EPISODE_S}] (one "
            f"control tick to a day), got {value!r}"
        )
    return float(value)


STEAL_PROBABILITY = {"low": 0.0, "medium": 0.0, "high": 0.3}
"""The co-worker's chance of going for the robot's target, per interaction level."""


def owners(rows: int, cols: int, interaction: str) -> NDArray[np.int64]:
    """Owner of each compartment, row by row (0 robot, 1 human, 2 either), for a level."""
    if interaction not in INTERACTIONS:
        raise ValueError(f"interaction must be one of {INTERACTIONS}, got {interaction!r}")
    col = np.tile(np.arange(cols), rows)
    if interaction == "high":
        return np.full(rows * cols, OWNER_EITHER, dtype=np.int64)
    if interaction == "low":
        split = cols // 2 if cols > 1 else 1
        out = np.where(col < split, OWNER_ROBOT, OWNER_HUMAN)
        if cols == 1:  # one column: split by rows instead (near rows to the robot)
            out = np.where(np.arange(rows) < max(1, rows // 2), OWNER_ROBOT, OWNER_HUMAN)
        return out.astype(np.int64)
    q = max(1, cols // 4)
    out = np.full(rows * cols, OWNER_EITHER, dtype=np.int64)
    out[col < q] = OWNER_ROBOT
    out[col >= cols - q] = OWNER_HUMAN if cols > 1 else OWNER_EITHER
    return out


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward's terms (each term is reported in ``info["reward_terms"]``)."""

    robot_fill: float = 1.0
    """Per token the robot placed."""
    completion: float = 5.0
    """Once, when the tray is full (team completion)."""
    time_per_s: float = -0.05
    """Per simulated second (a step's duration)."""
    safety_stop: float = -1.0
    """Per safety stop issued."""
    masked_action: float = -0.1
    """Per action the mask did not allow (it is carried out as a wait)."""
    contact: float = 0.0
    """Per contact while the robot moves (the cost counts these too)."""
    human_wait_per_s: float = 0.0
    """Per second the person waited for the robot during the step: slowed, paused or sent back
    by it (the fluency metric ``human_wait_s``, :mod:`~ttc_gym.envs.metrics`)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"reward weight {f.name} must be a finite number, got {v!r}")

    @classmethod
    def from_any(cls, value) -> RewardWeights:
        """From a :class:`RewardWeights`, a dict of some weights, or None (the defaults)."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            names = {f.name for f in fields(cls)}
            unknown = sorted(set(value) - names)
            if unknown:
                raise ValueError(
                    f"reward_weights has unknown key(s) {unknown}; allowed: {sorted(names)}"
                )
            return cls(**value)
        raise ValueError(f"reward_weights must be a RewardWeights, a dict or None, got {value!r}")


class Tray:
    """Which compartments are filled, and by whom the others may be (the task's state).

    Args:
        owner: the owner of each compartment (:func:`owners`), row by row.
        centres: each compartment's centre on the table, (n, 3) m.
    """

    def __init__(self, owner: NDArray[np.int64], centres: NDArray[np.float64]):
        self.owner, self.centres = owner, centres
        self.n = len(owner)
        self.robot_may_fill = owner != OWNER_HUMAN
        self.reset()

    def reset(self) -> None:
        self.occupancy = np.zeros(self.n, dtype=bool)
        self._filled = 0  # the count of occupancy, checked every tick

    def fill(self, k: int) -> None:
        """Compartment ``k`` receives a token."""
        self.occupancy[k] = True
        self._filled += 1

    @property
    def full(self) -> bool:
        return self._filled == self.n

    def allowed(self) -> NDArray[np.bool_]:
        """The robot's allowed actions: free compartments it may fill, then the wait (True)."""
        mask = np.ones(self.n + 1, dtype=bool)
        mask[: self.n] = ~self.occupancy & self.robot_may_fill
        return mask


def reward_terms(
    w: RewardWeights,
    placed: int,
    full: bool,
    sim_time_s: float,
    stops: int,
    masked: bool,
    contacts_moving: int,
    human_wait_s: float = 0.0,
) -> dict[str, float]:
    """The step's reward, term by term (its sum is the reward; the order is the summation's)."""
    return {
        "robot_fill": w.robot_fill * placed,
        "completion": w.completion * float(full),
        "time": w.time_per_s * sim_time_s,
        "safety_stop": w.safety_stop * stops,
        "masked_action": w.masked_action * float(masked),
        "contact": w.contact * contacts_moving,
        "human_wait": w.human_wait_per_s * human_wait_s,
    }
