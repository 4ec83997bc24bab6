"""Paths around sphere obstacles: clearance against a brute-force oracle, the detour planner,
and the minimum-jerk follower (hand-computed timing)."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.humans.paths import (
    _RINGS,
    PathFollower,
    _length,
    clearance,
    plan_detour,
    point_clearance,
    smooth,
)

coord = st.floats(-1.0, 1.0, allow_nan=False)
point = st.tuples(coord, coord, coord).map(np.array)


def brute_clearance(points, centres, radii, n=2001):
    """The smallest sampled distance between the polyline and the sphere surfaces."""
    best = math.inf
    for a, b in itertools.pairwise(points):
        s = a + np.linspace(0, 1, n)[:, None] * (b - a)
        d = np.linalg.norm(s[:, None, :] - centres[None], axis=2) - radii[None]
        best = min(best, float(d.min()))
    return best


@settings(max_examples=60, deadline=None)
@given(st.lists(point, min_size=2, max_size=4), st.lists(point, min_size=1, max_size=5))
def test_clearance_matches_a_dense_sampling_of_the_path(path, centres):
    path, centres = np.array(path), np.array(centres)
    radii = np.linspace(0.05, 0.15, len(centres))
    exact = clearance(path, centres, radii)
    sampled = brute_clearance(path, centres, radii)
    assert exact <= sampled + 1e-9  # the exact minimum is never above a sample
    seg = max(np.linalg.norm(np.diff(path, axis=0), axis=1).max(), 1e-9)
    assert sampled - exact <= seg / 2000 + 1e-9  # and within the sampling step of it


def test_clearance_hand_values():
    c, r = np.array([[0.0, 0.1, 0.0]]), np.array([0.05])
    path = np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    assert clearance(path, c, r) == pytest.approx(0.05)
    assert point_clearance(np.array([0.0, 0.5, 0.0]), c, r) == pytest.approx(0.35)
    assert clearance(path, np.zeros((0, 3)), np.zeros(0)) == math.inf


WALL = (np.array([[0.5, y, 0.1] for y in (-0.1, 0.0, 0.1)]), np.full(3, 0.06))


def test_a_free_straight_line_is_kept_and_a_blocked_one_detours_with_the_clearance():
    start, goal = np.array([0.0, 0.0, 0.1]), np.array([1.0, 0.0, 0.1])
    free = plan_detour(start, goal + (0, 1.0, 0), *WALL, clear_m=0.08)
    assert free.shape == (2, 3)  # the straight line misses the wall
    path = plan_detour(start, goal, *WALL, clear_m=0.08)
    assert path is not None and len(path) > 2
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    assert clearance(path, *WALL) >= 0.08 - 1e-9
    assert clearance(np.vstack((start, goal)), *WALL) < 0  # the straight line went through


def test_no_free_path_gives_none():
    goal = np.array([0.5, 0.0, 0.1])  # inside the wall's middle sphere
    assert plan_detour(np.array([0.0, 0.0, 0.1]), goal, *WALL, clear_m=0.08) is None


def test_a_hand_starting_close_may_leave_without_entering():
    start = np.array([0.5, 0.0, 0.19])  # 0.03 m above the middle sphere's surface
    goal = np.array([0.5, 0.0, 0.5])
    path = plan_detour(start, goal, *WALL, clear_m=0.08)
    assert path is not None and clearance(path, *WALL) > 0


def detour_oracle(start, goal, centres, radii, clear_m, ceiling_z=0.65):
    """plan_detour by its definition, one candidate and one leg at a time: the straight line;
    over; of the nearest ring with a via whose two legs are both free, the 3 shortest vias."""
    need = max(
        min(clear_m, point_clearance(start, centres, radii), point_clearance(goal, centres, radii))
        - 1e-6,
        1e-6,
    )
    if clearance(np.vstack((start, goal)), centres, radii) >= need:
        return np.vstack((start, goal))
    ab = goal - start
    t = np.clip((centres - start) @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    closest = start + t[:, None] * ab
    block = np.linalg.norm(centres - closest, axis=1) - radii < clear_m
    candidates = []
    z_over = float((centres[block, 2] + radii[block]).max()) + clear_m
    if z_over <= ceiling_z:
        up_a = np.array([start[0], start[1], max(z_over, start[2])])
        up_b = np.array([goal[0], goal[1], max(z_over, goal[2])])
        candidates.append(np.vstack((start, up_a, up_b, goal)))
    hub = closest[block].mean(axis=0)
    for ring in _RINGS:
        vias = [v for v in hub + ring if 0.03 <= v[2] <= ceiling_z]
        free = [
            v
            for v in vias
            if clearance(np.vstack((start, v)), centres, radii) >= need
            and clearance(np.vstack((v, goal)), centres, radii) >= need
        ]
        if free:
            length = [np.linalg.norm(v - start) + np.linalg.norm(goal - v) for v in free]
            candidates += [np.vstack((start, free[k], goal)) for k in np.argsort(length)[:3]]
            break
    best, best_len = None, math.inf
    for c in candidates:
        for path in (smooth(c), c):
            if clearance(path, centres, radii) >= need:
                if _length(path) < best_len:
                    best, best_len = path, _length(path)
                break
    return best


def test_the_detour_planner_is_its_definition_on_random_robot_scenes():
    """A chain of 12 spheres (an arm) and its copy 0.3 s on, between a hand and its goal: the
    planner, which tries the legs to the goal of every ring at once and the legs from the start
    only where needed, gives the path of the definition, one leg at a time."""
    rng = np.random.default_rng(7)
    kinds = {"straight": 0, "around": 0, "over": 0, "none": 0}
    for _ in range(300):
        base = rng.uniform([0.3, -0.3, 0.05], [0.7, 0.3, 0.3])
        chain = base + np.cumsum(rng.normal(0.0, 0.05, (12, 3)), axis=0)
        centres = np.vstack((chain, chain + rng.normal(0.0, 0.05, 3)))
        radii = np.tile(rng.uniform(0.03, 0.07, 12), 2)
        start = rng.uniform([0.0, -0.5, 0.05], [0.3, 0.5, 0.4])
        goal = rng.uniform([0.5, -0.5, 0.05], [1.0, 0.5, 0.4])
        clear_m = rng.uniform(0.05, 0.15)
        got = plan_detour(start, goal, centres, radii, clear_m)
        want = detour_oracle(start, goal, centres, radii, clear_m)
        assert (got is None) == (want is None)
        if got is not None:
            np.testing.assert_array_equal(got, want)
            kinds["straight" if len(got) == 2 else "over" if len(got) in (4, 10) else "around"] += 1
        else:
            kinds["none"] += 1
    assert min(kinds.values()) >= 2, kinds  # every branch is taken


def test_smoothing_keeps_the_ends_and_cuts_the_corner():
    p = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    q = smooth(p)
    np.testing.assert_allclose(q[0], p[0])
    np.testing.assert_allclose(q[-1], p[-1])
    assert np.linalg.norm(q - p[1], axis=1).min() > 0.1  # the corner is gone


def test_the_follower_is_a_minimum_jerk_reach_of_the_path_length():
    path = np.array([[0.0, 0, 0], [0.3, 0, 0]])
    f = PathFollower(path, peak_speed_mps=0.5, dt_s=0.01)
    assert f.duration_s == pytest.approx(1.875 * 0.3 / 0.5)
    speeds, pos = [], []
    while not f.done:
        p, v = f.advance(1.0)
        speeds.append(np.linalg.norm(v))
        pos.append(p)
    assert max(speeds) == pytest.approx(0.5, rel=1e-3)  # the peak, at mid-reach
    np.testing.assert_allclose(pos[-1], [0.3, 0, 0], atol=1e-12)
    # the velocity is the derivative of the position (central differences)
    pos = np.array(pos)
    fd = (pos[2:] - pos[:-2]) / 0.02
    np.testing.assert_allclose(fd[:, 0], np.array(speeds)[1:-1], atol=2e-3)


def test_a_speed_factor_of_zero_holds_the_hand_and_half_halves_the_speed():
    f = PathFollower(np.array([[0.0, 0, 0], [0.3, 0, 0]]), 0.5, 0.01)
    for _ in range(30):
        f.advance(1.0)
    p0, v_full = f.at(f.tau)[0], f.advance(1.0)[1]
    tau = f.tau
    p, v = f.advance(0.0)
    assert f.tau == tau and v == [0.0, 0.0, 0.0]
    _, v_half = f.advance(0.5)
    assert np.linalg.norm(v_half) == pytest.approx(0.5 * np.linalg.norm(v_full), rel=0.02)
    assert p0 is not None
