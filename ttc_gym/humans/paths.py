"""Paths for a hand that goes around the robot: clearance of a path from sphere obstacles, a
detour planner, and a minimum-jerk follower along a smoothed path.

The robot is a set of spheres (centres, radii). A path is a polyline of points ``(k, 3)``; its
*clearance* is the smallest distance between a segment and a sphere's surface (negative: the
path enters a sphere). :func:`plan_detour` tries the straight line, then going over the
obstacles and around them on either side, and returns the shortest path whose clearance is at
least the asked one (None when no candidate is free: the person waits). :class:`PathFollower`
moves along a path with the minimum-jerk timing of a reach of its length (Flash and Hogan,
1985; duration T = 1.875 L / v_peak), at a speed factor the person may lower (slowing for
comfort) or set to 0 (pausing); the velocity stays continuous when the factor changes smoothly.

NumPy, with the clearances compiled (:mod:`~ttc_gym.humans.kernels`); the per-tick path
(:meth:`PathFollower.advance`) uses plain floats.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["PathFollower", "clearance", "plan_detour", "point_clearance", "smooth"]


@functools.cache
def compiled():
    """The compiled kernels (:mod:`~ttc_gym.humans.kernels`), imported at their first use:
    Numba, and the SciPy it loads, stay out of ``import ttc_gym.humans``."""
    from ttc_gym.humans import kernels

    return kernels


def _f64(x) -> NDArray[np.float64]:
    """``x`` as a C-contiguous float64 array (itself when it is one: this runs on hot paths)."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.flags.c_contiguous:
        return x
    return np.ascontiguousarray(x, dtype=np.float64)


def _rows(name: str, x) -> NDArray[np.float64]:
    """``x`` as an (n, 3) array for the kernels, which do not check their bounds."""
    a = _f64(x)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {a.shape}")
    return a


def _spheres(centres, radii) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    c, r = _rows("centres", centres), _f64(radii)
    if r.shape != (len(c),):
        raise ValueError(f"radii must have shape ({len(c)},), got {r.shape}")
    return c, r


def clearance(points: NDArray, centres: NDArray, radii: NDArray) -> float:
    """The smallest distance between the polyline ``points`` (k, 3) and the surfaces of the
    spheres (``centres`` (m, 3), ``radii`` (m,)), m; inf with no spheres (compiled:
    :func:`~ttc_gym.humans.kernels.polyline_clearance`)."""
    return compiled().polyline_clearance(_rows("points", points), *_spheres(centres, radii))


def point_clearance(p: NDArray, centres: NDArray, radii: NDArray) -> float:
    """Distance from the point ``p`` (3,) to the nearest sphere surface, m (inf if none)."""
    q = _f64(p)
    if q.shape != (3,):
        raise ValueError(f"p must have shape (3,), got {q.shape}")
    return compiled().point_clearance(q, *_spheres(centres, radii))


def smooth(points: NDArray, iterations: int = 2) -> NDArray:
    """Chaikin's corner cutting, keeping the end points: a polyline without sharp corners."""
    p = points
    for _ in range(iterations):
        if len(p) < 3:
            return p
        q = np.empty((2 * (len(p) - 1), 3))
        q[0::2] = 0.75 * p[:-1] + 0.25 * p[1:]
        q[1::2] = 0.25 * p[:-1] + 0.75 * p[1:]
        p = np.vstack((p[:1], q[1:-1], p[-1:]))
    return p


def _rings() -> list[NDArray]:
    """Offsets of the detour planner's via points, ring by ring (0.1, 0.18, 0.26, 0.36 m):
    16 directions, each level and 0.1, 0.2, 0.3 m higher."""
    a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    return [
        np.array([(r * math.cos(t), r * math.sin(t), dz) for t in a for dz in (0.0, 0.1, 0.2, 0.3)])
        for r in (0.1, 0.18, 0.26, 0.36)
    ]


_RINGS = _rings()


