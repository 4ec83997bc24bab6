"""Where the team's time goes: the robot's and the person's rates side by side, under each
shield and with none, against what each does alone.

    python -m ttc_gym.benchmarks.planner_headroom [--planner nearest] [--population test]
        [--episodes 400] [--seed 100000] [--workers 2] [--out docs/results/headroom]

Evaluates the planner (``ttc-gym evaluate``, high interaction) under ``ttc``, ``iso`` and
``fuzzy_iso``, and with no shield at all (``none``: the robot is never stopped, whatever the
hand does; not safe, a reference for what the stops cost), on the same seeds. It also measures
each of those seeds' person working alone (:func:`~ttc_gym.benchmarks.planner_ceiling.
person_alone`) and the robot working alone (:func:`~ttc_gym.benchmarks.planner_ceiling.
robot_alone`). Per episode, the team's targets per minute splits into the robot's and the
person's, each read against its rate alone; the team is read against that person's
whole-token ceiling (:func:`~ttc_gym.benchmarks.planner_ceiling.whole_token_ceiling`: both
agents busy from the start, never in each other's way, the tray's whole tokens split at best).

What the tables say, read together:

- ``none`` against a shield, paired on the same seeds: the most that any planner could win
  by never being stopped, if it did everything else as this planner does;
- the whole-token ceiling against ``none``: what working side by side costs when no stop
  happens (the person slowing, pausing, detouring and yielding beside a moving robot; the
  robot's waits);
- the goal line: a planner that fills 10 % more than this one under a shield, set against
  this planner with no stop at all and against the ceiling.

Writes ``OUT/headroom.md`` and ``OUT/headroom.json`` (the evaluations, with the per-episode
rows, and the person's time alone per seed). About 8 minutes on 2 cores for 400 episodes.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from ttc_gym.agents.evaluate import DEFAULT_SEED, evaluate, prepare_study
from ttc_gym.benchmarks import planner_ceiling, planners_report

from ttc_gym.humans.population import POPULATIONS
from ttc_gym.utils.cli import Parser, atomic_write_text
from ttc_gym.utils.stats import mean_ci95

SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
KEPT = ("seed", "targets_per_min", "robot_targets_per_min", "time_stopped_frac", "n_stops",
        "contacts_moving")  # fmt: skip
"""The per-episode values ``OUT/headroom.json`` keeps of each evaluation."""
GOAL = 1.10
"""The learned planner's goal: this many times the reference planner's targets per minute."""


def run(planner: str, population: str, episodes: int, seed: int, workers: int) -> dict:
    """The evaluations under :data:`SHIELDS`, the robot's and each person's time alone."""
    evaluations = []
    for shield in SHIELDS:
        print(f"  {planner} / {shield} / {population}", flush=True)
        evaluations.append(
            evaluate(planner, shield, "high", episodes, seed, workers, {"population": population})
        )
    print("  alone", flush=True)
    robot = planner_ceiling.robot_alone(3, "high", "ttc")
    people = planner_ceiling.person_alone(range(seed, seed + episodes), "high", population, workers)
    return {
        "planner": planner,
        "population": population,
        "episodes": episodes,
        "seed": seed,
        "robot_s_per_token": robot,
        "people": people,
        "evaluations": evaluations,
    }


def episodes_table(study: dict) -> dict[str, list[dict]]:
    """Per shield, per episode: the team's, the robot's and the person's targets per minute,
    each as a share of its rate alone, and the team's share of its whole-token ceiling."""
    r = study["robot_s_per_token"]
    alone = {p["seed"]: p for p in study["people"]}
    out = {}
    for doc in study["evaluations"]:
        rows = []
        for e in doc["per_episode"]:
            p = alone[e["seed"]]
            h = p["human_s_per_token"]
            team, robot = e["targets_per_min"], e["robot_targets_per_min"]
            person = team - robot
            ceiling = planner_ceiling.whole_token_ceiling(p["n"], r, h)
            rows.append(
                {
                    "seed": e["seed"],
                    "team": team,
                    "robot": robot,
                    "person": person,
                    "robot_of_alone": robot / (60.0 / r),
                    "person_of_alone": person / (60.0 / h),
                    "ceiling": ceiling,
                    "of_ceiling": team / ceiling,
                    "stopped": e.get("time_stopped_frac"),
                }
            )
        out[doc["shield"]] = rows
    return out


