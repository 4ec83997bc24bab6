"""Hoffman's fluency metrics against hand-computed timelines, and whole-person contacts."""

import math

import numpy as np
import pytest

from ttc_gym.envs.metrics import EpisodeMetrics, Fluency, StepTotals


def timeline(spans, dt=0.01):
    """Record spans of (seconds, robot_active, human_active, human_waiting)."""
    f = Fluency()
    for seconds, r, h, w in spans:
        for _ in range(round(seconds / dt)):
            f.record(r, h, w, dt)
    return f


def test_a_hand_computed_timeline():
    # 2 s both work, 1 s only the robot (the person waits for it), 3 s only the person,
    # 4 s nobody: 10 s in all
    f = timeline([(2, True, True, False), (1, True, False, True), (3, False, True, False),
                  (4, False, False, False)])  # fmt: skip
    info = f.as_info()
    assert info["concurrent_activity_frac"] == pytest.approx(0.2)
    assert info["robot_idle_frac"] == pytest.approx(0.7)  # 3 s + 4 s
    assert info["human_idle_frac"] == pytest.approx(0.5)  # 1 s + 4 s
    assert info["functional_delay_s"] == pytest.approx(4.0)
    assert info["human_wait_s"] == pytest.approx(1.0)
    # the fractions of a timeline add up: concurrent + robot-only + human-only + nobody = 1
    only_robot = 1 - info["robot_idle_frac"] - info["concurrent_activity_frac"]
    only_human = 1 - info["human_idle_frac"] - info["concurrent_activity_frac"]
    nobody = info["functional_delay_s"] / 10
    assert info["concurrent_activity_frac"] + only_robot + only_human + nobody == pytest.approx(1)


def test_an_empty_timeline_is_all_zeros():
    assert set(Fluency().as_info().values()) == {0.0}


class FakeTick:
    def __init__(self, hand_sep, arm_sep, stopped=False):
        self.separation_m, self.arm_separation_m, self.stopped = hand_sep, arm_sep, stopped
        self.event = "none"


def test_hand_and_arm_contacts_are_counted_apart_once_per_onset():
    m, step = EpisodeMetrics(), StepTotals()
    seq = [(0.1, 0.1, True), (0.1, -0.01, True), (0.1, -0.02, True), (0.1, 0.05, False),
           (-0.01, 0.2, False), (-0.01, -0.01, False), (0.2, 0.3, True)]  # fmt: skip
    for hand, arm, moving in seq:
        m.record(FakeTick(hand, arm), moving, 0.01, step)
    assert (m.arm_contacts_moving, m.arm_contacts_stopped) == (1, 1)
    assert (m.contacts_moving, m.contacts_stopped) == (0, 1)
    assert step.contacts_moving == 1  # the person's contacts while moving (cost)
    assert m.episode_min_separation_person_m == pytest.approx(-0.02)
    assert math.isinf(EpisodeMetrics().episode_min_separation_person_m)
    assert np.isclose(m.end_step(step), 1.0)


def test_a_contact_ends_only_once_the_gap_exceeds_the_release_distance():
    m, step = EpisodeMetrics(), StepTotals()
    # touching, the tremor 4 mm off and back (one contact), 2 cm off (ended), touching again
    for hand in (0.05, -0.001, 0.004, -0.002, 0.009, 0.0, 0.02, -0.001, 0.05):
        m.record(FakeTick(hand, 0.3), False, 0.01, step)
    assert m.contacts_stopped == 2
