"""The env's compiled runs of ordinary ticks (ttc_gym.envs.tick_loop): whole episodes to the bit
against every tick in Python, on every shield the cell's whole tick decides for and both
sphere sets; most ticks in runs; the configurations a run cannot take fall back to Python."""

import copy

import numpy as np
import pytest
from ttc_gym.agents.scripted import make_planner

from ttc_gym.envs import TrayCollabEnv
from ttc_gym.envs import tick_loop as tl
from ttc_gym.sim import compiled_tick

pytestmark = pytest.mark.skipif(
    not compiled_tick.enabled(), reason="the cell's compiled tick is off or not available"
)


def _episode(loop: bool, seed: int, planner: str = "nearest", steps: int | None = None, **kw):
    """Every step's observation, reward and info of an episode, the final physics state, and
    the share of its ticks in compiled runs."""
    env = TrayCollabEnv(**kw)
    env.tick_loop = loop
    pl = make_planner(planner, env=env, seed=seed)
    obs, info = env.reset(seed=seed)
    pl.reset(seed)
    out, done, n = [obs.tobytes()], False, 0
    while not done and (steps is None or n < steps):
        obs, r, term, trunc, info = env.step(pl.act(obs, env.action_masks()))
        out.append((obs.tobytes(), r, repr(sorted(info.items()))))
        done, n = term or trunc, n + 1
    ticks = round(env.data.time / env.dt_s)
    state = (env.data.qpos.tobytes(), env.data.qvel.tobytes(), env.data.time)
    return out, state, env._loop.ticks / ticks, env


CASES = [
    dict(shield="ttc", interaction="high"),
    dict(shield="iso", interaction="medium"),
    dict(shield="fuzzy_iso", interaction="high"),
    dict(shield="none", interaction="low"),
    dict(shield="ttc", interaction="high", sphere_set="whole_body"),
    dict(shield="fuzzy_iso", interaction="medium", sphere_set="whole_body"),
    dict(shield="iso", interaction="high", sleep=False),
    dict(shield="ttc", interaction="medium", substeps=5),
]


@pytest.mark.parametrize("kw", CASES, ids=lambda kw: "-".join(str(v) for v in kw.values()))
def test_whole_episodes_are_the_python_ticks_to_the_bit(kw):
    """Two whole episodes (stops, resumes, looks, reaches, the tray filled or the time up) give
    the same observations, rewards, infos and physics state with runs of ordinary ticks in
    one compiled call as with every tick in Python; most of their ticks are in runs."""
    for seed in (0, 3):
        steps, state, share, _ = _episode(True, seed, **kw)
        ref, ref_state, none, _ = _episode(False, seed, **kw)
        assert none == 0.0
        assert len(steps) == len(ref)
        for k, (a, b) in enumerate(zip(steps, ref, strict=True)):
            assert a == b, f"step {k} differs"
        assert state == ref_state
        assert share > 0.5, share


def test_a_human_aware_planner_and_the_fetch_decision_too():
    kw = dict(shield="ttc", interaction="high", fetch_action=True)
    a, state, share, _ = _episode(True, 1, "human_aware", **kw)
    b, ref_state, _, _ = _episode(False, 1, "human_aware", **kw)
    assert a == b and state == ref_state and share > 0.5


def test_a_deep_copy_mid_episode_goes_on_to_the_bit():
    _, _, _, env = _episode(True, 2, steps=3, shield="ttc", interaction="high")
    twin = copy.deepcopy(env)
    assert twin._loop.env is twin  # the copy's runs tick the copy
    twin.tick_loop, results = False, []
    for e in (env, twin):
        pl = make_planner("nearest", env=e)
        obs = e._obs()
        for _ in range(8):
            obs, r, term, trunc, info = e.step(pl.act(obs, e.action_masks()))
            if term or trunc:
                break
        results.append((obs.tobytes(), e.data.qpos.tobytes(), e.data.time, repr(info)))
    assert results[0] == results[1]


def _with_on_tick(env):
    env.on_tick = lambda e: None
    return env


class _Subclass(TrayCollabEnv):
    """Overrides the env's tick: runs would skip it, so it takes none."""

    def _tick(self, step):
        self.seen = getattr(self, "seen", 0) + 1
        return super()._tick(step)


