"""Render the cell offscreen to a PNG: the robot carrying a token to the tray, the human reaching.

    python -m benchmarks.render_cell [--out results/cell.png] [--camera overview]
                                     [--width 960] [--height 720] [--shield ttc]

Headless: uses ``MUJOCO_GL=egl`` unless the variable is set (``osmesa`` also works when its
library is installed). The robot picks the first token of its feeder and carries it toward the
tray's far corner while the hand comes toward the tray; the picture is taken when the shield
first warns (amber lamp) or stops (red), else at the end of the carry.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported

import numpy as np

from benchmarks._io import atomic_write_bytes, fail
from ttc_gym.sim.cell import Cell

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


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.render_cell", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("results/cell.png"),
        help="PNG path (default results/cell.png)",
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
    args = parser.parse_args(argv)
    if not (16 <= args.width <= 1280 and 16 <= args.height <= 960):
        fail(
            "--width must be 16..1280 and --height 16..960 (the offscreen buffer), "
            f"got {args.width} x {args.height}"
        )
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
