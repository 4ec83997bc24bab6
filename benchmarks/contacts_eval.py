"""Do the shields prevent contacts while the robot moves? Seeded episodes of ``TrayCollab-v0``.

    python -m ttc_gym.benchmarks.contacts_eval [--episodes 200] [--interaction high]
        [--humans coworker] [--shields ttc,iso,fuzzy_iso,none] [--planner random]
        [--population train] [--substeps N] [--workers 2] [--out results/]
    python -m ttc_gym.benchmarks.contacts_eval --compare BEFORE.json AFTER.json [--out DIR]

Runs the same seeded episodes under each shield and counts the contacts of the person with the
robot: of the hand sphere and, apart, of the arm's four spheres, against every robot sphere;
while the robot moves (its TCP faster than the env's ``moving_threshold_mps`` at the contact's
onset) and while it is stopped. The goal: no contact while moving with the three shields, and
contacts with ``none`` (so that the count can fail). It also reports each setting's mean and
smallest episode minimum separation, startles and attention lapses of the reactive co-worker,
and the fluency metrics; stops, completion time and time moving with their 95 % confidence
intervals. ``--interaction`` and ``--humans`` take several values (comma separated): each
(human, interaction) is a table. ``--substeps`` runs the physics at another timestep (the env's
``substeps``; the same seeds, so two runs compare the timesteps), and ``--compare`` sets two
runs' ``contacts_eval.json`` side by side (:func:`compare`). Writes ``contacts_eval.json`` and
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
from ttc_gym.sim.tick import MAX_SUBSTEPS, SimConfig
from ttc_gym.utils.cli import (
    Parser,
    atomic_write_bytes,
    check_int_range,
    compare_files,
    fail,
)
from ttc_gym.utils.stats import mean_ci95

SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
DEFAULT_SUBSTEPS = SimConfig.substeps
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
    substeps: int | None = None, joint_friction: bool = False,
) -> dict[str, dict[str, list[dict]]]:  # fmt: skip
    """Episodes of seeds 0 .. episodes - 1 under each shield (the suite's runner), per setting
    ``"human/interaction"`` and shield; ``substeps``: the env's physics substeps (None: its
    default); ``joint_friction``: the Gen3's joint friction of the results recorded before."""
    physics = []
    if substeps is not None and substeps != DEFAULT_SUBSTEPS:
        physics.append(("env.substeps", substeps))
    if joint_friction:
        physics.append(("env.joint_friction", True))
    params = (lambda shield: [tuple(physics)]) if physics else None
    units = matrix(
        shields, humans, interactions, [planner], range(episodes), max_episode_s, population,
        params,
    )  # fmt: skip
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
            "stops_ci95": mean_ci95([r["n_stops"] for r in rows])["ci95"],
            "completed": len(done),
            "completion_time_mean_s": float(np.mean(done)) if done else None,
            "completion_time_ci95": mean_ci95(done)["ci95"],
            "time_moving_mean_s": float(np.mean([r["time_moving_s"] for r in rows])),
            "time_moving_ci95": mean_ci95([r["time_moving_s"] for r in rows])["ci95"],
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


