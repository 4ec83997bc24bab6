"""Scripted planners: only allowed actions (property test over masks and states), their rules."""

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ttc_gym.agents.scripted import (
    PLANNERS,
    HumanAwarePlanner,
    NearestPlanner,
    RandomPlanner,
    make_planner,
)

import ttc_gym  # noqa: F401


@pytest.fixture(scope="module")
def env():
    e = gym.make("TrayCollab-v0", interaction="high")
    e.reset(seed=0)
    return e


@settings(max_examples=150, deadline=None)
@given(
    mask=st.lists(st.booleans(), min_size=12, max_size=12),
    tcp=st.tuples(*[st.floats(-0.5, 1.0)] * 3),
    hand=st.tuples(*[st.floats(-0.5, 1.2)] * 3),
    holding=st.booleans(),
    human_target=st.integers(-1, 11),
    name=st.sampled_from(sorted(PLANNERS)),
)
def test_scripted_planners_never_pick_a_masked_action(
    env, mask, tcp, hand, holding, human_target, name
):
    full_mask = np.array([*mask, True])
    L = env.unwrapped.obs_layout
    obs = np.zeros(env.observation_space.shape, dtype=np.float32)
    obs[L.tcp], obs[L.holding], obs[L.hand] = tcp, float(holding), hand
    if human_target >= 0:
        obs[L.human_target.start + human_target] = 1.0
    planner = make_planner(name, env, seed=1)
    a = planner.act(obs, full_mask)
    assert 0 <= a <= 12 and full_mask[a]


def test_random_waits_only_when_nothing_is_allowed():
    p = RandomPlanner(0)
    mask = np.array([False, True, False, True, True])
    assert {p.act(None, mask) for _ in range(200)} == {1, 3}
    assert p.act(None, np.array([False, False, False, False, True])) == 4
    a, b = RandomPlanner(3), RandomPlanner(3)
    full = np.ones(13, dtype=bool)
    assert [a.act(None, full) for _ in range(20)] == [b.act(None, full) for _ in range(20)]


def test_nearest_takes_the_shortest_path_and_human_aware_keeps_away(env):
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    mask = np.ones(13, dtype=bool)
    nearest = NearestPlanner(env=env)
    k = nearest.act(obs, mask)
    lengths = nearest.path_lengths(obs)
    assert lengths[k] == lengths.min()
    # the hand over compartment k and the human heading for the next nearest one
    L = u.obs_layout
    obs = obs.copy()
    obs[L.hand] = u.compartments[k] + (0, 0, 0.07)
    second = int(np.argsort(lengths)[1])
    obs[L.human_target.start + second] = 1.0
    aware = HumanAwarePlanner(env=env)
    choice = aware.act(obs, mask)
    assert choice not in (k, second)
    assert np.linalg.norm(u.compartments[choice, :2] - obs[L.hand][:2]) > 0.15
    # everything allowed near the hand: wait
    only = np.zeros(13, dtype=bool)
    only[[k, 12]] = True
    assert aware.act(obs, only) == 12


def test_unknown_planner_and_missing_env_are_errors():
    with pytest.raises(ValueError, match="planner"):
        make_planner("greedy")
    with pytest.raises(ValueError, match="env"):
        NearestPlanner()
