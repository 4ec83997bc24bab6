"""Render the cell offscreen: a PNG of a telling moment, or an MP4 of a whole episode.

    ttc-gym render [--out results/cell.png | --out episode.mp4] [--camera overview]
                   [--width 960] [--height 720] [--shield ttc]
                   [--human coworker] [--interaction high] [--planner nearest] [--seed 0]
                   [--seconds 60] [--fps 20]

Headless: uses ``MUJOCO_GL=egl`` unless the variable is set (``osmesa`` also works when its
library is installed). The format follows ``--out``'s suffix:

- ``.png``: the robot picks the first token of its feeder and carries it toward the tray's far
  corner while the hand comes toward the tray; the picture is taken when the shield first warns
  (amber lamp) or stops (red), else at the end of the carry.
- ``.mp4``: an episode of ``TrayCollab-v0`` (shield, human, interaction level, planner and
  seed as given) for at most ``--seconds`` of simulated time, at ``--fps`` frames per simulated
  second (H.264, through the ffmpeg that the imageio-ffmpeg wheel carries).
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported

import numpy as np

from ttc_gym.sim.cell import Cell
from ttc_gym.utils.cli import Parser, atomic_write_bytes, fail

CAMERAS = ("overview", "top")


def stage(cell: Cell) -> str:
    """Drive the cell into a telling moment; returns the lamp state at the picture."""
    m, d = cell.model, cell.data
    token = d.xpos[m.body("token_robot_0").id].copy()
    rest = np.array((0.85, 0.22, 0.12))
    for goal in (token + np.array((0, 0, 0.08)), token + np.array((0, 0, 0.004))):
        cell.move_to(goal)
        for _ in range(400):
            cell.tick(rest, np.zeros(3))
            if cell.controller.arrived:
                break
    cell.grasp("token_robot_0")
    for _ in range(30):
        cell.tick(rest, np.zeros(3))
    cell.move_to(token + np.array((0, 0, 0.10)))
    for _ in range(100):
        cell.tick(rest, np.zeros(3))
    target = cell.cell_cfg.compartment_centers()[-1] + (0, 0, 0.10)
    cell.move_to(target)
    hand, hand_v = rest.copy(), np.array((-0.12, -0.10, 0.0))
    lamp = "clear"
    for _ in range(600):
        hand = hand + hand_v * cell.sim_cfg.dt_s
        lamp = cell.tick(hand, hand_v).lamp
        if lamp != "clear" or cell.controller.arrived:
            break
    return lamp


def episode_mp4(args: argparse.Namespace) -> str:
    """Record an episode into ``args.out`` (whole or not at all); returns how it ended."""
    import imageio.v2 as imageio
    from ttc_gym.agents.scripted import run_episode
    from ttc_gym.benchmarks.suite.units import WorkUnit

    unit = WorkUnit(
        args.shield, args.human, args.interaction, args.planner, args.seed, args.seconds
    )
    env = unit.make_env(
        render_mode="rgb_array", width=args.width, height=args.height, camera=args.camera
    )
    every = max(1, round(1.0 / (args.fps * env.unwrapped.dt_s)))  # ticks per frame
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(f".{args.out.name}.tmp.mp4")
    writer = imageio.get_writer(
        tmp, fps=args.fps, codec="libx264", macro_block_size=2, ffmpeg_log_level="error"
    )
    ticks = [0]

    def record(e) -> None:
        if ticks[0] % every == 0:
            writer.append_data(e.render())
        ticks[0] += 1

    try:
        env.unwrapped.on_tick = record
        info = run_episode(env, unit.make_planner(env), seed=unit.seed)
        writer.close()
        tmp.replace(args.out)
    except BaseException:
        writer.close()
        tmp.unlink(missing_ok=True)
        raise
    finally:
        env.close()
    end = "tray filled" if info["terminated"] else "time limit"
    return (
        f"{ticks[0] // every} frames, {end} at {info['steps']} decisions, "
        f"{info['n_stops']} stops, {info['contacts_moving']} contacts while moving"
    )


def main(argv: list[str] | None = None) -> Path:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.render_cell", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("results/cell.png"),
        help="a .png (a still) or an .mp4 (an episode) path (default results/cell.png)",
    )
    parser.add_argument(
        "--camera", choices=CAMERAS, default="overview", help="camera (default overview)"
    )
    parser.add_argument("--width", type=int, default=960, help="pixels (default 960, at most 1280)")
    parser.add_argument("--height", type=int, default=720, help="pixels (default 720, at most 960)")
    parser.add_argument(
        "--shield",
        choices=("ttc", "iso", "fuzzy_iso", "none"),
        default="ttc",
        help="shield (default ttc)",
    )
    parser.add_argument("--human", default="coworker", help="MP4: human model (default coworker)")
    parser.add_argument(
        "--interaction", choices=("low", "medium", "high"), default="high", help="MP4 (high)"
    )
    parser.add_argument(
        "--planner",
        choices=("random", "nearest", "human_aware", "predictive"),
        default="nearest",
        help="MP4: task planner (default nearest)",
    )
    parser.add_argument("--seed", type=int, default=0, help="MP4: episode seed (default 0)")
    parser.add_argument(
        "--seconds", type=float, default=60.0, help="MP4: at most this simulated time (60)"
    )
    parser.add_argument("--fps", type=int, default=20, help="MP4: frames per simulated s (20)")
    args = parser.parse_args(argv)
    suffix = args.out.suffix.lower()
    if suffix not in (".png", ".mp4"):
        fail(f"--out must end in .png (a still) or .mp4 (an episode), got {args.out}")
    if suffix == ".mp4":
        if not (1 <= args.fps <= 100 and args.seconds > 0 and args.seed >= 0):
            fail(
                "--fps must be 1..100, --seconds > 0 and --seed >= 0, "
                f"got {args.fps}, {args.seconds}, {args.seed}"
            )
        if args.width % 2 or args.height % 2:
            fail(f"an MP4 needs an even --width and --height, got {args.width} x {args.height}")
    if not (16 <= args.width <= 1280 and 16 <= args.height <= 960):
        fail(
            "--width must be 16..1280 and --height 16..960 (the offscreen buffer), "
            f"got {args.width} x {args.height}"
        )
    if suffix == ".mp4":
        try:
            what = episode_mp4(args)
        except ValueError as exc:  # a bad --human, named by the env
            fail(str(exc))
        except OSError as exc:
            fail(f"cannot write --out {args.out}: {exc}")
        print(f"wrote {args.out} ({args.width} x {args.height}, camera {args.camera}, {what})")
        return args.out
    cell = Cell(args.shield)
    lamp = stage(cell)
    try:
        image = cell.render(args.camera, args.width, args.height)
    except Exception as exc:  # no OpenGL: say what to install, do not write a file
        fail(f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')}: {exc}")
    finally:
        cell.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    plt.imsave(buf, image, format="png")
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(args.out, buf.getvalue())
    except OSError as exc:
        fail(f"cannot write --out {args.out}: {exc}")
    print(
        f"wrote {args.out} ({args.width} x {args.height}, camera {args.camera}, lamp {lamp})",
        file=sys.stdout,
    )
    return args.out


if __name__ == "__main__":
    main()
