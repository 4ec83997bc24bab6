"""Scripted task planners for ``TrayCollab-v0``, by name, and a loop that runs an episode.

A planner maps the env's observation and action mask to an action (:class:`Planner`); it never
sees the shield, which the env applies underneath. The scripted ones read the observation as the
env documents it (:attr:`TrayCollabEnv.obs_names`) and the tray's fixed geometry:

- ``random``: uniform over the allowed compartments (waits only when none is allowed);
- ``nearest``: the allowed compartment with the shortest robot path first (TCP to the feeder,
  when it must pick a token, then to the compartment);
- ``human_aware``: never the human's current target or a compartment within ``keep_out_m`` of
  the hand, and among the rest the one farthest from the hand (the tray's far side from the
  human first), the path length breaking ties; waits when everything allowed is near the hand.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ttc_gym.envs.plan import ABOVE_Z

__all__ = [
    "PLANNERS",
    "HumanAwarePlanner",
    "NearestPlanner",
    "Planner",
    "RandomPlanner",
    "make_planner",
    "run_episode",
]


class Planner(Protocol):
    def reset(self, seed: int | None = None) -> None: ...

    def act(self, obs: NDArray[np.float32], mask: NDArray[np.bool_]) -> int: ...


class RandomPlanner:
    """Uniform over the allowed compartments; waits only when none is allowed."""

    def __init__(self, seed: int | None = None, env=None):
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, obs, mask) -> int:
        fills = np.flatnonzero(mask[:-1])
        if fills.size == 0:
            return len(mask) - 1
        return int(self.rng.choice(fills))


class _Geometric:
    """Shared by the planners that reason on the tray's geometry (taken from the env)."""

    def __init__(self, seed: int | None = None, env=None):
        if env is None:
            raise ValueError(f"{type(self).__name__} needs the env (its tray geometry)")
        u = env.unwrapped
        self.n, self.layout = u.n, u.obs_layout
        self.centres = u.compartments + (0.0, 0.0, ABOVE_Z)
        self.feeder = u.robot_feeder + (0.0, 0.0, ABOVE_Z)

    def reset(self, seed: int | None = None) -> None:
        pass

    def path_lengths(self, obs) -> NDArray[np.float64]:
        tcp = obs[self.layout.tcp].astype(np.float64)
        holding = obs[self.layout.holding] > 0.5
        if holding:
            return np.linalg.norm(self.centres - tcp, axis=1)
        return np.linalg.norm(self.feeder - tcp) + np.linalg.norm(
            self.centres - self.feeder, axis=1
        )


class NearestPlanner(_Geometric):
    """The allowed compartment with the shortest robot path first."""

    def act(self, obs, mask) -> int:
        allowed = mask[: self.n]
        if not allowed.any():
            return self.n
        cost = np.where(allowed, self.path_lengths(obs), np.inf)
        return int(np.argmin(cost))


class HumanAwarePlanner(_Geometric):
    """Keeps away from the hand and the human's target; the far side first (module docstring)."""

    def __init__(self, seed: int | None = None, env=None, keep_out_m: float = 0.15):
        super().__init__(seed, env)
        if not keep_out_m >= 0:
            raise ValueError(f"keep_out_m must be >= 0, got {keep_out_m!r}")
        self.keep_out_m = float(keep_out_m)

    def act(self, obs, mask) -> int:
        n = self.n
        allowed = mask[:n].copy()
        human_target = obs[self.layout.human_target] > 0.5
        hand = obs[self.layout.hand].astype(np.float64)
        dist = np.linalg.norm(self.centres[:, :2] - hand[:2], axis=1)
        safe = allowed & ~human_target & (dist > self.keep_out_m)
        if not safe.any():
            return n  # everything allowed is where the human works: wait
        score = np.where(safe, dist - 0.1 * self.path_lengths(obs), -np.inf)
        return int(np.argmax(score))


PLANNERS = {"random": RandomPlanner, "nearest": NearestPlanner, "human_aware": HumanAwarePlanner}


def make_planner(name: str, env=None, seed: int | None = None) -> Planner:
    """A scripted planner by name (:data:`PLANNERS`)."""
    if name not in PLANNERS:
        raise ValueError(f"planner must be one of {sorted(PLANNERS)}, got {name!r}")
    return PLANNERS[name](seed=seed, env=env)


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
