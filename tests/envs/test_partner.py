"""The ``partner_*`` elements: what the robot senses of its partner over the last seconds,
checked on hand-computed motions and in the env."""

import math

import gymnasium as gym
import numpy as np
import pytest

import ttc_gym  # noqa: F401
from ttc_gym.envs.partner import HOVER_M, PartnerHistory

DT = 0.01
COMPARTMENTS = np.array([[0.5, 0.0, 0.0], [0.5, 0.3, 0.0], [0.2, 0.0, 0.0]])


def run(history, positions, t0=0.0, stopped=()):
    """Feed one reading per tick; ``stopped`` the ticks at which the robot is stopped."""
    for i, p in enumerate(positions):
        history.update(np.asarray(p, dtype=float), i in stopped, t0 + (i + 1) * DT)


def straight(start, velocity, ticks):
    start, velocity = np.asarray(start, float), np.asarray(velocity, float)
    return [start + velocity * (i + 1) * DT for i in range(ticks)]


def test_a_hand_reaching_straight_for_a_compartment_closes_on_it_at_its_speed():
    h = PartnerHistory(COMPARTMENTS, DT)
    start = np.array([0.0, 0.0, HOVER_M])
    h.reset(start, 0.0)
    run(h, straight(start, (0.3, 0.0, 0.0), 150))  # 1.5 s at 0.3 m/s along +x, toward 0
    (speed, peak, still, pace, since_stop, tcp_closing), closing = h.features((1.0, 0.0, HOVER_M))
    assert speed == pytest.approx(0.3) and peak == pytest.approx(0.3)
    assert still == 0.0 and pace == 0.0 and since_stop == 1.0
    assert tcp_closing == pytest.approx(0.3)  # the TCP lies straight ahead too
    # compartment 0 is ahead (closing at the full 0.3 m/s), 2 is behind (receding at 0.3);
    # 1 is off to the side: the rate of change of the distance to (0.5, 0.3), by hand
    assert closing[0] == pytest.approx(0.3) and closing[2] == pytest.approx(-0.3)
    now, then = np.array([0.45, 0.0]), np.array([0.3, 0.0])
    expected = (np.hypot(*(then - (0.5, 0.3))) - np.hypot(*(now - (0.5, 0.3)))) / 0.5
    assert closing[1] == pytest.approx(expected)


def test_a_still_hand_counts_up_to_three_seconds_and_speeds_are_zero():
    h = PartnerHistory(COMPARTMENTS, DT)
    h.reset((0.3, 0.3, 0.1), 0.0)  # at rest since before the run: still for the whole history
    assert h.features((0.0, 0.0, 0.0))[0][2] == 1.0
    run(h, straight((0.3, 0.3, 0.1), (0.2, 0, 0), 30))  # a move, then 1.5 s still
    run(h, [(0.36, 0.3, 0.1)] * 150, t0=0.3)
    scalars, closing = h.features((0.0, 0.0, 0.0))
    assert scalars[0] == 0.0 and scalars[2] == pytest.approx(0.5)
    assert scalars[1] == pytest.approx(0.2)  # the move is within the last 3 s
    np.testing.assert_array_equal(closing, 0.0)
    run(h, [(0.36, 0.3, 0.1)] * 300, t0=1.8)
    scalars, _ = h.features((0.0, 0.0, 0.0))
    assert scalars[2] == 1.0 and scalars[1] == 0.0  # capped at 3 s; the move is forgotten


def test_pace_counts_the_fills_of_the_last_20_seconds_and_stops_are_timed():
    h = PartnerHistory(COMPARTMENTS, DT)
    h.reset((0.3, 0.3, 0.1), 0.0)
    for t in (1.0, 5.0, 9.0):
        h.filled(t)
    run(h, [(0.3, 0.3, 0.1)] * 1000, stopped=set(range(200, 250)))  # stopped at 2.01 s
    scalars, _ = h.features((0, 0, 0))  # now 10 s
    assert scalars[3] == pytest.approx(3 / 5) and scalars[4] == pytest.approx(7.99 / 10)
    run(h, [(0.3, 0.3, 0.1)] * 1200, t0=10.0)  # now 22 s: the fill at 1 s is out
    scalars, _ = h.features((0, 0, 0))
    assert scalars[3] == pytest.approx(2 / 5) and scalars[4] == 1.0


def test_a_reading_that_is_not_finite_keeps_the_last_finite_one():
    h = PartnerHistory(COMPARTMENTS, DT)
    h.reset((0.3, 0.3, 0.1), 0.0)
    run(h, [(0.3, 0.3, 0.1)] * 20 + [(math.nan, 0.3, 0.1)] * 40 + [(0.3, math.inf, 0.1)] * 20)
    scalars, closing = h.features((0, 0, 0))
    assert np.isfinite(scalars).all() and np.isfinite(closing).all()
    assert scalars[0] == 0.0


def test_the_env_observes_the_partner_as_a_history_fed_its_readings_would():
    env = gym.make("TrayCollab-v0", interaction="high", sensor_noise_std_m=0.005)
    u = env.unwrapped
    L = u.obs_layout
    shadow = PartnerHistory(u.compartments, u.dt_s)
    obs, _ = env.reset(seed=4)
    shadow.reset(u.tracker.reading[0], 0.0)
    fills = [0]

    def tick(e):
        shadow.update(e.tracker.reading[0], e.cell.monitor.stopped, float(e.data.time))
        filled = e.metrics.targets_filled_human
        if filled > fills[0]:
            shadow.filled(float(e.data.time) - e.dt_s)
            fills[0] = filled

    u.on_tick = tick
    moved = False
    for _ in range(8):
        obs, *_ = env.step(u.action_masks().nonzero()[0][0])
        scalars, closing = shadow.features(obs[L.tcp])
        block = obs[L.partner_speed : L.partner_tcp_closing + 1]
        np.testing.assert_allclose(block, scalars, atol=1e-6)
        np.testing.assert_allclose(obs[L.partner_closing], closing, atol=1e-6)
        moved |= obs[L.partner_peak_speed] > 0.2
    assert moved and env.observation_space.contains(obs)