@pytest.mark.parametrize(
    "make",
    [
        lambda: TrayCollabEnv(sensor_noise_std_m=0.005),
        lambda: TrayCollabEnv(sensor_latency_s=0.03),
        lambda: TrayCollabEnv(human="coworker:blind"),
        lambda: TrayCollabEnv(shield="ttc_scaled"),
        lambda: _with_on_tick(TrayCollabEnv()),
        _Subclass,
    ],
    ids=["noise", "latency", "open-loop human", "speed scaling", "on_tick", "subclass"],
)
def test_what_a_run_cannot_take_ticks_in_python(make):
    env = make()
    pl = make_planner("nearest", env=env)
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        obs, _, term, trunc, _ = env.step(pl.act(obs, env.action_masks()))
        if term or trunc:
            break
    assert env._loop.ticks == 0
    if isinstance(env, _Subclass):
        assert env.seen == round(env.data.time / env.dt_s)  # every tick through its override


def test_tick_loop_off_and_on_again():
    env = TrayCollabEnv()
    assert env.tick_loop
    env.tick_loop = False
    env.reset(seed=0)
    env.step(0)
    assert env._loop.ticks == 0 and not env.tick_loop
    env.tick_loop = True
    env.step(1)
    assert env._loop.ticks > 0


def _cw(mode, **values):
    cw, ci = np.zeros(tl._CW), np.zeros(tl._CI, dtype=np.int64)
    cw[tl._DT] = cw[tl._FDT] = 0.01
    cw[tl._LOOK] = cw[tl._STARTLE] = np.inf
    cw[tl._RAMP] = 0.1
    ci[tl._MODE] = mode
    for name, v in values.items():
        flag = name in ("_BLOCKED", "_LAPSE", "_WITHDRAW", "_SLOWED", "_NOISE_K", "_KIND")
        (ci if flag else cw)[getattr(tl, name)] = v
    return cw, ci


PTS = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0]])  # 0.5 m
CUM = np.array([0.0, 0.5])
NO_NOISE = np.zeros((0, 3))


def test_a_reach_tick_by_hand():
    """Half-way along a 0.5 m reach of 1 s at full speed: s = 0.5 * (10 t^3 - 15 t^4 + 6 t^5)
    at t = 0.5 + 0.01 is 0.2594 m along (3, 4, 0) / 5, the speed 0.5 * 30 t^2 (1 - t)^2."""
    cw, ci = _cw(tl.REACH, _TAU=0.5, _LEN=0.5, _DUR=1.0, _FACTOR=1.0, _GOAL=1.0)
    ok, hx, hy, hz, vx, vy, vz, active, waiting = tl.coworker_tick(cw, ci, PTS, CUM, NO_NOISE, 0)
    t = 0.5 + 1.0 * 0.01 / 1.0
    s = 0.5 * (10 * t**3 - 15 * t**4 + 6 * t**5)
    speed = 0.5 * 30 * t**2 * (1 - t) ** 2
    assert ok and active and not waiting
    assert (hx, hy, hz) == pytest.approx((0.6 * s, 0.8 * s, 0.0), abs=1e-15)
    assert (vx, vy, vz) == pytest.approx((0.6 * speed, 0.8 * speed, 0.0), abs=1e-15)
    assert cw[tl._TAU] == t and cw[tl._FACTOR] == 1.0


@pytest.mark.parametrize(
    "mode, values",
    [
        (tl.REACH, dict(_TAU=0.995, _LEN=0.5, _DUR=1.0, _FACTOR=1.0, _GOAL=1.0)),  # ends
        (tl.REACH, dict(_TAU=0.3, _LEN=0.5, _DUR=1.0, _FACTOR=0.06, _BLOCKED=1)),  # given up
        (tl.REACH, dict(_TAU=0.3, _LEN=0.5, _DUR=1.0, _FACTOR=1.0, _LOOK=0.0)),  # a look
        (tl.REACH, dict(_TAU=0.3, _LEN=0.5, _DUR=1.0, _FACTOR=1.0, _STARTLE=0.0)),  # a startle
        (tl.REACH, dict(_TAU=0.3, _LEN=0.5, _DUR=1.0, _STD=0.1, _NOISE_K=0)),  # new noise
        (tl.HOLD, dict(_HOLD_T=0.29, _HOLD_S=0.3)),  # the hold ends
        (tl.WAIT, dict(_WAITED=1.995, _KIND=tl.KIND_COMPARTMENT)),  # out of patience
        (tl.WAIT, dict(_WAITED=0.5, _LOOK=0.0)),  # a look: the reach tries to start again
        (0, dict()),  # a reach that has not started
    ],
    ids=[
        "reach ends",
        "given up",
        "look",
        "startle",
        "noise block",
        "hold ends",
        "patience",
        "wait look",
        "no path",
    ],
)
def test_a_tick_that_needs_python_changes_nothing(mode, values):
    cw, ci = _cw(mode, **values)
    before = (cw.copy(), ci.copy())
    assert not tl.coworker_tick(cw, ci, PTS, CUM, NO_NOISE, 0.0)[0]
    assert (cw == before[0]).all() and (ci == before[1]).all()


