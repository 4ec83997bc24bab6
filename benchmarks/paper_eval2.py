"""Reproduce the chapter's Evaluation II (section 1.5.2) in the MuJoCo cell.

    python -m ttc_gym.benchmarks.paper_eval2 [--out results/] [--seed 0] [--no-figures]

The chapter's real Gen3 moved between the grasp pose of a token and the release pose over a tray
compartment while a simulated human's hand approached as in cases A, C and E, at four speeds from
each case's interval, under each shield; it reports the TCP's final distance to its target. Here
the Gen3 is the cell's model, driven by its controller at 0.2 m/s, and the hand is the chapter's
simulated human (:func:`ttc_gym.humans.linear_hand`: a line at the case's speed, -20 dBW velocity
noise), with every other setting of Evaluation I (tt_stop = T_b = 0.5 s, radii 0.05 m, 100 Hz,
the ``paper`` preset's readings). As in the chapter, the human stops moving at the safety stop and
the robot stays stopped.

Geometry (the cell's frame): grasp pose above the robot's feeder, release pose above the far
corner compartment of the tray, both 0.10 m above the table; the hand moves along the segment's
line at the TCP's height. Case A: the hand starts 0.9 m (between surfaces) ahead of the TCP and
comes toward it; C: 0.4 m ahead, moving the same way, slower; E: the robot goes back (release to
grasp) with the hand 0.4 m behind, following faster. The four speeds are evenly spaced over each
case's interval, and each speed's noise is shared by the three shields (common random numbers).

Writes into ``--out``: ``paper_eval2.json`` (schema ``benchmarks/schemas/paper_eval2.json``),
``paper_eval2.md`` (our figures beside the chapter's), and ``fig1_7_distance_to_target.png``
(distance to target over time, per case, shield and human speed). Files are written whole or not
at all.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ttc_gym.humans import linear_hand, scenario
from ttc_gym.sim.cell import Cell
from ttc_gym.sim.scene import CellConfig
from ttc_gym.sim.two_spheres import METHODS, TwoSphereConfig, make_method_shields
from ttc_gym.utils.cli import Parser, atomic_write_bytes, fail

CASES = ("A", "C", "E")
LABELS = {"ttc": "TTC", "iso": "ISO", "fuzzy_iso": "Fuzzy ISO"}
GRASP_M = (0.28, -0.38, 0.10)
"""The grasp pose's TCP: above the centre of the robot's feeder, m."""
RELEASE_HEIGHT_M = 0.10
REACHED_M = 0.005
"""A run whose final distance to target is below this reached it, m."""
SETTLE_S = 1.0
"""Simulated time after the stop (or the arrival) before a run ends, s: the TCP is at rest."""

# Section 1.5.2: final distance to target with TTC shorter than with ISO / Fuzzy ISO, %
# ("around 2 %" in case A, no figure per method).
CHAPTER = {
    "A": {"iso": 2.0, "fuzzy_iso": 2.0},
    "C": {"iso": 23.22, "fuzzy_iso": 19.92},
    "E": {"iso": 31.53, "fuzzy_iso": 29.16},
}


class Run(NamedTuple):
    """One run: the traces per tick and the figures of merit."""

    time_s: np.ndarray
    distance_to_target_m: np.ndarray
    time_moving_s: float
    final_distance_to_target_m: float
    min_surface_distance_m: float
    stopped: bool


def release_pose(cell_cfg: CellConfig) -> tuple[float, float, float]:
    """Above the compartment farthest from the robot's feeder (last row, last column), m."""
    x, y, _ = cell_cfg.compartment_centers()[-1]
    return (float(x), float(y), RELEASE_HEIGHT_M)


def case_geometry(key: str, cfg: TwoSphereConfig, cell_cfg: CellConfig):
    """(robot start, robot target, hand start, hand direction) of a case in the cell, m."""
    grasp, release = np.array(GRASP_M), np.array(release_pose(cell_cfg))
    start, target = (release, grasp) if key == "E" else (grasp, release)
    u = (target - start) / np.linalg.norm(target - start)
    sc = scenario(key)
    # the taxonomy's 1-D layout (robot at 0 moving +x) mapped onto the segment's line, with the
    # initial distance between surfaces as in the paper preset
    along = sc.human_start_m[0]
    along += np.sign(along) * (2 * cfg.radius_m if cfg.initial_distance == "surface" else 0.0)
    return start, target, start + along * u, sc.human_direction[0] * u


