"""The physics timestep: what fewer substeps per tick cost in fidelity and gain in speed, side by
side in one run.

    python -m ttc_gym.benchmarks.perf_timestep [--substeps 5,2,1] [--decisions 60] [--repeat 3]

The shield and the controller run at 100 Hz whatever the timestep; the physics runs
``substeps`` MuJoCo steps of 10 ms / ``substeps`` per tick (``SimConfig.substeps``, the env's
``substeps``). For each value this prints, all measured in this process:

- **tracking**: the TCP's largest lag behind its commanded path point and its largest distance
  from the straight line, on a 0.46 m segment at 0.2 m/s (the controller's test, mm);
- **the stop**: the ticks from the stop until the TCP stays below 5 mm/s (the arm's
  ``stopping_time_s`` of 0.3 s is 30 ticks), its largest speed after the stopping time (mm/s)
  and how far the held TCP creeps from then on (mm);
- **contacts**: the deepest penetration of any contact while a token is carried to a
  compartment, dropped and settles (mm), and where the token lands (its distance from the
  compartment's centre, mm); and how far the resting tokens move over 60 s (um);
- **speed**: ``TrayCollab-v0``'s simulated seconds per wall second (TTC, high interaction,
  nearest-first planner) and its tick, the best of ``--repeat`` interleaved rounds over the
  same seeded episode, and the speed against the first value's (``perf_env`` sets the tick
  against the raw physics of the same ticks).
"""

from __future__ import annotations

import mujoco
import numpy as np

from ttc_gym.sim.cell import Cell
from ttc_gym.sim.controller import ControllerConfig
from ttc_gym.sim.tick import MAX_SUBSTEPS, SimConfig
from ttc_gym.utils.cli import Parser

STOP_TICKS = 30
"""The arm's ``stopping_time_s`` in the stop's measurement, in 10 ms ticks."""
FAR = np.array([1.3, 0.6, 0.3])  # a hand far away: the shield stays clear
STILL = np.zeros(3)


def tracking(substeps: int) -> dict[str, float]:
    """The TCP on a straight segment at 0.2 m/s: largest lag and distance off the line, m."""
    cell = Cell("ttc", sim=SimConfig(substeps=substeps))
    cell.settle_at([0.40, -0.20, 0.20])
    start, goal = cell.tcp()[0], np.array([0.55, 0.20, 0.12])
    cell.move_to(goal)
    tcp, point = [], []
    for _ in range(1000):
        t = cell.tick(FAR, STILL)
        tcp.append(t.tcp_m)
        point.append(cell.controller.point())
        if cell.controller.arrived:
            break
    tcp, u = np.array(tcp), (goal - start) / np.linalg.norm(goal - start)
    off = np.linalg.norm((tcp - start) - ((tcp - start) @ u)[:, None] * u, axis=1)
    return {
        "lag_m": float(np.linalg.norm(tcp - np.array(point), axis=1).max()),
        "off_line_m": float(off.max()),
    }


def stop(substeps: int) -> dict[str, float]:
    """A hand 12 cm ahead of the cruising TCP: the ticks until the TCP stays below 5 mm/s, its
    largest speed after the stopping time, and how far it creeps from there on."""
    cell = Cell(
        "ttc",
        controller=ControllerConfig(stopping_time_s=STOP_TICKS / 100),
        sim=SimConfig(substeps=substeps),
    )
    cell.settle_at([0.40, -0.20, 0.20])
    cell.move_to([0.40, 0.30, 0.20])
    for _ in range(60):  # cruising
        cell.tick(FAR, STILL)
    ticks = []
    for _ in range(150):
        p, _ = cell.tcp()
        ticks.append(cell.tick(p + np.array([0.0, 0.12, 0.0]), STILL))
    speed = np.linalg.norm([t.tcp_velocity_mps for t in ticks], axis=1)
    moving = np.flatnonzero(speed >= 5e-3)
    after = STOP_TICKS + 1  # the tick after the stopping time
    held = np.array([t.tcp_m for t in ticks[after:]])
    return {
        "ticks_to_rest": float(moving[-1] + 1 if moving.size else 0),
        "speed_after_stopping_time_mps": float(speed[after:].max()),
        "creep_m": float(np.linalg.norm(held - held[0], axis=1).max()),
    }


