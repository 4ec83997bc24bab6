"""The observation of ``TrayCollab-v0``, built each step from the env's parts on the blocks of
:class:`~ttc_gym.envs.layout.ObsLayout` (the env's class docstring says what each element is)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ttc_gym.envs.layout import ObsLayout
from ttc_gym.envs.partner import PartnerHistory
from ttc_gym.envs.task import Tray
from ttc_gym.sim.cell import Cell, Tick

__all__ = ["Observer"]


class Observer:
    """Turns the cell, the tray and the tracker's reading into the observation.

    Args:
        layout: the observation's blocks.
        criterion_unit: the criterion's full scale: 10 s for TTC, 2 m for the distances, 1 for
            a speed-scaling shield's scale.
        max_episode_s: the episode's time limit, s (for the time left).
    """

    def __init__(self, layout: ObsLayout, criterion_unit: float, max_episode_s: float):
        self.layout, self.unit, self.max_episode_s = layout, criterion_unit, max_episode_s
        self._last_finite = (np.zeros(3), np.zeros(3))

    def reset(self, reading: tuple[NDArray[np.float64], NDArray[np.float64]]) -> None:
        """A new run, whose first reading of the hand is ``reading`` (position, velocity)."""
        self._last_finite = reading

    def observe(
        self,
        cell: Cell,
        tray: Tray,
        tick: Tick | None,
        reading: tuple[NDArray[np.float64], NDArray[np.float64]],
        robot_target: int,
        human_target: int,
        partner: PartnerHistory,
    ) -> NDArray[np.float32]:
        """The observation now: ``tick`` the last control tick (None right after a reset),
        ``reading`` the tracker's, the robot's and the human's targets (-1: none), the
        partner's last seconds."""
        L, unit = self.layout, self.unit
        obs = np.empty(L.size, dtype=np.float64)
        if tick is None:
            obs[L.tcp], obs[L.tcp_velocity] = cell.tcp()
        else:
            obs[L.tcp], obs[L.tcp_velocity] = tick.tcp_m, tick.tcp_velocity_mps
        obs[L.gripper_opening] = cell.controller.gripper_opening
        obs[L.holding] = float(bool(cell.holding))
        obs[L.hand], obs[L.hand_velocity] = self._finite(reading)
        obs[L.filled] = tray.occupancy
        obs[L.robot_may_fill] = tray.robot_may_fill
        obs[L.robot_target] = 0.0
        obs[L.human_target] = 0.0
        if robot_target >= 0:
            obs[L.robot_target.start + robot_target] = 1.0
        if human_target >= 0:
            obs[L.human_target.start + human_target] = 1.0
        obs[L.stopped] = float(cell.monitor.stopped)
        dec = tick.decision if tick is not None else None
        value, margin = (unit, unit) if dec is None else (dec.value, dec.margin)
        if math.isnan(value) or math.isnan(margin):  # invalid input: the shield stopped
            value, margin = 0.0, -unit
        obs[L.criterion] = min(max(value, 0.0), unit) / unit
        obs[L.margin] = min(max(margin, -unit), unit) / unit
        obs[L.time_left] = max(0.0, 1.0 - float(cell.data.time) / self.max_episode_s)
        scalars, closing = partner.features(obs[L.tcp])
        obs[L.partner_speed : L.partner_tcp_closing + 1] = scalars
        obs[L.partner_closing] = closing
        return np.clip(obs, L.low, L.high).astype(np.float32)

    def _finite(self, reading):
        """A reading that is not finite (which stops the robot) is shown as the last finite
        one, so that the observation stays inside its space."""
        p, v = reading
        if np.isfinite(p).all() and np.isfinite(v).all():
            self._last_finite = (p, v)
            return p, v
        last_p, last_v = self._last_finite
        return np.where(np.isfinite(p), p, last_p), np.where(np.isfinite(v), v, last_v)
