"""The simulated human's body in the cell: a kinematic arm placed from its hand position.

The human models in :mod:`ttc_gym.humans` produce the hand's position and velocity; this module
places the arm behind it. The shoulder is fixed per episode; the elbow comes from a two-link
inverse kinematics in the plane of shoulder, hand and a "pole" direction (the elbow hangs down
and out, as in a seated or standing reach). A hand beyond reach stretches the arm toward it
(the hand is what the shields watch; the arm only follows). The bodies are mocap bodies that
collide with nothing.

The tick places the arm inside the compiled kernels of :mod:`ttc_gym.sim.kernels`, with the
same elbow (:func:`elbow_position` calls the kernels' :func:`~ttc_gym.sim.kernels.elbow_xyz`);
this module writes the arm's bodies for pictures and gives the set's centres to tests.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.sim.kernels import elbow_xyz

UPPER_ARM_M = 0.30  # shoulder to elbow
FOREARM_M = 0.27  # elbow to the hand sphere's centre
SHOULDER = (0.98, 0.16, 0.33)  # the human's right shoulder (the human faces -x), m
_P = math.sqrt(0.3**2 + 0.5**2 + 1.0)
POLE = (0.3 / _P, 0.5 / _P, -1.0 / _P)  # the elbow bends down and out (to the right)


def elbow_position(
    shoulder: ArrayLike,
    hand: ArrayLike,
    upper: float = UPPER_ARM_M,
    fore: float = FOREARM_M,
    pole: ArrayLike = POLE,
) -> tuple[float, float, float]:
    """The elbow of a two-link arm with its ends at ``shoulder`` and ``hand`` (m), bent toward
    ``pole`` (a unit vector). A shoulder-hand distance outside ``[|upper - fore|, upper + fore]``
    is clamped to the nearest reachable one (the arm stretches, or folds, toward the hand)."""
    # one implementation, compiled: the tick's kernels place the elbow with it too
    return elbow_xyz(
        float(shoulder[0]), float(shoulder[1]), float(shoulder[2]),
        float(hand[0]), float(hand[1]), float(hand[2]),
        float(pole[0]), float(pole[1]), float(pole[2]),
        float(upper), float(fore),
    )  # fmt: skip


def quat_z_to(dx: float, dy: float, dz: float) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) rotating +z onto the direction (dx, dy, dz)."""
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    c = dz / n
    if c < -0.999999:
        return (0.0, 1.0, 0.0, 0.0)
    # axis z x d = (-dy, dx, 0) / n; q = (1 + c, axis) normalised
    w, x, y = 1.0 + c, -dy / n, dx / n
    m = math.sqrt(w * w + x * x + y * y)
    return (w / m, x / m, y / m, 0.0)


class HumanBody:
    """Writes the human's arm into the cell's mocap bodies each tick."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, shoulder: ArrayLike = SHOULDER):
        self.data = data
        self.shoulder = np.asarray(shoulder, dtype=float)
        self._s = tuple(float(c) for c in self.shoulder)
        self.mocap = {
            name: int(model.body(f"human_{name}").mocapid[0])
            for name in ("upper_arm", "forearm", "hand")
        }

    def place(self, hand: ArrayLike) -> tuple[float, float, float]:
        """Put the hand sphere's centre at ``hand`` (m) and the arm behind it; returns the elbow."""
        elbow = elbow_position(self._s, hand)
        d = self.data
        hx, hy, hz = float(hand[0]), float(hand[1]), float(hand[2])
        ex, ey, ez = elbow
        sx, sy, sz = self._s
        k = self.mocap["upper_arm"]
        d.mocap_pos[k] = (0.5 * (sx + ex), 0.5 * (sy + ey), 0.5 * (sz + ez))
        d.mocap_quat[k] = quat_z_to(ex - sx, ey - sy, ez - sz)
        k = self.mocap["forearm"]
        d.mocap_pos[k] = (0.5 * (ex + hx), 0.5 * (ey + hy), 0.5 * (ez + hz))
        d.mocap_quat[k] = quat_z_to(hx - ex, hy - ey, hz - ez)
        d.mocap_pos[self.mocap["hand"]] = (hx, hy, hz)
        return elbow

    def _arm_rows(self, hand, elbow) -> list[list[float]]:
        """The arm's four sphere centres behind the hand: two on the forearm (0.4 and 0.8 of
        the way from the hand to the elbow), two on the upper arm (0.75 and 0.3 of the way from
        the shoulder to the elbow); plain floats (this runs every tick)."""
        hx, hy, hz = hand
        ex, ey, ez = elbow
        sx, sy, sz = self._s
        fx, fy, fz = ex - hx, ey - hy, ez - hz
        ux, uy, uz = ex - sx, ey - sy, ez - sz
        return [
            [hx + fx * 0.4, hy + fy * 0.4, hz + fz * 0.4],
            [hx + fx * 0.8, hy + fy * 0.8, hz + fz * 0.8],
            [sx + ux * 0.75, sy + uy * 0.75, sz + uz * 0.75],
            [sx + ux * 0.3, sy + uy * 0.3, sz + uz * 0.3],
        ]

    def arm_spheres(self, hand: list[float]) -> NDArray[np.float64]:
        """Centres of the arm's four spheres behind the hand at ``hand`` (3 floats), the elbow
        placed by :func:`elbow_position`: :meth:`spheres` without the hand, (4, 3)."""
        return np.array(self._arm_rows(hand, elbow_position(self._s, hand)))

    def spheres(self, hand: ArrayLike, elbow: ArrayLike) -> NDArray[np.float64]:
        """Centres of the whole-arm sphere set, (5, 3): the hand, two on the forearm, two on
        the upper arm (radii: :data:`ttc_gym.sim.sensing.HUMAN_SPHERE_RADII`)."""
        h = [float(hand[0]), float(hand[1]), float(hand[2])]
        e = (float(elbow[0]), float(elbow[1]), float(elbow[2]))
        return np.array([h, *self._arm_rows(h, e)])
