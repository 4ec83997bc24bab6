"""Speed scaling instead of a stop: the largest fraction of the robot's nominal velocity that
keeps each criterion clear (ISO/TS 15066 lets speed and separation monitoring slow the robot;
the chapter's future work asks for a TTC that adapts the speed).

Both functions take the robot's velocity *at nominal speed* (the direction it is moving, or
about to move, times the nominal speed), the human's velocity as sensed, and return a scale
``k`` in [0, 1] per pair: the robot moving at ``k v_r`` keeps

* :func:`ttc_speed_scale`: the time to contact above ``ttstop_s`` (the TTC shield's stop rule is
  TTC <= tt_stop). With p = p_r - p_h and v(k) = k v_r - v_h, TTC(k) <= T exactly when the
  segment {p + t v(k), 0 <= t <= T} meets the ball of radius R about the origin. Its far end is
  linear in k, and the set of far ends for which the segment meets the ball (the ball and its
  shadow seen from p) is convex, so the scales that fail form one interval: if k = 1 passes, the
  answer is 1; if k = 0 fails (the hand reaches the robot within T even if the robot stands
  still, or they touch), it is 0; otherwise the passing scales are [0, a) and a bisection on
  [0, 1] finds a to ``tol``, keeping the passing end.
* :func:`iso_speed_scale`: the protective distance S(k) at most the separation (the ISO
  shield's stop rule is distance <= max(S, 0)). Every speed reading of
  :data:`~ttc_gym.safety.iso.SPEED_MODES` makes the robot's directed speed k times its nominal
  one, so S(k) = S(0) + k (S(1) - S(0)) is linear in k (``alpha`` multiplies the speed part, as
  in Fuzzy ISO's Eq. 1.8, with alpha evaluated at the nominal motion) and the scale is closed
  form: (d - S(0)) / (S(1) - S(0)) clipped to [0, 1].

Non-finite input gives 0 (stop), never a scale: the fail-safe of the shields.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.iso import ISOParams, directed_speeds
from ttc_gym.safety.ttc import time_to_contact_pair, ttc_relative

__all__ = [
    "iso_scale_kernel",
    "iso_speed_scale",
    "ttc_scale_kernel",
    "ttc_scale_pair",
    "ttc_speed_scale",
]


def _inputs(p_r, v_r, p_h, v_h, r_r, r_h):
    p_r, v_r = _checks.vec3("p_r", p_r), _checks.vec3("v_r", v_r)
    p_h, v_h = _checks.vec3("p_h", p_h), _checks.vec3("v_h", v_h)
    radius = _checks.positive_array("r_r", r_r) + _checks.positive_array("r_h", r_h)
    shape = _checks.broadcast_batch(p_r=p_r, v_r=v_r, p_h=p_h, v_h=v_h)
    shape = _checks.with_radii(shape, radius)
    full = (shape or (1,)) + (3,)
    b = lambda x: np.broadcast_to(x, full)  # noqa: E731
    return shape, b(p_r), b(v_r), b(p_h), b(v_h), np.broadcast_to(radius, full[:-1])


def ttc_speed_scale(
    p_r: ArrayLike,
    v_r: ArrayLike,
    p_h: ArrayLike,
    v_h: ArrayLike,
    r_r: ArrayLike,
    r_h: ArrayLike,
    ttstop_s: float,
    tol: float = 1e-6,
) -> NDArray[np.float64] | float:
    """The largest k in [0, 1] with TTC(p_r, k v_r, p_h, v_h) > ``ttstop_s`` (module docstring).

    Args:
        p_r, p_h: sphere centres, m, shape (..., 3), broadcasting.
        v_r: the robot sphere's velocity at nominal speed, m/s.
        v_h: the human sphere's velocity, m/s.
        r_r, r_h: radii, m, > 0.
        ttstop_s: the TTC threshold, s, > 0.
        tol: the bisection's resolution in k, in (0, 0.1].

    Returns:
        k with the broadcast batch shape (a float for one pair); 0 for non-finite input.
    """
    ttstop_s = _checks.positive("ttstop_s", ttstop_s)
    if not (isinstance(tol, int | float) and 0.0 < tol <= 0.1):
        raise ValueError(f"tol must be a number in (0, 0.1], got {tol!r}")
    shape, p_r, v_r, p_h, v_h, radius = _inputs(p_r, v_r, p_h, v_h, r_r, r_h)
    k = ttc_scale_kernel(p_r - p_h, v_r, v_h, radius, ttstop_s, _iterations(tol))
    return k if shape else float(k[0])


def _iterations(tol: float) -> int:
    return math.ceil(math.log2(1.0 / tol))


def ttc_scale_kernel(p, v_r, v_h, radius, ttstop_s: float, iterations: int) -> NDArray:
    """The kernel of :func:`ttc_speed_scale`, unchecked: p = p_r - p_h, v_r (at nominal) and
    v_h of shape (n..., 3), radius sums broadcasting with the batch; ``iterations`` halvings."""

    def passes(k):
        with np.errstate(invalid="ignore", over="ignore"):
            ttc = ttc_relative(p, k[..., None] * v_r - v_h, radius)
        return ttc > ttstop_s  # NaN fails

    ones = np.ones(p.shape[:-1])
    at_full, at_rest = passes(ones), passes(0.0 * ones)
    lo, hi = np.zeros_like(ones), ones.copy()
    search = at_rest & ~at_full
    if search.any():
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            ok = passes(mid)
            lo = np.where(search & ok, mid, lo)
            hi = np.where(search & ~ok, mid, hi)
    return np.where(at_full, 1.0, np.where(search, lo, 0.0))


def ttc_scale_pair(p_r, v_r, p_h, v_h, radius_sum: float, ttstop_s: float, iterations: int):
    """:func:`ttc_speed_scale` for one pair of finite 3-sequences, in plain Python (the control
    loop's path); NaN when the TTC cannot be computed (overflow)."""
    full = time_to_contact_pair(p_r, v_r, p_h, v_h, radius_sum)
    rest = time_to_contact_pair(p_r, (0.0, 0.0, 0.0), p_h, v_h, radius_sum)
    if math.isnan(rest) or math.isnan(full):
        return math.nan
    if full > ttstop_s:  # full speed passes: whatever rest does (a hand closing from behind)
        return 1.0
    if not rest > ttstop_s:
        return 0.0
    lo, hi = 0.0, 1.0
    vx, vy, vz = v_r[0], v_r[1], v_r[2]
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if (
            time_to_contact_pair(p_r, (mid * vx, mid * vy, mid * vz), p_h, v_h, radius_sum)
            > ttstop_s
        ):
            lo = mid
        else:
            hi = mid
    return lo


def iso_speed_scale(
    p_r: ArrayLike,
    v_r: ArrayLike,
    p_h: ArrayLike,
    v_h: ArrayLike,
    r_r: ArrayLike,
    r_h: ArrayLike,
    params: ISOParams | None = None,
    alpha: ArrayLike = 1.0,
) -> NDArray[np.float64] | float:
    """The largest k in [0, 1] with S(k) <= d, the surface distance (module docstring).

    Args:
        p_r, v_r, p_h, v_h, r_r, r_h: as :func:`ttc_speed_scale` (``v_r`` at nominal speed).
        params: the cell's ISO/TS 15066 terms and speed reading (default: the chapter's).
        alpha: the factor on S's speed part, in (0, 1] (Fuzzy ISO's alpha; 1: plain ISO).

    Returns:
        k with the broadcast batch shape (a float for one pair); 0 when the spheres touch, when
        even a robot at rest is inside S, and for non-finite input.
    """
    params = ISOParams() if params is None else params
    if not isinstance(params, ISOParams):
        raise ValueError(f"params must be an ISOParams, got {type(params).__name__}")
    alpha = np.asarray(alpha, dtype=np.float64)
    if not np.all((alpha > 0.0) & (alpha <= 1.0)):
        raise ValueError(f"alpha must lie in (0, 1], got {_checks._short(alpha)}")
    shape, p_r, v_r, p_h, v_h, radius = _inputs(p_r, v_r, p_h, v_h, r_r, r_h)
    d = p_h - p_r
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        centre = np.sqrt(np.einsum("...i,...i->...", d, d))
        vh, vr = directed_speeds(p_r, v_r, p_h, v_h, params.speed_mode)
        k = iso_scale_kernel(centre - radius, 0.0, vh, vr, params, alpha)
    k = np.broadcast_to(k, p_r.shape[:-1])
    return np.array(k) if shape else float(k.reshape(-1)[0])


def iso_scale_kernel(value, floor, vh, vr, params: ISOParams, alpha) -> NDArray:
    """The kernel of :func:`iso_speed_scale`: the separation ``value`` (held against
    max(S, ``floor``)), the directed speeds ``vh`` and ``vr`` (the robot's at nominal speed);
    arrays or floats broadcasting. 0 where anything is not finite."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        # the robot's terms scale with k (v_s too, when v_s = v_r); the human's do not
        s0 = alpha * params.speed_part(vh, 0.0 * vr) + params.constant_m
        s1 = alpha * params.speed_part(vh, vr) + params.constant_m
        slope = s1 - s0
        k = np.where(slope > 0.0, (value - s0) / np.where(slope > 0.0, slope, 1.0), 1.0)
        k = np.where(s1 < value, 1.0, np.where(slope > 0.0, np.clip(k, 0.0, 1.0), 0.0))
        finite = np.isfinite(value) & np.isfinite(s1) & np.isfinite(s0)
        return np.where(finite & (value > floor), k, 0.0)