def test_a_hold_tick_with_noise_by_hand():
    """Holding at p with offset o: o += (n - 5 o) dt, the hand p + o, its velocity n."""
    cw, ci = _cw(tl.HOLD, _HOLD_T=0.1, _HOLD_S=0.3, _STD=0.1, _LEAK=5.0, _NOISE_K=1)
    cw[0:6] = (0.5, 0.2, 0.1, 0.01, -0.02, 0.0)
    noise = np.array([[9.0, 9.0, 9.0], [0.2, -0.1, 0.05]])
    ok, hx, hy, hz, vx, vy, vz, active, waiting = tl.coworker_tick(cw, ci, PTS, CUM, noise, 0)
    o = (
        0.01 + (0.2 - 5.0 * 0.01) * 0.01,
        -0.02 + (-0.1 - 5.0 * -0.02) * 0.01,
        0.0 + (0.05 - 5.0 * 0.0) * 0.01,
    )
    assert ok and not waiting and not active  # "choose": the person is not at work
    assert (hx, hy, hz) == (0.5 + o[0], 0.2 + o[1], 0.1 + o[2])
    assert (vx, vy, vz) == (0.2, -0.1, 0.05)
    assert ci[tl._NOISE_K] == 2 and cw[tl._HOLD_T] == 0.1 + 0.01


def test_a_wait_tick_by_hand():
    """Waiting for a free path (a reach with no path between two looks): the hand stays where
    it is, the person waits and is not at work, and the wait adds a tick; for the feeder (not
    a compartment) the wait goes on past the patience of PATIENCE_S."""
    from ttc_gym.humans.reactive import PATIENCE_S

    for waited, compartment in ((0.5, 1), (PATIENCE_S + 1.0, 0)):
        cw, ci = _cw(tl.WAIT, _WAITED=waited, _KIND=compartment)
        cw[0:6] = (0.5, 0.2, 0.1, 0.0, 0.0, 0.0)
        ok, hx, hy, hz, vx, vy, vz, active, waiting = tl.coworker_tick(
            cw, ci, PTS, CUM, NO_NOISE, 0.0
        )
        assert ok and waiting and not active
        assert (hx, hy, hz, vx, vy, vz) == (0.5, 0.2, 0.1, 0.0, 0.0, 0.0)
        assert cw[tl._WAITED] == waited + 0.01


def _play(env, seed: int) -> dict:
    """A whole ``nearest`` episode from ``seed``; its last info."""
    pl = make_planner("nearest", env=env, seed=seed)
    obs, _ = env.reset(seed=seed)
    pl.reset(seed)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(pl.act(obs, env.action_masks()))
        done = term or trunc
    return info


def test_the_persons_looks_and_waits_are_in_runs():
    """The person's looks are taken in runs (in the kernel where they change only numbers,
    else Python's before the run goes on), and the ticks of a wait for a free path are run:
    only a few of an episode's ticks remain Python's (the stops, a reach's start and end, a
    new block of noise)."""
    env = TrayCollabEnv(shield="ttc", interaction="high")
    looks_in_runs = 0
    run = env._loop.run

    def counting(*args):
        nonlocal looks_in_runs
        before = env.human_model.looks
        t = run(*args)
        if t is not None:
            looks_in_runs += env.human_model.looks - before
        return t

    env.plan.run_ticks = counting
    _play(env, seed=1)
    ticks = round(env.data.time / env.dt_s)
    assert looks_in_runs > 0.8 * env.human_model.looks
    assert env._loop.ticks / ticks > 0.85


def test_the_ticks_of_a_stop_are_in_runs():
    """While the robot is stopped the person goes on (its resume command held back while its
    work lies beside the robot, or its hand is too near): those ticks are run, Python taking
    only the ones with an event (the lamp seen, a look, the command given, the resume)."""
    env = TrayCollabEnv(shield="iso", interaction="high")
    in_python = 0
    tick = env._tick

    def counting(step):
        nonlocal in_python
        in_python += env.cell.monitor.stopped
        return tick(step)

    env._tick = counting
    info = _play(env, seed=2)
    stopped = round(info["time_stopped_s"] / env.dt_s)
    assert info["n_stops"] > 0 and stopped > 50
    assert in_python < 0.3 * stopped, (in_python, stopped)