def _ci(values, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    m = mean_ci95([v * scale for v in values if v is not None])
    if m["mean"] is None:
        return "-"
    lo, hi = m["ci95"]
    return f"{fmt.format(m['mean'])} [{fmt.format(lo)}, {fmt.format(hi)}]"


def summary(study: dict) -> dict:
    """The numbers the report's sentences are made of, per shield (means)."""
    table = episodes_table(study)
    docs = {d["shield"]: d for d in study["evaluations"]}
    out = {}
    for shield, rows in table.items():
        mean = {k: float(np.mean([row[k] for row in rows])) for k in ("team", "ceiling")}
        paired = planners_report.paired_difference(docs["none"], docs[shield])
        out[shield] = {
            **mean,
            "goal": GOAL * mean["team"],
            "none_minus_this": paired["mean"],
            "none_minus_this_ci95": paired["ci95"],
        }
    return out


def markdown(study: dict) -> str:
    table = episodes_table(study)
    docs = {d["shield"]: d for d in study["evaluations"]}
    r = study["robot_s_per_token"]
    people = [p["human_s_per_token"] for p in study["people"]]
    planner, n = study["planner"], study["episodes"]
    s = summary(study)
    lines = [
        f"# Where the team's time goes: `{planner}` beside the {study['population']} population",
        "",
        "Written by `python -m ttc_gym.benchmarks.planner_headroom`. High interaction, "
        f"{n} episodes from seed {study['seed']}, the same people under every shield (paired). "
        "Means with their 95 % CIs. Targets per minute of the team, split into the robot's "
        'and the person\'s; "of alone": that rate against the same agent working alone (the '
        f"robot {r:.2f} s per token, {60 / r:.2f} per minute; each seed's person alone, "
        f"{np.mean(people):.2f} s per token on average, {np.mean([60 / h for h in people]):.2f} "
        'per minute); "of the ceiling": the team against that person\'s whole-token ceiling. '
        "`none` is no shield: the robot is never stopped (not safe; a reference).",
        "",
        "| shield | team / min | of the ceiling | robot / min | robot of alone | person / min "
        "| person of alone | robot stopped (% of the episode) | stops | contacts moving | "
        "none minus this shield (paired) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for shield in SHIELDS:
        rows, doc = table[shield], docs[shield]

        def col(k, fmt="{:.2f}", scale=1.0, rows=rows):
            return _ci([row[k] for row in rows], fmt, scale)

        contacts = sum(e["contacts_moving"] for e in doc["per_episode"])
        if shield == "none":
            diff = "-"
        else:
            lo, hi = s[shield]["none_minus_this_ci95"]
            diff = (
                f"{s[shield]['none_minus_this']:+.2f} [{lo:+.2f}, {hi:+.2f}] "
                f"({100 * s[shield]['none_minus_this'] / s[shield]['team']:+.1f} %)"
            )
        lines.append(
            f"| `{shield}` | {col('team')} | {col('of_ceiling', '{:.1f}', 100.0)} % | "
            f"{col('robot')} | {col('robot_of_alone', '{:.1f}', 100.0)} % | {col('person')} | "
            f"{col('person_of_alone', '{:.1f}', 100.0)} % | {col('stopped', '{:.1f}', 100.0)} | "
            f"{_ci([e['n_stops'] for e in doc['per_episode']])} | {contacts:.0f} | {diff} |"
        )
    none = s["none"]
    lines += [
        "",
        f"Whole-token ceiling, the mean of the people's own: {none['ceiling']:.2f} targets per "
        "minute.",
        "",
        f"## A planner {100 * (GOAL - 1):.0f} % above `{planner}`, read against these",
        "",
        f"| shield | `{planner}` | goal | goal against `{planner}` with no stop at all "
        f"({none['team']:.2f}) | goal of the whole-token ceiling ({none['ceiling']:.2f}) |",
        "|---|---|---|---|---|",
    ]
    for shield in SHIELDS[:-1]:
        g = s[shield]["goal"]
        lines.append(
            f"| `{shield}` | {s[shield]['team']:.2f} | {g:.2f} | "
            f"{100 * (g / none['team'] - 1):+.1f} % | {100 * g / none['ceiling']:.1f} % |"
        )
    return "\n".join(lines) + "\n"


def _round(x):
    return round(x, 4) if isinstance(x, float) else x


def to_json(study: dict) -> str:
    """``study`` as ``OUT/headroom.json``: the per-episode values of :data:`KEPT` and the
    people's times alone rounded to 4 decimals, one episode (or person) a line."""
    rows: list[str] = []

    def row(r: dict, keys) -> str:
        rows.append(json.dumps({k: _round(r[k]) for k in keys}))
        return f"\0{len(rows) - 1}\0"  # a placeholder, replaced by the row's one line

    slim = [
        {**d, "per_episode": [row(r, KEPT) for r in d["per_episode"]]} for d in study["evaluations"]
    ]
    people = [row(p, p) for p in study["people"]]
    text = json.dumps({**study, "evaluations": slim, "people": people}, indent=1)
    placeholder = re.compile(
        re.escape(json.dumps("\0")[:-1]) + r"(\d+)" + re.escape(json.dumps("\0")[1:])
    )
    return placeholder.sub(lambda m: rows[int(m.group(1))], text) + "\n"


def main(argv: list[str] | None = None) -> dict:
    p = Parser(
        prog="python -m ttc_gym.benchmarks.planner_headroom", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--planner", default="nearest", help="a scripted planner, model or model.zip")
    p.add_argument("--population", choices=tuple(POPULATIONS), default="test")
    p.add_argument("--episodes", type=int, default=400)
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("docs") / "results" / "headroom")
    args = p.parse_args(argv)
    prepare_study(args.planner, args.episodes, args.workers, args.out)
    study = run(args.planner, args.population, args.episodes, args.seed, args.workers)
    md = markdown(study)
    atomic_write_text(args.out / "headroom.json", to_json(study))
    atomic_write_text(args.out / "headroom.md", md)
    print(md)
    return study


if __name__ == "__main__":
    main()
