"""The random planner: only allowed actions, waits only when it must, reproducible."""

import numpy as np

from agents.scripted import RandomPlanner


def test_picks_only_allowed_fills_and_waits_when_none_is_allowed():
    p = RandomPlanner(0)
    mask = np.array([False, True, False, True, True])
    picks = {p.act(None, mask) for _ in range(200)}
    assert picks == {1, 3}
    assert p.act(None, np.array([False, False, False, False, True])) == 4


def test_same_seed_same_choices():
    mask = np.ones(13, dtype=bool)
    a, b = RandomPlanner(3), RandomPlanner(3)
    assert [a.act(None, mask) for _ in range(20)] == [b.act(None, mask) for _ in range(20)]
