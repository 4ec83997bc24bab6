"""Compiled kernels of the co-worker's geometry (Numba): the clearance of a path from the robot's
spheres, and what one look at the robot measures.

A person looks at the robot every 0.1-0.2 s and plans a reach around it a few times a second;
each time, a handful of segments is measured against 24 spheres (the robot's 12, where they
are and 0.3 s on). In NumPy every such call costs tens of microseconds of per-call overhead for
a few hundred flops: a profile of ``TrayCollab-v0`` (line_profiler) put the look at about 40 %
of the reactive co-worker's tick, a third of it in one ``clearance`` call. Here each is one
loop over plain floats. The human layer stays free of MuJoCo: these take NumPy arrays and
floats, and :mod:`~ttc_gym.humans.paths` and :mod:`~ttc_gym.humans.reactive` call them.

Every dot product of 3-vectors adds its products as ``(x + y) + z``; the tests hold the kernels
to NumPy oracles written the same way, and to brute-force ones.
"""

from __future__ import annotations

import math

import numpy as np

from ttc_gym.utils.jit import njit

__all__ = [
    "look_at_spheres",
    "point_clearance",
    "polyline_clearance",
    "robot_heading",
    "segments_clearance",
]


@njit
def _lower(best, g):
    """NumPy's minimum of ``best`` and ``g``: NaN once either is NaN."""
    return g if (g != g or g < best) else best


@njit
def _segment_clearance(ax, ay, az, bx, by, bz, centres, radii):
    """The smallest distance between the segment a-b and the spheres' surfaces, m (NaN if a
    distance is NaN, inf with no spheres)."""
    abx, aby, abz = bx - ax, by - ay, bz - az
    len2 = max((abx * abx + aby * aby) + abz * abz, 1e-18)
    best = math.inf
    for j in range(centres.shape[0]):
        acx, acy, acz = centres[j, 0] - ax, centres[j, 1] - ay, centres[j, 2] - az
        t = ((acx * abx + acy * aby) + acz * abz) / len2
        t = min(max(t, 0.0), 1.0)
        dx, dy, dz = acx - t * abx, acy - t * aby, acz - t * abz
        best = _lower(best, math.sqrt((dx * dx + dy * dy) + dz * dz) - radii[j])
    return best


