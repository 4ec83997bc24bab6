"""Scripted task planners for ``TrayCollab-v0``, and a loop that runs an episode with one.

A planner maps the env's observation and action mask to an action; it never sees the shield
(the env applies it underneath). :func:`run_episode` returns the episode's final ``info``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Planner", "RandomPlanner", "run_episode"]


class Planner(Protocol):
    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: NDArray[np.float32], mask: NDArray[np.bool_]) -> int: ...


class RandomPlanner:
    """Uniform over the allowed actions; waits only when nothing else is allowed (so that it
    makes progress)."""

    def __init__(self, seed: int | None = None):
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, obs, mask) -> int:
        fills = np.flatnonzero(mask[:-1])
        if fills.size == 0:
            return len(mask) - 1
        return int(self.rng.choice(fills))


def run_episode(env, planner: Planner, seed: int | None = None, max_steps: int = 10_000) -> dict:
    """Run one episode; returns the last step's ``info`` plus ``steps``, ``return`` and
    ``terminated``/``truncated``."""
    obs, info = env.reset(seed=seed)
    planner.reset(seed)
    total, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated) and steps < max_steps:
        action = planner.act(obs, env.unwrapped.action_masks())
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
    return {
        **info,
        "steps": steps,
        "return": total,
        "terminated": terminated,
        "truncated": truncated,
    }