def _segments_clearance(a: NDArray, b: NDArray, centres: NDArray, radii: NDArray) -> NDArray:
    """Clearance of each segment ``a[i]``-``b[i]`` ((n, 3) each) from the spheres, (n,): each
    the very number :func:`clearance` gives for that segment alone."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    a, b = _rows("a", a), _rows("b", b)  # a broadcast view: a copy
    out = np.empty(len(a))
    compiled().segments_clearance(a, b, *_spheres(centres, radii), out)
    return out


def _length(points: NDArray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def plan_detour(
    start: NDArray,
    goal: NDArray,
    centres: NDArray,
    radii: NDArray,
    clear_m: float,
    ceiling_z: float = 0.65,
) -> NDArray | None:
    """The shortest free path from ``start`` to ``goal`` among: the straight line; over the
    spheres in the way (up to ``ceiling_z``, m); around them through one via point on rings of
    0.1-0.36 m about the middle of where the line meets them, level or up to 0.3 m higher.
    Free: clearance >= ``clear_m`` (the hand's radius plus the person's margin), or the
    clearance the start or the goal has when it is less (a hand already near the robot can
    still leave). Returns the smoothed polyline, or
    None when no candidate is free."""
    # a hand that starts (or a goal that lies) nearer than clear_m may still leave (arrive) on a
    # path that keeps the clearance it has, and never enters a sphere
    need = max(
        min(clear_m, point_clearance(start, centres, radii), point_clearance(goal, centres, radii))
        - 1e-6,
        1e-6,
    )
    direct = np.vstack((start, goal))
    if clearance(direct, centres, radii) >= need:
        return direct
    # the spheres the straight line passes within clear_m of (the ones in the way)
    ab = goal - start
    len2 = max(float(ab @ ab), 1e-18)
    t = np.clip((centres - start) @ ab / len2, 0.0, 1.0)
    closest = start + t[:, None] * ab
    gap = np.linalg.norm(centres - closest, axis=1) - radii
    block = gap < clear_m
    candidates: list[NDArray] = []
    # over: rise to above the highest blocking sphere, cross, come down
    z_over = float((centres[block, 2] + radii[block]).max()) + clear_m
    if z_over <= ceiling_z:
        up_a = np.array([start[0], start[1], max(z_over, start[2])])
        up_b = np.array([goal[0], goal[1], max(z_over, goal[2])])
        candidates.append(np.vstack((start, up_a, up_b, goal)))
    # around: one via point on rings about the middle of where the line meets the spheres, the
    # nearest ring with a free via point first. The vias' legs to the goal are tried for every
    # ring at once, and the legs from the start only on a ring with a free leg to the goal: the
    # robot near the goal blocks the second legs far more often than the first (the same
    # clearances, each leg's computed on its own row, as when both legs were tried together)
    hub = closest[block].mean(axis=0)
    rings = [hub + ring for ring in _RINGS]
    rings = [v[(v[:, 2] <= ceiling_z) & (v[:, 2] >= 0.03)] for v in rings]
    every = np.vstack(rings)
    to_goal = _segments_clearance(every, np.broadcast_to(goal, every.shape), centres, radii)
    ends = np.cumsum([len(v) for v in rings])
    for vias, end in zip(rings, ends, strict=True):
        ok = to_goal[end - len(vias) : end] >= need
        if not ok.any():
            continue
        ok &= _segments_clearance(np.broadcast_to(start, vias.shape), vias, centres, radii) >= need
        if ok.any():
            v = vias[ok]
            length = np.linalg.norm(v - start, axis=1) + np.linalg.norm(goal - v, axis=1)
            for k in np.argsort(length)[:3]:
                candidates.append(np.vstack((start, v[k], goal)))
            break
    best, best_len = None, math.inf
    for c in candidates:
        for path in (smooth(c), c):  # the smoothed path if it is free, else the corners
            if clearance(path, centres, radii) >= need:
                length = _length(path)
                if length < best_len:
                    best, best_len = path, length
                break
    return best


class PathFollower:
    """Moves along a polyline with the minimum-jerk timing of a reach of its length.

    Args:
        points: the path, (k, 3), m.
        peak_speed_mps: the reach's peak speed at full speed factor, m/s.
        dt_s: the tick, s.
    """

    def __init__(self, points: NDArray, peak_speed_mps: float, dt_s: float):
        self.points = [tuple(float(c) for c in p) for p in points]
        self._array = np.array(self.points, dtype=np.float64).reshape(-1, 3)
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        self.cum = [0.0, *np.cumsum(seg).tolist()]
        self._cum = np.array(self.cum)  # for the env's compiled ticks
        self.length = self.cum[-1]
        self.duration_s = max(1.875 * self.length / peak_speed_mps, dt_s)
        self.dt_s = dt_s
        self.tau = 0.0  # phase, 0 .. 1

    @property
    def done(self) -> bool:
        return self.tau >= 1.0 - 1e-12

    @property
    def remaining(self) -> NDArray:
        """The path still ahead, from the current point to the end, (j, 3)."""
        s = self._s(self.tau)
        i = min(bisect.bisect_right(self.cum, s), len(self.points) - 1)
        rem = np.empty((len(self.points) - i + 1, 3))
        rem[0] = self.at(self.tau)[0]
        rem[1:] = self._array[i:]
        return rem

    def _s(self, tau: float) -> float:
        t = min(max(tau, 0.0), 1.0)
        return self.length * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)

    def at(self, tau: float) -> tuple[list[float], list[float]]:
        """Position (m) and unit tangent of the path at phase ``tau``, lists of floats."""
        t = min(max(tau, 0.0), 1.0)  # _s, inlined: this runs every tick
        s = self.length * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
        cum, pts = self.cum, self.points
        i = min(max(bisect.bisect_right(cum, s) - 1, 0), len(pts) - 2)
        seg = cum[i + 1] - cum[i]
        f = (s - cum[i]) / seg if seg > 1e-12 else 0.0
        a, b = pts[i], pts[i + 1]
        d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
        n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) or 1.0
        return [a[0] + d[0] * f, a[1] + d[1] * f, a[2] + d[2] * f], [d[0] / n, d[1] / n, d[2] / n]

    def advance(self, factor: float) -> tuple[list[float], list[float]]:
        """One tick at the speed factor ``factor`` in [0, 1]: the new position and velocity."""
        self.tau = min(1.0, self.tau + factor * self.dt_s / self.duration_s)
        p, u = self.at(self.tau)
        t = self.tau
        speed = self.length * 30.0 * t * t * (1.0 - t) * (1.0 - t) * factor / self.duration_s
        return p, [u[0] * speed, u[1] * speed, u[2] * speed]
