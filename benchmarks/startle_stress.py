"""A stress test of the shields against startled people: every approach of the robot startles.

    ttc-gym stress [--episodes 25] [--shields ttc,iso,fuzzy_iso,none]
        [--interaction high] [--workers 2] [--max-episode-s 180] [--out results/startle_stress]

TTC extrapolates the hand at constant velocity; a startle (Kirschner et al. 2022, Hattori et al.
2014: an involuntary throw 20-150 ms after the stimulus, peak hand acceleration 20-40 m/s^2) is
exactly the accelerating hand it does not model. Here the reactive co-worker (train
population, by seed) is startled by *every* robot part that approaches its hand within 0.25 m
(``human_params={"startle_probability": 1.0}``; the population draws 0.05-0.5 and scales it by
the approach speed), planner nearest-first, the same seeds under each shield. It counts the
startles, the contacts of the person with the moving robot (hand and arm) and how many of those
began within 1 s of a startle, and keeps, per shield, the moment the moving robot came closest
to the person after a startle: its separation, the hand's and the TCP's speed over the 1.5 s
around it (the figure), and whether the stop had been issued. Writes ``startle_stress.json``,
``startle_stress.md`` and ``startle_stress.png`` into ``--out``, each whole or not at all.
"""

from __future__ import annotations

import io
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from ttc_gym.benchmarks.suite.runner import run_units
from ttc_gym.benchmarks.suite.units import WorkUnit, matrix

from ttc_gym.envs.task import INTERACTIONS, check_max_episode_s
from ttc_gym.safety import ALL_SHIELD_NAMES
from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail
from ttc_gym.utils.stats import rate_upper95

AFTER_STARTLE_S = 1.0  # a contact this soon after a startle's onset is the startle's
WINDOW_S = 1.5  # the figure's time window around the closest moment, s


def run_stressed(unit: WorkUnit) -> dict:
    """One episode with every approach startling; the row: counts, and the trace around the
    closest moving approach within ``AFTER_STARTLE_S`` of a startle."""
    from ttc_gym.agents.scripted import run_episode

    env = unit.make_env(human_params={"startle_probability": 1.0})
    e = env.unwrapped
    trace: list[tuple] = []
    state = {"startles": 0, "last_startle": -math.inf, "person_in": False, "contacts": []}

    def on_tick(env_):
        t = env_._last_tick
        human = env_.human_model
        if human.counts["startles"] > state["startles"]:
            state["startles"] = human.counts["startles"]
            state["last_startle"] = t.time_s
        person = min(t.separation_m, t.arm_separation_m)
        moving = t.tcp_speed_mps > env_.moving_threshold_mps
        if person <= 0.0 and not state["person_in"] and moving:
            state["contacts"].append(t.time_s - state["last_startle"])
        state["person_in"] = person <= 0.0
        trace.append((t.time_s, person, t.tcp_speed_mps, *t.hand_m, bool(t.stopped), moving,
                      t.time_s - state["last_startle"]))  # fmt: skip

    e.on_tick = on_tick
    info = run_episode(env, unit.make_planner(env), seed=unit.seed)
    env.close()
    tr = np.array(trace, dtype=float)
    hand_v = np.zeros(len(tr))
    if len(tr) > 1:
        hand_v[1:] = np.linalg.norm(np.diff(tr[:, 3:6], axis=0), axis=1) / np.diff(tr[:, 0])
    after = (tr[:, 8] <= AFTER_STARTLE_S) & (tr[:, 7] > 0)
    closest = None
    if after.any():
        k = int(np.flatnonzero(after)[np.argmin(tr[after, 1])])
        w = np.abs(tr[:, 0] - tr[k, 0]) <= WINDOW_S / 2
        closest = {
            "time_s": float(tr[k, 0]),
            "separation_m": float(tr[k, 1]),
            "since_startle_s": float(tr[k, 8]),
            "stopped_at_closest": bool(tr[k, 6]),
            "t": (tr[w, 0] - tr[k, 0]).round(3).tolist(),
            "separation": tr[w, 1].round(4).tolist(),
            "tcp_speed": tr[w, 2].round(4).tolist(),
            "hand_speed": hand_v[w].round(4).tolist(),
            "stopped": tr[w, 6].astype(bool).tolist(),
        }
    return {
        "seed": unit.seed,
        "startles": int(info["n_startles"]),
        "contacts_moving": int(info["contacts_moving"] + info["arm_contacts_moving"]),
        "contacts_after_startle": int(sum(s <= AFTER_STARTLE_S for s in state["contacts"])),
        "min_separation_moving_m": float(info["min_separation_moving_m"]),
        "n_stops": int(info["n_stops"]),
        "closest_after_startle": closest,
    }


