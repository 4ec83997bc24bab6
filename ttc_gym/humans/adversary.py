"""A bounded space of hand motions for falsifying a shield: the worst a person can do.

The chapter's hand moves at a constant velocity (its taxonomy, Fig. 1.2); a person does not.
:class:`HandMotionSpace` generalises the taxonomy's geometry (where the hand starts, which way
and how fast it moves) and adds what the constant-velocity hand lacks: at a switch time the hand
changes to a new velocity, aimed relative to where the robot is *then* (a dart at it, a sudden
reversal, a stop), reaching it with a bounded acceleration. A motion is a point of the unit cube
``[0, 1]^d`` (what an optimiser searches) mapped to physical parameters by :meth:`decode`.

Bounds, and where each comes from:

- **speed** 0-2.0 m/s: ISO 13855:2010's hand approach speed (2.0 m/s for distances up to
  0.5 m), the speed every motion of the project's people is bounded by;
- **acceleration** up to 40 m/s^2: the peak of a startle or harm-avoidance motion (the reactive
  co-worker's startle: 20-40 m/s^2, after Kirschner et al., IEEE RA-L 7(2) 2022, and Hattori et
  al., J. Robot. Mechatron. 26(3) 2014); at least 2 m/s^2, a slow change of mind;
- **start**: the hand's surface 0.02-1.0 m from the robot's (closer than 2 cm is a contact
  before the robot could move; 1 m is the taxonomy's largest initial distance), anywhere around
  it within 60 degrees of its horizontal plane;
- **switch time** 0-3 s; the horizon is :data:`HORIZON_S`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["HORIZON_S", "PARAMETERS", "HandDynamics", "HandMotion", "HandMotionSpace"]

HORIZON_S = 4.0
"""How long a motion lasts, s: long enough for a hand 1 m away at any speed of the space."""

PARAMETERS: tuple[tuple[str, float, float, str], ...] = (
    ("start_gap_m", 0.02, 1.0, "surface gap hand-robot at the start, m"),
    ("start_azimuth_rad", -np.pi, np.pi, "where the hand starts around the robot, about z"),
    ("start_elevation_rad", -np.pi / 3, np.pi / 3, "... and above or below it"),
    ("speed0_mps", 0.0, 2.0, "the hand's first speed, m/s (ISO 13855: 2.0 m/s)"),
    ("aim0_rad", 0.0, np.pi, "its first direction: the angle off the line to the robot"),
    ("roll0_rad", -np.pi, np.pi, "... and its roll about that line"),
    ("switch_s", 0.0, 3.0, "when the hand changes velocity, s"),
    ("speed1_mps", 0.0, 2.0, "the new speed, m/s (0: it stops)"),
    ("aim1_rad", 0.0, np.pi, "the new direction off the line to the robot *at the switch*"),
    ("roll1_rad", -np.pi, np.pi, "... and its roll"),
    ("accel_mps2", 2.0, 40.0, "the acceleration of the change, m/s^2 (startle peak: 40)"),
)
"""(name, low, high, meaning) of each coordinate of the space, in order."""
_ELEVATION = 2  # the start elevation's coordinate, whose lower bound a table raises


@dataclass(frozen=True)
class HandMotion:
    """A batch of motions in physical units: each field an array of shape (n,)."""

    start_gap_m: NDArray[np.float64]
    start_azimuth_rad: NDArray[np.float64]
    start_elevation_rad: NDArray[np.float64]
    speed0_mps: NDArray[np.float64]
    aim0_rad: NDArray[np.float64]
    roll0_rad: NDArray[np.float64]
    switch_s: NDArray[np.float64]
    speed1_mps: NDArray[np.float64]
    aim1_rad: NDArray[np.float64]
    roll1_rad: NDArray[np.float64]
    accel_mps2: NDArray[np.float64]

    def at(self, i: int) -> dict[str, float]:
        """Motion ``i`` as a dict of floats (for reports)."""
        return {name: float(getattr(self, name)[i]) for name, *_ in PARAMETERS}

    def take(self, mask: NDArray) -> HandMotion:
        """The motions selected by ``mask`` (a boolean or index array)."""
        return HandMotion(*(getattr(self, name)[mask] for name, *_ in PARAMETERS))

    @classmethod
    def one(cls, values: dict[str, float]) -> HandMotion:
        """A batch of one motion from its physical values (a report's ``params``)."""
        missing = [name for name, *_ in PARAMETERS if name not in values]
        if missing:
            raise ValueError(f"a hand motion needs {missing}, got {sorted(values)}")
        return cls(*(np.array([float(values[name])]) for name, *_ in PARAMETERS))


def _aimed(line: NDArray, aim: NDArray, roll: NDArray) -> NDArray:
    """Unit vectors at angle ``aim`` off the unit vectors ``line`` (n, 3), rolled by ``roll``."""
    helper = np.where(np.abs(line[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(line, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(line, e1)
    side = np.cos(roll)[:, None] * e1 + np.sin(roll)[:, None] * e2
    return np.cos(aim)[:, None] * line + np.sin(aim)[:, None] * side


class HandMotionSpace:
    """The space of :data:`PARAMETERS`; ``decode`` maps unit-cube points to motions and
    ``hand_start`` / ``velocity_target`` drive them."""

    names = tuple(name for name, *_ in PARAMETERS)
    max_speed_mps = 2.0

    def __init__(
        self,
        min_start_gap_m: float | None = None,
        floor_z_m: float = -np.inf,
        radius_sum_m: float = 0.1,
    ):
        """``min_start_gap_m``: a closer bound on the start than :data:`PARAMETERS`' (a hand
        that starts that far away at least), in [0.02, 1.0).

        ``floor_z_m``: a table's top plus the hand's radius, relative to the robot's centre
        (-inf: no table), with ``radius_sum_m`` the two spheres' radii summed: the start's
        elevation then ranges from the lowest that keeps the hand above the table at its start
        gap (``asin(floor / (gap + radius sum))``, if that is above -60 degrees) to +60 degrees,
        so that every motion of the space starts where a hand can be."""
        self.low = np.array([lo for _, lo, _, _ in PARAMETERS])
        self.high = np.array([hi for _, _, hi, _ in PARAMETERS])
        if min_start_gap_m is not None:
            if not (isinstance(min_start_gap_m, int | float) and
                    self.low[0] <= min_start_gap_m < self.high[0]):  # fmt: skip
                raise ValueError(
                    f"min_start_gap_m must be in [{self.low[0]}, {self.high[0]}), "
                    f"got {min_start_gap_m!r}"
                )
            self.low[0] = float(min_start_gap_m)
        if np.isnan(floor_z_m) or floor_z_m >= 0.0:
            raise ValueError(f"floor_z_m must be < 0 (below the robot) or -inf, got {floor_z_m!r}")
        if not radius_sum_m > 0.0:
            raise ValueError(f"radius_sum_m must be > 0, got {radius_sum_m!r}")
        self.floor_z_m, self.radius_sum_m = float(floor_z_m), float(radius_sum_m)

    @property
    def dim(self) -> int:
        return len(PARAMETERS)

    def _elevation_low(self, gap: NDArray) -> NDArray:
        """The lowest start elevation at each start gap (the table's, or the space's bound)."""
        low = self.low[_ELEVATION]
        if not np.isfinite(self.floor_z_m):
            return np.full_like(gap, low)
        return np.maximum(low, np.arcsin(np.clip(self.floor_z_m / (gap + self.radius_sum_m),
                                                 -1.0, 1.0)))  # fmt: skip

    def decode(self, x: NDArray) -> HandMotion:
        """Points of ``[0, 1]^d`` (shape (n, d); clipped into the cube) as motions."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"x must have shape (n, {self.dim}), got {x.shape}")
        if not np.isfinite(x).all():
            raise ValueError("x must be finite")
        u = np.clip(x, 0.0, 1.0)
        v = self.low + u * (self.high - self.low)
        el_low = self._elevation_low(v[:, 0])
        v[:, _ELEVATION] = el_low + u[:, _ELEVATION] * (self.high[_ELEVATION] - el_low)
        return HandMotion(*(v[:, j].copy() for j in range(self.dim)))

    def encode(self, values: dict[str, float]) -> NDArray:
        """One motion in physical units as a point of the cube (the inverse of decode)."""
        out = np.array(
            [(values[n] - lo) / (hi - lo) for n, lo, hi in zip(self.names, self.low, self.high,
                                                                strict=True)],
            dtype=np.float64,
        )  # fmt: skip
        el_low = float(self._elevation_low(np.array([values["start_gap_m"]]))[0])
        span = self.high[_ELEVATION] - el_low
        out[_ELEVATION] = (values["start_elevation_rad"] - el_low) / span
        return out

    @staticmethod
    def hand_start(m: HandMotion, robot_m: NDArray, radius_sum_m: float):
        """The hand's centre and velocity at t = 0 for a robot sphere centred at ``robot_m``
        (n, 3): placed ``start_gap_m`` (surface) away, moving ``speed0_mps`` at ``aim0_rad``
        off the line to the robot."""
        ce = np.cos(m.start_elevation_rad)
        out = np.stack(
            [ce * np.cos(m.start_azimuth_rad), ce * np.sin(m.start_azimuth_rad),
             np.sin(m.start_elevation_rad)], axis=1,
        )  # fmt: skip
        p_h = robot_m + (m.start_gap_m + radius_sum_m)[:, None] * out
        v_h = m.speed0_mps[:, None] * _aimed(-out, m.aim0_rad, m.roll0_rad)
        return p_h, v_h

    @staticmethod
    def new_velocity(m: HandMotion, p_h: NDArray, robot_m: NDArray) -> NDArray:
        """The velocity the hand changes to at its switch, aimed off the line to the robot
        where it is then: (n, 3)."""
        line = robot_m - p_h
        norm = np.linalg.norm(line, axis=1, keepdims=True)
        line = np.where(norm > 0, line / np.where(norm > 0, norm, 1.0), [[1.0, 0.0, 0.0]])
        return m.speed1_mps[:, None] * _aimed(line, m.aim1_rad, m.roll1_rad)


class HandDynamics:
    """The hand of a batch of motions, tick by tick: its first velocity until ``switch_s``,
    then a new velocity aimed off the line to where the robot is at that tick
    (:meth:`HandMotionSpace.new_velocity`), reached within ``accel_mps2``; never faster than
    :attr:`HandMotionSpace.max_speed_mps`. Positions and velocities are (n, 3), m and m/s.

    The same law drives the hand in the two-sphere simulator and in the MuJoCo cell, both in the
    taxonomy's frame (the robot moving along +x; the cell maps its segment onto it): the roll
    reference of a direction is world z, or world x for a line within 26 degrees of vertical,
    so the law is not invariant to rotations about z for every motion.

    ``floor_z_m``: the lowest the hand's centre may go (a table's top plus the hand's radius;
    -inf: no table). The hand cannot pass it: a start below it is lifted onto it, and a hand
    that reaches it stays on it, sliding along it while its target velocity points down.
    """

    def __init__(self, motions: HandMotion, p_h: NDArray, v_h: NDArray, floor_z_m: float = -np.inf):
        self.motions = motions
        self.floor = float(floor_z_m)
        if np.isnan(self.floor):
            raise ValueError("floor_z_m must be a number or -inf, got nan")
        self.p = np.array(p_h, dtype=np.float64)
        self.v = np.array(v_h, dtype=np.float64)
        self._on_floor()
        self.target = self.v.copy()
        self.switched = np.zeros(len(self.p), dtype=bool)

    def _on_floor(self) -> None:
        below = self.p[:, 2] < self.floor
        if below.any():
            self.p[below, 2] = self.floor
            self.v[below, 2] = np.maximum(self.v[below, 2], 0.0)

    def step(self, t_s: float, robot_m: NDArray, dt_s: float) -> tuple[NDArray, NDArray]:
        """Advance by ``dt_s`` from time ``t_s`` with the robot (sphere centres, (n, 3)) where
        it is after this tick; returns the new (positions, velocities), new arrays."""
        m = self.motions
        now = ~self.switched & (t_s >= m.switch_s)
        if now.any():
            self.target[now] = HandMotionSpace.new_velocity(m.take(now), self.p[now],
                                                            robot_m[now])  # fmt: skip
            self.switched |= now
        dv = self.target - self.v
        norm = np.linalg.norm(dv, axis=1)
        step = m.accel_mps2 * dt_s
        scale = np.where(norm > step, step / np.where(norm > 0, norm, 1.0), 1.0)
        v = self.v + dv * scale[:, None]
        sp = np.linalg.norm(v, axis=1)
        cap = HandMotionSpace.max_speed_mps
        self.v = v * np.where(sp > cap, cap / np.where(sp > 0, sp, 1.0), 1.0)[:, None]
        self.p = self.p + self.v * dt_s
        self._on_floor()
        return self.p, self.v
