"""Do the shields prevent contacts while the robot moves? Seeded episodes of ``TrayCollab-v0``.

    python -m ttc_gym.benchmarks.contacts_eval [--episodes 200] [--interaction high] [--workers 2]
                                       [--out results/]

Runs the same seeded episodes (a random planner beside the stochastic co-worker) under each
shield, ``ttc``, ``iso``, ``fuzzy_iso`` and ``none``, and counts contacts (the hand sphere
touching any robot sphere): while the robot moves (its TCP faster than the env's
``moving_threshold_mps`` at the contact's onset) and while it is stopped. The goal: no contact
while moving with the three shields, and contacts with ``none`` (so that the count can fail).
Writes ``contacts_eval.json`` and ``contacts_eval.md`` (with the seeds of any episode that had a
contact while moving, to replay it) into ``--out``; files are written whole or not at all.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from ttc_gym.benchmarks.suite.runner import run_units
from ttc_gym.benchmarks.suite.units import matrix

from ttc_gym.utils.cli import Parser, atomic_write_bytes, fail

SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
FIELDS = (
    "contacts_moving",
    "contacts_stopped",
    "n_stops",
    "time_moving_s",
    "time_stopped_s",
    "episode_min_separation_m",
    "targets_filled_robot",
    "targets_filled_human",
)


def run(
    episodes: int, interaction: str, workers: int, max_episode_s: float = 180.0
) -> dict[str, list[dict]]:
    """Episodes of seeds 0 .. episodes - 1 under each shield (the suite's runner), per shield."""
    units = matrix(SHIELDS, ["coworker"], [interaction], ["random"], range(episodes), max_episode_s)
    rows: dict[str, dict] = {}
    report = run_units(units, lambda u, row: rows.__setitem__(u.key, row), workers=workers)
    if report.interrupted:
        raise KeyboardInterrupt
    if report.failures:
        f = report.failures[0]
        fail(f"{len(report.failures)} episodes failed twice, the first {f.unit.key}: {f.error}")
    keep = (*FIELDS, "seed", "completion_time_s", "terminated")
    per: dict[str, list[dict]] = {s: [] for s in SHIELDS}
    for u in units:
        per[u.shield].append({k: rows[u.key][k] for k in keep})
    return per


def summary(per: dict[str, list[dict]]) -> dict:
    out = {}
    for shield, rows in per.items():
        done = [r["completion_time_s"] for r in rows if r["completion_time_s"] is not None]
        out[shield] = {
            "episodes": len(rows),
            "contacts_moving": int(sum(r["contacts_moving"] for r in rows)),
            "episodes_with_contact_moving": [r["seed"] for r in rows if r["contacts_moving"]],
            "contacts_stopped": int(sum(r["contacts_stopped"] for r in rows)),
            "stops_per_episode": float(np.mean([r["n_stops"] for r in rows])),
            "completed": len(done),
            "completion_time_mean_s": float(np.mean(done)) if done else None,
            "time_moving_mean_s": float(np.mean([r["time_moving_s"] for r in rows])),
            "min_separation_m": float(min(r["episode_min_separation_m"] for r in rows)),
        }
    return out


def markdown(summ: dict, episodes: int, interaction: str) -> str:
    lines = [
        f"# Contacts in {episodes} seeded episodes of TrayCollab-v0 ({interaction} interaction, "
        "co-worker, random planner)",
        "",
        "| shield | contacts while moving | contacts while stopped | stops / episode "
        "| completed | completion time (s) | time moving (s) | min separation (m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s, r in summ.items():
        ct = f"{r['completion_time_mean_s']:.1f}" if r["completion_time_mean_s"] else "-"
        lines.append(
            f"| {s} | {r['contacts_moving']} | {r['contacts_stopped']} | "
            f"{r['stops_per_episode']:.2f} | {r['completed']}/{r['episodes']} | {ct} | "
            f"{r['time_moving_mean_s']:.1f} | {r['min_separation_m']:.3f} |"
        )
    lines.append("")
    for s, r in summ.items():
        if r["episodes_with_contact_moving"] and s != "none":
            seeds = r["episodes_with_contact_moving"]
            lines.append(f"- {s}: contact while moving in the episodes of seeds {seeds}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.contacts_eval", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--episodes", type=int, default=200, help="episodes per shield (default 200)"
    )
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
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
    per = run(args.episodes, args.interaction, args.workers, args.max_episode_s)
    summ = summary(per)
    doc = {
        "config": {
            "episodes": args.episodes,
            "interaction": args.interaction,
            "max_episode_s": args.max_episode_s,
            "human": "coworker",
            "planner": "random",
            "wall_s": time.perf_counter() - t0,
        },
        "shields": summ,
        "episodes": per,
    }
    md = markdown(summ, args.episodes, args.interaction)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(
            args.out / "contacts_eval.json", (json.dumps(doc, indent=2) + "\n").encode()
        )
        atomic_write_bytes(args.out / "contacts_eval.md", md.encode())
    except OSError as exc:
        fail(f"cannot write into --out {args.out}: {exc}")
    sys.stdout.write(md)
    print(f"\n{len(SHIELDS) * args.episodes} episodes in {doc['config']['wall_s']:.0f} s")
    return doc


if __name__ == "__main__":
    main()
