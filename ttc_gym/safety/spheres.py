"""Sphere sets: the robot and the human as collections of spheres (chapter: one sphere each).

A :class:`SphereSet` holds centres and velocities with shape (..., n, 3) and radii of shape (n,).
Pairwise criteria between two sets are evaluated on the (..., n_robot, n_human) grid of pairs and
reduced to the worst pair; the chapter's single end-effector-and-hand pair is the n = 1 case, and
whole-body sets (robot links against the human arm) are its named future work.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.ttc import time_to_contact

__all__ = ["PairResult", "SphereSet", "min_distance", "min_time_to_contact"]


@dataclass(frozen=True)
class SphereSet:
    """Spheres of one agent at one instant (or a batch of instants).

    Attributes:
        positions: centres, m, shape (..., n, 3).
        velocities: velocities, m/s, shape (..., n, 3) (broadcasting with ``positions``).
        radii: radii, m, > 0, shape (n,) or a scalar for all.
        names: optional names of the n spheres, for reports ("tcp", "hand", "forearm").
    """

    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    radii: NDArray[np.float64]
    names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        pos = _checks.vec3("positions", self.positions)
        vel = _checks.vec3("velocities", self.velocities)
        if pos.ndim < 2:
            raise ValueError(f"positions must have shape (..., n, 3), got shape {pos.shape}")
        n = pos.shape[-2]
        try:
            np.broadcast_shapes(pos.shape, vel.shape)
        except ValueError:
            raise ValueError(
                f"velocities of shape {vel.shape} do not broadcast with positions {pos.shape}"
            ) from None
        radii = np.broadcast_to(_checks.positive_array("radii", self.radii), (n,)) if n else None
        if radii is None:
            raise ValueError("a SphereSet needs at least one sphere, got n = 0")
        if self.names and len(self.names) != n:
            raise ValueError(f"names has {len(self.names)} entries for {n} spheres")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "velocities", vel)
        object.__setattr__(self, "radii", np.array(radii))

    @classmethod
    def single(
        cls, position: ArrayLike, velocity: ArrayLike, radius: float, name: str = ""
    ) -> SphereSet:
        """One sphere (the chapter's end effector or hand)."""
        pos = _checks.vec3("position", position)[..., None, :]
        vel = _checks.vec3("velocity", velocity)[..., None, :]
        return cls(pos, vel, np.array([radius], dtype=np.float64), (name,) if name else ())

    def moved(self, positions: NDArray[np.float64], velocities: NDArray[np.float64]) -> SphereSet:
        """The same spheres (radii, names) at new centres (m) and velocities (m/s) of this set's
        shapes: the control loop's per-tick update, which checks the shapes only (the radii were
        checked once, when this set was built; values are the shields' business)."""
        pos = np.asarray(positions, dtype=np.float64)
        vel = np.asarray(velocities, dtype=np.float64)
        if pos.shape != self.positions.shape or vel.shape != self.velocities.shape:
            raise ValueError(
                f"moved() needs positions of shape {self.positions.shape} and velocities of "
                f"shape {self.velocities.shape}, got {pos.shape} and {vel.shape}"
            )
        new = object.__new__(SphereSet)
        for name, value in (
            ("positions", pos),
            ("velocities", vel),
            ("radii", self.radii),
            ("names", self.names),
        ):
            object.__setattr__(new, name, value)
        return new

    def __len__(self) -> int:
        return self.positions.shape[-2]

    def pairs_with(self, other: SphereSet):
        """Broadcast views on the (..., n_self, n_other) grid of pairs: p, v, radii of each side."""
        p_a = self.positions[..., :, None, :]
        v_a = self.velocities[..., :, None, :]
        p_b = other.positions[..., None, :, :]
        v_b = other.velocities[..., None, :, :]
        return p_a, v_a, self.radii[:, None], p_b, v_b, other.radii[None, :]


class PairResult(NamedTuple):
    """The extreme value over all pairs and which pair gave it (indices into each set)."""

    value: NDArray[np.float64] | float
    robot_index: NDArray[np.intp] | int
    human_index: NDArray[np.intp] | int


def _reduce_min(grid: NDArray[np.float64], n_human: int) -> PairResult:
    """Minimum over the last two axes with NaN winning (NaN is invalid data: the worst case)."""
    flat = grid.reshape(*grid.shape[:-2], -1)
    key = np.where(np.isnan(flat), -np.inf, flat)
    k = np.argmin(key, axis=-1)
    value = np.take_along_axis(flat, k[..., None], axis=-1)[..., 0]
    r, h = np.divmod(k, n_human)
    if value.ndim == 0:
        return PairResult(float(value), int(r), int(h))
    return PairResult(value, r, h)


def min_time_to_contact(robot: SphereSet, human: SphereSet) -> PairResult:
    """The smallest TTC (s) over all robot-human sphere pairs, and the pair.

    NaN (non-finite sensor data in any pair) is reported as the minimum, so that it is never
    hidden behind a finite value of another pair."""
    p_r, v_r, r_r, p_h, v_h, r_h = robot.pairs_with(human)
    grid = np.asarray(time_to_contact(p_r, v_r, p_h, v_h, r_r, r_h))
    return _reduce_min(grid, len(human))


def min_distance(robot: SphereSet, human: SphereSet) -> PairResult:
    """The smallest surface distance (m, negative when overlapping) over all pairs, and the pair."""
    p_r, _, r_r, p_h, _, r_h = robot.pairs_with(human)
    d = p_r - p_h
    grid = np.sqrt(np.einsum("...i,...i->...", d, d)) - (r_r + r_h)
    return _reduce_min(grid, len(human))
