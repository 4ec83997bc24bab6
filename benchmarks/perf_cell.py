"""Cost of the cell's 100 Hz control tick against its raw physics, side by side in one run.

    python -m ttc_gym.benchmarks.perf_cell [--ticks 250] [--repeat 7] [--sphere-set effector]
        [--substeps 2]

Prints the raw ``mj_step`` time of the compiled cell (all tokens in their feeders), the time of
one full control tick (human arm placement, sensing, shield and Algorithm 1, differential IK,
and its physics substeps), and the ratio of the tick to its substeps of raw physics. The arm
moves along a 0.5 m segment and the human's hand moves, so that no work is skipped; the raw
physics replays the same commands, so both do the same physical work. Each
timing is the best of ``--repeat`` interleaved rounds (the machine is shared and noisy).
Goal: the tick costs at most 1.3 times its raw substeps. With both sets, it also prints each
shield's whole-body tick against its effector tick (goal: at most 1.3 times).
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from ttc_gym.sim.cell import Cell, SimConfig
from ttc_gym.utils.cli import Parser

GOAL_RATIO = 1.3


def _run_ticks(cell: Cell, ticks: int, record: bool = False) -> np.ndarray | None:
    """Reset, start the segment, tick with a moving hand; optionally record each tick's
    commands (ctrl and mocap poses) for the raw replay."""
    cell.reset()
    cell.move_to(GOAL)
    h, hand_v = HAND.copy(), HAND_VELOCITY
    rows = []
    for _ in range(ticks):
        h += hand_v * cell.sim_cfg.dt_s
        cell.tick(h, hand_v)
        if record:
            d = cell.data
            rows.append(np.concatenate((d.ctrl, d.mocap_pos.ravel(), d.mocap_quat.ravel())))
    return np.array(rows) if record else None


GOAL = (0.20, 0.30, 0.20)  # from home: a 0.5 m segment, about 2.7 s at 0.2 m/s
HAND = np.array([0.9, -0.1, 0.15])
HAND_VELOCITY = np.array([-0.05, 0.0, 0.0])


def measure(
    shield: str, sphere_set: str, ticks: int, repeat: int, substeps: int = SimConfig.substeps
) -> dict[str, float]:
    """Seconds per raw ``mj_step``, per tick, and their ratio (tick / (substeps x step)).

    The raw physics replays the very commands the ticks sent (recorded in an untimed pass; the
    cell is deterministic), from the same start: the same trajectory, contacts and solver work,
    with nothing computed between the steps."""
    cell = Cell(shield, sim=SimConfig(sphere_set=sphere_set, substeps=substeps))
    m, nu = cell.model, cell.model.nu
    commands = _run_ticks(cell, ticks, record=True)
    ctrl = commands[:, :nu]
    mocap_pos = commands[:, nu : nu + 3 * m.nmocap].reshape(ticks, m.nmocap, 3)
    mocap_quat = commands[:, nu + 3 * m.nmocap :].reshape(ticks, m.nmocap, 4)
    cell.reset()
    cell.move_to(GOAL)
    start = mujoco.MjData(m)
    mujoco.mj_copyData(start, m, cell.data)
    raw = mujoco.MjData(m)
    best_step = best_tick = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        _run_ticks(cell, ticks)
        best_tick = min(best_tick, (time.perf_counter() - t0) / ticks)
        mujoco.mj_copyData(raw, m, start)
        t0 = time.perf_counter()
        for k in range(ticks):
            raw.ctrl[:] = ctrl[k]
            raw.mocap_pos[:] = mocap_pos[k]
            raw.mocap_quat[:] = mocap_quat[k]
            mujoco.mj_step(m, raw, nstep=substeps)
        best_step = min(best_step, (time.perf_counter() - t0) / (ticks * substeps))
    return {
        "step_s": best_step,
        "tick_s": best_tick,
        "ratio": best_tick / (substeps * best_step),
        "substeps": substeps,
    }


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=250, help="ticks per round (default 250)")
    parser.add_argument("--repeat", type=int, default=7, help="interleaved rounds (default 7)")
    parser.add_argument(
        "--sphere-set",
        choices=("effector", "whole_body"),
        default=None,
        help="one set only (default both)",
    )
    parser.add_argument(
        "--substeps",
        type=int,
        default=SimConfig.substeps,
        help=f"physics steps per tick (default {SimConfig.substeps})",
    )
    args = parser.parse_args(argv)
    if args.ticks < 1 or args.repeat < 1:
        parser.error(f"--ticks and --repeat must be >= 1, got {args.ticks} and {args.repeat}")
    try:
        sim = SimConfig(substeps=args.substeps)
    except ValueError as exc:
        parser.error(str(exc))
    sets = (args.sphere_set,) if args.sphere_set else ("effector", "whole_body")
    model = Cell("none", sim=sim).model
    print(
        f"cell: nq={model.nq} nv={model.nv} nbody={model.nbody} ngeom={model.ngeom}, "
        f"timestep {model.opt.timestep * 1e3:.0f} ms, {sim.substeps} substeps per 10 ms tick"
    )
    print(
        f"{'shield':<10} {'spheres':<11} {'mj_step us':>10} {'tick us':>9} "
        f"{'tick / raw substeps':>20}"
    )
    results = {}
    for sphere_set in sets:
        for shield in ("ttc", "iso", "fuzzy_iso"):
            r = measure(shield, sphere_set, args.ticks, args.repeat, sim.substeps)
            results[f"{shield}/{sphere_set}"] = r
            flag = "" if r["ratio"] <= GOAL_RATIO else f"  (goal <= {GOAL_RATIO})"
            print(
                f"{shield:<10} {sphere_set:<11} {r['step_s'] * 1e6:>10.1f} "
                f"{r['tick_s'] * 1e6:>9.1f} "
                f"{r['ratio']:>19.2f}x{flag}"
            )
    if len(sets) == 2:  # the whole-body sets against the effector pair, tick for tick
        print("whole-body tick / effector tick (goal <= 1.3):")
        for shield in ("ttc", "iso", "fuzzy_iso"):
            ratio = (
                results[f"{shield}/whole_body"]["tick_s"] / results[f"{shield}/effector"]["tick_s"]
            )
            results[f"{shield}/whole_body"]["vs_effector"] = ratio
            print(f"  {shield:<10} {ratio:.2f}x")
    return results


if __name__ == "__main__":
    main()
