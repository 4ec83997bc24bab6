"""The robot's side of a decision: a pick-and-place plan as typed steps, and its executor.

A decision to fill compartment ``k`` becomes, when the gripper is empty, a visit to the next
token of the robot's feeder (above it, down, grasp, wait for the fingers, up) and then a visit
to the compartment (above, down, release, wait, up); the wait decision becomes a move to the safe
pose beside the feeder and a pause. :class:`PlanExecutor` carries the steps out one control tick
at a time, through the cell (whose shield may stop every move), until the decision's outcome:

``"placed"`` (the token is in the compartment), ``"taken"`` (the human filled it first; the
robot keeps its token), ``"resumed"`` (a stop during the step was resolved by the human's resume
command), ``"waited"``, ``"fetched"`` (the fetch decision, when the env has one: the feeder's
next token is in the gripper, no compartment chosen yet), ``"grasp_failed"`` (the token was not
under the gripper; the next decision takes the next token), ``"tray_full"``, ``"time_limit"``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ttc_gym.envs.metrics import StepTotals
from ttc_gym.envs.task import Tray
from ttc_gym.envs.tick_loop import AGAIN, LOOK, SETTLED
from ttc_gym.sim.cell import Cell, Tick

__all__ = [
    "ABOVE_Z",
    "OUTCOMES",
    "READY",
    "Dwell",
    "Grasp",
    "Move",
    "PlanExecutor",
    "Release",
    "Until",
]

ABOVE_Z = 0.12
"""TCP height for travelling above the tray and the feeder, m."""
RELEASE_Z = 0.045
"""TCP height at which a token is let go over a compartment, m."""
GRASP_DZ = 0.004
"""TCP above a token's centre when the gripper closes on it, m."""
READY = (0.32, -0.22, 0.22)
"""The safe pose: beside the robot's feeder, clear of the tray, m."""
SETTLE_TOL_M = 0.003
"""A move is done when the TCP is this close to its goal, at rest, m..."""
SETTLE_MAX_S = 0.5
"""...or when it has been at rest at the segment's end this long, s."""
DWELL_S = 0.2
"""Time for the gripper to close or open, s."""
OUTCOMES = (
    "placed", "taken", "resumed", "waited", "fetched", "grasp_failed", "tray_full", "time_limit",
)  # fmt: skip


@dataclass(frozen=True)
class Move:
    """A straight TCP segment to ``goal`` (m), gripper down, at the speed the shield allows."""

    goal: NDArray[np.float64]


@dataclass(frozen=True)
class Grasp:
    """Close the gripper on the feeder's next token."""


@dataclass(frozen=True)
class Release:
    """Let the token go into ``compartment`` (unless the human filled it first)."""

    compartment: int


@dataclass(frozen=True)
class Dwell:
    """Wait ``seconds`` (the fingers moving)."""

    seconds: float


@dataclass(frozen=True)
class Until:
    """Wait until the simulated time ``time_s``."""

    time_s: float


Step = Move | Grasp | Release | Dwell | Until


def visit(point: NDArray[np.float64], low_z: float, act: Grasp | Release) -> list[Step]:
    """Above ``point``, down to ``low_z`` over it, ``act``, wait for the gripper, back up."""
    above, low = point + (0, 0, ABOVE_Z), point + (0, 0, low_z)
    return [Move(above), Move(low), act, Dwell(DWELL_S), Move(above.copy())]