def _ci(mean, ci, digits: int) -> str:
    if mean is None:
        return "-"
    lo, hi = ci
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def markdown(
    summ: dict, episodes: int, planner: str, population: str, substeps: int = DEFAULT_SUBSTEPS
) -> str:
    lines = [
        f"# Contacts in {episodes} seeded episodes of TrayCollab-v0 per shield and setting "
        f"({planner} planner, {population} population for the reactive co-worker, "
        f"{substeps} physics substeps per 10 ms tick)",
        "",
        "Contacts: hand + arm (the arm's apart in brackets). Separation: the hand's, between "
        "surfaces; mean and smallest of the episodes' minima. Stops, completion time and time "
        "moving: mean [95 % CI].",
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
            moving = r["contacts_moving"] + r["arm_contacts_moving"]
            stopped = r["contacts_stopped"] + r["arm_contacts_stopped"]
            lines.append(
                f"| {s} | {moving} ({r['arm_contacts_moving']}) | {stopped} "
                f"({r['arm_contacts_stopped']}) | "
                f"{_ci(r['stops_per_episode'], r['stops_ci95'], 2)} | "
                f"{r['completed']}/{r['episodes']} | "
                f"{_ci(r['completion_time_mean_s'], r['completion_time_ci95'], 1)} | "
                f"{_ci(r['time_moving_mean_s'], r['time_moving_ci95'], 1)} | "
                f"{r['mean_min_separation_m']:.3f} / {r['min_separation_m']:.3f} | "
                f"{r['startles']} | {r['lapses']} | {r['human_wait_s']:.1f} |"
            )
        lines.append("")
        for s, r in table.items():
            if r["episodes_with_contact_moving"] and s != "none":
                seeds = r["episodes_with_contact_moving"]
                lines.append(f"- {s}: contact while moving in the episodes of seeds {seeds}")
    return "\n".join(lines) + "\n"


COMPARED = (
    ("completion_time_s", "completion time (s)", 1),
    ("n_stops", "stops / episode", 2),
    ("time_moving_s", "time moving (s)", 1),
)
"""What :func:`compare` sets side by side: (episode field, label, decimals)."""


def _substeps(doc: dict) -> str:
    k = doc["config"].get("substeps")
    physics = "substeps not recorded" if k is None else f"{k} substeps per tick"
    return physics + (", joint friction" if doc["config"].get("joint_friction") else "")


def compare(before: dict, after: dict) -> str:
    """Two runs' ``contacts_eval.json`` documents side by side (a change of the physics, of a
    model): per setting and shield in both, the contacts while moving, and for each of
    :data:`COMPARED` the mean [95 % CI] of each run, whether each mean lies inside the other's
    interval, and the paired difference (after - before) on the seeds both ran [95 % CI]
    (completion time: on the seeds where both filled the tray)."""
    lines = [
        "# Two contacts evaluations compared",
        "",
        f"before: {_substeps(before)}, after: {_substeps(after)}; mean [95 % CI]; paired: "
        "after - before on the same seeds [95 % CI]; within: each mean inside the other's CI.",
    ]
    for setting, shields in after["episodes"].items():
        then = before["episodes"].get(setting, {})
        common = [s for s in shields if s in then]
        if not common:
            continue
        lines += [
            "",
            f"## {setting}",
            "",
            "| shield | contacts moving before / after | metric | before | after | within | "
            "paired difference |",
            "|---|---|---|---|---|---|---|",
        ]
        for shield in common:
            old = {r["seed"]: r for r in then[shield]}
            new = {r["seed"]: r for r in shields[shield]}
            touch = [
                sum(r["contacts_moving"] + r["arm_contacts_moving"] for r in rows.values())
                for rows in (old, new)
            ]
            for key, label, digits in COMPARED:
                a, b = (mean_ci95([r[key] for r in rows.values()]) for rows in (old, new))
                pairs = [
                    new[k][key] - old[k][key]
                    for k in sorted(old.keys() & new.keys())
                    if old[k][key] is not None and new[k][key] is not None
                ]
                diff = mean_ci95(pairs)
                within = (
                    a["mean"] is not None
                    and b["mean"] is not None
                    and b["ci95"][0] <= a["mean"] <= b["ci95"][1]
                    and a["ci95"][0] <= b["mean"] <= a["ci95"][1]
                )
                lines.append(
                    f"| {shield} | {touch[0]} / {touch[1]} | {label} | "
                    f"{_ci(a['mean'], a['ci95'], digits)} | {_ci(b['mean'], b['ci95'], digits)} | "
                    f"{'yes' if within else 'no'} | "
                    f"{_ci(diff['mean'], diff['ci95'], digits)} (n={diff['n']}) |"
                )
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
    parser.add_argument(
        "--substeps",
        type=int,
        default=DEFAULT_SUBSTEPS,
        help=f"physics substeps per 10 ms tick, 1..{MAX_SUBSTEPS} (default {DEFAULT_SUBSTEPS})",
    )
    parser.add_argument(
        "--joint-friction",
        action="store_true",
        help="the Gen3's joint friction of the results recorded before it was dropped",
    )
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument(
        "--max-episode-s", type=float, default=180.0, help="episode time limit, s (default 180)"
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default results/)"
    )
    parser.add_argument(
        "--compare",
        nargs=2,
        type=Path,
        metavar=("BEFORE", "AFTER"),
        help="compare two contacts_eval.json (runs nothing; writes contacts_compare.md)",
    )
    args = parser.parse_args(argv)
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    if args.compare:
        md = compare_files(
            args.compare, args.out, "contacts_compare.md", "contacts_eval.json",
            {"episodes", "config"}, compare,
        )  # fmt: skip
        return {"comparison": md}
    if args.episodes < 1 or args.workers < 1:
        fail(f"--episodes and --workers must be >= 1, got {args.episodes} and {args.workers}")
    check_int_range("--substeps", args.substeps, 1, MAX_SUBSTEPS)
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
        args.planner, args.population, args.substeps, args.joint_friction,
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
            "substeps": args.substeps,
            "joint_friction": args.joint_friction,
            "wall_s": time.perf_counter() - t0,
        },
        "settings": summ,
        "episodes": per,
    }
    md = markdown(summ, args.episodes, args.planner, args.population, args.substeps)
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
