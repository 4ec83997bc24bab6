"""A falsifying hand motion played in the MuJoCo cell: does the two-sphere simulator's worst case
hold on the Gen3 model?

:func:`confirm_in_cell` drives the cell's TCP along one long straight segment of the table
(:data:`SEGMENT_M`, 0.95 m at the TCP's working height: the robot cruises at nominal speed for
the whole of a motion's horizon) under a shield on the effector pair, as the two-sphere
simulator does. The hand waits far away until the TCP cruises (its path at nominal speed, then
``stopping_time_s`` more for the servos to catch up); then it is put where the motion starts,
relative to the TCP and the segment's direction (the taxonomy's frame: +x along the segment, z
up), and moves by the same law (:class:`~ttc_gym.humans.adversary.HandDynamics`), seen by the
shield ``sensor_latency_s`` late. What differs from the two-sphere simulator is the robot: the
controller's braking and servo lag, and the measured TCP velocity the stop-only shields see
(the TCP's actual path, not a perfect line at a perfect speed). The person's whole hand is
counted too: its separation from every sphere of the robot's body while the TCP moves.

The hand meets the table the simulator was given (``AdversaryConfig.table_below_m`` under the
TCP: 0.10 m is the cell's own table, which the segment runs 0.10 m above); without one it is a
free sphere that the motion may take through the cell's table (``hand_below_table`` says so).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.adversary import HandDynamics, HandMotion, HandMotionSpace
from ttc_gym.safety import Shield
from ttc_gym.sim.adversarial import AdversaryConfig
from ttc_gym.sim.cell import Cell
from ttc_gym.sim.controller import ControllerConfig
from ttc_gym.sim.sensing import HUMAN_SPHERE_RADII, ROBOT_SPHERE_RADII
from ttc_gym.sim.tick import SimConfig

__all__ = ["SEGMENT_M", "CellRun", "CellStage", "confirm_in_cell"]

SEGMENT_M = ((0.25, -0.45, 0.10), (0.55, 0.45, 0.10))
"""Start and end of the robot's segment, the cell's frame, m: 0.95 m, within the Gen3's reach,
0.10 m above the table (the height of the chapter's Evaluation II)."""
TABLE_TOP_M = 0.0
"""The table's top in the cell's frame, m."""
HAND_RADIUS_M = float(HUMAN_SPHERE_RADII[0])
RADIUS_SUM_M = float(ROBOT_SPHERE_RADII[0] + HUMAN_SPHERE_RADII[0])
"""The hand's and the TCP's spheres, radii summed, m."""
PARKED_M = 3.0
"""How far from the TCP the hand waits until the motion starts, m (far beyond every shield's
reach)."""


class CellRun(NamedTuple):
    """One motion in the cell."""

    min_separation_moving_m: float
    """Smallest surface gap, the hand to the TCP sphere, while the TCP moved, m."""
    contact_speed_mps: float
    """The TCP's speed at the first contact of that pair while it moved, m/s; 0 without one."""
    body_min_separation_moving_m: float
    """Smallest gap from the hand to any sphere of the robot while the TCP moved, m."""
    body_contact_speed_mps: float
    """The TCP's speed at the first contact of the hand with any robot sphere while it moved."""
    stop_time_s: float
    """When the stop was issued, from the motion's start, s (the horizon if never)."""
    hand_below_table: bool
    """The hand sphere went below the table's top at some tick before its closest approach."""
    tcp_path_m: NDArray[np.float64]
    """(ticks, 3) TCP centres in the taxonomy's frame (the segment's start at the origin)."""
    hand_path_m: NDArray[np.float64]
    """(ticks, 3) hand centres, the same frame."""


class CellStage:
    """A cell set up for confirmations under ``shield``: the arm settled at the segment's start
    (done once; every run starts from the same state, so runs are deterministic)."""

    def __init__(self, shield: Shield, cfg: AdversaryConfig):
        self.cfg = cfg
        controller = ControllerConfig(
            nominal_speed_mps=cfg.nominal_speed_mps, stopping_time_s=cfg.stopping_time_s
        )
        sim = SimConfig(control_hz=1.0 / cfg.dt_s, sphere_set="effector")
        self.cell = Cell(shield, controller=controller, sim=sim)
        self.start, self.end = (np.array(p, dtype=np.float64) for p in SEGMENT_M)
        u = (self.end - self.start) / np.linalg.norm(self.end - self.start)
        self.rotation = np.column_stack((u, np.cross([0.0, 0.0, 1.0], u), [0.0, 0.0, 1.0]))
        self._parked = self.start - PARKED_M * u
        self.cell.reset(hand=self._parked)
        self.q_start = self.cell.settle_at(self.start)

    def run(self, motion: HandMotion) -> CellRun:
        """Play one motion (a batch of one) from the TCP's first tick at nominal speed."""
        cell, cfg, rot = self.cell, self.cfg, self.rotation
        cell.reset(arm_q=self.q_start, hand=self._parked)
        cell.move_to(self.end)
        zero = [0.0, 0.0, 0.0]
        ramp = round(4.0 * cfg.stopping_time_s / cfg.dt_s)
        for _ in range(ramp):  # the path's ramp up to nominal speed
            cell.tick(self._parked, zero)
            if cell.controller.path_speed >= cfg.nominal_speed_mps - 1e-12:
                break
        else:
            raise RuntimeError("the TCP's path did not reach its nominal speed on the segment")
        for _ in range(round(cfg.stopping_time_s / cfg.dt_s)):  # the servos catch up with it
            cell.tick(self._parked, zero)
        start = self.start
        tcp, _ = cell.tcp()
        # the hand moves in the taxonomy's frame (HandDynamics), placed in the world each tick
        local_p, local_v = HandMotionSpace.hand_start(motion, np.zeros((1, 3)), RADIUS_SUM_M)
        floor = cfg.floor_z_m + float(tcp[2] - start[2])  # the simulator's table, under the TCP
        hand = HandDynamics(motion, (tcp - start) @ rot + local_p, local_v, floor)

        def world():
            return start + hand.p[0] @ rot.T, hand.v[0] @ rot.T

        now = world()  # the hand's pose this tick, in the world
        seen = [now] * (cfg.latency_ticks + 1)
        sep = body_sep = np.inf
        speed_at = body_speed_at = 0.0
        stop_time = cfg.horizon_s
        below, below_before_closest = False, False
        tcps, hands = [], []
        for k in range(round(cfg.horizon_s / cfg.dt_s)):
            t = k * cfg.dt_s
            p_h, v_h = now
            tick = cell.tick(p_h, v_h, seen[0][0], seen[0][1])
            tcps.append(tick.tcp_m)
            hands.append(p_h)
            below |= bool(p_h[2] - HAND_RADIUS_M < TABLE_TOP_M - 1e-9)
            if tick.tcp_speed_mps > cfg.moving_threshold_mps:
                if tick.surface_distance_m < sep:
                    sep, below_before_closest = tick.surface_distance_m, below
                body_sep = min(body_sep, tick.separation_m)
                if tick.surface_distance_m <= 0.0 and speed_at == 0.0:
                    speed_at = tick.tcp_speed_mps
                if tick.separation_m <= 0.0 and body_speed_at == 0.0:
                    body_speed_at = tick.tcp_speed_mps
            if tick.stopped and stop_time == cfg.horizon_s:
                stop_time = t
            tcp_after, _ = cell.tcp()
            hand.step(t, ((tcp_after - start) @ rot)[None, :], cfg.dt_s)
            now = world()
            seen = [*seen[1:], now]
        to_local = (np.array(tcps) - self.start) @ rot, (np.array(hands) - self.start) @ rot
        return CellRun(
            float(sep),
            float(speed_at),
            float(body_sep),
            float(body_speed_at),
            float(stop_time),
            below_before_closest,
            *to_local,
        )


def confirm_in_cell(
    shield: Shield, motions: list[dict[str, float]], cfg: AdversaryConfig
) -> list[CellRun]:
    """Play each motion (physical values, as :meth:`HandMotion.at` gives them) in one cell
    under ``shield`` (a fresh instance: the cell's monitor keeps its state)."""
    stage = CellStage(shield, cfg)
    return [stage.run(HandMotion.one(m)) for m in motions]
