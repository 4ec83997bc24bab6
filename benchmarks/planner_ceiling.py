"""How many targets per minute can any planner reach in ``TrayCollab-v0``? An upper bound.

    python -m ttc_gym.benchmarks.planner_ceiling [--episodes 3] [--interaction high]
                                                 [--population train] [--shield ttc]

Measures the robot's time per token working alone (nearest-first, a still hand far away that
fills nothing) and the co-worker's time per token working alone (the robot only waits), and
prints the team's ceiling, ``60 / t_robot + 60 / t_human`` targets per minute: both agents busy
all the time, never in each other's way, no stop, no end effect. A planner only chooses the
robot's order, so it cannot beat this rate; planner comparisons should be read against it.

The tray holds whole tokens, so the end effect can be bounded too: with ``n`` compartments
split ``k`` to the robot and ``n - k`` to the person, the tray is full no sooner than
``max(k t_robot, (n - k) t_human)``, at best for the best ``k``
(:func:`whole_token_ceiling`); averaged over the people (each one's own ``t_human``) this is
the whole-token ceiling, the same assumptions otherwise.

The co-worker is the reactive one, drawn from ``--population`` (``train`` or the held-out
``test``) on seeds 0.. (one person per seed). While it works alone the robot waits at its safe
pose beside its feeder; that robot never moves, so no shield is needed to keep the person safe,
and the co-worker's time is measured without one (``shield="none"``: "no stop" as the bound
says). Under a shield a parked robot is still stopped by a hand that reaches fast toward it
(TTC uses the relative velocity), and a person who resumes it and reaches again is stopped
again: 107 stops in one test episode, which would make the ceiling the person's livelock.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
from ttc_gym.agents.scripted import NearestPlanner, run_episode

import ttc_gym  # noqa: F401
from ttc_gym.humans.population import POPULATIONS
from ttc_gym.safety import SHIELD_NAMES
from ttc_gym.utils.cli import Parser


class _Wait:
    def reset(self, seed=None) -> None:
        pass

    def act(self, obs, mask) -> int:
        return len(mask) - 1


def whole_token_ceiling(n: int, t_robot_s: float, t_human_s: float) -> float:
    """Targets per minute of the best split of ``n`` whole tokens between a robot at
    ``t_robot_s`` and a person at ``t_human_s`` per token, both busy from the start (module
    docstring)."""
    makespan = min(max(k * t_robot_s, (n - k) * t_human_s) for k in range(n + 1))
    return 60.0 * n / makespan


def robot_alone(episodes: int = 3, interaction: str = "high", shield: str = "ttc") -> float:
    """The robot's seconds per token working alone (nearest-first beside a still hand far
    away that fills nothing), the mean of ``episodes`` seeds from 0."""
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
    return float(np.mean(robot))


def _person_alone(job: tuple[str, str, list[int]]) -> list[dict]:
    interaction, population, seeds = job
    env = gym.make("TrayCollab-v0", interaction=interaction, shield="none", population=population)
    n, rows = env.unwrapped.n, []
    for s in seeds:
        run = run_episode(env, _Wait(), seed=s)
        if not run["terminated"]:
            raise RuntimeError(f"the co-worker alone did not fill the tray (seed {s})")
        rows.append({"seed": s, "human_s_per_token": run["completion_time_s"] / n, "n": n})
    env.close()
    return rows


def person_alone(
    seeds: list[int], interaction: str = "high", population: str = "train", workers: int = 1
) -> list[dict]:
    """Per seed, the co-worker's seconds per token working alone (the robot only waits; no
    shield: module docstring): the person of that seed, the one an evaluation on the same seed
    meets. Rows ``seed``, ``human_s_per_token`` and ``n`` (the tray's compartments)."""
    from ttc_gym.agents.evaluate import map_seeds

    return map_seeds(
        _person_alone, lambda chunk: (interaction, population, chunk), list(seeds), workers
    )


def ceiling(
    episodes: int = 3, interaction: str = "high", shield: str = "ttc", population: str = "train"
) -> dict[str, float]:
    """The robot's and the co-worker's seconds per token alone, and the team's ceiling
    (module docstring); ``shield`` is the robot's while it works alone."""
    r = robot_alone(episodes, interaction, shield)
    rows = person_alone(range(episodes), interaction, population)
    human = [row["human_s_per_token"] for row in rows]
    n = rows[0]["n"]
    h = float(np.mean(human))
    return {
        "robot_s_per_token": r,
        "human_s_per_token": h,
        "ceiling_targets_per_min": 60 / r + 60 / h,
        "whole_token_ceiling_targets_per_min": float(
            np.mean([whole_token_ceiling(n, r, t) for t in human])
        ),
        "population": population,
        "episodes": episodes,
    }


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.planner_ceiling", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    parser.add_argument("--population", choices=tuple(POPULATIONS), default="train")
    parser.add_argument("--shield", choices=SHIELD_NAMES, default="ttc")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    c = ceiling(args.episodes, args.interaction, args.shield, args.population)
    print(
        f"robot alone {c['robot_s_per_token']:.2f} s/token, co-worker ({args.population}) alone "
        f"{c['human_s_per_token']:.2f} s/token: ceiling {c['ceiling_targets_per_min']:.2f} "
        f"targets/min; whole tokens, each person's own time: "
        f"{c['whole_token_ceiling_targets_per_min']:.2f}"
    )
    return c


if __name__ == "__main__":
    main()
