"""How many targets per minute can any planner reach in ``TrayCollab-v0``? An upper bound.

    python -m ttc_gym.benchmarks.planner_ceiling [--episodes 3] [--interaction high]

Measures the robot's time per token working alone (nearest-first, a still hand far away that
fills nothing) and the co-worker's time per token working alone (the robot only waits), and
prints the team's ceiling, ``60 / t_robot + 60 / t_human`` targets per minute: both agents busy
all the time, never in each other's way, no stop, no end effect. A planner only chooses the
robot's order, so it cannot beat this rate; planner comparisons should be read against it.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
from ttc_gym.agents.scripted import NearestPlanner, run_episode

import ttc_gym  # noqa: F401
from ttc_gym.utils.cli import Parser


class _Wait:
    def reset(self, seed=None) -> None:
        pass

    def act(self, obs, mask) -> int:
        return len(mask) - 1


def ceiling(episodes: int = 3, interaction: str = "high", shield: str = "ttc") -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        still = Path(tmp) / "still.csv"
        still.write_text("t_s,x_m,y_m,z_m\n0,1.1,0.4,0.3\n1,1.1,0.4,0.3\n")
        env = gym.make(
            "TrayCollab-v0", human=f"replay:{still}", interaction=interaction, shield=shield
        )
        n = env.unwrapped.n
        robot = [
            run_episode(env, NearestPlanner(env=env), seed=s)["completion_time_s"] / n
            for s in range(episodes)
        ]
        env.close()
    env = gym.make("TrayCollab-v0", interaction=interaction, shield=shield)
    human = [run_episode(env, _Wait(), seed=s)["completion_time_s"] / n for s in range(episodes)]
    env.close()
    r, h = float(np.mean(robot)), float(np.mean(human))
    return {
        "robot_s_per_token": r,
        "human_s_per_token": h,
        "ceiling_targets_per_min": 60 / r + 60 / h,
    }


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.planner_ceiling", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    c = ceiling(args.episodes, args.interaction)
    print(
        f"robot alone {c['robot_s_per_token']:.2f} s/token, co-worker alone "
        f"{c['human_s_per_token']:.2f} s/token: ceiling {c['ceiling_targets_per_min']:.2f} "
        "targets/min"
    )
    return c


if __name__ == "__main__":
    main()
