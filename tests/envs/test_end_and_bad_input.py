"""TrayCollab-v0 at its edges: kwargs refused at ``gym.make`` rather than at the first step, no
step after the end, finite observations through a NaN reading, and ``render_mode="human"``
without a display raising instead of ending the interpreter."""

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import ttc_gym  # noqa: F401
from ttc_gym.humans import CoWorker


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"nominal_speed_mps": "0.2"}, r"nominal_speed_mps must be a finite number > 0, got '0.2'"),
        ({"stopping_time_s": "0.25"}, r"stopping_time_s must be a finite number > 0, got '0.25'"),
        ({"tray_rows": True}, r"tray_rows must be an integer >= 1, got True"),
        ({"tray_cols": 9}, r"tray_cols must be an integer from 1 to 8, got 9"),
        ({"sensor_latency_s": 1e9}, r"sensor_latency_s must be a whole number of 0.01 s .* 1.0 s"),
        ({"sensor_latency_s": 0.005}, r"sensor_latency_s must be a whole number .*got 0.005"),
        ({"max_episode_s": 1e-9}, r"max_episode_s must be a number of seconds in \[0.01, 86400"),
        ({"max_episode_s": float("inf")}, r"max_episode_s must be a finite number > 0"),
        ({"width": True}, "width and height must be integers"),
        ({"substeps": 0}, r"substeps must be an integer from 1 to 100 .*got 0"),
        ({"substeps": 2.0}, r"substeps must be an integer from 1 to 100 .*got 2.0"),
        ({"substeps": True}, r"substeps must be an integer .*got True"),
    ],
)
def test_kwargs_that_used_to_fail_later_are_refused_at_make(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("TrayCollab-v0", **kwargs)


def test_latency_of_whole_ticks_is_taken():
    env = gym.make("TrayCollab-v0", sensor_latency_s=0.05)
    assert env.unwrapped.latency_ticks == 5


def _wait_until_done(env):
    while True:
        obs, reward, terminated, truncated, info = env.step(env.unwrapped.wait_action)
        if terminated or truncated:
            return obs, reward, terminated, truncated, info


def test_a_step_after_the_end_is_an_error_not_a_second_bonus():
    env = gym.make("TrayCollab-v0", interaction="high", max_episode_s=2.0)
    env.reset(seed=0)
    *_, truncated, _ = _wait_until_done(env)
    assert truncated
    with pytest.raises(gym.error.ResetNeeded, match=r"truncated: call reset\(\) before step"):
        env.step(env.unwrapped.wait_action)
    env.reset(seed=0)  # and a reset starts over
    env.step(env.unwrapped.wait_action)


def test_terminated_pays_the_completion_bonus_once():
    env = gym.make("TrayCollab-v0", interaction="high", tray_rows=1, tray_cols=1, human="coworker")
    obs, _ = env.reset(seed=3)
    terminated = truncated = False
    while not (terminated or truncated):
        mask = env.unwrapped.action_masks()
        obs, reward, terminated, truncated, info = env.step(int(np.flatnonzero(mask)[0]))
    assert terminated and info["reward_terms"]["completion"] == 5.0
    with pytest.raises(gym.error.ResetNeeded, match="terminated"):
        env.step(0)


class BlindTracker(CoWorker):
    """The co-worker whose tracked velocity reads NaN from t = 1.5 s on."""

    def step(self, world):
        s = super().step(world)
        if world.time_s >= 1.5:
            s = s._replace(velocity=np.full(3, np.nan))
        return s


def test_a_nan_reading_at_the_time_limit_leaves_a_finite_observation_that_says_stopped():
    env = gym.make("TrayCollab-v0", human=BlindTracker(), max_episode_s=2.0)
    obs, _ = env.reset(seed=0)
    obs, _, _, truncated, info = _wait_until_done(env)
    u = env.unwrapped
    assert truncated and u.cell.monitor.stopped
    assert u._last_tick.decision.reason == "invalid_input"
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)
    names = u.obs_names
    assert obs[names.index("stopped")] == 1.0
    assert obs[names.index("criterion")] == 0.0 and obs[names.index("margin")] == -1.0


NO_DISPLAY = """
import gymnasium as gym, ttc_gym
from gymnasium.utils.env_checker import check_env
env = gym.make("TrayCollab-v0", render_mode="human")
try:
    check_env(env.unwrapped, skip_render_check=False)
except RuntimeError as exc:
    print("raised:", exc)
print("still running")
"""


def test_human_rendering_without_a_display_raises_and_the_interpreter_lives_on():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run(
        [sys.executable, "-c", NO_DISPLAY], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert "raised: render_mode='human' needs a display" in proc.stdout
    assert "rgb_array" in proc.stdout and "still running" in proc.stdout


def test_sleeping_islands_keep_the_task_and_the_checker_happy():
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make("TrayCollab-v0", sleep=True).unwrapped, skip_render_check=True)
    env = gym.make("TrayCollab-v0", sleep=True, interaction="high", tray_rows=2, tray_cols=2)
    obs, _ = env.reset(seed=5)
    terminated = truncated = False
    while not (terminated or truncated):
        mask = env.unwrapped.action_masks()
        obs, _, terminated, truncated, info = env.step(int(np.flatnonzero(mask)[0]))
    assert terminated and info["targets_filled_robot"] + info["targets_filled_human"] == 4
    assert info["targets_filled_robot"] >= 1 and info["contacts_moving"] == 0
    with pytest.raises(ValueError, match="sleep must be True or False, got 'on'"):
        gym.make("TrayCollab-v0", sleep="on")
    with pytest.raises(ValueError, match="joint_friction must be True or False, got 1"):
        gym.make("TrayCollab-v0", joint_friction=1)


@pytest.mark.parametrize("substeps", [1, 5])
def test_substeps_set_the_physics_timestep_and_keep_the_checker_happy(substeps):
    """The shield and the controller tick at 100 Hz whatever the timestep (10 ms / substeps)."""
    from gymnasium.utils.env_checker import check_env

    env = gym.make("TrayCollab-v0", substeps=substeps).unwrapped
    assert env.cell.sim_cfg.substeps == substeps
    assert env.model.opt.timestep == pytest.approx(0.01 / substeps)
    assert env.cell.sim_cfg.dt_s == pytest.approx(0.01)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.wait_action)  # whole 10 ms ticks of physics
    assert info["sim_time_s"] == pytest.approx(env.data.time)
    assert env.data.time == pytest.approx(round(env.data.time / 0.01) * 0.01)
