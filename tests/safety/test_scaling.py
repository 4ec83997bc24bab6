"""Speed scales of TTC and ISO: hand-computed cases, the edge cases of the TTC (touching,
parallel, receding, a hand that arrives on its own), and brute-force oracles over a grid of
scales with hypothesis."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.safety import ISOParams, directed_speeds, protective_distance, time_to_contact
from ttc_gym.safety.iso import SPEED_MODES
from ttc_gym.safety.scaling import iso_speed_scale, ttc_speed_scale

Z, X = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)
GRID = np.linspace(0.0, 1.0, 401)


def test_ttc_scale_by_hand():
    # gap 0.9 m, the robot at 0.5 m/s toward a still hand: TTC(k) = 0.9 / (0.5 k)
    assert ttc_speed_scale(Z, (0.5, 0, 0), X, Z, 0.05, 0.05, 0.5) == 1.0  # 3.6 s > 0.5 s
    k = ttc_speed_scale(Z, (0.5, 0, 0), X, Z, 0.05, 0.05, 3.0)  # 0.9 / (0.5 k) > 3: k < 0.6
    assert k == pytest.approx(0.6, abs=2e-6) and k < 0.6


@pytest.mark.parametrize(
    ("case", "v_r", "p_h", "v_h", "expected"),
    [
        ("touching", (0.5, 0, 0), (0.09, 0, 0), Z, 0.0),
        ("receding", (-0.5, 0, 0), X, Z, 1.0),
        ("parallel: both at the same velocity", (0.3, 0.2, 0), X, (0.3, 0.2, 0), 1.0),
        ("passing side by side", (0, 0.5, 0), X, Z, 1.0),
        ("the hand arrives within tt_stop on its own", (0.1, 0, 0), X, (-2.0, 0, 0), 0.0),
        ("a sensor's NaN", (0.5, 0, 0), X, (math.nan, 0, 0), 0.0),
        ("a sensor's inf", (0.5, 0, 0), (math.inf, 0, 0), Z, 0.0),
    ],
)
def test_ttc_scale_edge_cases(case, v_r, p_h, v_h, expected):
    assert ttc_speed_scale(Z, v_r, p_h, v_h, 0.05, 0.05, 0.5) == expected, case


def test_iso_scale_by_hand():
    # S(k) = (v_h + k v_r) T_b, T_b = 0.5 s; gap 0.9 m; v_r = 2 m/s toward: S(1) = 1.0 > 0.9
    assert iso_speed_scale(Z, (2.0, 0, 0), X, Z, 0.05, 0.05) == pytest.approx(0.9)
    # a hand coming at 1 m/s: S(0) = 0.5, (0.9 - 0.5) / 1.0
    assert iso_speed_scale(Z, (2.0, 0, 0), X, (-1.0, 0, 0), 0.05, 0.05) == pytest.approx(0.4)
    # Fuzzy ISO's alpha halves the speed part: S(1) = 0.5 < 0.9
    assert iso_speed_scale(Z, (2.0, 0, 0), X, Z, 0.05, 0.05, alpha=0.5) == 1.0
    # C = 0.2 m and a fixed v_s = 0.4 m/s over T_s = 0.5 s: S(k) = 0.2 + 0.2 + k 2 0.5
    p = ISOParams(reaction_time_s=0.5, stopping_time_s=0.5, stopping_speed_mps=0.4,
                  intrusion_m=0.2)  # fmt: skip
    assert iso_speed_scale(Z, (2.0, 0, 0), X, Z, 0.05, 0.05, p) == pytest.approx(0.5)
    # touching; a robot at rest already inside S; NaN
    assert iso_speed_scale(Z, (2.0, 0, 0), (0.1, 0, 0), Z, 0.05, 0.05) == 0.0
    assert iso_speed_scale(Z, (2.0, 0, 0), X, (-2.0, 0, 0), 0.05, 0.05) == 0.0
    # the robot moving away as fast as the hand comes: signed directed speeds give S(1) = 0
    # (full speed); clamped, moving away counts as standing still and S(k) = 1.0 > 0.9 for all k
    away, coming = (-2.0, 0, 0), (-2.0, 0, 0)
    assert iso_speed_scale(Z, away, X, coming, 0.05, 0.05) == 1.0
    clamped = ISOParams(speed_mode="directed_clamped")
    assert iso_speed_scale(Z, away, X, coming, 0.05, 0.05, clamped) == 0.0
    assert iso_speed_scale(Z, (2.0, 0, 0), X, (math.nan, 0, 0), 0.05, 0.05) == 0.0


def test_batches_equal_their_pairs():
    rng = np.random.default_rng(0)
    p_r, v_r = rng.uniform(-1, 1, (50, 3)), rng.uniform(-2, 2, (50, 3))
    p_h, v_h = rng.uniform(-1, 1, (50, 3)), rng.uniform(-2, 2, (50, 3))
    kt = ttc_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05, 2.0)
    ki = iso_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05)
    assert kt.shape == ki.shape == (50,)
    for i in range(50):
        assert kt[i] == ttc_speed_scale(p_r[i], v_r[i], p_h[i], v_h[i], 0.05, 0.05, 2.0)
        assert ki[i] == iso_speed_scale(p_r[i], v_r[i], p_h[i], v_h[i], 0.05, 0.05)
    assert ((kt > 0) & (kt < 1)).any() and ((ki > 0) & (ki < 1)).any()  # not all 0 or 1


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="ttstop_s"):
        ttc_speed_scale(Z, X, X, Z, 0.05, 0.05, 0.0)
    with pytest.raises(ValueError, match="tol"):
        ttc_speed_scale(Z, X, X, Z, 0.05, 0.05, 0.5, tol=0.5)
    with pytest.raises(ValueError, match="alpha"):
        iso_speed_scale(Z, X, X, Z, 0.05, 0.05, alpha=1.5)
    with pytest.raises(ValueError, match="params"):
        iso_speed_scale(Z, X, X, Z, 0.05, 0.05, params={"reaction_time_s": 1})
    with pytest.raises(ValueError, match="r_r"):
        ttc_speed_scale(Z, X, X, Z, -0.05, 0.05, 0.5)


coord = st.floats(-1.0, 1.0, allow_nan=False)
speed = st.floats(-1.5, 1.5, allow_nan=False)
vec = st.tuples(coord, coord, coord)
vel = st.tuples(speed, speed, speed)


@settings(max_examples=300, deadline=None)
@given(vec, vel, vec, vel, st.floats(0.1, 2.0))
def test_ttc_scale_against_a_grid_of_scales(p_r, v_r, p_h, v_h, ttstop):
    # the oracle: TTC at every scale of a grid, by the vectorised time_to_contact
    k = ttc_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05, ttstop, tol=1e-6)
    ks = np.append(GRID, k)
    ttc = time_to_contact(p_r, ks[:, None] * np.asarray(v_r), p_h, v_h, 0.05, 0.05)
    ok = ttc > ttstop
    if k > 0.0:
        assert ok[-1]  # the scale returned keeps TTC above tt_stop
    # no larger scale passes (beyond the bisection's resolution): the passing scales are [0, a)
    assert not ok[:-1][k + 2e-6 < GRID].any()
    if k == 0.0:
        assert not ok[:-1][GRID > 2e-6].any()


@settings(max_examples=300, deadline=None)
@given(vec, vel, vec, vel, st.sampled_from(SPEED_MODES), st.floats(0.0, 1.0),
       st.floats(0.0, 0.5), st.floats(0.3, 1.0))  # fmt: skip
def test_iso_scale_against_a_grid_of_scales(p_r, v_r, p_h, v_h, mode, t_r, t_s, alpha):
    params = ISOParams(reaction_time_s=t_r, stopping_time_s=t_s, speed_mode=mode)
    k = iso_speed_scale(p_r, v_r, p_h, v_h, 0.05, 0.05, params, alpha=alpha)
    gap = float(np.linalg.norm(np.subtract(p_h, p_r))) - 0.1

    # the oracle: S on a grid of scales from the library's directed speeds and Eq. 1.6
    ks = np.append(GRID, k)
    vh, vr = directed_speeds(p_r, ks[:, None] * np.asarray(v_r), p_h, v_h, mode)
    s = alpha * protective_distance(vh, vr, reaction_time_s=t_r, stopping_time_s=t_s)
    passes = (gap > 0) & (s <= gap + 1e-12)
    if k > 0.0:
        assert passes[-1]  # the scale returned keeps S within the separation
    assert not passes[:-1][k + 1e-9 < GRID].any()  # no larger scale passes
    if passes[:-1].any():  # and k is not below a scale the grid passes
        assert k >= GRID[passes[:-1]].max() - 1e-9
