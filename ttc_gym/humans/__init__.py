"""Human motion models (pure NumPy; randomness from the caller's generator)."""

from ttc_gym.humans.linear import HandTrajectory, linear_hand
from ttc_gym.humans.taxonomy import SCENARIOS, Scenario, scenario

__all__ = ["SCENARIOS", "HandTrajectory", "Scenario", "linear_hand", "scenario"]
