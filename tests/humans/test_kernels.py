"""The co-worker's compiled geometry against NumPy oracles that add every dot product as
(x + y) + z (the same numbers to the bit), and against brute force (test_paths.py samples the
clearance densely); NaN in, NaN out."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.humans import kernels
from ttc_gym.humans.paths import _segments_clearance, clearance, point_clearance


def dot(a, b):
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def clearance_oracle(points, centres, radii):
    """The clearance as the NumPy code computed it before it was compiled, einsum replaced."""
    a = points[:-1, None, :]
    ab = (points[1:] - points[:-1])[:, None, :]
    ac = centres[None, :, :] - a
    len2 = np.maximum(dot(ab, ab), 1e-18)
    t = np.clip(dot(ac, ab) / len2, 0.0, 1.0)
    d = ac - t[..., None] * ab
    return float((np.sqrt(dot(d, d)) - radii[None, :]).min())


def scene(rng, k, m):
    points = rng.uniform(-1.0, 1.0, (k, 3))
    centres = rng.uniform(-1.0, 1.0, (m, 3))
    return points, centres, rng.uniform(0.02, 0.2, m)


def test_the_clearances_are_their_numpy_oracles_to_the_bit():
    rng = np.random.default_rng(3)
    for _ in range(500):
        points, centres, radii = scene(rng, int(rng.integers(2, 9)), int(rng.integers(1, 30)))
        if rng.random() < 0.2:  # repeated points: a segment of length zero
            points[1] = points[0]
        assert clearance(points, centres, radii) == clearance_oracle(points, centres, radii)
        p = points[0]
        assert point_clearance(p, centres, radii) == float(
            (np.sqrt(dot(centres - p, centres - p)) - radii).min()
        )


def test_each_segments_clearance_is_the_clearance_of_that_segment_alone():
    rng = np.random.default_rng(4)
    a, centres, radii = scene(rng, 64, 24)
    b = rng.uniform(-1.0, 1.0, (64, 3))
    got = _segments_clearance(a, b, centres, radii)
    want = [clearance(np.vstack((a[i], b[i])), centres, radii) for i in range(64)]
    np.testing.assert_array_equal(got, want)
    # one end shared by every segment (a broadcast view), as the detour planner passes it
    fan = _segments_clearance(np.broadcast_to(a[0], b.shape), b, centres, radii)
    np.testing.assert_array_equal(fan, [clearance(np.vstack((a[0], x)), centres, radii) for x in b])


def test_no_spheres_give_inf_and_a_nan_gives_nan():
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    assert clearance(points, np.zeros((0, 3)), np.zeros(0)) == math.inf
    assert point_clearance(points[0], np.zeros((0, 3)), np.zeros(0)) == math.inf
    centres = np.array([[0.5, 0.5, 0.0], [np.nan, 0.0, 0.0], [0.5, 0.01, 0.0]])
    radii = np.full(3, 0.1)
    assert math.isnan(clearance(points, centres, radii))
    assert math.isnan(point_clearance(points[0], centres, radii))
    nan_path = np.array([[0.0, np.nan, 0.0], [1.0, 0.0, 0.0]])
    assert math.isnan(clearance(nan_path, centres[:1], radii[:1]))


def look_oracle(c, seen, dt, r, hand, hand_r, comfort_m, comfort_speed_s, gain):
    """The look's arithmetic as the NumPy code of ``ReactiveCoWorker._look`` computed it."""
    v = (c - seen) / dt if dt > 0 else np.zeros_like(c)
    speeds = np.sqrt(dot(v, v))
    v_max = float(speeds.max())
    comfort = (comfort_m + comfort_speed_s * v_max) * gain
    bubble = np.where(speeds > 0.02, r + 0.4 * comfort, r)
    both = np.concatenate((c, c + v * 0.3))
    rel = hand - c
    dist = np.sqrt(dot(rel, rel))
    gaps = dist - r - hand_r
    i = int(np.argmin(gaps))
    away = rel[i] / max(float(dist[i]), 1e-9)
    closing = float(dot(v[i], away))
    return (both, np.concatenate((bubble, bubble)), np.concatenate((r, r)), v_max, comfort, i,
            float(gaps[i]), *away.tolist(), closing)  # fmt: skip


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 14),
    st.sampled_from([0.0, -0.1, 0.01, 0.13]),
    st.sampled_from([1.0, 1.5]),
)
def test_the_look_measures_what_its_numpy_oracle_does(seed, m, dt, gain):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-0.5, 0.5, (m, 3))
    seen = c + rng.normal(0.0, 0.01, (m, 3)) * rng.integers(0, 2, (m, 1))  # some at rest
    r = rng.uniform(0.03, 0.08, m)
    hand = rng.uniform(-0.5, 0.5, 3)
    if m > 1 and rng.random() < 0.3:  # two spheres equally near: the first one is taken
        c[1], r[1] = c[0], r[0]
    got = kernels.look_at_spheres(c, seen, dt, r, hand, 0.04, 0.2, 0.5, gain, 0.02, 0.4, 0.3)
    want = look_oracle(c, seen, dt, r, hand, 0.04, 0.2, 0.5, gain)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)


