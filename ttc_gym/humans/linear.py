"""The chapter's simulated human: a hand moving along a line at a set speed, with velocity noise.

Evaluation I and II move the hand mainly along one axis at a constant speed and add white
Gaussian noise to its velocity on all three axes (power -20 dBW, a standard deviation of 0.1 m/s),
"to simulate a realistic human motion, not just a straight line". The position integrates the
noisy velocity (forward Euler at the control rate), and the shield is told that noisy velocity,
as in :mod:`ttc_gym.sim.two_spheres`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks

__all__ = ["HandTrajectory", "linear_hand"]


class HandTrajectory(NamedTuple):
    """A hand's path sampled at the control rate.

    Attributes:
        positions: centres at ticks 0..n-1, m, (n, 3).
        velocities: the velocity reported at each tick (nominal plus noise), m/s, (n, 3);
            ``positions[k + 1] = positions[k] + velocities[k] * dt``.
    """

    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]


def linear_hand(
    start_m: ArrayLike,
    velocity_mps: ArrayLike,
    n_ticks: int,
    dt_s: float,
    noise_std_mps: float = 0.0,
    rng: np.random.Generator | None = None,
) -> HandTrajectory:
    """``n_ticks`` samples of a hand starting at ``start_m`` (m) with nominal velocity
    ``velocity_mps`` (m/s) plus per-axis Gaussian noise of ``noise_std_mps`` (needs ``rng``)."""
    start = _checks.vec3("start_m", start_m)
    v = _checks.vec3("velocity_mps", velocity_mps)
    if start.shape != (3,) or v.shape != (3,):
        raise ValueError(
            f"start_m and velocity_mps must have shape (3,), got {start.shape}, {v.shape}"
        )
    if not (np.isfinite(start).all() and np.isfinite(v).all()):
        raise ValueError(f"start_m and velocity_mps must be finite, got {start!r}, {v!r}")
    if int(n_ticks) != n_ticks or n_ticks < 1:
        raise ValueError(f"n_ticks must be an integer >= 1, got {n_ticks!r}")
    _checks.positive("dt_s", dt_s)
    _checks.non_negative("noise_std_mps", noise_std_mps)
    velocities = np.broadcast_to(v, (int(n_ticks), 3)).copy()
    if noise_std_mps > 0:
        if rng is None:
            raise ValueError("rng must be a numpy.random.Generator when noise_std_mps > 0")
        velocities += rng.normal(0.0, noise_std_mps, velocities.shape)
    positions = start + np.concatenate(
        (np.zeros((1, 3)), np.cumsum(velocities[:-1] * dt_s, axis=0))
    )
    return HandTrajectory(positions, velocities)