@njit
def polyline_clearance(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> float:
    """The smallest distance between the polyline ``points`` (k, 3) and the surfaces of the
    spheres (``centres`` (m, 3), ``radii`` (m,)), m; inf with no spheres or no segment, NaN if a
    distance is NaN."""
    best = math.inf
    for i in range(points.shape[0] - 1):
        best = _lower(best, _segment_clearance(
            points[i, 0], points[i, 1], points[i, 2],
            points[i + 1, 0], points[i + 1, 1], points[i + 1, 2],
            centres, radii,
        ))  # fmt: skip
    return best


@njit
def segments_clearance(
    a: np.ndarray, b: np.ndarray, centres: np.ndarray, radii: np.ndarray, out: np.ndarray
) -> None:
    """``out[i]``: the clearance of the segment ``a[i]``-``b[i]`` ((n, 3) each) from the spheres,
    computed as :func:`polyline_clearance` computes it for that one segment."""
    for i in range(a.shape[0]):
        out[i] = _segment_clearance(
            a[i, 0], a[i, 1], a[i, 2], b[i, 0], b[i, 1], b[i, 2], centres, radii
        )


@njit
def point_clearance(p: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> float:
    """Distance from the point ``p`` (3,) to the nearest sphere surface, m (inf if none): the
    clearance of the segment from ``p`` to itself, whose nearest point is ``p``."""
    return _segment_clearance(p[0], p[1], p[2], p[0], p[1], p[2], centres, radii)


@njit
def look_at_spheres(
    c: np.ndarray,
    seen: np.ndarray,
    dt: float,
    radii: np.ndarray,
    hand: np.ndarray,
    hand_radius: float,
    comfort_m: float,
    comfort_speed_s: float,
    comfort_gain: float,
    moving_mps: float,
    pause_fraction: float,
    lookahead_s: float,
):
    """What a look at the robot's spheres measures.

    Args:
        c: the spheres' centres now, (m, 3); ``seen``: at the last look, (m, 3).
        dt: the time since the last look, s (<= 0: no earlier look, the velocities are 0).
        radii: the spheres' radii, (m,); hand, hand_radius: the hand sphere.
        comfort_m, comfort_speed_s, comfort_gain: the comfort distance is
            ``(comfort_m + comfort_speed_s * v_max) * comfort_gain`` for the fastest sphere's
            speed ``v_max``.
        moving_mps: a sphere faster than this is moving; it is avoided by ``pause_fraction``
            of the comfort distance more than its radius.
        lookahead_s: the spheres are also avoided where they will be this far on.

    Returns:
        ``(centres, bubbles, bare, v_max, comfort, i, gap, ax, ay, az, closing)``: the
        obstacles, now and ``lookahead_s`` on, (2m, 3), with their radii plus bubbles and bare
        (2m,); the fastest speed (m/s) and the comfort distance (m); the nearest sphere ``i``
        (by surface gap to the hand, the first of equals, or the first NaN), its gap (m), the
        unit vector from it to the hand, and its speed toward the hand (m/s).
    """
    m = c.shape[0]
    v = np.zeros((m, 3))
    if dt > 0.0:
        for j in range(m):
            for k in range(3):
                v[j, k] = (c[j, k] - seen[j, k]) / dt
    speeds = np.empty(m)
    v_max = -math.inf
    nan = False
    for j in range(m):
        s = math.sqrt((v[j, 0] * v[j, 0] + v[j, 1] * v[j, 1]) + v[j, 2] * v[j, 2])
        speeds[j] = s
        if s != s:
            nan = True
        elif s > v_max:
            v_max = s
    if nan:
        v_max = math.nan
    comfort = (comfort_m + comfort_speed_s * v_max) * comfort_gain
    centres = np.empty((2 * m, 3))
    bubbles = np.empty(2 * m)
    bare = np.empty(2 * m)
    for j in range(m):
        b = radii[j] + pause_fraction * comfort if speeds[j] > moving_mps else radii[j]
        bubbles[j], bubbles[m + j] = b, b
        bare[j], bare[m + j] = radii[j], radii[j]
        for k in range(3):
            centres[j, k] = c[j, k]
            centres[m + j, k] = c[j, k] + v[j, k] * lookahead_s
    hx, hy, hz = hand[0], hand[1], hand[2]
    i, gap, dist_i = 0, math.inf, math.inf
    for j in range(m):
        rx, ry, rz = hx - c[j, 0], hy - c[j, 1], hz - c[j, 2]
        d = math.sqrt((rx * rx + ry * ry) + rz * rz)
        g = (d - radii[j]) - hand_radius
        if g != g:
            i, gap, dist_i = j, g, d
            break
        if g < gap or j == 0:
            i, gap, dist_i = j, g, d
    n = max(dist_i, 1e-9)
    ax, ay, az = (hx - c[i, 0]) / n, (hy - c[i, 1]) / n, (hz - c[i, 2]) / n
    closing = (v[i, 0] * ax + v[i, 1] * ay) + v[i, 2] * az
    return centres, bubbles, bare, v_max, comfort, i, gap, ax, ay, az, closing


@njit
def robot_heading(
    ux: float,
    uy: float,
    tcp_x: float,
    tcp_y: float,
    compartments: np.ndarray,
    segment_length: float,
) -> int:
    """The compartment the robot's motion points at: the nearest one ahead of the TCP within
    5 cm of its segment's line (``u``: the segment's direction, its horizontal part here), or,
    on a vertical segment (horizontal part under 0.3), the one within 5 cm under the TCP; -1 if
    none. ``compartments``: their centres, (n, 2 or 3), m."""
    n = math.sqrt(ux * ux + uy * uy)
    k = -1
    if n < 0.3:
        best = math.inf
        for j in range(compartments.shape[0]):
            dx, dy = compartments[j, 0] - tcp_x, compartments[j, 1] - tcp_y
            d = math.sqrt(dx * dx + dy * dy)
            if d != d:
                return -1
            if k < 0 or d < best:
                k, best = j, d
        return k if k >= 0 and best < 0.05 and n > 0 else -1
    ux, uy = ux / n, uy / n
    best = math.inf
    for j in range(compartments.shape[0]):
        dx, dy = compartments[j, 0] - tcp_x, compartments[j, 1] - tcp_y
        along = dx * ux + dy * uy
        perp = abs(dx * -uy + dy * ux)
        if along > -0.02 and perp < 0.05 and along < segment_length + 0.05 and along < best:
            k, best = j, along
    return k
