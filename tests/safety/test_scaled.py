"""The speed-scaling shields and the monitor's published speed: the scale by hand and against
the scaling functions, the stop below the floor, the fail-safe, whole-body sets, the resume
modes, and the stop-only shields unchanged (scale 1 while clear, 0 when stopped)."""

import math

import numpy as np
import pytest

from ttc_gym.safety import (
    BatchSafetyMonitor,
    MonitorEvent,
    SafetyMonitor,
    SphereSet,
    iso_speed_scale,
    make_shield,
    ttc_speed_scale,
)
from ttc_gym.safety.scaled import SCALED_SHIELD_NAMES

Z, X = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)
TOWARD = (0.5, 0.0, 0.0)  # the robot at nominal speed toward a hand 1 m away (gap 0.9 m)


@pytest.mark.parametrize("name", ["ttc", "iso", "fuzzy_iso", "none"])
def test_stop_only_shields_scale_1_while_clear_and_0_when_stopped(name):
    shield = make_shield(name)
    clear = shield.decide(Z, TOWARD, X, Z)
    assert not clear.stop and clear.speed_scale == 1.0
    if name != "none":
        touching = shield.decide(Z, TOWARD, (0.09, 0, 0), Z)
        assert touching.stop and touching.speed_scale == 0.0
        assert shield.decide(Z, TOWARD, (math.nan, 0, 0), Z).speed_scale == 0.0
    batch = shield.decide_batch(np.zeros((2, 3)), TOWARD, [X, (0.09, 0, 0)], Z)
    assert batch.scale.tolist() == ([1.0, 1.0] if name == "none" else [1.0, 0.0])
    assert batch.at(0).speed_scale == 1.0


def test_ttc_scaled_by_hand_and_against_ttc_speed_scale():
    shield = make_shield("ttc_scaled", ttstop_s=3.0, tol=1e-6)
    d = shield.decide(Z, TOWARD, X, Z)  # TTC(k) = 0.9 / (0.5 k) > 3 s: k < 0.6
    assert not d.stop and d.value == d.speed_scale == pytest.approx(0.6, abs=2e-6)
    assert d.threshold == 0.05 and d.margin == pytest.approx(d.value - 0.05)
    rng = np.random.default_rng(1)
    p_r, v_r = rng.uniform(-1, 1, (40, 3)), rng.uniform(-2, 2, (40, 3))
    p_h, v_h = rng.uniform(-1, 1, (40, 3)), rng.uniform(-2, 2, (40, 3))
    batch = shield.decide_batch(p_r, v_r, p_h, v_h)
    k = ttc_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05, 3.0, tol=1e-6)
    np.testing.assert_allclose(batch.value, k, atol=1e-12)
    np.testing.assert_array_equal(batch.stop, k <= 0.05)
    np.testing.assert_array_equal(batch.scale, np.where(k <= 0.05, 0.0, k))
    for i in range(40):  # the plain-Python pair path agrees with the vectorised one
        one = shield.decide(p_r[i], v_r[i], p_h[i], v_h[i])
        assert one.value == pytest.approx(k[i], abs=2e-6) and one.stop == batch.stop[i]


def test_a_hand_closing_from_behind_a_robot_that_moves_away_keeps_full_speed():
    """The robot moves away at 0.2 m/s, the hand follows at 1 m/s with its surface 0.45 m
    behind: at full speed the gap closes at 0.8 m/s, TTC = 0.5625 s > 0.5 s; standing still,
    TTC = 0.45 s <= 0.5 s. The largest passing scale is 1 (slowing down would bring the hand
    sooner). The pair path (SafetyMonitor's) once answered 0, a stop, where the batch path
    answered 1; Evaluation I's case E showed it."""
    shield = make_shield("ttc_scaled")
    p_h, v_h, v_r = (-0.55, 0.0, 0.0), (1.0, 0.0, 0.0), (0.2, 0.0, 0.0)
    one = shield.decide(Z, v_r, p_h, v_h)
    batch = shield.decide_batch(np.zeros((1, 3)), v_r, [p_h], v_h)
    assert one.speed_scale == 1.0 and not one.stop
    assert batch.scale.tolist() == [1.0]
    assert ttc_speed_scale(Z, v_r, p_h, v_h, 0.05, 0.05, 0.5) == 1.0
    monitor = SafetyMonitor(shield)
    assert monitor.step(Z, v_r, p_h, v_h).speed_mps == pytest.approx(0.2)


def test_iso_scaled_by_hand_and_against_iso_speed_scale():
    shield = make_shield("iso_scaled")
    d = shield.decide(Z, (2.0, 0, 0), X, Z)  # S(k) = 2 k 0.5 <= 0.9
    assert d.speed_scale == pytest.approx(0.9) and not d.stop
    rng = np.random.default_rng(2)
    p_r, v_r = rng.uniform(-1, 1, (40, 3)), rng.uniform(-2, 2, (40, 3))
    p_h, v_h = rng.uniform(-1, 1, (40, 3)), rng.uniform(-2, 2, (40, 3))
    batch = shield.decide_batch(p_r, v_r, p_h, v_h)
    np.testing.assert_allclose(batch.value, iso_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05))
    for i in range(40):
        assert shield.decide(p_r[i], v_r[i], p_h[i], v_h[i]).value == pytest.approx(batch.value[i])
    fuzzy = make_shield("fuzzy_iso_scaled")
    alpha = make_shield("fuzzy_iso").alpha(Z, (2.0, 0, 0), X, Z)
    assert fuzzy.decide(Z, (2.0, 0, 0), X, Z).value == pytest.approx(min(1.0, 0.9 / alpha))


