"""time_to_contact: hand-computed cases, a brute-force oracle, invariances and bad input."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ttc_gym.safety import time_to_contact, time_to_contact_pair

R = 0.05  # the chapter's radius for both spheres; contact at centre distance 0.1


@pytest.mark.parametrize(
    ("p_r", "v_r", "p_h", "v_h", "expected"),
    [
        # head-on: gap 0.9 - 0.1 = 0.8 m closed at 0.2 + 0.4 m/s
        ((0, 0, 0), (0.2, 0, 0), (0.9, 0, 0), (-0.4, 0, 0), 0.8 / 0.6),
        # robot following a slower human: gap 0.3 m closed at 0.2 - 0.1 m/s
        ((0, 0, 0), (0.2, 0, 0), (0.4, 0, 0), (0.1, 0, 0), 3.0),
        # human following a faster robot... from behind: human 0.5 m/s, robot 0.2 m/s ahead
        ((0.4, 0, 0), (0.2, 0, 0), (0, 0, 0), (0.5, 0, 0), 1.0),
        # oblique hit: human passes 0.06 m off the robot's centre; contact when |dx| = 0.08
        ((0, 0, 0), (0, 0, 0), (1.0, 0.06, 0), (-1.0, 0, 0), 0.92),
        # tangential miss: closest approach 0.2 m > 0.1 m
        ((0, 0, 0), (0, 0, 0), (1.0, 0.2, 0), (-1.0, 0, 0), math.inf),
        # parallel motion at equal velocity: no relative motion
        ((0, 0, 0), (0.3, 0.1, 0), (0.5, 0, 0), (0.3, 0.1, 0), math.inf),
        # zero relative velocity, both still
        ((0, 0, 0), (0, 0, 0), (0.5, 0, 0), (0, 0, 0), math.inf),
        # moving apart
        ((0, 0, 0), (-0.2, 0, 0), (0.5, 0, 0), (0.3, 0, 0), math.inf),
        # already overlapping, and moving apart: 0, not the time they separate
        ((0, 0, 0), (-0.2, 0, 0), (0.05, 0, 0), (0.3, 0, 0), 0.0),
        # exactly touching
        ((0, 0, 0), (0, 0, 0), (0.1, 0, 0), (0, 0, 0), 0.0),
        # concentric
        ((0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 0, 0), 0.0),
        # the same head-on case in 3D along a diagonal
        (
            (0, 0, 0),
            (0.2, 0.2, 0.2),
            (0.3, 0.3, 0.3),
            (0, 0, 0),
            (0.3 * 3**0.5 - 0.1) / (0.2 * 3**0.5),
        ),
    ],
)
def test_hand_computed_cases(p_r, v_r, p_h, v_h, expected):
    got = time_to_contact(p_r, v_r, p_h, v_h, R, R)
    assert isinstance(got, float)
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert time_to_contact_pair(p_r, v_r, p_h, v_h, 2 * R) == pytest.approx(
        expected, rel=1e-12, abs=1e-12
    )


def test_unequal_radii():
    # gap = 1.0 - (0.1 + 0.3) closed at 1 m/s
    assert time_to_contact((0, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0, 0), 0.1, 0.3) == pytest.approx(
        0.6
    )


def test_batch_shapes_and_radius_broadcast():
    p_r = np.zeros((4, 1, 3))
    p_h = np.array([[1.0, 0, 0], [2.0, 0, 0]])  # (2, 3)
    ttc = time_to_contact(p_r, (1, 0, 0), p_h, (0, 0, 0), R, R)
    assert ttc.shape == (4, 2)
    np.testing.assert_allclose(ttc, [[0.9, 1.9]] * 4)
    # one pair, one radius per batch entry
    ttc = time_to_contact((0, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0, 0), R, [0.05, 0.15, 0.95])
    np.testing.assert_allclose(ttc, [0.9, 0.8, 0.0])


def test_large_batch_matches_pair_function():
    rng = np.random.default_rng(7)
    n = 2000
    args = [rng.normal(scale=s, size=(n, 3)) for s in (0.5, 0.5, 0.5, 0.5)]
    ttc = time_to_contact(*args, R, R)
    ref = [time_to_contact_pair(*(a[i] for a in args), 2 * R) for i in range(n)]
    np.testing.assert_allclose(ttc, ref, rtol=1e-12, atol=1e-15)
    assert np.isfinite(ttc).any() and np.isinf(ttc).any() and (ttc == 0).any()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", range(4))
def test_non_finite_input_gives_nan(bad, where):
    args = [np.array(x, dtype=float) for x in ((0, 0, 0), (0.2, 0, 0), (0.5, 0, 0), (0, 0, 0))]
    args[where][1] = bad
    assert math.isnan(time_to_contact(*args, R, R))
    assert math.isnan(time_to_contact_pair(*(a.tolist() for a in args), 2 * R))
    finite = [(0, 0, 0), (0.2, 0, 0), (0.5, 0, 0), (0, 0, 0)]
    batch = [np.stack([a, np.array(f, dtype=float)]) for a, f in zip(args, finite, strict=True)]
    out = time_to_contact(*batch, R, R)
    assert math.isnan(out[0]) and not math.isnan(out[1])


@pytest.mark.parametrize(
    ("name", "value"), [("r_r", 0.0), ("r_r", -0.1), ("r_h", np.nan), ("r_h", np.inf)]
)
def test_bad_radius(name, value):
    kwargs = {"r_r": R, "r_h": R, name: value}
    with pytest.raises(ValueError, match=rf"{name} must be finite and > 0 everywhere, got"):
        time_to_contact((0, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0, 0), **kwargs)


def test_wrong_trailing_axis_names_parameter():
    with pytest.raises(ValueError, match=r"v_h must have a trailing axis of length 3.*\(2,\)"):
        time_to_contact((0, 0, 0), (1, 0, 0), (1, 0, 0), (0, 0), R, R)
    with pytest.raises(ValueError, match="p_r must have a trailing axis"):
        time_to_contact(0.0, (1, 0, 0), (1, 0, 0), (0, 0, 0), R, R)


def test_mismatched_batch_shapes():
    with pytest.raises(ValueError, match=r"do not broadcast.*p_r\(4, 3\).*p_h\(5, 3\)"):
        time_to_contact(np.zeros((4, 3)), (1, 0, 0), np.ones((5, 3)), (0, 0, 0), R, R)
    with pytest.raises(ValueError, match="radii of shape"):
        time_to_contact(np.zeros((4, 3)), (1, 0, 0), (1, 0, 0), (0, 0, 0), R, np.full(5, R))


# ---- property tests against a brute-force oracle -------------------------------------------

HORIZON_S = 10.0
DT = 1e-3


def oracle(p_r, v_r, p_h, v_h, radius_sum):
    """March time in steps of DT up to HORIZON_S, then bisect the first step that is in contact.

    Returns (first contact time or inf, the smallest sampled centre distance)."""
    t = np.arange(0.0, HORIZON_S + DT, DT)
    p = np.asarray(p_r) - np.asarray(p_h)
    v = np.asarray(v_r) - np.asarray(v_h)
    dist = np.linalg.norm(p[None, :] + t[:, None] * v[None, :], axis=1)
    inside = np.flatnonzero(dist <= radius_sum)
    if inside.size == 0:
        return math.inf, dist.min()
    k = inside[0]
    if k == 0:
        return 0.0, dist.min()
    lo, hi = t[k - 1], t[k]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.linalg.norm(p + mid * v) <= radius_sum:
            hi = mid
        else:
            lo = mid
    return hi, dist.min()


coord = st.floats(-1.5, 1.5, allow_nan=False)
speed = st.floats(-1.0, 1.0, allow_nan=False)
vec = st.tuples(coord, coord, coord)
vel = st.tuples(speed, speed, speed)
radius = st.floats(0.01, 0.2)


@settings(max_examples=300, deadline=None)
@given(vec, vel, vec, vel, radius, radius)
def test_agrees_with_brute_force_oracle(p_r, v_r, p_h, v_h, r_r, r_h):
    expected, closest = oracle(p_r, v_r, p_h, v_h, r_r + r_h)
    # The marching oracle cannot resolve grazing contacts shorter than its step: keep cases whose
    # closest sampled approach is clearly inside or clearly outside the contact distance.
    assume(abs(closest - (r_r + r_h)) > 1e-3)
    got = time_to_contact(p_r, v_r, p_h, v_h, r_r, r_h)
    if math.isinf(expected):
        assert got > HORIZON_S - DT  # no contact within the horizon (maybe one beyond it)
    else:
        assert got == pytest.approx(expected, abs=1e-6)


LONG_S = 1e3  # beyond this a TTC means "no contact in practice"; rounding may turn it into inf


@settings(max_examples=300, deadline=None)
@given(vec, vel, vec, vel, radius, radius, vec, vel)
def test_invariances(p_r, v_r, p_h, v_h, r_r, r_h, shift, drift):
    gap = float(np.sum(np.subtract(p_r, p_h) ** 2)) - (r_r + r_h) ** 2
    assume(abs(gap) > 1e-9)  # exactly touching: rounding decides the side, either answer is right
    base = time_to_contact(p_r, v_r, p_h, v_h, r_r, r_h)
    swapped = time_to_contact(p_h, v_h, p_r, v_r, r_h, r_r)
    moved = time_to_contact(np.add(p_r, shift), v_r, np.add(p_h, shift), v_h, r_r, r_h)
    boosted = time_to_contact(p_r, np.add(v_r, drift), p_h, np.add(v_h, drift), r_r, r_h)
    assert swapped == base  # swapping is exact: the same numbers up to sign
    for other in (moved, boosted):
        if base >= LONG_S:
            assert other >= LONG_S * (1 - 1e-6)
        else:
            assert other == pytest.approx(base, rel=1e-7, abs=1e-9)
