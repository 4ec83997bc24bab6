"""Speed of ``TrayCollab-v0``, side by side in one run (the machine is shared and noisy).

    python -m ttc_gym.benchmarks.perf_env [--decisions 40] [--repeat 3] [--shield ttc]

Prints, all measured in this process:

- decisions (env steps) per second and simulated seconds per wall second of a random planner
  at medium interaction with the reactive co-worker (the default), with MuJoCo's sleeping
  islands (the default) and without them, and with the open-loop ``coworker:blind``;
- the human model's share of the tick with every tick in Python: the time spent in its
  ``step`` (goal <= 10 %, set for a 166 us tick), and that time per tick;
- the raw physics of the same episode: the very commands of the timed ticks (servo targets,
  mocap poses, weld switches, the human's token placements) replayed with bare ``mj_step``,
  and the ratio of the env's time to it (goal <= 1.3x, as for the cell's tick); and the same
  physics calls timed inside the env's ticks (a recorded round) against that bare replay: what
  the physics itself costs more inside the env, the interpreter's work between the calls
  leaving MuJoCo's data colder in the caches; and the cell's compiled tick's calls (the
  physics, the TCP, the shield and Algorithm 1, the controller, the separations) timed inside
  the env's ticks against the same bare replay; the env's tick as a user gets it (runs of
  ordinary ticks in one compiled call, :mod:`ttc_gym.envs.tick_loop`; the share of the ticks
  in them) and with every tick in Python around the cell's compiled tick (the same states);
- the same with ``substeps=5``, the 2 ms physics of the results recorded before the 5 ms and
  the 10 ms defaults, and the default's speed against it;
- the env with the cell's compiled tick (:mod:`ttc_gym.sim.compiled_tick`) against the same
  env on the cell's Python tick, in alternating pairs of rounds;
- the env's compiled runs of ordinary ticks against a compiled call a tick
  (``TrayCollabEnv.tick_loop``), in alternating pairs of rounds;
- Gymnasium's ``Pusher-v5`` measured alongside: its step against its ``frame_skip`` bare
  ``mj_step`` calls (Gymnasium's own MuJoCo overhead, for scale);
- the throughput of ``gym.make_vec(..., vectorization_mode="async")`` with 1, 2 and 4 envs,
  and the speed-up two envs can reach in lockstep given the spread of one env's step times;
- the throughput of 1 and 2 free-running envs, each collecting its share of a rollout with its
  own copy of a policy (training's default sampler, :mod:`ttc_gym.agents.sampler`; needs
  ``ttc-gym[rl]``), which the lockstep bound does not hold back (goal >= 1.8x).
"""

from __future__ import annotations

import time

import gymnasium as gym
import mujoco
import numpy as np
from ttc_gym.agents.scripted import RandomPlanner

import ttc_gym  # noqa: F401  (registers TrayCollab-v0)
from ttc_gym.envs.tray_collab import TrayCollabEnv
from ttc_gym.sim import cell as cell_module
from ttc_gym.sim import mjc
from ttc_gym.sim.tick import SimConfig
from ttc_gym.utils.cli import Parser

GOAL_RATIO = 1.3
OLD_SUBSTEPS = 5
"""The physics substeps of the results recorded before 2 (and then 1) became the default: 2 ms,
the physics of the day the speed goals were set."""


class _TimedHuman:
    """Wraps a human model's ``step`` to add up the wall time spent in it."""

    def __init__(self, model):
        self.model, self.seconds = model, 0.0

    def __getattr__(self, name):
        return getattr(self.model, name)

    def reset(self, *args, **kwargs):
        return self.model.reset(*args, **kwargs)

    def step(self, world):
        t0 = time.perf_counter()
        out = self.model.step(world)
        self.seconds += time.perf_counter() - t0
        return out


