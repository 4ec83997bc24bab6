"""The taxonomy of Fig. 1.2: geometry, lookup, and which cases can end in contact."""

import numpy as np
import pytest

from ttc_gym.humans import SCENARIOS, scenario
from ttc_gym.safety import time_to_contact


def test_seven_cases_and_the_chapters_settings():
    assert list(SCENARIOS) == list("ABCDEFG")
    assert [k for k, s in SCENARIOS.items() if s.probable_contact] == ["A", "C", "E"]
    assert scenario("A").initial_distance_m == pytest.approx(0.9)
    assert scenario("c").initial_distance_m == pytest.approx(0.4)
    assert scenario("(e)").human_speed_range_mps == (0.3, 0.6)
    assert scenario("C").human_speed_range_mps == (0.0, 0.15)


@pytest.mark.parametrize("key", list("ABCDEFG"))
def test_contact_ahead_exactly_in_the_contact_cases(key):
    """Noise-free, every speed of the case's interval gives a finite TTC in A, C, E only."""
    sc = scenario(key)
    speeds = np.linspace(*sc.human_speed_range_mps, 25)
    if key == "C":
        speeds = speeds[1:]  # a standing human (speed 0) is still reached; keep the interval open
    p_r, v_r, p_h, v_h = sc.initial_state(speeds, robot_speed_mps=0.2)
    ttc = time_to_contact(p_r, v_r, p_h, v_h, 0.05, 0.05)
    assert np.isfinite(ttc).all() == sc.probable_contact
    assert np.isinf(ttc).all() == (not sc.probable_contact)


def test_unknown_case():
    with pytest.raises(ValueError, match="scenario must be one of A, B, C, D, E, F, G, got 'H'"):
        scenario("H")


def test_speeds_drawn_from_the_callers_generator():
    a = scenario("E").human_speeds(np.random.default_rng(4), 1000)
    b = scenario("E").human_speeds(np.random.default_rng(4), 1000)
    np.testing.assert_array_equal(a, b)
    assert a.min() >= 0.3 and a.max() <= 0.6 and abs(a.mean() - 0.45) < 0.01