@pytest.mark.parametrize("name", SCALED_SHIELD_NAMES)
def test_below_the_floor_and_on_bad_data_the_scaled_shields_stop(name):
    shield = make_shield(name, floor=0.3)
    slow = {"ttc_scaled": (Z, TOWARD, X, (-1.5, 0, 0))}.get(name, (Z, (2, 0, 0), X, (-1.5, 0, 0)))
    d = shield.decide(*slow)  # a hand coming fast: at most a small scale
    assert d.stop == (d.value <= 0.3) and (d.speed_scale == 0.0) == d.stop
    bad = shield.decide(Z, TOWARD, (math.nan, 0, 0), Z)
    assert bad.stop and bad.reason == "invalid_input" and bad.speed_scale == 0.0
    b = shield.decide_batch(Z, TOWARD, [(math.inf, 0, 0), X], Z)
    assert b.stop.tolist() == [True, False] and b.scale[0] == 0.0 and b.scale[1] > 0.3


def test_whole_body_sets_take_the_most_restrictive_pair():
    shield = make_shield("ttc_scaled", ttstop_s=3.0)
    # two robot spheres: one heading at the hand (scale 0.6 alone), one moving past it
    robot = SphereSet(np.array([[0.0, 0, 0], [1.0, 0.5, 0]]), np.array([TOWARD, (0, 0.5, 0)]), 0.05)
    hand = SphereSet(np.array([X]), np.zeros((1, 3)), 0.05)
    d = shield.decide_sets(robot, hand).at()
    assert d.speed_scale == pytest.approx(0.6, abs=1e-3) and d.robot_index == 0


def test_the_monitor_publishes_the_scaled_speed_and_latches_below_the_floor():
    mon = SafetyMonitor("ttc_scaled", nominal_speed_mps=0.2, ttstop_s=3.0)
    out = mon.step(Z, TOWARD, X, Z)
    assert out.speed_mps == pytest.approx(0.2 * out.decision.speed_scale) and not out.stopped
    assert 0.11 < out.speed_mps < 0.12  # 0.2 m/s x 0.6
    near = (0.15, 0, 0)  # the hand 5 cm off: every scale fails
    out = mon.step(Z, TOWARD, near, Z)
    assert out.stopped and out.event == MonitorEvent.STOP_ISSUED and out.speed_mps == 0.0
    out = mon.step(Z, TOWARD, X, Z)  # clear again, but Algorithm 1 waits for the command
    assert out.stopped and out.speed_mps == 0.0
    mon.request_resume()
    out = mon.step(Z, TOWARD, X, Z)
    assert out.event == MonitorEvent.RESUMED and out.speed_mps > 0.1


def test_automatic_resume_ends_the_stop_once_clear():
    for mon in (SafetyMonitor("iso", resume="automatic"),
                SafetyMonitor("iso_scaled", resume="automatic")):  # fmt: skip
        assert mon.step(Z, TOWARD, (0.105, 0, 0), Z).stopped  # gap 5 mm: k = 0.02
        out = mon.step(Z, TOWARD, X, Z)
        assert not out.stopped and out.event == MonitorEvent.RESUMED and out.speed_mps > 0
    batch = BatchSafetyMonitor("ttc_scaled", n=2, resume="automatic", ttstop_s=3.0)
    out = batch.step(np.zeros((2, 3)), TOWARD, [X, (0.15, 0, 0)], Z)
    assert out.stopped.tolist() == [False, True]
    np.testing.assert_allclose(out.speed_mps, [0.2 * out.decision.scale[0], 0.0])
    out = batch.step(np.zeros((2, 3)), TOWARD, [X, X], Z)
    assert out.resumed.tolist() == [False, True] and (out.speed_mps > 0.1).all()
    command = BatchSafetyMonitor("ttc", n=1)
    command.step(np.zeros((1, 3)), TOWARD, [(0.12, 0, 0)], Z)
    assert command.step(np.zeros((1, 3)), TOWARD, [X], Z).stopped.tolist() == [True]


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="floor must be a number in"):
        make_shield("ttc_scaled", floor=1.0)
    with pytest.raises(ValueError, match="floor"):
        make_shield("iso_scaled", floor=-0.1)
    with pytest.raises(ValueError, match="tol"):
        make_shield("ttc_scaled", tol=0.0)
    with pytest.raises(ValueError, match="resume must be one of 'command', 'automatic'"):
        SafetyMonitor("ttc", resume="sometimes")
    with pytest.raises(ValueError, match="'fuzzy_iso_scaled', got 'ttc_fast'"):
        make_shield("ttc_fast")