class _Timed:
    """Stands in for ``target`` (a module, or an object whose calls are to be timed): the calls
    named are the target's own, their wall time added up in ``seconds``; every other name is
    the target's.

    Two uses while a round is recorded: for the ``mujoco`` module in :mod:`ttc_gym.sim.cell`,
    timing the Python tick's physics calls (``mj_step1``, ``mj_step2``, ``mj_step``); and for
    a cell's compiled calls (``_whole``, the whole tick, or its two halves ``_begin`` and
    ``_finish``: the physics, the TCP, the controller, the separations), put in the cell's
    place by :func:`_timing_kernels`. What the
    same physics costs inside the env's ticks, against the same ticks replayed bare (the
    interpreter's work between the calls leaves MuJoCo's data colder in the caches than a bare
    loop does)."""

    def __init__(self, target, names: tuple[str, ...]):
        self.seconds = 0.0
        self._target = target
        for name in names:
            setattr(self, name, self._timer(getattr(target, name)))

    def _timer(self, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            self.seconds += time.perf_counter() - t0
            return out

        return timed

    def __getattr__(self, name):
        return getattr(self._target, name)


PHYSICS_CALLS = ("mj_step1", "mj_step2", "mj_step")
KERNEL_CALLS = ("_begin", "_finish", "_whole")


def _timing_kernels(cell) -> _Timed:
    """Time a compiled cell's compiled calls (its whole tick, where its shield's decision is
    compiled too, else its two physics halves) until they are bound again (``cell._link()``,
    or a change of the shield's parameters)."""
    cell._whole_tick(cell.monitor)  # bound now, for the shield as it is
    timer = _Timed(cell, KERNEL_CALLS)
    cell._begin, cell._finish = timer._begin, timer._finish
    if cell._whole is not None:
        cell._whole = timer._whole
    return timer


class _Recording(TrayCollabEnv):
    """The env, recording what each tick sent to the physics (for the raw replay)."""

    record = True

    def _tick(self, step):
        d = self.data
        before = self.next_human_token
        tick = super()._tick(step)
        if self.record:
            teleport = (d.qpos.copy(), d.qvel.copy()) if self.next_human_token != before else None
            self.tape.append(
                (
                    d.ctrl.copy(),
                    d.mocap_pos.copy(),
                    d.mocap_quat.copy(),
                    d.eq_active.copy(),
                    teleport,
                )
            )
        return tick

    def reset(self, *args, **kwargs):
        out = super().reset(*args, **kwargs)
        if self.record and self.tape:  # an episode ended: the replay starts the next one there
            d = self.data
            self.tape.append((None, None, None, None, (d.qpos.copy(), d.qvel.copy())))
        return out


def timed_decisions(env, planner, n: int, seed: int) -> tuple[float, float, int]:
    """(wall s, simulated s, decisions) for n decisions of ``planner`` from a reset with
    ``seed`` (the planner reset with it too), resetting at episode ends."""
    obs, _ = env.reset(seed=seed)
    planner.reset(seed)
    sim = 0.0
    t0 = time.perf_counter()
    for _ in range(n):
        obs, _, term, trunc, info = env.step(planner.act(obs, env.action_masks()))
        sim += info["sim_time_s"]
        if term or trunc:
            obs, _ = env.reset()
    return time.perf_counter() - t0, sim, n


def env_vs_raw(
    shield: str, decisions: int, repeat: int, sleep: bool = True, human: str = "coworker",
    substeps: int = SimConfig.substeps, seed: int | None = None,
) -> dict[str, float]:  # fmt: skip
    """The env's tick against its raw physics, best of ``repeat`` rounds of ``decisions``
    decisions: round r from seed r (different stretches of episode), or every round from
    ``seed`` (the same stretch each time, so that the best round filters the machine's noise
    only: for comparing two checkouts). The timed rounds take the cell's tick as it is built
    (its compiled tick where available). The round that records the commands for the bare
    replay times that tick's compiled calls inside the ticks (where compiled); a further round
    on the Python tick times its physics calls (the same states, bit for bit)."""
    kwargs = dict(shield=shield, interaction="medium", sleep=sleep, human=human, substeps=substeps)
    env = _Recording(**kwargs)  # every tick in Python (it records them)
    plain = TrayCollabEnv(**kwargs)  # as a user gets it: runs of ordinary ticks compiled
    cell = env.cell
    timed_path = cell.compiled
    timed = env.human_model = _TimedHuman(env.human_model)
    m = env.model
    best_env = best_raw = best_single = float("inf")
    looped = 0.0  # the share of the ticks in compiled runs
    sim_s = wall_s = human_frac = 0.0
    in_env = []  # per round: the physics timed inside the env's ticks / the same ticks bare
    kernels_in_env = []  # per round: the compiled tick's calls inside the ticks / bare physics
    for r in range(repeat):
        r = r if seed is None else seed
        # the env, recording; then the same ticks as bare physics from the same start
        env.tape = []
        env.reset(seed=r)
        start = mujoco.MjData(m)
        mujoco.mj_copyData(start, m, env.data)
        env.record = False
        timed.seconds = 0.0
        # timed, not recording: every tick in Python (the human model timed)
        wall_single, sim, _ = timed_decisions(env, RandomPlanner(r), decisions, r)
        in_human = timed.seconds
        before = plain._loop.ticks
        wall, sim_plain, _ = timed_decisions(plain, RandomPlanner(r), decisions, r)
        if sim_plain != sim:
            raise RuntimeError("the env with compiled runs of ticks left the Python path's states")
        env.record = True
        env.tape = []
        kernels = _timing_kernels(cell)
        try:  # the same episode, recorded, the physics halves timed (compiled where available)
            timed_decisions(env, RandomPlanner(r), decisions, r)
        finally:
            cell._link()
        env.record = False
        physics = cell_module.mujoco = _Timed(mujoco, PHYSICS_CALLS)
        # the compiled tick calls MuJoCo's C library itself, which no stand-in can time: this
        # round takes the Python tick (the same states, bit for bit)
        cell.compiled = False
        try:  # the same episode again, its physics calls timed
            timed_decisions(env, RandomPlanner(r), decisions, r)
        finally:
            cell_module.mujoco = mujoco
            cell.compiled = timed_path
        ticks = sum(entry[0] is not None for entry in env.tape)
        per_tick_env = wall / ticks
        best_single = min(best_single, wall_single / ticks)
        raw = mujoco.MjData(m)
        mujoco.mj_copyData(raw, m, start)
        t0 = time.perf_counter()
        for ctrl, mpos, mquat, eq, teleport in env.tape:
            if ctrl is None:  # the env's reset: its state, no step
                raw.qpos[:], raw.qvel[:] = teleport
                continue
            raw.ctrl[:] = ctrl
            raw.mocap_pos[:] = mpos
            raw.mocap_quat[:] = mquat
            raw.eq_active[:] = eq
            mujoco.mj_step(m, raw, nstep=substeps)
            if teleport is not None:
                raw.qpos[:], raw.qvel[:] = teleport
        per_tick_raw = (time.perf_counter() - t0) / ticks
        in_env.append(physics.seconds / ticks / per_tick_raw)
        kernels_in_env.append(kernels.seconds / ticks / per_tick_raw)
        if per_tick_env < best_env:
            best_env, sim_s, wall_s = per_tick_env, sim, wall
            human_frac, looped = in_human / wall_single, (plain._loop.ticks - before) / ticks
        best_raw = min(best_raw, per_tick_raw)
    env.close()
    plain.close()
    return {
        "single_tick_s": best_single,
        "single_ratio": best_single / best_raw,
        "looped_frac": looped,
        "decisions_per_s": decisions / wall_s,
        "sim_s_per_wall_s": sim_s / wall_s,
        "tick_s": best_env,
        "raw_tick_s": best_raw,
        "ratio": best_env / best_raw,
        "human_frac": human_frac,
        "physics_in_env_ratio": float(np.median(in_env)),
        "kernels_in_env_ratio": float(np.median(kernels_in_env)) if timed_path else None,
        "substeps": substeps,
        "sim_s": sim_s,
        "compiled": timed_path,
    }


def _alternating(env, switch, decisions: int, pairs: int, seed: int | None) -> dict:
    """``pairs`` pairs of rounds of ``decisions`` decisions on ``env`` with ``switch(env,
    True)`` and ``switch(env, False)`` alternating (which goes first alternates too), each
    round from the same seed (both sides give the same states, bit for bit, so both time the
    same stretch of episode): each pair's ratio of simulated seconds per wall second, True's
    over False's, and their median."""
    seed = 7 if seed is None else seed
    timed_decisions(env, RandomPlanner(seed), 2, seed)  # warm: every kernel loaded
    ratios = []
    for k in range(pairs):
        rate = {}
        for on in (True, False) if k % 2 else (False, True):
            switch(env, on)
            wall, sim, _ = timed_decisions(env, RandomPlanner(seed), decisions, seed)
            rate[on] = sim / wall
        ratios.append(rate[True] / rate[False])
    env.close()
    return {"ratios": ratios, "median": float(np.median(ratios))}


def compiled_against_python(
    shield: str, decisions: int, pairs: int, seed: int | None = None
) -> dict | None:
    """The env's simulated seconds per wall second with the cell's compiled tick
    (:mod:`ttc_gym.sim.compiled_tick`) against its Python tick, in alternating pairs of rounds
    on one env (:func:`_alternating`); None where the compiled tick is not available."""
    env = TrayCollabEnv(shield=shield, interaction="medium")
    if not env.cell.compiled:
        env.close()
        return None
    return _alternating(env, _set_compiled, decisions, pairs, seed)


def loop_against_single(
    shield: str, decisions: int, pairs: int, seed: int | None = None
) -> dict | None:
    """As :func:`compiled_against_python`, for the env's compiled runs of ordinary ticks
    (:mod:`ttc_gym.envs.tick_loop`) against a compiled call a tick (``tick_loop`` off); None
    where the compiled tick is not available."""
    env = TrayCollabEnv(shield=shield, interaction="medium")
    if not env.tick_loop:
        env.close()
        return None
    return _alternating(env, _set_loop, decisions, pairs, seed)


def _set_compiled(env, on: bool) -> None:
    env.cell.compiled = on


def _set_loop(env, on: bool) -> None:
    env.tick_loop = on


def pusher_overhead(steps: int, repeat: int) -> float:
    env = gym.make("Pusher-v5").unwrapped
    env.reset(seed=0)
    m, d, skip = env.model, env.data, env.frame_skip
    action = np.zeros(env.action_space.shape)
    best_step = best_raw = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        best_step = min(best_step, (time.perf_counter() - t0) / steps)
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d, nstep=skip)
        best_raw = min(best_raw, (time.perf_counter() - t0) / steps)
    env.close()
    return best_step / best_raw


