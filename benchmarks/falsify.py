"""``ttc-gym falsify``: search for the hand motions that bring the moving robot closest to the
person, and that hit it fastest, under one shield; beside it, random sampling with the same
budget.

    ttc-gym falsify --shield NAME [--shield-param NAME=V ...] [--budget N] [--popsize P]
                    [--seed S] [--min-start-gap-m G] [--sensor-latency-s L] [--out DIR]
                    [--no-progress]

The motions are :class:`~ttc_gym.humans.adversary.HandMotionSpace` (a start, a velocity, a
switch to a new velocity aimed at where the robot then is, within 2.0 m/s and 40 m/s^2); the
simulator is :mod:`~ttc_gym.sim.adversarial` (the robot brakes within ``stopping_time_s``,
vectorised over a population). The search screens a fifth of its budget at random, then runs
CMA-ES (Hansen's ``cma``) from the best screened motions in turn, minimising ``min separation
while moving - 10 x robot speed at contact``: once in contact, faster first, then deeper.
Random sampling draws the same number of motions uniformly. Writes into ``--out`` (default
``results/falsify/<shield>``): ``falsify.json``, ``falsify.md`` and ``falsify.png`` (the worst
motion found, top and side views). A run takes seconds to a minute; it is not resumable (it is
rerun whole, with the same numbers for the same seed). Bad arguments: a one-line error, exit
code 2, nothing written.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import time
from pathlib import Path

import numpy as np
from ttc_gym.benchmarks.suite.sweep import parse_value

from ttc_gym.humans.adversary import HandMotionSpace
from ttc_gym.safety import ALL_SHIELD_NAMES, make_shield
from ttc_gym.sim.adversarial import AdversaryConfig, simulate_motions
from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail

__all__ = ["cma_search", "evaluate", "main", "random_search"]


def evaluate(shield, space: HandMotionSpace, x: np.ndarray, cfg: AdversaryConfig) -> dict:
    """Run the motions ``x`` (points of the unit cube, (n, d)); per motion its min separation
    while the robot moved, the robot's speed at contact and the search's objective."""
    r = simulate_motions(shield, space.decode(x), cfg)
    sep, speed = r.min_separation_moving_m, r.contact_speed_mps
    sep_clean = np.where(np.isfinite(sep), sep, 10.0)  # never moved near the hand: far
    # first faster at contact (the harm a contact does), then closer
    return {"min_sep": sep_clean, "contact_speed": speed, "objective": sep_clean - 10.0 * speed}


class _Best:
    def __init__(self):
        self.x_sep = self.x_speed = None
        self.sep, self.speed = np.inf, 0.0
        self.contacts, self.n = 0, 0

    def update(self, x, out) -> None:
        i = int(np.argmin(out["min_sep"]))
        if out["min_sep"][i] < self.sep:
            self.sep, self.x_sep = float(out["min_sep"][i]), x[i].copy()
        j = int(np.argmax(out["contact_speed"]))
        if out["contact_speed"][j] > self.speed:
            self.speed, self.x_speed = float(out["contact_speed"][j]), x[j].copy()
        self.contacts += int((out["contact_speed"] > 0).sum())
        self.n += len(x)


def random_search(shield, space, cfg, budget: int, seed: int, batch: int = 500, bar=None):
    """``budget`` motions drawn uniformly from the cube."""
    rng = np.random.default_rng([seed, 1])
    best = _Best()
    while best.n < budget:
        x = rng.uniform(size=(min(batch, budget - best.n), space.dim))
        best.update(x, evaluate(shield, space, x, cfg))
        if bar is not None:
            bar.update(len(x))
    return best


def cma_search(shield, space, cfg, budget: int, seed: int, popsize: int, bar=None):
    """A fifth of the budget screens the cube at random; CMA-ES (bounds [0, 1]) then starts from
    the best screened motions in turn, one restart each time it converges (a plateau of
    harmless motions with rare dangerous ones defeats a search from the cube's centre)."""
    import cma

    rng = np.random.default_rng([seed, 2])
    best = _Best()
    screen = rng.uniform(size=(max(2 * popsize, budget // 5), space.dim))
    out = evaluate(shield, space, screen, cfg)
    best.update(screen, out)
    if bar is not None:
        bar.update(len(screen))
    starts = screen[np.argsort(out["objective"], kind="stable")]
    restarts = 0
    while best.n < budget:
        x0 = starts[restarts] if restarts < len(starts) else rng.uniform(size=space.dim)
        opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": int(seed * 1000 + restarts + 1),
                "verbose": -9, "tolfun": 1e-6}  # fmt: skip
        es = cma.CMAEvolutionStrategy(x0, 0.1, opts)
        while not es.stop() and best.n < budget:
            xs = es.ask()
            x = np.clip(np.array(xs), 0.0, 1.0)[: budget - best.n]
            out = evaluate(shield, space, x, cfg)
            best.update(x, out)
            if bar is not None:
                bar.update(len(x))
            if len(x) < len(xs):
                break
            es.tell(xs, out["objective"].tolist())
        restarts += 1
    best.restarts = restarts
    return best


def _report_case(shield, space, cfg, x) -> dict | None:
    if x is None:
        return None
    out = evaluate(shield, space, x[None, :], cfg)
    return {
        "min_separation_moving_m": float(out["min_sep"][0]),
        "contact_speed_mps": float(out["contact_speed"][0]),
        "params": space.decode(x[None, :]).at(0),
    }


def _figure(shield, space, cfg, x, title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = simulate_motions(shield, space.decode(x[None, :]), cfg, record=0)
    rob, hand = r.robot_path, r.hand_path
    gap = np.linalg.norm(rob - hand, axis=1) - 2 * cfg.radius_m
    k = int(np.argmin(gap))
    stop = round(min(r.stop_time_s[0], cfg.horizon_s - cfg.dt_s) / cfg.dt_s)
    end = min(len(gap), k + 30)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    for ax, (i, j, name) in zip(axes, ((0, 1, "top view, x-y"), (0, 2, "side view, x-z")),
                                strict=True):  # fmt: skip
        ax.plot(hand[:end, i], hand[:end, j], "-", color="#d95f02", lw=1.5, label="hand centre")
        ax.plot(rob[:end, i], rob[:end, j], "-", color="#1b9e77", lw=3, label="robot centre")
        ax.plot(hand[0, i], hand[0, j], "o", color="#d95f02", label="hand start")
        if stop < len(rob):
            ax.plot(rob[stop, i], rob[stop, j], "s", color="black", label="stop issued")
        for c, colour in ((rob[k], "#1b9e77"), (hand[k], "#d95f02")):
            ax.add_patch(plt.Circle((c[i], c[j]), cfg.radius_m, color=colour, alpha=0.3))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[i]} (m)")
        ax.set_ylabel(f"{'xyz'[j]} (m)")
        ax.set_title(f"{name}; spheres at the closest tick ({k * cfg.dt_s:.2f} s)", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def parse_args(argv):
    p = Parser(
        prog="ttc-gym falsify",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[2:]),
    )
    p.add_argument("--shield", required=True, metavar="NAME", help=f"of {list(ALL_SHIELD_NAMES)}")
    p.add_argument(
        "--shield-param",
        action="append",
        default=[],
        metavar="NAME=V",
        help="a shield parameter (ttstop_s=1.0, intrusion_m=0.3 ...); repeatable",
    )
    p.add_argument("--budget", type=int, default=4000, help="motions per method (default 4000)")
    p.add_argument("--popsize", type=int, default=40, help="CMA-ES population (default 40)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument(
        "--min-start-gap-m",
        type=float,
        default=0.02,
        help="the hand's closest start to the robot, surfaces, m (default 0.02)",
    )
    p.add_argument("--sensor-latency-s", type=float, default=0.0,
                   help="the shield sees the hand this late, s (default 0, the env's)")  # fmt: skip
    p.add_argument("--out", type=Path, help="output folder (default results/falsify/<shield>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.shield not in ALL_SHIELD_NAMES:
        fail(f"unknown shield {args.shield!r}: --shield takes {list(ALL_SHIELD_NAMES)}")
    params = {}
    for text in args.shield_param:
        name, sep, value = text.partition("=")
        if not sep or not name or not value:
            fail(f"--shield-param takes NAME=V, got {text!r}")
        params[name.strip()] = parse_value(value.strip())
    try:
        shield = make_shield(args.shield, **params)
    except ValueError as exc:
        fail(f"--shield-param: {exc}")
    if args.budget < 2 * args.popsize:
        fail(f"--budget must be at least 2 x --popsize ({2 * args.popsize}), got {args.budget}")
    if args.popsize < 4:
        fail(f"--popsize must be >= 4, got {args.popsize}")
    if args.seed < 0:
        fail(f"--seed must be >= 0, got {args.seed}")
    try:
        space = HandMotionSpace(args.min_start_gap_m)
    except ValueError as exc:
        fail(f"--{exc}".replace("min_start_gap_m", "min-start-gap-m", 1))
    try:
        cfg = AdversaryConfig(sensor_latency_s=args.sensor_latency_s)
        if abs(cfg.latency_ticks * cfg.dt_s - args.sensor_latency_s) > 1e-9:
            raise ValueError(
                f"sensor_latency_s must be a whole number of {cfg.dt_s} s ticks, "
                f"got {args.sensor_latency_s}"
            )
    except ValueError as exc:
        fail(f"--sensor-latency-s: {exc}")
    out = args.out or Path("results/falsify") / args.shield
    if out.exists() and not out.is_dir():
        fail(f"--out must be a folder, got the file {out}")

    from tqdm import tqdm

    t0 = time.perf_counter()
    with tqdm(total=2 * args.budget, unit="motion", file=sys.stderr, disable=args.no_progress,
              dynamic_ncols=True) as bar:  # fmt: skip
        searched = cma_search(shield, space, cfg, args.budget, args.seed, args.popsize, bar)
        sampled = random_search(shield, space, cfg, args.budget, args.seed, bar=bar)
    wall = time.perf_counter() - t0
    doc = {
        "shield": args.shield,
        "shield_params": params,
        "evaluations": searched.n,
        "search": "random screening (a fifth), then CMA-ES (cma) from the best screened",
        "restarts": searched.restarts,
        "worst": _report_case(shield, space, cfg, searched.x_sep),
        "fastest_contact": _report_case(shield, space, cfg, searched.x_speed),
        "contacts_found": searched.contacts,
        "random_baseline": {
            "evaluations": sampled.n,
            "min_separation_moving_m": sampled.sep,
            "contact_speed_mps": sampled.speed,
            "contacts_found": sampled.contacts,
            "worst": _report_case(shield, space, cfg, sampled.x_sep),
        },
        "config": {
            "budget": args.budget,
            "popsize": args.popsize,
            "seed": args.seed,
            "min_start_gap_m": args.min_start_gap_m,
            "sensor_latency_s": args.sensor_latency_s,
            "nominal_speed_mps": cfg.nominal_speed_mps,
            "stopping_time_s": cfg.stopping_time_s,
            "moving_threshold_mps": cfg.moving_threshold_mps,
            "horizon_s": cfg.horizon_s,
        },
        "cell_confirmation": None,
        "wall_s": wall,
    }
    text = markdown(doc)
    title = f"worst motion found for {args.shield} {params or ''}: min separation while moving "
    title += (
        f"{searched.sep:.3f} m, robot at {doc['worst']['contact_speed_mps']:.3f} m/s at contact"
    )
    try:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "falsify.json", json.dumps(doc, indent=2) + "\n")
        atomic_write_text(out / "falsify.md", text)
        atomic_write_bytes(out / "falsify.png", _figure(shield, space, cfg, searched.x_sep, title))
    except OSError as exc:
        fail(f"cannot write into --out {out}: {exc.strerror or exc}")
    sys.stdout.write(text)
    return 0


def markdown(doc: dict) -> str:
    w, f, r = doc["worst"], doc["fastest_contact"], doc["random_baseline"]
    lines = [
        f"# Falsifying `{doc['shield']}` {doc['shield_params'] or ''}",
        "",
        f"{doc['evaluations']} motions by the search (a fifth screened at random, then CMA-ES "
        f"from the best, {doc['restarts']} runs) and "
        f"{r['evaluations']} drawn at random; hand starts at least "
        f"{doc['config']['min_start_gap_m']} m from the robot (surfaces), sensor latency "
        f"{doc['config']['sensor_latency_s']} s, robot at {doc['config']['nominal_speed_mps']} m/s "
        f"braking within {doc['config']['stopping_time_s']} s.",
        "",
        "| method | min separation while moving (m) | fastest robot at a contact (m/s) "
        "| motions with a contact while moving |",
        "|---|---|---|---|",
        f"| CMA-ES | {w['min_separation_moving_m']:.4f} | "
        f"{(f or {}).get('contact_speed_mps', 0.0):.4f} | {doc['contacts_found']} |",
        f"| random | {r['min_separation_moving_m']:.4f} | {r['contact_speed_mps']:.4f} | "
        f"{r['contacts_found']} |",
        "",
        "The worst motion found (closest while moving):",
        "",
        "| parameter | value |",
        "|---|---|",
        *(f"| {k} | {v:.3f} |" for k, v in w["params"].items()),
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    from ttc_gym.benchmarks.cli import exit_with

    exit_with(main())
