"""The Gen3's task-space controller: straight-line TCP moves by damped least squares.

Each 100 Hz tick the controller advances a point along the current straight segment at the
path speed, and asks the arm for the TCP twist that follows it: the segment's velocity plus a
proportional correction of the measured position, and an orientation correction that keeps the
gripper pointing down. Damped least squares turns the twist into joint rates, which are scaled
down together if any joint would pass its speed limit; the commanded joint positions integrate
them, are clipped to the limited joints' ranges (the continuous joints 1, 3, 5, 7 are not), and
go to the position servos with a velocity feed-forward (``ctrl = q_cmd + (kv / kp) qdot_cmd``,
which cancels the servos' damping lag). All of that after the path speed runs compiled, in
:func:`ttc_gym.sim.kernels.dls_track`.

The path speed follows the speed Algorithm 1 publishes (nominal or 0) with a bounded
acceleration, ramping from nominal to 0 in ``(1 - settle_fraction) * stopping_time_s`` and
leaving the rest to the servos: a safety stop brings the TCP to rest within ``stopping_time_s``
(a category-2 style controlled stop) and then holds the pose. The path
speed also slows down in time to stop at the segment's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.sim.kernels import advance_path, dls_track
from ttc_gym.sim.scene import ARM_JOINTS
from ttc_gym.sim.views import LinkedViews

# Joint speed limits of the Gen3 (reference: 80 deg/s large, 70 deg/s small actuators)
JOINT_SPEED_LIMITS = np.array([1.3963] * 4 + [1.2218] * 3)
GRIPPER_OPEN_M = 0.0425
"""The 2F-85's finger opening per side when open, m (85 mm stroke)."""
GRIPPER_ON_TOKEN_M = 0.006
"""The opening at which the pads close onto a token's sides, m."""


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and limits of the TCP controller."""

    nominal_speed_mps: float = 0.2
    """Cruise speed of the TCP along a segment, m/s (chapter: 0.2)."""
    stopping_time_s: float = 0.25
    """The TCP is at rest within this time of a stop command from nominal speed, s (the
    path speed ramps down in ``settle_fraction`` less, leaving the rest to the servos)."""
    settle_fraction: float = 0.2
    """Part of the stopping time left for the servos to settle after the path's ramp, in [0, 1)."""
    position_gain: float = 20.0
    """Proportional gain on the TCP position error, 1/s."""
    orientation_gain: float = 10.0
    """Proportional gain on the gripper orientation error, 1/s."""
    damping_m: float = 0.01
    """Damping of the least-squares solve, m (larger: smoother near singularities)."""
    joint_margin_rad: float = 0.02
    """Commands stay this far inside the limited joints' ranges, rad."""

    def __post_init__(self) -> None:
        for name in (
            "nominal_speed_mps",
            "stopping_time_s",
            "position_gain",
            "orientation_gain",
            "damping_m",
        ):
            _checks.positive(name, getattr(self, name))
        _checks.non_negative("joint_margin_rad", self.joint_margin_rad)
        if not 0.0 <= self.settle_fraction < 1.0:
            raise ValueError(f"settle_fraction must be in [0, 1), got {self.settle_fraction!r}")

    @property
    def max_accel_mps2(self) -> float:
        """The path's acceleration and deceleration, m/s^2."""
        return self.nominal_speed_mps / (self.stopping_time_s * (1.0 - self.settle_fraction))


DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
"""The TCP frame with the gripper pointing down (its z axis along world -z), x along world x."""