def async_throughput(n_envs: int, steps: int) -> tuple[float, list[float]]:
    """Decisions per second of an async vector env (random allowed actions), and the wall time
    of each of its steps."""
    envs = gym.make_vec("TrayCollab-v0", num_envs=n_envs, vectorization_mode="async")
    _, info = envs.reset(seed=0)
    rng = np.random.default_rng(0)
    durations = []
    t0 = time.perf_counter()
    for _ in range(steps):
        masks = info["action_mask"]
        actions = np.array(
            [rng.choice(np.flatnonzero(mk[:-1])) if mk[:-1].any() else len(mk) - 1 for mk in masks]
        )
        t1 = time.perf_counter()
        _, _, _, _, info = envs.step(actions)
        durations.append(time.perf_counter() - t1)
    rate = steps * n_envs / (time.perf_counter() - t0)
    envs.close()
    return rate, durations


def free_running_throughput(n_envs: int, steps: int) -> tuple[float, list[float]]:
    """Decisions per second of ``n_envs`` envs, each in a process of its own collecting
    ``steps`` decisions with its own copy of an untrained MaskablePPO policy, as training's
    ``free`` sampler does (:mod:`ttc_gym.agents.sampler`): the envs wait for each other once,
    at the end, instead of at every decision. Also each env's own collection time, s (env 0
    makes the same decisions in every call: the same seed, the same policy)."""
    from functools import partial

    import torch
    from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
    from ttc_gym.agents.sampler import PolicyRollouts
    from ttc_gym.agents.train import make_env

    venv = make_vec_env(
        partial(make_env, {}),
        n_envs=n_envs,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        wrapper_class=PolicyRollouts,
    )
    torch.manual_seed(0)  # the same policy in every call: env 0 makes the same decisions
    policy = MaskableActorCriticPolicy(venv.observation_space, venv.action_space, lambda _: 3e-4)
    state = policy.state_dict()
    venv.reset()
    venv.env_method("collect", 1, 0.99, state, policy)  # the copies arrive; not timed
    t0 = time.perf_counter()
    parts = venv.env_method("collect", steps, 0.99, state)
    rate = steps * n_envs / (time.perf_counter() - t0)
    venv.close()
    return rate, [p["wall_s"] for p in parts]