def run_one(cell: Cell, q_start, target, hand, horizon_s: float) -> Run:
    """Run the segment under the cell's shield with the hand on ``hand``'s trajectory."""
    cell.reset(arm_q=q_start, hand=hand.positions[0])
    cell.move_to(target)
    n = len(hand.positions)
    times, dists = [], []
    min_surface = np.inf
    end_tick, time_moving = n, horizon_s
    p_h, v_h = hand.positions[0], hand.velocities[0]
    stopped = False
    k = 0
    while k < end_tick:
        if not stopped:  # the chapter: at the stop the human's simulation finishes
            p_h, v_h = hand.positions[k], hand.velocities[k]
        else:
            v_h = np.zeros(3)
        tick = cell.tick(p_h, v_h)
        times.append(tick.time_s)
        dists.append(float(np.linalg.norm(tick.tcp_m - target)))
        min_surface = min(min_surface, tick.surface_distance_m)
        if tick.stopped and not stopped:
            stopped, time_moving = True, tick.time_s
            end_tick = min(n, k + 1 + round(SETTLE_S * cell.sim_cfg.control_hz))
        elif not stopped and cell.controller.arrived and end_tick == n:
            time_moving = tick.time_s
            end_tick = min(n, k + 1 + round(SETTLE_S * cell.sim_cfg.control_hz))
        k += 1
    tcp, _ = cell.tcp()
    final = float(np.linalg.norm(tcp - target))
    return Run(np.array(times), np.array(dists), time_moving, final, float(min_surface), stopped)


def run_all(seed: int, cfg: TwoSphereConfig, cell_cfg: CellConfig) -> dict:
    """Every case, speed and shield: {case: {"speeds": [...], "runs": {method: [Run x 4]}}}."""
    shields = make_method_shields(cfg)
    cells = {m: Cell(shields[m], cell=cell_cfg) for m in METHODS}
    n_ticks = cfg.n_ticks
    out = {}
    for key in CASES:
        start, target, hand_start, hand_dir = case_geometry(key, cfg, cell_cfg)
        setup = cells["ttc"]
        setup.reset()
        q_start = setup.settle_at(start)
        lo, hi = scenario(key).human_speed_range_mps
        speeds = np.linspace(lo, hi, 4)
        runs = {m: [] for m in METHODS}
        for i, v in enumerate(speeds):
            rng = np.random.default_rng([seed, ord(key), i])
            hand = linear_hand(hand_start, v * hand_dir, n_ticks, cfg.dt_s, cfg.noise_std_mps, rng)
            for m in METHODS:
                runs[m].append(run_one(cells[m], q_start, target, hand, cfg.horizon_s))
        out[key] = {"speeds": speeds, "runs": runs, "path_m": float(np.linalg.norm(target - start))}
    return out


def report(
    results: dict, seed: int, cfg: TwoSphereConfig, cell_cfg: CellConfig, runtime_s: float
) -> dict:
    """The JSON document (schema ``benchmarks/schemas/paper_eval2.json``)."""
    return {
        "config": {
            "seed": seed,
            "grasp_pose_m": list(GRASP_M),
            "release_pose_m": list(release_pose(cell_cfg)),
            "nominal_speed_mps": cfg.robot_speed_mps,
            "ttstop_s": cfg.ttstop_s,
            "brake_time_s": cfg.brake_time_s,
            "radius_m": cfg.radius_m,
            "noise_std_mps": cfg.noise_std_mps,
            "speed_mode": cfg.speed_mode,
            "distance": cfg.distance,
            "initial_distance": cfg.initial_distance,
            "horizon_s": cfg.horizon_s,
            "settle_s": SETTLE_S,
            "runtime_s": runtime_s,
        },
        "cases": {
            key: {
                "human_speeds_mps": [float(v) for v in res["speeds"]],
                "methods": {
                    m: {
                        "final_distance_to_target_m": [
                            r.final_distance_to_target_m for r in res["runs"][m]
                        ],
                        "time_moving_s": [r.time_moving_s for r in res["runs"][m]],
                        "collisions": int(
                            sum(r.min_surface_distance_m <= 0.0 for r in res["runs"][m])
                        ),
                    }
                    for m in METHODS
                },
            }
            for key, res in results.items()
        },
    }


def shorter_pct(doc: dict, key: str, other: str) -> float:
    """How much shorter TTC's mean final distance to target is than ``other``'s, %."""
    methods = doc["cases"][key]["methods"]
    ttc = np.mean(methods["ttc"]["final_distance_to_target_m"])
    ref = np.mean(methods[other]["final_distance_to_target_m"])
    return float(100.0 * (ref - ttc) / ref) if ref > 0 else float("nan")