class Gen3Controller(LinkedViews):
    """Drives the Gen3 of a cell model along straight TCP segments (module docstring).

    Args:
        model, data: the cell's MuJoCo model and data (their arm joints and actuators are
            found by name).
        cfg: gains and limits.
        dt_s: the control period, s.
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, cfg: ControllerConfig, dt_s: float
    ):
        self.model, self.data, self.cfg, self.dt_s = (
            model,
            data,
            cfg,
            _checks.positive("dt_s", dt_s),
        )
        self.site = model.site("tcp").id
        self.qadr = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self.dadr = np.array([model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self.act = np.array([model.actuator(j).id for j in ARM_JOINTS])
        self.gripper_act = model.actuator("gripper").id
        self.limited = model.jnt_limited[[model.joint(j).id for j in ARM_JOINTS]].astype(bool)
        rng = model.jnt_range[[model.joint(j).id for j in ARM_JOINTS]]
        # the continuous joints get infinite bounds: one np.clip handles all seven
        self.lo = np.where(self.limited, rng[:, 0] + cfg.joint_margin_rad, -np.inf)
        self.hi = np.where(self.limited, rng[:, 1] - cfg.joint_margin_rad, np.inf)
        kp = model.actuator_gainprm[self.act, 0]
        kv = -model.actuator_biasprm[self.act, 2]
        self.feedforward = kv / kp
        # mj_jacSite writes the two halves of one (6, nv) array, which the compiled tick reads
        self._jac_full = np.zeros((6, model.nv))
        self._inv_speed_limits = 1.0 / JOINT_SPEED_LIMITS
        lo_dof = int(self.dadr[0])
        if not np.array_equal(self.dadr, np.arange(lo_dof, lo_dof + 7)):
            raise ValueError(f"the arm's dofs must be contiguous, got {self.dadr.tolist()}")
        self._dof0 = lo_dof
        # per joint: 1 / speed limit, the command's bounds (+-inf: a continuous joint), the
        # servo feed-forward; the compiled tick reads them as one (7, 4) array
        self._joints = np.ascontiguousarray(
            np.stack([self._inv_speed_limits, self.lo, self.hi, self.feedforward], axis=1)
        )
        act = self.act.tolist()
        if act != list(range(act[0], act[0] + 7)):
            raise ValueError(f"the arm's actuators must be contiguous, got {act}")
        # the kernel writes the servo commands straight into this slice of data.ctrl
        self._act = slice(act[0], act[0] + 7)
        # the path's acceleration and the kernel's gains, once: the config is frozen
        self._accel = cfg.max_accel_mps2
        self._gains = (cfg.position_gain, 0.5 * cfg.orientation_gain, cfg.damping_m**2)
        # the state the tick's kernels read and advance, in arrays allocated once and written
        # in place (reset, move_to), so that the cell's compiled tick can hold them: the
        # commanded joints and their rates; the path's distance travelled along the segment
        # (m), its length (m) and speed (m/s); the segment's start and unit direction; the
        # commanded TCP rotation, row-major
        self._q, self._qdot = np.zeros(7), np.zeros(7)
        self._path, self._line, self._orientation_flat = np.zeros(3), np.zeros(6), np.zeros(9)
        self._link()
        self.reset()

    def _link(self) -> None:
        """The views the tick reads and writes: the Jacobian's halves of ``_jac_full``, and the
        TCP's position and frame and the arm's commands in ``data`` (MuJoCo's arrays stay where
        they are for the life of the data, so a view taken once serves every tick)."""
        d = self.data
        self._jacp, self._jacr = self._jac_full[:3], self._jac_full[3:]
        self._tcp_pos, self._tcp_mat = d.site_xpos[self.site], d.site_xmat[self.site]
        self._ctrl = d.ctrl[self._act]

    # views of _jac_full and of data: a copy takes its own again (LinkedViews)
    _VIEWS = ("_jacp", "_jacr", "_tcp_pos", "_tcp_mat", "_ctrl")

    def reset(self, orientation: NDArray | None = None) -> None:
        """Hold the current pose: the commanded joints are the measured ones, no segment."""
        rot = DOWN.copy() if orientation is None else np.asarray(orientation, dtype=np.float64)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6):
            raise ValueError(f"orientation must be a 3 x 3 rotation matrix, got {orientation!r}")
        self._q[:] = self.data.qpos[self.qadr]
        self._qdot[:] = 0.0
        self.start = self.data.site_xpos[self.site].copy()
        self.goal = self.start.copy()
        self._path[:] = 0.0
        self._dir = np.zeros(3)
        self._line[:3], self._line[3:] = self.start, 0.0
        self._dir_f = (0.0, 0.0, 0.0)
        self.orientation = rot
        self._orientation_flat[:] = rot.ravel()

    def move_to(self, goal: ArrayLike) -> None:
        """Start a straight segment from the current path point to ``goal`` (m, world frame).
        The path speed carries over, so that a new goal does not jerk the arm."""
        here = self.point()
        goal = np.asarray(goal, dtype=np.float64)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be a finite (x, y, z) in m, got {goal!r}")
        self.start, self.goal = here, goal.copy()
        length = float(np.linalg.norm(goal - here))
        self._path[0], self._path[1] = 0.0, length
        self._dir = (goal - here) / length if length > 0 else np.zeros(3)
        self._line[:3], self._line[3:] = here, self._dir
        self._dir_f = tuple(self._dir.tolist())

    @property
    def s(self) -> float:
        """Distance travelled along the current segment, m."""
        return float(self._path[0])

    @property
    def length(self) -> float:
        """The current segment's length, m (0 while there is none)."""
        return float(self._path[1])

    @property
    def path_speed(self) -> float:
        """The path's speed, m/s."""
        return float(self._path[2])

    def point(self) -> NDArray[np.float64]:
        """The current point of the path (where the TCP is commanded to be), m."""
        if self.length == 0.0:
            return self.goal.copy()
        return self.start + (self.goal - self.start) * (self.s / self.length)

    @property
    def remaining_m(self) -> float:
        """Path length left to the segment's goal, m."""
        s, length, _ = self._path.tolist()
        return length - s

    @property
    def arrived(self) -> bool:
        s, length, speed = self._path.tolist()
        return length - s <= 1e-9 and speed == 0.0

    @property
    def direction(self) -> NDArray[np.float64]:
        """The current segment's unit direction (zeros while there is none), world frame."""
        return self._dir

    def nominal_velocity(self) -> list[float]:
        """The TCP's velocity at nominal speed along what is left of its segment, m/s (zeros
        at the segment's end): what a speed-scaling shield scales."""
        s, length, _ = self._path.tolist()
        if length - s <= 1e-9:
            return [0.0, 0.0, 0.0]
        v = self.cfg.nominal_speed_mps
        return [self._dir_f[0] * v, self._dir_f[1] * v, self._dir_f[2] * v]

    def set_gripper(self, opening_m: float) -> None:
        """Command the finger opening per side, m (0: closed, :data:`GRIPPER_OPEN_M`: open)."""
        self.data.ctrl[self.gripper_act] = min(max(float(opening_m), 0.0), GRIPPER_OPEN_M)

    @property
    def gripper_opening(self) -> float:
        """The commanded opening as a fraction: 0 closed .. 1 open."""
        return float(self.data.ctrl[self.gripper_act]) / GRIPPER_OPEN_M

    def tick(self, speed_limit_mps: float) -> None:
        """One control period: advance the path at up to ``speed_limit_mps`` (the speed Algorithm
        1 published) and write the actuators' commands. Uses the kinematics in ``data``, which
        the cell's tick computes for the current state just before (``mj_step1``).

        This runs every tick: the compiled :func:`~ttc_gym.sim.kernels.advance_path` (the path
        speed), MuJoCo's Jacobian and the compiled :func:`~ttc_gym.sim.kernels.dls_track` (the
        twist, the solve, the limits and the servo commands) on preallocated arrays. The cell's
        compiled tick (:mod:`ttc_gym.sim.compiled_tick`) runs the same three in one call."""
        dt, path = self.dt_s, self._path
        # path speed: toward the limit at bounded acceleration, and slow enough to stop in time
        advance_path(path, speed_limit_mps, self.cfg.nominal_speed_mps, self._accel, dt)
        s, _, speed = path.tolist()

        mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site)
        kp, ko, damping2 = self._gains
        dls_track(
            self._jac_full,
            self._dof0,
            self._tcp_pos,
            self._tcp_mat,
            self._orientation_flat,
            self._line,
            s,
            speed,
            kp,
            ko,
            damping2,
            self._joints,
            self._q,
            self._qdot,
            self._ctrl,
            dt,
        )

    @property
    def q_cmd(self) -> NDArray[np.float64]:
        """The commanded joint positions, rad (7)."""
        return self._q.copy()

    @property
    def qdot_cmd(self) -> NDArray[np.float64]:
        """The commanded joint rates, rad/s (7)."""
        return self._qdot.copy()