def test_the_look_hand_values():
    # one sphere 0.5 m from the hand, moving toward it at 0.1 m/s; one far and still
    c = np.array([[0.5, 0.0, 0.0], [0.0, 2.0, 0.0]])
    seen = c - [[0.01, 0.0, 0.0], [0.0, 0.0, 0.0]]
    out = kernels.look_at_spheres(
        c, seen, 0.1, np.array([0.05, 0.05]), np.array([1.0, 0.0, 0.0]), 0.04,
        0.2, 0.5, 1.0, 0.02, 0.4, 0.3,
    )  # fmt: skip
    both, bubble, bare, v_max, comfort, i, gap, ax, ay, az, closing = out
    assert v_max == pytest.approx(0.1) and comfort == pytest.approx(0.25)
    np.testing.assert_allclose(both[2], [0.53, 0.0, 0.0])  # 0.3 s on
    np.testing.assert_allclose(bubble, [0.15, 0.05, 0.15, 0.05])  # the moving one's + 0.1 m
    np.testing.assert_array_equal(bare, [0.05, 0.05, 0.05, 0.05])
    assert i == 0 and gap == pytest.approx(0.41)
    assert (ax, ay, az) == (1.0, 0.0, 0.0) and closing == pytest.approx(0.1)


def heading_oracle(u, tcp, compartments, length):
    """``ReactiveCoWorker._robot_heading`` as the NumPy code computed it."""
    comp = compartments[:, :2] - tcp[:2]
    n = math.sqrt(u[0] * u[0] + u[1] * u[1])
    if n < 0.3:
        d = np.sqrt(comp[:, 0] * comp[:, 0] + comp[:, 1] * comp[:, 1])
        k = int(np.argmin(d))
        return k if d[k] < 0.05 and n > 0 else -1
    ux, uy = u[0] / n, u[1] / n
    along = comp[:, 0] * ux + comp[:, 1] * uy
    perp = np.abs(comp[:, 0] * -uy + comp[:, 1] * ux)
    ok = (along > -0.02) & (perp < 0.05) & (along < length + 0.05)
    return int(np.flatnonzero(ok)[np.argmin(along[ok])]) if ok.any() else -1


def test_the_robot_heading_is_its_numpy_oracle():
    rng = np.random.default_rng(5)
    grid = np.array([(x, y, 0.0) for x in (0.4, 0.5, 0.6) for y in (-0.15, -0.05, 0.05, 0.15)])
    found = {"ahead": 0, "under": 0, "none": 0}
    for _ in range(3000):
        tcp = rng.uniform([0.3, -0.25, 0.1], [0.7, 0.25, 0.3])
        if rng.random() < 0.3:
            tcp[:2] = grid[rng.integers(len(grid)), :2] + rng.normal(0, 0.02, 2)
        u = rng.normal(size=3)
        if rng.random() < 0.3:
            u[:2] *= 0.1  # nearly vertical
        u /= np.linalg.norm(u)
        length = float(rng.uniform(0.0, 0.5))
        got = kernels.robot_heading(u[0], u[1], tcp[0], tcp[1], grid[:, :2].copy(), length)
        assert got == heading_oracle(u, tcp, grid, length)
        found["none" if got < 0 else "under" if math.hypot(u[0], u[1]) < 0.3 else "ahead"] += 1
    assert min(found.values()) >= 50, found
    assert kernels.robot_heading(np.nan, 0.0, 0.5, 0.0, grid[:, :2].copy(), 0.2) == -1
    assert kernels.robot_heading(0.0, 0.0, 0.5, 0.05, grid[:, :2].copy(), 0.2) == -1  # at rest


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: clearance(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros(2)), r"radii .* \(3,\)"),
        (lambda: clearance(np.zeros((2, 2)), np.zeros((3, 3)), np.zeros(3)), r"points .* \(n, 3\)"),
        (lambda: point_clearance(np.zeros(2), np.zeros((3, 3)), np.zeros(3)), r"p .* \(3,\)"),
        (lambda: point_clearance(np.zeros(3), np.zeros(3), np.zeros(1)), r"centres .* \(n, 3\)"),
    ],
)
def test_shapes_the_kernels_cannot_read_are_refused(call, message):
    # the compiled loops do not check their bounds: the wrappers check the shapes first
    with pytest.raises(ValueError, match=message):
        call()