def run(
    episodes: int, shields, interaction: str = "high", workers: int = 2,
    max_episode_s: float = 180.0,
) -> dict:  # fmt: skip
    """Seeds 0 .. episodes - 1 under each shield: per shield, the rows."""
    units = matrix(
        shields, ["coworker"], [interaction], ["nearest"], range(episodes), max_episode_s
    )
    rows: dict[str, dict] = {}
    report = run_units(
        units, lambda u, row: rows.__setitem__(u.key, row), workers=workers, fn=run_stressed
    )
    if report.interrupted:
        raise KeyboardInterrupt
    if report.failures:
        f = report.failures[0]
        fail(f"{len(report.failures)} episodes failed twice, the first {f.unit.key}: {f.error}")
    out: dict[str, list[dict]] = {}
    for u in units:
        out.setdefault(u.shield, []).append(rows[u.key])
    return out


def summary(per: dict[str, list[dict]]) -> dict:
    out = {}
    for shield, rows in per.items():
        cases = [r["closest_after_startle"] for r in rows if r["closest_after_startle"]]
        worst = min(cases, key=lambda c: c["separation_m"]) if cases else None
        seed = next((r["seed"] for r in rows if r["closest_after_startle"] is worst), None)
        k = sum(r["contacts_moving"] > 0 for r in rows)
        out[shield] = {
            "episodes": len(rows),
            "startles": sum(r["startles"] for r in rows),
            "contacts_moving": sum(r["contacts_moving"] for r in rows),
            "contacts_after_startle": sum(r["contacts_after_startle"] for r in rows),
            "episodes_with_contact_moving": [r["seed"] for r in rows if r["contacts_moving"]],
            "contact_rate_upper95": rate_upper95(k, len(rows)),
            "stops_per_episode": float(np.mean([r["n_stops"] for r in rows])),
            "min_separation_moving_m": float(min(r["min_separation_moving_m"] for r in rows)),
            "closest_after_startle": None if worst is None else {"seed": seed, **worst},
        }
    return out


def markdown(summ: dict, episodes: int, interaction: str) -> str:
    lines = [
        f"# Every approach startles: {episodes} episodes per shield ({interaction} interaction, "
        "nearest-first, reactive co-worker with startle_probability 1.0)",
        "",
        "| shield | startles | contacts while moving (within 1 s of a startle) "
        "| contact rate, 95 % bound | stops / episode | closest while moving (m) "
        "| closest moving approach after a startle (m, seed, s after onset, stop issued) |",
        "|---|---|---|---|---|---|---|",
    ]
    for s, r in summ.items():
        c = r["closest_after_startle"]
        case = "-" if c is None else (
            f"{c['separation_m']:.3f} (seed {c['seed']}, {c['since_startle_s']:.2f} s, "
            f"{'yes' if c['stopped_at_closest'] else 'no'})"
        )  # fmt: skip
        lines.append(
            f"| {s} | {r['startles']} | {r['contacts_moving']} ({r['contacts_after_startle']}) "
            f"| <= {100 * r['contact_rate_upper95']:.1f} % | {r['stops_per_episode']:.2f} "
            f"| {r['min_separation_moving_m']:.3f} | {case} |"
        )
    lines.append("")
    for s, r in summ.items():
        if s != "none" and r["episodes_with_contact_moving"]:
            lines.append(
                f"- {s}: contact while moving in seeds {r['episodes_with_contact_moving']}"
            )
    return "\n".join(lines) + "\n"