def markdown(doc: dict) -> str:
    lines = [
        "# Evaluation II in the MuJoCo cell (chapter section 1.5.2)",
        "",
        "Final distance of the TCP to its target after the stop, mean over the four human speeds, "
        "and how much shorter it is with TTC (chapter's figure in brackets; case A: 'around 2 %').",
        "",
        "| case | TTC (m) | ISO (m) | Fuzzy ISO (m) | TTC shorter than ISO "
        "| TTC shorter than Fuzzy ISO | collisions (TTC/ISO/Fuzzy) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key in CASES:
        methods = doc["cases"][key]["methods"]
        means = {m: np.mean(methods[m]["final_distance_to_target_m"]) for m in METHODS}
        cols = [f"{means[m]:.3f}" for m in METHODS]
        rel = [
            f"{shorter_pct(doc, key, o):.2f} % ({CHAPTER[key][o]:.2f} %)"
            for o in ("iso", "fuzzy_iso")
        ]
        coll = "/".join(str(methods[m]["collisions"]) for m in METHODS)
        lines.append(f"| {key} | " + " | ".join(cols + rel) + f" | {coll} |")
    lines += [
        "",
        "Runs (of 4) in which the TCP reached its target (within 5 mm) before any stop:",
        "",
    ]
    for key in CASES:
        methods = doc["cases"][key]["methods"]
        reached = {
            m: sum(d < REACHED_M for d in methods[m]["final_distance_to_target_m"]) for m in METHODS
        }
        lines.append(f"- case {key}: " + ", ".join(f"{LABELS[m]} {reached[m]}" for m in METHODS))
    lines += ["", "Per run (human speed: final distance to target m, time moving s):", ""]
    for key in CASES:
        case = doc["cases"][key]
        lines.append(f"- case {key}:")
        for m in METHODS:
            runs = case["methods"][m]
            cells = ", ".join(
                f"{v:.2f} m/s: {d:.3f} m, {t:.2f} s"
                for v, d, t in zip(
                    case["human_speeds_mps"],
                    runs["final_distance_to_target_m"],
                    runs["time_moving_s"],
                    strict=True,
                )
            )
            lines.append(f"  - {LABELS[m]}: {cells}")
    return "\n".join(lines) + "\n"


def figure(results: dict) -> bytes:
    """PNG bytes of Fig. 1.7: distance to target over time, per case, shield and speed."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    colours = {"ttc": "tab:orange", "iso": "tab:cyan", "fuzzy_iso": "tab:green"}
    styles = ("-", "--", "-.", ":")
    titles = {
        "A": "A: both approaching",
        "C": "C: robot following the human",
        "E": "E: human following the robot",
    }
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), sharey=True)
    for ax, key in zip(axes, CASES, strict=True):
        res = results[key]
        for m in METHODS:
            for i, run in enumerate(res["runs"][m]):
                ax.plot(run.time_s, run.distance_to_target_m, styles[i], color=colours[m], lw=1.3)
        speeds = [
            Line2D([], [], color="k", ls=styles[i], label=f"hand {v:.2f} m/s")
            for i, v in enumerate(res["speeds"])
        ]
        ax.legend(handles=speeds, fontsize=7, loc="upper right")
        ax.set_title(f"case {titles[key]}", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("TCP distance to target (m)")
    methods = [Line2D([], [], color=colours[m], label=LABELS[m]) for m in METHODS]
    fig.legend(handles=methods, loc="lower center", ncol=3, bbox_to_anchor=(0.5, -0.1))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.paper_eval2", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default results/)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the human's noise (default 0)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    if args.seed < 0:
        fail(f"--seed must be >= 0, got {args.seed}")
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    cfg, cell_cfg = TwoSphereConfig(), CellConfig()
    t0 = time.perf_counter()
    results = run_all(args.seed, cfg, cell_cfg)
    runtime = time.perf_counter() - t0
    doc = report(results, args.seed, cfg, cell_cfg, runtime)
    files = {
        "paper_eval2.json": (json.dumps(doc, indent=2) + "\n").encode(),
        "paper_eval2.md": markdown(doc).encode(),
    }
    if not args.no_figures:
        files["fig1_7_distance_to_target.png"] = figure(results)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            atomic_write_bytes(args.out / name, data)
    except OSError as exc:
        fail(f"cannot write into --out {args.out}: {exc}")
    sys.stdout.write(files["paper_eval2.md"].decode())
    print(f"\n{3 * 4 * 3} runs in {runtime:.1f} s; wrote {', '.join(files)} into {args.out}/")
    return doc


if __name__ == "__main__":
    main()
