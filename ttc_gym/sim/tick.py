"""The cell's timing and what one control tick reports (:class:`~ttc_gym.sim.cell.Cell` runs
it): the control rate and physics substeps, the sphere set the shield watches, the lamp."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from ttc_gym.safety import ShieldDecision, _checks
from ttc_gym.safety.monitor import MonitorEvent
from ttc_gym.sim.sensing import SPHERE_SETS

__all__ = ["HAND_REST", "LAMP_COLOURS", "MAX_SUBSTEPS", "KinematicsSync", "SimConfig", "Tick"]

LAMP_COLOURS = {
    "clear": (0.1, 0.8, 0.2, 1.0),
    "warning": (1.0, 0.6, 0.0, 1.0),
    "stopped": (0.9, 0.1, 0.1, 1.0),
}
"""The lamp on the robot's base shows the shield's state in these colours (RGBA)."""

MAX_SUBSTEPS = 100
"""The most physics steps per control tick: a 0.1 ms timestep at 100 Hz."""

HAND_REST = (0.85, 0.22, 0.12)
"""Where the human's hand rests after a reset (near the human's side of the table), m."""


class KinematicsSync:
    """Brings a cell's data's kinematics and velocities (``xpos``, ``site_xpos``, ``cvel``,
    ``subtree_com``, ...) to its current state, once, when something reads them between ticks.

    A tick computes them for the state it starts from (``mj_step1``, the first half of MuJoCo's
    step) and leaves them so after the physics (``mj_step2``), as ``mj_step`` does: they are then
    one step old. Whatever reads them between ticks (the cell's :meth:`~ttc_gym.sim.cell.Cell.tcp`,
    the tokens' grasp, a picture, a user through
    :meth:`~ttc_gym.sim.cell.Cell.sync_kinematics`) calls this first; the tick's next
    ``mj_step1`` computes them anyway, so an env that nobody reads between ticks never pays for
    them twice.
    """

    __slots__ = ("data", "model", "stale")

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData):
        self.model, self.data = model, data
        self.stale = False
        """Whether the arrays are of an earlier state than ``qpos`` and ``qvel``."""

    def __call__(self) -> None:
        if self.stale:
            m, d = self.model, self.data
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
            self.stale = False


@dataclass(frozen=True)
class SimConfig:
    """Timing and sensing of the cell."""

    control_hz: float = 100.0
    """Rate of Algorithm 1 and the controller, Hz (chapter: 100)."""
    substeps: int = 1
    """Physics steps per control period, 1..:data:`MAX_SUBSTEPS`; the model's timestep is
    1 / (control_hz * substeps): 10 ms by default (5 ms, 2 substeps, before; 2 ms, 5 substeps,
    before that). ``python -m ttc_gym.benchmarks.perf_timestep`` measures what the timestep
    changes, side by side: at 10 ms the TCP tracks its line (0.8 mm lag), stops in the same
    tick (28 ticks to rest against the 30 of ``stopping_time_s``) and holds as at 5 ms and 2 ms,
    resting tokens do not drift, a dropped token lands in its compartment (1.6 mm off centre
    against 1.4 and 1.2 mm), and the deepest contact (a gripper pad grazing the tray's wall
    while placing) sinks 5.0 mm against 3.9 and 2.9 mm. MuJoCo's contacts are soft: their time
    constant (``solref``, 0.02 s by default) should be at least twice the timestep, which 10 ms
    keeps exactly (MuJoCo raises a smaller one to twice the timestep, ``mjENBL_REFSAFE``). The
    contacts evaluation (200 episodes per shield) gives the same contacts, stops, fill times and
    time moving at 10 ms as at 5 ms, within their 95 % intervals; the env runs about 1.3x as many
    simulated seconds per wall second as at 5 ms. Set 2 (or 5) where contact depth matters."""
    sphere_set: str = "effector"
    """``"effector"``: the chapter's TCP-and-hand pair; ``"whole_body"``: robot links against
    the human's arm (module :mod:`ttc_gym.sim.sensing`)."""
    warning_factor: float = 2.0
    """The lamp warns (amber) while the criterion is below this many times its threshold
    (TTC below 2 tt_stop, or distance below 2 S), >= 1."""
    grasp_tolerance_m: float = 0.02
    """A grasp succeeds when a token's centre is this close to the TCP, m."""
    sleep: bool = True
    """MuJoCo's sleeping islands (``mjENBL_SLEEP``, MuJoCo >= 4): bodies at rest (the tokens in
    the feeders and the tray) stop being simulated until something touches, welds or moves
    them. About 2x the env's speed; on by default (the contacts evaluation gave the same counts
    in all 800 episodes with and without it; False: every body simulated every step)."""
    joint_friction: bool = False
    """The Gen3's joint friction (``frictionloss`` 0.1 N m on joints 1-4, 0.05 N m on 5-7) of
    every result recorded before it was dropped: with ``substeps`` 2 (or 5) it gives those
    results' physics to the bit. Off by default, as in MuJoCo Menagerie's Gen3: the seven
    friction rows made the constraint solver run on every step (a raw step costs 1.3-1.4x more
    with them) for torques 10^4 times below the servos', and the contacts evaluation gives the
    same contacts, stops, fill times and time moving without them, within their intervals."""

    def __post_init__(self) -> None:
        _checks.positive("control_hz", self.control_hz)
        if (
            isinstance(self.substeps, bool)
            or not isinstance(self.substeps, int | np.integer)
            or not 1 <= self.substeps <= MAX_SUBSTEPS
        ):
            raise ValueError(
                f"substeps must be an integer from 1 to {MAX_SUBSTEPS} (physics steps per "
                f"control tick), got {self.substeps!r}"
            )
        object.__setattr__(self, "substeps", int(self.substeps))
        _checks.choice("sphere_set", self.sphere_set, SPHERE_SETS)
        if not self.warning_factor >= 1.0:
            raise ValueError(f"warning_factor must be >= 1, got {self.warning_factor!r}")
        _checks.positive("grasp_tolerance_m", self.grasp_tolerance_m)
        _checks.boolean("sleep", self.sleep)
        _checks.boolean("joint_friction", self.joint_friction)

    @property
    def dt_s(self) -> float:
        return 1.0 / self.control_hz

    @property
    def timestep_s(self) -> float:
        return self.dt_s / self.substeps


