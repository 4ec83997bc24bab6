"""ISO/TS 15066: directed speeds in each reading, the linear form and Eq. 1.7/1.8, by hand."""

import numpy as np
import pytest

from ttc_gym.safety import (
    ISOParams,
    directed_speeds,
    protective_distance,
    separation_distance,
    simplified_protective_distance,
)
from ttc_gym.safety.iso import directed_speeds_pair

ROBOT = ((0, 0, 0), (0.2, 0, 0))  # at the origin, moving +x at 0.2 m/s (toward the human)
T_B = 0.5


@pytest.mark.parametrize(
    ("v_h", "mode", "expected_vh", "expected_vr"),
    [
        # human at x = 0.5 coming toward the robot at 0.3 m/s: every reading agrees
        ((-0.3, 0, 0), "directed", 0.3, 0.2),
        ((-0.3, 0, 0), "directed_clamped", 0.3, 0.2),
        ((-0.3, 0, 0), "magnitude", 0.3, 0.2),
        # human walking away at 0.3 m/s
        ((0.3, 0, 0), "directed", -0.3, 0.2),
        ((0.3, 0, 0), "directed_clamped", 0.0, 0.2),
        ((0.3, 0, 0), "magnitude", 0.3, 0.2),
        # human crossing sideways (+y): no directed component
        ((0, 0.3, 0), "directed", 0.0, 0.2),
        ((0, 0.3, 0), "magnitude", 0.3, 0.2),
        # oblique: (-0.3, 0.4) has 0.3 toward the robot and magnitude 0.5
        ((-0.3, 0.4, 0), "directed", 0.3, 0.2),
        ((-0.3, 0.4, 0), "magnitude", 0.5, 0.2),
    ],
)
def test_directed_speeds_by_hand(v_h, mode, expected_vh, expected_vr):
    vh, vr = directed_speeds(ROBOT[0], ROBOT[1], (0.5, 0, 0), v_h, mode)
    assert (float(vh), float(vr)) == pytest.approx((expected_vh, expected_vr))
    assert directed_speeds_pair(ROBOT[0], ROBOT[1], (0.5, 0, 0), v_h, mode) == pytest.approx(
        (expected_vh, expected_vr)
    )
    s = simplified_protective_distance(vh, vr, T_B)
    assert s == pytest.approx((expected_vh + expected_vr) * T_B)


def test_robot_moving_away_directed_negative():
    vh, vr = directed_speeds((0, 0, 0), (-0.2, 0, 0), (0.5, 0, 0), (0, 0, 0))
    assert float(vr) == pytest.approx(-0.2) and float(vh) == 0.0


def test_coincident_centres_give_zero_directed_speed():
    vh, vr = directed_speeds((0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 1, 0))
    assert float(vh) == 0.0 and float(vr) == 0.0


def test_full_linear_form_by_hand():
    # S = v_h (T_r + T_s) + v_r T_r + v_s T_s + C + Z_r + Z_s
    #   = 1.6 * 0.4 + 0.25 * 0.1 + 0.125 * 0.3 + 0.2 + 0.001 + 0.1 = 1.0035
    s = protective_distance(
        1.6,
        0.25,
        reaction_time_s=0.1,
        stopping_time_s=0.3,
        stopping_speed_mps=0.125,
        intrusion_m=0.2,
        robot_uncertainty_m=0.001,
        sensor_uncertainty_m=0.1,
    )
    assert s == pytest.approx(1.0035)
    # v_s defaults to v_r: the chapter's assumption, which makes it Eq. 1.7 for any T_r/T_s split
    for t_r in (0.0, 0.2, 0.5):
        s = protective_distance(0.3, 0.2, reaction_time_s=t_r, stopping_time_s=T_B - t_r)
        assert s == pytest.approx(simplified_protective_distance(0.3, 0.2, T_B))


def test_protective_distance_vectorised():
    s = protective_distance(
        np.array([0.0, 0.3, 0.6]), 0.2, reaction_time_s=0.5, stopping_time_s=0.0
    )
    np.testing.assert_allclose(s, [0.1, 0.25, 0.4])


def test_fuzzy_scaling_and_its_bounds():
    assert simplified_protective_distance(0.3, 0.2, T_B, alpha=0.5) == pytest.approx(0.125)
    for bad in (0.0, 1.5, np.nan):
        with pytest.raises(ValueError, match="alpha must lie in"):
            simplified_protective_distance(0.3, 0.2, T_B, alpha=bad)


def test_separation_surface_and_centre():
    assert separation_distance((0, 0, 0), (0.3, 0.4, 0), 0.05, 0.1) == pytest.approx(0.35)
    assert separation_distance((0, 0, 0), (0.3, 0.4, 0), 0.05, 0.1, surface=False) == pytest.approx(
        0.5
    )
    assert separation_distance((0, 0, 0), (0.1, 0, 0), 0.1, 0.1) == pytest.approx(-0.1)


@pytest.mark.parametrize(
    "field",
    [
        "reaction_time_s",
        "stopping_time_s",
        "stopping_speed_mps",
        "intrusion_m",
        "robot_uncertainty_m",
    ],
)
def test_negative_terms_rejected_with_name(field):
    with pytest.raises(ValueError, match=rf"{field} must be a finite number >= 0, got -0.1"):
        ISOParams(**{field: -0.1})


def test_unknown_speed_mode():
    with pytest.raises(ValueError, match=r"speed_mode must be one of 'directed'.*got 'signed'"):
        ISOParams(speed_mode="signed")
    with pytest.raises(ValueError, match="mode must be one of"):
        directed_speeds((0, 0, 0), (0, 0, 0), (1, 0, 0), (0, 0, 0), "fast")


def test_negative_time_in_function():
    with pytest.raises(ValueError, match="reaction_time_s must be a finite number >= 0, got -1"):
        protective_distance(0.3, 0.2, reaction_time_s=-1, stopping_time_s=0.0)
    with pytest.raises(ValueError, match="brake_time_s must be a finite number >= 0"):
        simplified_protective_distance(0.3, 0.2, -0.5)
