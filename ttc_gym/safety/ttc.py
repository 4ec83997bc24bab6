"""Time to contact of two spheres moving at constant velocity (chapter Eq. 1.1 to 1.5).

With p = p_r - p_h, v = v_r - v_h and R = r_r + r_h, contact at time t means |p + v t| = R, the
quadratic a t^2 + 2 beta t + c = 0 with a = v.v, beta = p.v, c = p.p - R^2. Cases:

* c <= 0: the spheres already touch or overlap, TTC = 0. (The plain "smallest positive root" rule
  is wrong here: the one positive root is then the time they separate.)
* beta >= 0 (not closing, which includes a = 0, no relative motion) or a negative discriminant
  beta^2 - a c (they pass each other): no contact ahead, TTC = +inf.
* otherwise TTC = c / (-beta + sqrt(beta^2 - a c)), the smaller root in the form that does not
  cancel (-beta > 0 and the square root are added, never subtracted).

Non-finite input (a sensor's NaN or inf) gives NaN, never a finite or infinite "all clear": the
shields in :mod:`ttc_gym.safety.shields` turn NaN into a stop. So does finite input whose
products overflow (|p| or |v| beyond about 1e154 m or m/s): the discriminant is then not a
number the case analysis can trust.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety._vec import dot3

__all__ = ["time_to_contact", "time_to_contact_pair", "ttc_relative"]


def time_to_contact(
    p_r: ArrayLike,
    v_r: ArrayLike,
    p_h: ArrayLike,
    v_h: ArrayLike,
    r_r: ArrayLike,
    r_h: ArrayLike,
) -> NDArray[np.float64] | float:
    """Seconds until two spheres touch, assuming both keep their current velocity.

    Args:
        p_r: robot sphere centre, m, shape (..., 3).
        v_r: robot sphere velocity, m/s, shape (..., 3).
        p_h: human sphere centre, m, shape (..., 3).
        v_h: human sphere velocity, m/s, shape (..., 3).
        r_r: robot sphere radius, m, > 0; a scalar or an array broadcasting with the batch.
        r_h: human sphere radius, m, > 0; likewise.

    Returns:
        TTC in s with the broadcast batch shape (a float for a single pair): 0.0 when the spheres
        touch or overlap, +inf when no contact lies ahead, NaN when an input is not finite.

    Raises:
        ValueError: a radius is not finite and > 0, a vector's trailing axis is not 3, or the
            batch shapes do not broadcast.
    """
    p_r = _checks.vec3("p_r", p_r)
    v_r = _checks.vec3("v_r", v_r)
    p_h = _checks.vec3("p_h", p_h)
    v_h = _checks.vec3("v_h", v_h)
    radius = _checks.positive_array("r_r", r_r) + _checks.positive_array("r_h", r_h)
    shape = _checks.broadcast_batch(p_r=p_r, v_r=v_r, p_h=p_h, v_h=v_h)
    shape = _checks.with_radii(shape, radius)

    # A batch of at least one, at the full broadcast shape, so that the masked writes below apply
    # to arrays (a view, no copy, where an input is smaller than the batch).
    full = (shape or (1,)) + (3,)
    ttc = ttc_relative(np.broadcast_to(p_r - p_h, full), np.broadcast_to(v_r - v_h, full), radius)
    return ttc if shape else float(ttc[0])


def ttc_relative(
    p: NDArray[np.float64], v: NDArray[np.float64], radius: NDArray[np.float64] | float
) -> NDArray[np.float64]:
    """The kernel of :func:`time_to_contact`, unchecked: relative position p = p_r - p_h and
    velocity v = v_r - v_h of shape (n..., 3) with at least one batch axis, radius sums
    broadcasting with the batch. Returns a new array (NaN where p or v is not finite)."""
    # each dot product added as time_to_contact_pair adds it (dot3): the same numbers; inf * 0
    # and overflows are NaN or inf here, and flagged below; huge c / tiny root: inf
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        a, beta, c = dot3(v, v), dot3(p, v), dot3(p, p)
        c = c - radius * radius
        disc = beta * beta
        disc -= a * c
        root = np.sqrt(disc)
        root -= beta
        ttc = np.divide(c, root)
    closing = beta < 0.0
    ttc[~(closing & (disc >= 0.0))] = np.inf
    # A finite disc means beta^2 and a c are finite, and so a, beta and c (inf times anything
    # is inf or NaN): one sum tells that the two masks for numbers that are not finite below
    # would be empty (the usual case, and a control loop's: it skips four array passes).
    finite = math.isfinite(disc.sum())
    if not finite:
        ttc[closing & ~np.isfinite(disc)] = np.nan  # beta^2 or a c overflowed: cannot tell
    ttc[c <= 0.0] = 0.0
    if not finite:
        # Any non-finite component of p or v makes c or a non-finite (inf or NaN): NaN.
        ttc[~(np.isfinite(a) & np.isfinite(c))] = np.nan
    return ttc


def time_to_contact_pair(
    p_r: tuple[float, float, float] | ArrayLike,
    v_r: tuple[float, float, float] | ArrayLike,
    p_h: tuple[float, float, float] | ArrayLike,
    v_h: tuple[float, float, float] | ArrayLike,
    radius_sum: float,
) -> float:
    """:func:`time_to_contact` for one pair, in plain Python: the control loop's hot path.

    Same cases and results as the vectorised function; no validation of ``radius_sum`` (the
    shields validate their radii once, at construction).
    """
    px = p_r[0] - p_h[0]
    py = p_r[1] - p_h[1]
    pz = p_r[2] - p_h[2]
    vx = v_r[0] - v_h[0]
    vy = v_r[1] - v_h[1]
    vz = v_r[2] - v_h[2]
    a = vx * vx + vy * vy + vz * vz
    beta = px * vx + py * vy + pz * vz
    c = px * px + py * py + pz * pz - radius_sum * radius_sum
    if not (math.isfinite(a) and math.isfinite(c)):
        return math.nan
    if c <= 0.0:
        return 0.0
    if beta >= 0.0:
        return math.inf
    disc = beta * beta - a * c
    if not math.isfinite(disc):
        return math.nan  # beta^2 or a c overflowed: cannot tell
    if disc < 0.0:
        return math.inf
    return c / (math.sqrt(disc) - beta)