def lockstep_bound(durations: list[float], n_envs: int) -> float:
    """The speed-up over one env that ``n_envs`` envs on as many cores can reach in lockstep
    (a vector env's step waits for its slowest env): n E[X] / E[max of n draws of X], for the
    step times X of one env, from their empirical distribution (its CDF to the n-th power)."""
    x = np.sort(np.asarray(durations, dtype=float))
    k = np.arange(1, len(x) + 1) / len(x)
    e_max = float(np.sum(x * (k**n_envs - (k - 1 / len(x)) ** n_envs)))
    return n_envs * float(x.mean()) / e_max


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.perf_env", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--decisions", type=int, default=40, help="decisions per timed round (default 40)"
    )
    parser.add_argument("--repeat", type=int, default=3, help="rounds, best kept (default 3)")
    parser.add_argument("--shield", choices=("ttc", "iso", "fuzzy_iso", "none"), default="ttc")
    parser.add_argument(
        "--async-steps",
        type=int,
        default=200,
        help="steps per async measurement (default 200: decisions vary in length, fewer "
        "steps leave the ratios to chance; 0: skip)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="every round from this seed, the same stretch of episode (default: round r from "
        "seed r); for comparing two checkouts side by side",
    )
    args = parser.parse_args(argv)
    if args.decisions < 1 or args.repeat < 1 or args.async_steps < 0:
        parser.error("--decisions and --repeat must be >= 1 and --async-steps >= 0")
    if args.seed is not None and args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    run = {"seed": args.seed}
    r = env_vs_raw(args.shield, args.decisions, args.repeat, **run)
    awake = env_vs_raw(args.shield, args.decisions, args.repeat, sleep=False, **run)
    blind = env_vs_raw(args.shield, args.decisions, args.repeat, human="coworker:blind", **run)
    fine = env_vs_raw(args.shield, args.decisions, args.repeat, substeps=OLD_SUBSTEPS, **run)
    pairs = compiled_against_python(args.shield, args.decisions, 2 * args.repeat + 1, args.seed)
    loops = loop_against_single(args.shield, args.decisions, 2 * args.repeat + 1, args.seed)
    pusher = pusher_overhead(2000, args.repeat)
    rows = (
        ("reactive co-worker (default)", r),
        ("reactive co-worker, sleep=False (every body simulated)", awake),
        ("coworker:blind", blind),
        (f"reactive co-worker, substeps={OLD_SUBSTEPS} (the 2 ms physics before)", fine),
    )
    for label, x in rows:
        print(f"TrayCollab-v0 ({args.shield}, medium, random planner, {label}):")
        print(
            f"  {x['decisions_per_s']:.1f} decisions/s, "
            f"{x['sim_s_per_wall_s']:.1f} simulated s per wall s"
        )
        print(
            f"  100 Hz tick {x['tick_s'] * 1e6:.0f} us, "
            f"its raw physics {x['raw_tick_s'] * 1e6:.0f} us: "
            f"{x['ratio']:.2f}x (goal <= {GOAL_RATIO}); the same physics timed inside the "
            f"env's ticks (the Python tick's calls): {x['physics_in_env_ratio']:.2f}x the bare "
            "replay (median of rounds)"
        )
        if x["kernels_in_env_ratio"] is not None:
            print(
                "  the compiled tick's calls (the physics, the TCP, the shield and Algorithm 1, "
                "the controller, the separations) timed inside the env's ticks: "
                f"{x['kernels_in_env_ratio']:.2f}x the bare physics replay (median of rounds; "
                "perf_cell replays them back to back)"
            )
        print(
            f"  {x['looped_frac'] * 100:.0f} % of the ticks in compiled runs of ordinary ticks "
            f"(ttc_gym.envs.tick_loop); every tick in Python around the cell's compiled tick: "
            f"{x['single_tick_s'] * 1e6:.0f} us, {x['single_ratio']:.2f}x the raw physics"
        )
        print(
            f"  the human model, with every tick in Python: {x['human_frac'] * 100:.1f} % of the "
            f"wall time (goal <= 10 %), {x['human_frac'] * x['single_tick_s'] * 1e6:.1f} us a tick"
        )
    print(
        f"sleep=True against sleep=False, same run: {awake['tick_s'] / r['tick_s']:.2f}x "
        f"faster ticks, {r['sim_s_per_wall_s'] / awake['sim_s_per_wall_s']:.2f}x the "
        "simulated seconds per wall second"
    )
    print(
        f"the default {r['substeps']} substeps against {OLD_SUBSTEPS}, same run: "
        f"{fine['tick_s'] / r['tick_s']:.2f}x faster ticks, "
        f"{r['sim_s_per_wall_s'] / fine['sim_s_per_wall_s']:.2f}x the simulated seconds per "
        "wall second"
    )
    if pairs:
        print(
            "the cell's compiled tick against its Python tick (TTC_GYM_COMPILED_TICK=0), "
            f"{len(pairs['ratios'])} alternating pairs of rounds on one env: "
            f"{pairs['median']:.2f}x the simulated seconds per wall second (median; pairs "
            f"{min(pairs['ratios']):.2f}-{max(pairs['ratios']):.2f}x)"
        )
        print(
            "runs of ordinary ticks in one compiled call against a call a tick "
            f"(TrayCollabEnv.tick_loop), {len(loops['ratios'])} alternating pairs of rounds on "
            f"one env: {loops['median']:.2f}x the simulated seconds per wall second (median; "
            f"pairs {min(loops['ratios']):.2f}-{max(loops['ratios']):.2f}x)"
        )
    else:
        print(f"the cell's compiled tick is not available here: {mjc.UNAVAILABLE_REASON}")
    print(f"Pusher-v5 step / its raw physics: {pusher:.2f}x")
    out = {
        **r, "pusher_ratio": pusher, "awake": awake, "blind": blind, "fine": fine,
        "compiled_vs_python": pairs, "loop_vs_single": loops,
    }  # fmt: skip
    if args.async_steps:
        (one, durations), (two, _) = (async_throughput(n, args.async_steps) for n in (1, 2))
        four, _ = async_throughput(4, args.async_steps)
        bound = lockstep_bound(durations, 2)
        print(
            f"async vector env on this machine's cores: 1 env {one:.1f} decisions/s, "
            f"2 envs {two:.1f} ({two / one:.2f}x), 4 envs {four:.1f} ({four / one:.2f}x)"
        )
        print(
            f"  lockstep bound for 2 envs from the 1-env step times: {bound:.2f}x (a step waits "
            "for the slower env's decision; decisions last from one tick to a whole move)"
        )
        out |= {"async_1": one, "async_2": two, "async_4": four, "lockstep_bound_2": bound}
        try:
            import sb3_contrib  # noqa: F401
        except ImportError:
            print("free-running rollouts: need ttc-gym[rl] (Stable-Baselines3), skipped")
        else:
            # alternating, args.repeat rounds: one round moves by +-15 % on a shared machine
            rounds = [
                (
                    free_running_throughput(1, args.async_steps),
                    free_running_throughput(2, args.async_steps),
                )
                for _ in range(args.repeat)
            ]
            f1 = max(one for (one, _), _ in rounds)
            f2 = max(two for _, (two, _) in rounds)
            print(
                f"free-running rollouts (each env's process runs its own copy of the policy, "
                f"as training's default sampler), best of {args.repeat}: 1 env {f1:.1f} "
                f"decisions/s, 2 envs {f2:.1f} ({f2 / f1:.2f}x; goal >= 1.8x); rounds: "
                + ", ".join(f"{two / one:.2f}x" for (one, _), (two, _) in rounds)
            )
            # what keeps 2 envs from 2x: the faster env's wait for the slower at the end, and
            # each env's own steps running slower beside another (the machine's shared parts)
            for (_, (w1,)), (_, w2) in rounds:
                print(
                    f"  env 0 took {w2[0]:.1f} s beside env 1 for the very decisions it took "
                    f"{w1:.1f} s for alone ({w2[0] / w1:.2f}x); env 1 {w2[1]:.1f} s: the faster "
                    f"waited {abs(w2[0] - w2[1]) / max(w2) * 100:.0f} % of the rollout"
                )
            out |= {"free_1": f1, "free_2": f2}
    return out


if __name__ == "__main__":
    main()
