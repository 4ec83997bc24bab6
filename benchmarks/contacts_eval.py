"""Do the shields prevent contacts while the robot moves? Seeded episodes of ``TrayCollab-v0``.

    python -m ttc_gym.benchmarks.contacts_eval [--episodes 200] [--interaction high]
        [--humans coworker] [--shields ttc,iso,fuzzy_iso,none] [--planner random]
        [--population train] [--workers 2] [--out results/]

Runs the same seeded episodes under each shield and counts the contacts of the person with the
robot: of the hand sphere and, apart, of the arm's four spheres, against every robot sphere;
while the robot moves (its TCP faster than the env's ``moving_threshold_mps`` at the contact's
onset) and while it is stopped. The goal: no contact while moving with the three shields, and
contacts with ``none`` (so that the count can fail). It also reports each setting's mean and
smallest episode minimum separation, startles and attention lapses of the reactive co-worker,
and the fluency metrics. ``--interaction`` and ``--humans`` take several values (comma
separated): each (human, interaction) is a table. Writes ``contacts_eval.json`` and
``contacts_eval.md`` (with the seeds of any episode that had a contact while moving, to replay
it) into ``--out``; files are written whole or not at all.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from ttc_gym.benchmarks.suite.runner import run_units
from ttc_gym.benchmarks.suite.units import SCRIPTED_PLANNERS, matrix

from ttc_gym.envs.task import INTERACTIONS
from ttc_gym.humans.factory import check_human
from ttc_gym.humans.population import POPULATIONS
from ttc_gym.safety import ALL_SHIELD_NAMES
from ttc_gym.utils.cli import Parser, atomic_write_bytes, fail

SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
FIELDS = (
    "contacts_moving",
    "contacts_stopped",
    "arm_contacts_moving",
    "arm_contacts_stopped",
    "n_stops",
    "time_moving_s",
    "time_stopped_s",
    "episode_min_separation_m",
    "episode_min_separation_person_m",
    "n_startles",
    "n_lapses",
    "targets_filled_robot",
    "targets_filled_human",
    "robot_idle_frac",
    "human_idle_frac",
    "concurrent_activity_frac",
    "functional_delay_s",
    "human_wait_s",
)


def run(
    episodes: int, interactions=("high",), workers: int = 2, max_episode_s: float = 180.0,
    humans=("coworker",), shields=SHIELDS, planner: str = "random", population: str = "train",
) -> dict[str, dict[str, list[dict]]]:  # fmt: skip
    """Episodes of seeds 0 .. episodes - 1 under each shield (the suite's runner), per setting
    ``"human/interaction"`` and shield."""
    units = matrix(
        shields, humans, interactions, [planner], range(episodes), max_episode_s, population
    )
    rows: dict[str, dict] = {}
    report = run_units(units, lambda u, row: rows.__setitem__(u.key, row), workers=workers)
    if report.interrupted:
        raise KeyboardInterrupt
    if report.failures:
        f = report.failures[0]
        fail(f"{len(report.failures)} episodes failed twice, the first {f.unit.key}: {f.error}")
    keep = (*FIELDS, "seed", "completion_time_s", "terminated")
    per: dict[str, dict[str, list[dict]]] = {}
    for u in units:
        rows_of = per.setdefault(f"{u.human}/{u.interaction}", {}).setdefault(u.shield, [])
        rows_of.append({k: rows[u.key][k] for k in keep})
    return per


def _sum(rows, key) -> int:
    return int(sum(r[key] for r in rows))


def summary(per: dict[str, list[dict]]) -> dict:
    """One setting's table: per shield, the counts and means of its episodes."""
    out = {}
    for shield, rows in per.items():
        done = [r["completion_time_s"] for r in rows if r["completion_time_s"] is not None]
        sep = [r["episode_min_separation_m"] for r in rows]
        out[shield] = {
            "episodes": len(rows),
            "contacts_moving": _sum(rows, "contacts_moving"),
            "arm_contacts_moving": _sum(rows, "arm_contacts_moving"),
            "episodes_with_contact_moving": [
                r["seed"] for r in rows if r["contacts_moving"] or r["arm_contacts_moving"]
            ],
            "contacts_stopped": _sum(rows, "contacts_stopped"),
            "arm_contacts_stopped": _sum(rows, "arm_contacts_stopped"),
            "stops_per_episode": float(np.mean([r["n_stops"] for r in rows])),
            "completed": len(done),
            "completion_time_mean_s": float(np.mean(done)) if done else None,
            "time_moving_mean_s": float(np.mean([r["time_moving_s"] for r in rows])),
            "min_separation_m": float(min(sep)),
            "mean_min_separation_m": float(np.mean(sep)),
            "mean_min_separation_person_m": float(
                np.mean([r["episode_min_separation_person_m"] for r in rows])
            ),
            "startles": _sum(rows, "n_startles"),
            "lapses": _sum(rows, "n_lapses"),
            **{
                k: float(np.mean([r[k] for r in rows]))
                for k in (
                    "robot_idle_frac",
                    "human_idle_frac",
                    "concurrent_activity_frac",
                    "functional_delay_s",
                    "human_wait_s",
                )
            },
        }
    return out


def markdown(summ: dict, episodes: int, planner: str, population: str) -> str:
    lines = [
        f"# Contacts in {episodes} seeded episodes of TrayCollab-v0 per shield and setting "
        f"({planner} planner, {population} population for the reactive co-worker)",
        "",
        "Contacts: hand + arm (the arm's apart in brackets). Separation: the hand's, between "
        "surfaces; mean and smallest of the episodes' minima.",
    ]
    for setting, table in summ.items():
        lines += [
            "",
            f"## {setting}",
            "",
            "| shield | contacts while moving | contacts while stopped | stops / episode "
            "| completed | completion time (s) | time moving (s) | min separation mean / min (m) "
            "| startles | lapses | human waits (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for s, r in table.items():
            ct = f"{r['completion_time_mean_s']:.1f}" if r["completion_time_mean_s"] else "-"
            moving = r["contacts_moving"] + r["arm_contacts_moving"]
            stopped = r["contacts_stopped"] + r["arm_contacts_stopped"]
            lines.append(
                f"| {s} | {moving} ({r['arm_contacts_moving']}) | {stopped} "
                f"({r['arm_contacts_stopped']}) | {r['stops_per_episode']:.2f} | "
                f"{r['completed']}/{r['episodes']} | {ct} | {r['time_moving_mean_s']:.1f} | "
                f"{r['mean_min_separation_m']:.3f} / {r['min_separation_m']:.3f} | "
                f"{r['startles']} | {r['lapses']} | {r['human_wait_s']:.1f} |"
            )
        lines.append("")
        for s, r in table.items():
            if r["episodes_with_contact_moving"] and s != "none":
                seeds = r["episodes_with_contact_moving"]
                lines.append(f"- {s}: contact while moving in the episodes of seeds {seeds}")
    return "\n".join(lines) + "\n"


def _names(text: str, allowed, what: str) -> list[str]:
    names = [n for n in text.split(",") if n]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        fail(f"--{what} must be a comma-separated list of {list(allowed)}, got {text!r}")
    return names


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.contacts_eval", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--episodes", type=int, default=200, help="episodes per shield (default 200)"
    )
    parser.add_argument(
        "--interaction", default="high", help="levels, comma separated (default high)"
    )
    parser.add_argument("--humans", default="coworker", help="human models (default coworker)")
    parser.add_argument("--shields", default=",".join(SHIELDS), help="shields (default all)")
    parser.add_argument(
        "--planner", default="random", choices=SCRIPTED_PLANNERS, help="(default random)"
    )
    parser.add_argument("--population", default="train", choices=tuple(POPULATIONS))
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument(
        "--max-episode-s", type=float, default=180.0, help="episode time limit, s (default 180)"
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default results/)"
    )
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.workers < 1:
        fail(f"--episodes and --workers must be >= 1, got {args.episodes} and {args.workers}")
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    t0 = time.perf_counter()
    if not args.max_episode_s > 0:
        fail(f"--max-episode-s must be > 0, got {args.max_episode_s}")
    levels = _names(args.interaction, INTERACTIONS, "interaction")
    shields = _names(args.shields, ALL_SHIELD_NAMES, "shields")
    humans = [n for n in args.humans.split(",") if n]
    try:
        for h in humans or [""]:
            check_human(h)
    except ValueError as exc:
        fail(f"--humans: {exc}")
    per = run(
        args.episodes, levels, args.workers, args.max_episode_s, humans, shields,
        args.planner, args.population,
    )  # fmt: skip
    summ = {setting: summary(table) for setting, table in per.items()}
    doc = {
        "config": {
            "episodes": args.episodes,
            "interactions": levels,
            "max_episode_s": args.max_episode_s,
            "humans": humans,
            "shields": shields,
            "planner": args.planner,
            "population": args.population,
            "wall_s": time.perf_counter() - t0,
        },
        "settings": summ,
        "episodes": per,
    }
    md = markdown(summ, args.episodes, args.planner, args.population)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(
            args.out / "contacts_eval.json", (json.dumps(doc, indent=2) + "\n").encode()
        )
        atomic_write_bytes(args.out / "contacts_eval.md", md.encode())
    except OSError as exc:
        fail(f"cannot write into --out {args.out}: {exc}")
    sys.stdout.write(md)
    n = len(shields) * len(humans) * len(levels) * args.episodes
    print(f"\n{n} episodes in {doc['config']['wall_s']:.0f} s")
    return doc


if __name__ == "__main__":
    main()