def figure_png(summ: dict) -> bytes:
    """Per shield, the closest moving approach after a startle: the person's separation, the
    hand's and the TCP's speed over time around it; the stop shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shields = [s for s, r in summ.items() if r["closest_after_startle"]]
    fig, axes = plt.subplots(
        2, max(len(shields), 1), figsize=(3.6 * max(len(shields), 1), 5.2), sharex=True,
        squeeze=False,
    )  # fmt: skip
    for j, s in enumerate(shields):
        c = summ[s]["closest_after_startle"]
        t = np.array(c["t"])
        top, bottom = axes[0][j], axes[1][j]
        top.plot(t, c["separation"], color="C0")
        top.axhline(0.0, color="k", lw=0.8)
        top.set_title(f"{s}: seed {c['seed']}, closest {c['separation_m']:.3f} m", fontsize=9)
        bottom.plot(t, c["hand_speed"], color="C3", label="hand")
        bottom.plot(t, c["tcp_speed"], color="C2", label="TCP")
        stopped = np.array(c["stopped"])
        for ax in (top, bottom):
            ax.fill_between(t, 0, 1, where=stopped, transform=ax.get_xaxis_transform(),
                            color="0.85", label="stopped" if ax is bottom else None)  # fmt: skip
            ax.axvline(-c["since_startle_s"], color="C1", ls="--", lw=0.8)
        bottom.set_xlabel("time from the closest moment (s)")
        if j == 0:
            top.set_ylabel("person's separation (m)")
            bottom.set_ylabel("speed (m/s)")
            bottom.legend(fontsize=8, loc="upper right")
    fig.suptitle(
        "Every approach startles (dashed: the startle's onset; grey: stopped)", fontsize=10
    )
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.startle_stress", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--episodes", type=int, default=25, help="per shield (default 25)")
    parser.add_argument(
        "--shields", default="ttc,iso,fuzzy_iso,none", help="comma separated (default all four)"
    )
    parser.add_argument("--interaction", default="high", help=f"one of {list(INTERACTIONS)}")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument(
        "--max-episode-s", type=float, default=180.0, help="simulated time limit (default 180)"
    )
    parser.add_argument("--out", type=Path, default=Path("results/startle_stress"))
    args = parser.parse_args(argv)
    shields = [s for s in args.shields.split(",") if s]
    bad = [s for s in shields if s not in ALL_SHIELD_NAMES]
    if bad or not shields:
        allowed = list(ALL_SHIELD_NAMES)
        fail(f"--shields must be a comma-separated list of {allowed}, got {args.shields!r}")
    if args.interaction not in INTERACTIONS:
        fail(f"--interaction must be one of {list(INTERACTIONS)}, got {args.interaction!r}")
    if args.episodes < 1:
        fail(f"--episodes must be >= 1, got {args.episodes}")
    if args.workers < 1:
        fail(f"--workers must be >= 1, got {args.workers}")
    try:
        check_max_episode_s(args.max_episode_s, "--max-episode-s")
    except ValueError as exc:
        fail(str(exc))
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    t0 = time.perf_counter()
    try:
        per = run(args.episodes, shields, args.interaction, args.workers, args.max_episode_s)
    except KeyboardInterrupt:
        print("interrupted: nothing written", file=sys.stderr)
        raise SystemExit(130) from None
    summ = summary(per)
    doc = {
        "episodes": args.episodes,
        "interaction": args.interaction,
        "human_params": {"startle_probability": 1.0},
        "wall_s": time.perf_counter() - t0,
        "shields": summ,
    }
    md = markdown(summ, args.episodes, args.interaction)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.out / "startle_stress.json", json.dumps(doc, indent=1) + "\n")
        atomic_write_text(args.out / "startle_stress.md", md)
        atomic_write_bytes(args.out / "startle_stress.png", figure_png(summ))
    except OSError as exc:
        fail(f"cannot write into --out {args.out}: {exc}")
    print(md, end="")
    print(f"wrote {args.out}/startle_stress.{{json,md,png}} in {doc['wall_s']:.0f} s")
    return doc


if __name__ == "__main__":
    main()