class Tick(NamedTuple):
    """What one control period did.

    Attributes:
        time_s: simulation time at the start of the tick, s.
        speed_mps: the speed Algorithm 1 published (nominal or 0), m/s.
        stopped: the safety stop is latched.
        event: :class:`~ttc_gym.safety.monitor.MonitorEvent` of the tick.
        decision: the shield's :class:`~ttc_gym.safety.ShieldDecision`.
        lamp: ``"clear"``, ``"warning"`` or ``"stopped"``.
        tcp_m, tcp_velocity_mps: the effector sphere as sensed, (3,).
        hand_m: the hand's centre, (3,).
        surface_distance_m: between the effector and hand spheres (< 0: they overlap), m.
        separation_m: between the hand sphere and the nearest of all the robot's spheres
            (:data:`~ttc_gym.sim.sensing.ROBOT_SPHERES`), whatever set the shield watches, m.
        tcp_speed_mps: the TCP's speed, m/s.
        robot_spheres_m: centres of all the robot's spheres at the tick's start, (12, 3).
        arm_separation_m: between the arm's four spheres (forearm, upper arm) and the nearest
            robot sphere, m (inf when the hand is too far from the robot for the arm to reach).
    """

    time_s: float
    speed_mps: float
    stopped: bool
    event: MonitorEvent
    decision: ShieldDecision
    lamp: str
    tcp_m: NDArray[np.float64]
    tcp_velocity_mps: NDArray[np.float64]
    hand_m: NDArray[np.float64]
    surface_distance_m: float
    separation_m: float
    tcp_speed_mps: float
    robot_spheres_m: NDArray[np.float64]
    arm_separation_m: float