class PlanExecutor:
    """Turns the robot's decisions into plans and runs them tick by tick.

    Args:
        cell: the running cell.
        tray: the task's tray.
        tokens: the body names of the robot's tokens, in feeder order.
        max_episode_s: the episode's time limit, s.
        wait_s: how long the wait decision waits, s.
        fetch: whether there is a fetch decision (action ``n + 1``: pick the feeder's next token
            and hold it, the compartment chosen at the next decision).
    """

    def __init__(
        self, cell: Cell, tray: Tray, tokens: list[str], max_episode_s, wait_s, fetch=False
    ):
        self.cell, self.tray, self.tokens = cell, tray, tokens
        self.max_episode_s, self.wait_s = max_episode_s, wait_s
        self.fetch_action = tray.n + 1 if fetch else None
        self.dt_s = cell.sim_cfg.dt_s
        self.settled_s = 0.0
        self.run_ticks: Callable | None = None
        """Runs ordinary ticks in one compiled call, or None (the env's
        :class:`~ttc_gym.envs.tick_loop.TickLoop`: ``run``)."""
        self.reset()

    def reset(self) -> None:
        self.next_token = 0  # a token that could not be grasped is skipped next time
        self.segment_index = 0  # counts the segments the TCP started (the humans read it)
        self.target = -1  # the compartment of the decision in progress, or -1
        self.placed = 0  # tokens placed during the current decision
        self.busy = False  # carrying out a fill decision (the fluency metrics' robot activity)

    @property
    def wait_action(self) -> int:
        return self.tray.n

    def plan(self, action: int, t0: float) -> list[Step]:
        """The steps of a decision taken at the simulated time ``t0``."""
        if action == self.wait_action:
            self._move(READY)  # toward the safe pose at once, for wait_s
            return [Until(t0 + self.wait_s)]
        if action == self.fetch_action:
            return visit(self.cell.token_position(self._token()), GRASP_DZ, Grasp())
        steps: list[Step] = []
        if not self.cell.holding:
            steps += visit(self.cell.token_position(self._token()), GRASP_DZ, Grasp())
        return steps + visit(self.tray.centres[action], RELEASE_Z, Release(action))

    def run(self, action: int, t0: float, tick: Callable[[], Tick], step: StepTotals) -> str:
        """Carry out a decision; ``tick`` advances the cell by one control period (the human,
        the tracker, the shield, the metrics into ``step``). Returns the outcome; the target is
        kept only while the decision is still open (a stop resolved, a wait, the time limit)."""
        self.target = action if action < self.tray.n else -1
        self.placed = 0
        self.busy = action < self.tray.n or action == self.fetch_action
        try:
            outcome = self._run(action, t0, tick, step)
        finally:
            self.busy = False
        if outcome in ("placed", "taken"):
            self.target = -1
        return outcome

    def _run(self, action: int, t0: float, tick: Callable[[], Tick], step: StepTotals) -> str:
        for s in self.plan(action, t0):
            if isinstance(s, Grasp):
                ok = self.cell.grasp(self._token())
                self.next_token += 1
                if not ok:
                    return "grasp_failed"
            elif isinstance(s, Release):
                if self.tray.occupancy[s.compartment]:
                    return "taken"
                self.cell.release()
                self.tray.fill(s.compartment)
                self.placed += 1
                self.target = -1
            else:
                if isinstance(s, Move):
                    self._move(s.goal)
                outcome = self._ticks_until_done(s, action, tick, step)
                if outcome:
                    return outcome
        if action == self.wait_action:
            return "waited"
        if action == self.fetch_action:
            return "fetched"
        return "placed" if self.placed else "taken"

    def _ticks_until_done(self, s, action: int, tick, step: StepTotals) -> str | None:
        """Tick until a move settles or a wait ends; an outcome that ends the decision first."""
        cell, tray = self.cell, self.tray
        data, monitor, controller = cell.data, cell.monitor, cell.controller
        end = float(data.time) + s.seconds if isinstance(s, Dwell) else None
        if isinstance(s, Until):
            end = s.time_s
        is_move = isinstance(s, Move)
        self.settled_s = 0.0  # at rest at the segment's end so far (a run of ticks adds to it)
        time_limit = self.max_episode_s - 1e-9
        watch = action if action < tray.n else -1  # the decision's compartment
        run_ticks, python_next = self.run_ticks, False
        until = math.inf if end is None else end
        while True:  # the env's hot loop: names bound once, above
            if tray.full:
                return "tray_full"
            if data.time >= time_limit:
                return "time_limit"
            if watch >= 0 and not self.placed and tray.occupancy[watch]:
                cell.move_to(controller.point())  # hold where it is
                return "taken"
            t = None
            if run_ticks is not None and not python_next:
                # a run of ordinary ticks in one compiled call (each leaves every check here
                # as it was), ended by one that needs Python: the checks first, then that tick
                t = run_ticks(step, s.goal if is_move else None, until, time_limit)
                if t is AGAIN:
                    python_next = True
                    continue
                if t is LOOK:  # the next run begins with the person's look
                    continue
                if t is SETTLED:
                    return None
            python_next = False
            if t is None:
                t = tick()
            if step.resumed:
                return "resumed"
            if monitor.stopped:
                continue
            if is_move:
                if controller.arrived:
                    self.settled_s += self.dt_s
                    # the squared distance summed in this order (a run of ticks sums it so)
                    g, (ex, ey, ez) = s.goal, t.tcp_m.tolist()
                    ex, ey, ez = ex - float(g[0]), ey - float(g[1]), ez - float(g[2])
                    close = ex * ex + ey * ey + ez * ez < SETTLE_TOL_M**2
                    if close or self.settled_s > SETTLE_MAX_S:
                        return None
            elif float(data.time) >= end - 1e-9:
                return None

    def _move(self, goal) -> None:
        self.cell.move_to(goal)
        self.segment_index += 1

    def _token(self) -> str:
        return self.tokens[min(self.next_token, len(self.tokens) - 1)]
