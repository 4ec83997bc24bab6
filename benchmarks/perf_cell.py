"""Cost of the cell's 100 Hz control tick against its raw physics, side by side in one run.

    python -m ttc_gym.benchmarks.perf_cell [--ticks 250] [--repeat 7] [--sphere-set effector]
        [--substeps 2]

Prints the raw ``mj_step`` time of the compiled cell (all tokens in their feeders, asleep:
the timed segment starts :data:`SETTLE_TICKS` ticks after a reset, once the tokens have
settled, as they are for all but the first 0.2 s of an episode), the time of one full control
tick (human arm placement, sensing, shield and Algorithm 1, differential IK, and its physics
substeps), and the ratio of the tick to its substeps of raw physics. The arm moves along a
0.5 m segment and the human's hand moves, so that no work is skipped; the raw physics replays
the same commands, so both do the same physical work. Each timing is the best of ``--repeat``
interleaved rounds (the machine is shared and noisy). Goal: the tick costs at most 1.3 times
its raw substeps. With both sets, it also prints each shield's whole-body tick against its
effector tick (goal: at most 1.3 times), and the whole-body tick with the shield's own NumPy
decision instead of its compiled twin (:mod:`ttc_gym.sim.compiled_sets`); and the raw physics
of the same run with no tokens in the feeders (what the resting, sleeping tokens still cost),
and of the settling ticks after a reset, with and without them. For TTC on the first set it
also prints the tick with the cell's Python tick instead of its compiled one
(:mod:`ttc_gym.sim.compiled_tick`), and with the shield and Algorithm 1 in Python between its
two compiled physics halves instead of inside its one compiled call, and the physics kernels
alone: the same ticks' two halves replayed back to back with the hands and speeds the ticks
had (the same states, bit for bit), no shield and no Python between them, against the raw
physics (the floor of a tick, with today's controller) and against the tick. Every
configuration runs once in every round, in turn, so that the machine's slow spells fall on all
of them alike.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from ttc_gym.sim.cell import Cell, SimConfig
from ttc_gym.sim.scene import CellConfig
from ttc_gym.utils.cli import Parser

GOAL_RATIO = 1.3


def _settle(cell: Cell, record: bool = False) -> np.ndarray | None:
    """Reset, and tick :data:`SETTLE_TICKS` times with the arm and the hand at rest: the tokens
    the reset put in the feeders settle, awake, and fall asleep, as in the first 0.2 s of every
    episode; then start the segment. Optionally record each tick's commands."""
    cell.reset()
    rows = []
    for _ in range(SETTLE_TICKS):
        cell.tick(HAND, ZERO)
        if record:
            rows.append(_commands(cell))
    cell.move_to(GOAL)
    return np.array(rows) if record else None


def _run_ticks(
    cell: Cell, ticks: int, record: bool = False, published: list | None = None
) -> np.ndarray | None:
    """From the settled start (:func:`_settle`), tick with a moving hand; optionally record
    each tick's commands (ctrl and mocap poses) for the raw replay, and into ``published``
    each tick's hand and the speed Algorithm 1 published (for the kernels' replay)."""
    h, hand_v = HAND.copy(), HAND_VELOCITY
    rows = []
    for _ in range(ticks):
        h += hand_v * cell.sim_cfg.dt_s
        t = cell.tick(h, hand_v)
        if record:
            rows.append(_commands(cell))
        if published is not None:
            published.append((h.tolist(), t.speed_mps))
    return np.array(rows) if record else None


def _commands(cell: Cell) -> np.ndarray:
    d = cell.data
    return np.concatenate((d.ctrl, d.mocap_pos.ravel(), d.mocap_quat.ravel()))


