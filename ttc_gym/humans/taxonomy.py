"""The chapter's taxonomy of human-robot situations (Fig. 1.2, cases (a) to (g)).

Each :class:`Scenario` places the robot's end effector at the origin moving along +x (its main
direction) and the human's hand on the x axis at ``initial_distance_m`` (between centres), moving
along ``human_direction``. Lateral offsets put the "without probable contact" cases off the line.
Cases A, C and E are the three in which a contact may happen, and the chapter's evaluations use
them with its speed intervals; the others get intervals of our choosing (documented per case).

Positions are in m, speeds in m/s, directions are unit vectors in the cell's frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["SCENARIOS", "Scenario", "scenario"]


@dataclass(frozen=True)
class Scenario:
    """One prototypical situation of Fig. 1.2.

    Attributes:
        key: "A" to "G" (the chapter calls (a), (c), (e) cases A, C, E).
        description: the chapter's caption for the case.
        human_start_m: the hand's initial centre, m (the robot starts at the origin).
        human_direction: unit vector of the hand's main direction.
        human_speed_range_mps: (low, high) of the hand's speed, m/s.
        probable_contact: whether the case can end in contact (and so trigger a stop).
        robot_direction: unit vector of the robot's main direction (+x in all cases).
    """

    key: str
    description: str
    human_start_m: tuple[float, float, float]
    human_direction: tuple[float, float, float]
    human_speed_range_mps: tuple[float, float]
    probable_contact: bool
    robot_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)

    @property
    def initial_distance_m(self) -> float:
        """Initial distance between the centres, m."""
        return float(np.linalg.norm(self.human_start_m))

    def human_speeds(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """``n`` speeds uniform in the case's interval, m/s (the chapter's 1000 per case)."""
        lo, hi = self.human_speed_range_mps
        return rng.uniform(lo, hi, size=n)

    def initial_state(self, human_speeds: NDArray[np.float64], robot_speed_mps: float):
        """Positions and nominal velocities for a batch of runs, each of shape (n, 3)."""
        n = len(human_speeds)
        p_r = np.zeros((n, 3))
        p_h = np.broadcast_to(np.asarray(self.human_start_m, dtype=np.float64), (n, 3)).copy()
        v_r = np.broadcast_to(robot_speed_mps * np.asarray(self.robot_direction), (n, 3)).copy()
        v_h = np.asarray(human_speeds, dtype=np.float64)[:, None] * np.asarray(self.human_direction)
        return p_r, v_r, p_h, v_h


_X, _NEG_X = (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)

SCENARIOS: dict[str, Scenario] = {
    s.key: s
    for s in (
        Scenario(
            "A",
            "Both agents approaching with probable contact.",
            (0.9, 0.0, 0.0),
            _NEG_X,
            (0.3, 0.6),
            True,
        ),
        Scenario(
            "B",
            "Both agents approaching without probable contact (paths 0.3 m apart).",
            (0.9, 0.3, 0.0),
            _NEG_X,
            (0.3, 0.6),
            False,
        ),
        Scenario(
            "C",
            "Robot following the human with probable contact (the robot moves faster).",
            (0.4, 0.0, 0.0),
            _X,
            (0.0, 0.15),
            True,
        ),
        Scenario(
            "D",
            "Robot following the human without probable contact (the human moves faster).",
            (0.4, 0.0, 0.0),
            _X,
            (0.3, 0.6),
            False,
        ),
        Scenario(
            "E",
            "Human following the robot with probable contact (the human moves faster).",
            (-0.4, 0.0, 0.0),
            _X,
            (0.3, 0.6),
            True,
        ),
        Scenario(
            "F",
            "Human following the robot without probable contact (the human moves slower).",
            (-0.4, 0.0, 0.0),
            _X,
            (0.0, 0.15),
            False,
        ),
        Scenario("G", "Both agents getting away.", (-0.4, 0.0, 0.0), _NEG_X, (0.3, 0.6), False),
    )
}
"""Cases (a) to (g) by key. A, C, E carry the chapter's settings (section 1.5.1)."""


def scenario(key: str) -> Scenario:
    """The scenario for ``key`` ("A" to "G", case-insensitive, "a" or "(a)" accepted)."""
    k = str(key).strip("() ").upper()
    if k not in SCENARIOS:
        raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}, got {key!r}")
    return SCENARIOS[k]