def _deepest(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    return min([float(data.contact[i].dist) for i in range(data.ncon)] + [0.0])


def contacts(substeps: int, rest_s: float = 60.0) -> dict[str, float]:
    """A token carried to compartment 5 and dropped: the deepest penetration on the way and
    after, and where it lands; the feeders' tokens over ``rest_s``: how far they move."""
    cell = Cell("none", sim=SimConfig(substeps=substeps))
    m, d = cell.model, cell.data
    token = d.xpos[m.body("token_robot_0").id].copy()
    cell.settle_at(token + np.array([0.0, 0.0, 0.08]))
    cell.settle_at(token + np.array([0.0, 0.0, 0.004]))
    if not cell.grasp("token_robot_0"):
        raise RuntimeError(f"substeps={substeps}: the gripper did not take the token")
    deepest = 0.0
    target = cell.cell_cfg.compartment_centers()[5]
    for z in (0.12, 0.02):
        cell.move_to(target + np.array([0.0, 0.0, z]))
        for _ in range(1000):
            cell.tick(FAR, STILL)
            deepest = min(deepest, _deepest(m, d))
            if cell.controller.arrived and np.linalg.norm(cell.tcp()[1]) < 1e-3:
                break
    cell.release()
    for _ in range(100):
        cell.tick(FAR, STILL)
        deepest = min(deepest, _deepest(m, d))
    landed = cell.token_position("token_robot_0")
    # the feeders' tokens, untouched, with the arm at rest and the hand away
    still = Cell("none", sim=SimConfig(substeps=substeps))
    names = [n for n in (m.body(i).name for i in range(m.nbody)) if n.startswith("token_")]
    for _ in range(100):  # 1 s to settle into their contacts
        still.tick(FAR, STILL)
    before = np.array([still.token_position(n) for n in names])
    for _ in range(round(rest_s * 100)):
        still.tick(FAR, STILL)
    after = np.array([still.token_position(n) for n in names])
    return {
        "deepest_contact_m": -deepest,
        "landed_off_centre_m": float(np.linalg.norm(landed[:2] - target[:2])),
        "resting_drift_m": float(np.abs(after - before).max()),
    }


def speed(values: list[int], decisions: int, repeat: int) -> dict[int, dict[str, float]]:
    """The env for each substeps value, interleaved rounds over the same seeded episode."""
    import gymnasium as gym
    from ttc_gym.agents.scripted import make_planner
    from ttc_gym.benchmarks.perf_env import timed_decisions

    import ttc_gym  # noqa: F401  (registers TrayCollab-v0)

    envs = {
        k: gym.make("TrayCollab-v0", shield="ttc", interaction="high", substeps=k).unwrapped
        for k in values
    }
    best = {k: {"wall_s": np.inf, "sim_s": 1.0} for k in values}
    for _ in range(repeat):
        for k, env in envs.items():
            wall, sim_s, _ = timed_decisions(env, make_planner("nearest", env, 0), decisions, 0)
            if wall / sim_s < best[k]["wall_s"] / best[k]["sim_s"]:
                best[k] = {"wall_s": wall, "sim_s": sim_s}
    for k, env in envs.items():
        best[k]["tick_s"] = best[k]["wall_s"] * env.dt_s / best[k]["sim_s"]  # wall s per tick
        best[k]["sim_s_per_wall_s"] = best[k]["sim_s"] / best[k]["wall_s"]
        env.close()
    return best


def _values(text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if (
        not values
        or not all(1 <= v <= MAX_SUBSTEPS for v in values)
        or len(set(values)) < len(values)
    ):
        raise ValueError(
            f"--substeps takes distinct integers from 1 to {MAX_SUBSTEPS}, comma separated, "
            f"got {text!r}"
        )
    return values


def main(argv: list[str] | None = None) -> dict[int, dict[str, float]]:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.perf_timestep", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--substeps", default="5,2,1", help="values to compare, comma separated (default 5,2,1)"
    )
    parser.add_argument(
        "--decisions", type=int, default=60, help="env steps per timed round (default 60)"
    )
    parser.add_argument("--repeat", type=int, default=3, help="interleaved rounds (default 3)")
    parser.add_argument(
        "--rest-s", type=float, default=60.0, help="simulated s of resting tokens (default 60)"
    )
    args = parser.parse_args(argv)
    try:
        values = _values(args.substeps)
    except ValueError as exc:
        parser.error(str(exc))
    if args.decisions < 1 or args.repeat < 1 or not args.rest_s > 0:
        parser.error(
            "--decisions and --repeat must be >= 1 and --rest-s > 0, got "
            f"{args.decisions}, {args.repeat} and {args.rest_s}"
        )
    out = {k: {**tracking(k), **stop(k), **contacts(k, args.rest_s)} for k in values}
    for k, r in speed(values, args.decisions, args.repeat).items():
        out[k].update(r)
    first = out[values[0]]["sim_s_per_wall_s"]
    print(
        f"{'substeps':>8} {'dt ms':>6} | {'lag mm':>6} {'off mm':>6} | {'to rest':>7} "
        f"{'then mm/s':>9} {'creep mm':>8} | {'contact mm':>10} {'landed mm':>9} "
        f"{'drift um':>8} | {'sim s/wall s':>12} {'tick us':>7} {'speed':>6}"
    )
    for k in values:
        r = out[k]
        r["speed_vs_first"] = r["sim_s_per_wall_s"] / first
        print(
            f"{k:>8} {10.0 / k:>6.1f} | {r['lag_m'] * 1e3:>6.2f} {r['off_line_m'] * 1e3:>6.2f} | "
            f"{r['ticks_to_rest']:>7.0f} {r['speed_after_stopping_time_mps'] * 1e3:>9.2f} "
            f"{r['creep_m'] * 1e3:>8.2f} | {r['deepest_contact_m'] * 1e3:>10.2f} "
            f"{r['landed_off_centre_m'] * 1e3:>9.1f} {r['resting_drift_m'] * 1e6:>8.2f} | "
            f"{r['sim_s_per_wall_s']:>12.1f} {r['tick_s'] * 1e6:>7.0f} "
            f"{r['speed_vs_first']:>5.2f}x"
        )
    print(
        f"(to rest: ticks from the stop until the TCP stays below 5 mm/s, {STOP_TICKS} = the "
        "stopping time; then: its largest speed after it; contact: the deepest penetration "
        "while placing a token)"
    )
    return out


if __name__ == "__main__":
    main()