SETTLE_TICKS = 30
"""Ticks at rest after a reset before the timed segment: the tokens are asleep after about 20
(MuJoCo's sleeping islands). An episode spends 0.2 s of its 30-180 in that transient, so the
segment is timed without it; :meth:`_Bench.settling` times the transient's raw physics."""
GOAL = (0.20, 0.30, 0.20)  # from home: a 0.5 m segment, about 2.7 s at 0.2 m/s
HAND = np.array([0.9, -0.1, 0.15])
HAND_VELOCITY = np.array([-0.05, 0.0, 0.0])
ZERO = np.zeros(3)


class _Bench:
    """One configuration, ready to time: its cell, and the raw physics replaying the very
    commands its ticks sent (recorded in an untimed pass; the cell is deterministic), from the
    same start: the same trajectory, contacts and solver work, nothing computed between steps.

    ``compiled=False`` makes the whole-body cell decide with the shield's own NumPy
    ``decide_sets_one`` instead of its compiled twin (:mod:`ttc_gym.sim.compiled_sets`);
    ``python_tick=True`` makes the cell take its Python tick instead of its compiled one
    (:mod:`ttc_gym.sim.compiled_tick`); ``halves=True`` its two compiled physics halves with
    the shield and Algorithm 1 in Python between them (``Cell.compiled_shield`` off) instead
    of its one compiled call."""

    def __init__(
        self, shield, sphere_set, ticks, substeps, compiled=True, tokens=None, python_tick=False,
        halves=False,
    ):  # fmt: skip
        cell = None if tokens is None else CellConfig(tokens_per_feeder=tokens)
        sim = SimConfig(sphere_set=sphere_set, substeps=substeps)
        self.cell = Cell(shield, cell=cell, sim=sim)
        self.ticks, self.substeps = ticks, substeps
        if not compiled:
            self.cell.sensing.compiled = False
        if python_tick:
            self.cell.compiled = False
        if halves:
            self.cell.compiled_shield = False
        m = self.cell.model
        self.reset = mujoco.MjData(m)
        self.cell.reset()
        mujoco.mj_copyData(self.reset, m, self.cell.data)
        settle = _settle(self.cell, record=True)
        self.published: list[tuple[list[float], float]] = []
        commands = _run_ticks(self.cell, ticks, record=True, published=self.published)
        self.end_qpos = self.cell.data.qpos.copy()
        self.ctrl, self.mocap_pos, self.mocap_quat = self._split(commands)
        self.settle = self._split(settle)
        _settle(self.cell)
        self.start = mujoco.MjData(m)
        mujoco.mj_copyData(self.start, m, self.cell.data)
        self.asleep = int(self.start.ntree_awake)  # the awake trees at the segment's start
        self.raw = mujoco.MjData(m)
        self.step_s = self.tick_s = self.settle_s = self.kernels_s = float("inf")

    def _split(self, commands: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        m, nu, n = self.cell.model, self.cell.model.nu, len(commands)
        return (
            commands[:, :nu],
            commands[:, nu : nu + 3 * m.nmocap].reshape(n, m.nmocap, 3),
            commands[:, nu + 3 * m.nmocap :].reshape(n, m.nmocap, 4),
        )

    def round(self) -> float:
        """Time the ticks once and the raw physics once; keep the best of each. Returns this
        round's seconds per tick."""
        m, raw = self.cell.model, self.raw
        _settle(self.cell)
        t0 = time.perf_counter()
        _run_ticks(self.cell, self.ticks)
        tick_s = (time.perf_counter() - t0) / self.ticks
        self.tick_s = min(self.tick_s, tick_s)
        mujoco.mj_copyData(raw, m, self.start)
        self.step_s = min(self.step_s, self._replay((self.ctrl, self.mocap_pos, self.mocap_quat)))
        return tick_s

    def settling(self) -> float:
        """Time the raw physics of the settling ticks once, from the reset; keep the best."""
        mujoco.mj_copyData(self.raw, self.cell.model, self.reset)
        self.settle_s = min(self.settle_s, self._replay(self.settle))
        return self.settle_s

    def kernels(self) -> float:
        """Time the cell's compiled kernels of the same ticks once, back to back (each tick's
        two physics halves as the cell binds them, :func:`~ttc_gym.sim.compiled_tick.begin`
        and :func:`~ttc_gym.sim.compiled_tick.finish`, with the hand and the speed the
        ticks had; no shield, no Python but this loop between them), from the settled start;
        keep the best. The same states as the ticks', bit for bit (checked: a replay that drifts
        raises). Seconds per tick."""
        cell = self.cell
        if not cell.compiled:
            raise ValueError("the kernels' replay needs the cell's compiled tick")
        _settle(cell)
        begin, finish, reach = cell._begin, cell._finish, cell._arm_reach
        t0 = time.perf_counter()
        for (hx, hy, hz), speed in self.published:
            finish(speed, begin(hx, hy, hz, True)[0], True, reach)
        seconds = (time.perf_counter() - t0) / len(self.published)
        if not np.array_equal(cell.data.qpos, self.end_qpos):
            raise RuntimeError("the kernels' replay left the ticks' trajectory")
        cell._sync.stale = True
        self.kernels_s = min(self.kernels_s, seconds)
        return seconds

    def _replay(self, commands: tuple[np.ndarray, np.ndarray, np.ndarray]) -> float:
        """The raw physics of these ticks' commands from ``raw``'s state: seconds per step."""
        m, raw = self.cell.model, self.raw
        ctrl, mocap_pos, mocap_quat = commands
        t0 = time.perf_counter()
        for k in range(len(ctrl)):
            raw.ctrl[:] = ctrl[k]
            raw.mocap_pos[:] = mocap_pos[k]
            raw.mocap_quat[:] = mocap_quat[k]
            mujoco.mj_step(m, raw, nstep=self.substeps)
        return (time.perf_counter() - t0) / (len(ctrl) * self.substeps)

    def result(self) -> dict[str, float]:
        return {
            "step_s": self.step_s,
            "tick_s": self.tick_s,
            "ratio": self.tick_s / (self.substeps * self.step_s),
            "substeps": self.substeps,
        }


SHIELDS = ("ttc", "iso", "fuzzy_iso")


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
    # every configuration runs once in every round, in turn: the machine's slow and fast
    # spells fall on all of them alike, and each ratio compares rounds run side by side
    configs = [(shield, sphere_set, True) for sphere_set in sets for shield in SHIELDS]
    if len(sets) == 2:
        configs += [(shield, "whole_body", False) for shield in SHIELDS]
    benches = {c: _Bench(c[0], c[1], args.ticks, sim.substeps, c[2]) for c in configs}
    # the same run with no tokens in the feeders: what the resting (sleeping) tokens still cost
    # the physics
    empty = _Bench("ttc", sets[0], args.ticks, sim.substeps, tokens=0)
    full_bench = benches[("ttc", sets[0], True)]
    # the same cell with its Python tick, and its compiled kernels alone (where it has them)
    python_bench = _Bench("ttc", sets[0], args.ticks, sim.substeps, python_tick=True)
    has_kernels = full_bench.cell.compiled
    # and with the shield in Python between its two compiled halves
    halves_bench = _Bench("ttc", sets[0], args.ticks, sim.substeps, halves=True)
    per_round = {shield: [] for shield in SHIELDS}
    for _ in range(args.repeat):
        ticks = {c: bench.round() for c, bench in benches.items()}
        empty.round()
        full_bench.settling()
        empty.settling()
        python_bench.round()
        if has_kernels:
            halves_bench.round()
            full_bench.kernels()
        if len(sets) == 2:
            for shield in SHIELDS:
                per_round[shield].append(
                    ticks[(shield, "whole_body", True)] / ticks[(shield, "effector", True)]
                )
    results = {}
    for (shield, sphere_set, compiled), bench in benches.items():
        r = bench.result()
        key = f"{shield}/{sphere_set}" + ("" if compiled else "/numpy")
        results[key] = r
        label = sphere_set if compiled else "whole/numpy"
        flag = "" if r["ratio"] <= GOAL_RATIO else f"  (goal <= {GOAL_RATIO})"
        print(
            f"{shield:<10} {label:<11} {r['step_s'] * 1e6:>10.1f} "
            f"{r['tick_s'] * 1e6:>9.1f} "
            f"{r['ratio']:>19.2f}x{flag}"
        )
    full, none = results[f"ttc/{sets[0]}"], empty.result()
    n_tokens = sum(model.body(i).name.startswith("token_") for i in range(model.nbody))
    results["tokens"] = {
        "step_s": full["step_s"], "empty_step_s": none["step_s"],
        "share": 1.0 - none["step_s"] / full["step_s"],
        "settle_step_s": full_bench.settle_s, "empty_settle_step_s": empty.settle_s,
        "awake_trees": full_bench.asleep,
    }  # fmt: skip
    print(
        f"raw mj_step with the {n_tokens} resting tokens asleep "
        f"{full['step_s'] * 1e6:.1f} us, with none {none['step_s'] * 1e6:.1f} us "
        f"(ttc, {sets[0]}): the sleeping tokens' share of the physics "
        f"{results['tokens']['share']:.0%}; while they settle after a reset (its first "
        f"{SETTLE_TICKS} ticks, untimed above) {full_bench.settle_s * 1e6:.1f} us, with none "
        f"{empty.settle_s * 1e6:.1f} us"
    )
    py = python_bench.result()
    results["python_tick"] = py
    if has_kernels:
        kernels = full_bench.kernels_s
        halves = results["halves"] = halves_bench.result()
        results["kernels"] = {
            "kernels_s": kernels, "vs_raw": kernels / (sim.substeps * full["step_s"]),
            "tick_vs_kernels": full["tick_s"] / kernels,
        }  # fmt: skip
        whole = full_bench.cell._whole is not None
        print(
            f"ttc, {sets[0]}: the tick {full['tick_s'] * 1e6:.1f} us "
            f"({'one compiled call' if whole else 'two compiled halves'}); with the shield "
            f"and Algorithm 1 in Python between its two compiled halves "
            f"{halves['tick_s'] * 1e6:.1f} us ({halves['tick_s'] / full['tick_s']:.2f}x the "
            f"tick); with the cell's Python tick (TTC_GYM_COMPILED_TICK=0) "
            f"{py['tick_s'] * 1e6:.1f} us ({py['tick_s'] / full['tick_s']:.2f}x); its physics "
            f"kernels alone, back to back (the physics, the TCP, the controller, the "
            f"separations; no shield, no Python between them) {kernels * 1e6:.1f} us, "
            f"{results['kernels']['vs_raw']:.2f}x the raw physics, and the tick "
            f"{results['kernels']['tick_vs_kernels']:.2f}x them"
        )
    else:
        print(f"the cell's compiled tick is not available here ({py['tick_s'] * 1e6:.1f} us)")
    if len(sets) == 2:  # the whole-body sets against the effector pair, tick for tick
        print(
            "whole-body tick / effector tick (goal <= 1.3): best against best; each round's, "
            "median [range]; with the shield's NumPy decision instead of its compiled twin:"
        )
        for shield in SHIELDS:
            whole, effector = results[f"{shield}/whole_body"], results[f"{shield}/effector"]
            whole["vs_effector"] = ratio = whole["tick_s"] / effector["tick_s"]
            rounds = sorted(per_round[shield])
            whole["vs_effector_rounds"] = rounds
            numpy = results[f"{shield}/whole_body/numpy"]
            numpy["vs_effector"] = numpy["tick_s"] / effector["tick_s"]
            print(
                f"  {shield:<10} {ratio:.2f}x   rounds {float(np.median(rounds)):.2f}x "
                f"[{rounds[0]:.2f}, {rounds[-1]:.2f}]   numpy decision {numpy['vs_effector']:.2f}x"
            )
    return results


if __name__ == "__main__":
    main()
