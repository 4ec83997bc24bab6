"""Algorithm 1 of the chapter: the safety-stop loop as a latching state machine.

Each control tick the monitor reads the robot and human state, asks its shield, and publishes the
robot's desired speed: the nominal speed while the shield is clear, 0 from the tick the shield
fires. The stop *latches* (Algorithm 1 leaves its loop, line 2): it holds whatever the shield says
afterwards, until the human gives an explicit resume command (chapter 1.3.3 and 1.5.3).

A resume command is checked on the next tick: if the shield is clear then, the robot resumes at
nominal speed (event ``resumed``); if not, it stays stopped (event ``resume_refused``) and the
command is spent. This is what restarting Algorithm 1 would do (its first tick would stop again)
without a one-tick lurch in between.

While not stopped, the published speed is the nominal speed times the decision's
``speed_scale``: 1 for the stop-only shields, the criterion's scale for the speed-scaling ones
(:mod:`~ttc_gym.safety.scaled`). ``resume="automatic"`` replaces the human's command by ISO/TS
15066's automatic restart: the stop ends at the first tick the shield is clear again (event
``resumed``).
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.registry import make_shield
from ttc_gym.safety.shields import BatchDecision, Shield, ShieldDecision
from ttc_gym.safety.spheres import SphereSet

__all__ = ["RESUME_MODES", "BatchSafetyMonitor", "MonitorEvent", "MonitorOutput", "SafetyMonitor"]

RESUME_MODES: tuple[str, ...] = ("command", "automatic")
"""How a latched stop ends: on the human's command (Algorithm 1) or once the shield is clear."""


class MonitorEvent(str, Enum):
    """What happened at a tick."""

    NONE = "none"
    STOP_ISSUED = "stop_issued"  # a safety-rated monitored stop was issued this tick
    RESUMED = "resumed"  # the human's resume command was accepted this tick
    RESUME_REFUSED = "resume_refused"  # a resume command came while the shield still fired


class MonitorOutput(NamedTuple):
    """One tick of Algorithm 1: the published speed (m/s), the latch, the event, the decision."""

    speed_mps: float
    stopped: bool
    event: MonitorEvent
    decision: ShieldDecision


_NONE = MonitorEvent.NONE
_new_tuple = tuple.__new__


def _shield(shield: Shield | str, params: dict) -> Shield:
    if isinstance(shield, Shield):
        if params:
            raise ValueError(f"shield parameters {sorted(params)} given with a built shield")
        return shield
    return make_shield(shield, **params)


class SafetyMonitor:
    """Algorithm 1 for one robot.

    Args:
        shield: a :class:`~.shields.Shield` or its name for :func:`~.shields.make_shield`.
        nominal_speed_mps: V_rn, the task's nominal speed published while clear, m/s, > 0.
        resume: ``"command"`` (Algorithm 1: the human's resume command) or ``"automatic"``
            (the stop ends once the shield is clear).
        **shield_params: parameters for :func:`make_shield` when ``shield`` is a name.
    """

    def __init__(
        self,
        shield: Shield | str = "ttc",
        nominal_speed_mps: float = 0.2,
        resume: str = "command",
        **shield_params,
    ):
        self.shield = _shield(shield, shield_params)
        self.nominal_speed_mps = _checks.positive("nominal_speed_mps", nominal_speed_mps)
        self.resume = _checks.choice("resume", resume, RESUME_MODES)
        self._automatic = self.resume == "automatic"
        self.reset()

    def reset(self) -> None:
        """Back to Algorithm 1's line 1: not stopped, no resume pending, counters at zero."""
        self.stopped = False
        self.n_stops = 0
        self._resume_pending = False

    def request_resume(self) -> None:
        """The human's resume command; takes effect at the next tick if the shield is clear then.
        Ignored while the robot is not stopped."""
        self._resume_pending = self.stopped

    def step(self, p_r: ArrayLike, v_r: ArrayLike, p_h: ArrayLike, v_h: ArrayLike) -> MonitorOutput:
        """One tick for the robot sphere (p_r m, v_r m/s) and the human sphere (p_h, v_h)."""
        return self.advance(self.shield.decide(p_r, v_r, p_h, v_h))

    def step_sets(self, robot: SphereSet, human: SphereSet) -> MonitorOutput:
        """One tick over whole-body sphere sets (the pair with the smallest margin decides)."""
        return self.advance(self.shield.decide_sets_one(robot, human))

    def advance(self, decision: ShieldDecision) -> MonitorOutput:
        """One tick on a decision of this monitor's shield made by its caller: what
        :meth:`step` and :meth:`step_sets` do once the shield has decided (the whole-body
        cell hands it the decision of the shield's compiled twin,
        :mod:`ttc_gym.sim.compiled_sets`)."""
        event = _NONE
        if self.stopped:
            if self._automatic:
                if not decision.stop:
                    self.stopped = False
                    event = MonitorEvent.RESUMED
            elif self._resume_pending:
                self._resume_pending = False
                if decision.stop:
                    event = MonitorEvent.RESUME_REFUSED
                else:
                    self.stopped = False
                    event = MonitorEvent.RESUMED
        elif decision.stop:
            self.stopped = True
            self.n_stops += 1
            event = MonitorEvent.STOP_ISSUED
        speed = 0.0 if self.stopped else self.nominal_speed_mps * decision.speed_scale
        # tuple.__new__: the NamedTuple's own constructor is Python code (this runs every tick)
        return _new_tuple(MonitorOutput, (speed, self.stopped, event, decision))


class BatchOutput(NamedTuple):
    """One tick of :class:`BatchSafetyMonitor`: arrays of shape (n,)."""

    speed_mps: NDArray[np.float64]
    stopped: NDArray[np.bool_]
    stop_issued: NDArray[np.bool_]
    resumed: NDArray[np.bool_]
    decision: BatchDecision


class BatchSafetyMonitor:
    """Algorithm 1 for ``n`` independent robots (runs of a simulation) advancing together.

    Args:
        shield: a shield or its name.
        n: number of runs, >= 1.
        nominal_speed_mps: V_rn, m/s, > 0.
        resume: one of :data:`RESUME_MODES`, as :class:`SafetyMonitor`.
    """

    def __init__(
        self,
        shield: Shield | str = "ttc",
        n: int = 1,
        nominal_speed_mps: float = 0.2,
        resume: str = "command",
        **shield_params,
    ):
        self.shield = _shield(shield, shield_params)
        self.n = _checks.integer("n", n, 1)
        self.nominal_speed_mps = _checks.positive("nominal_speed_mps", nominal_speed_mps)
        self.resume = _checks.choice("resume", resume, RESUME_MODES)
        self.reset()

    def reset(self) -> None:
        self.stopped = np.zeros(self.n, dtype=bool)
        self.n_stops = np.zeros(self.n, dtype=np.int64)
        self._resume_pending = np.zeros(self.n, dtype=bool)

    def request_resume(self, which: ArrayLike | None = None) -> None:
        """Resume commands for the runs selected by a boolean mask or indices (all if None)."""
        mask = np.zeros(self.n, dtype=bool)
        if which is None:
            mask[:] = True
        else:
            which = np.asarray(which)
            if which.dtype == bool:
                if which.shape != (self.n,):
                    raise ValueError(
                        f"which as a mask must have shape ({self.n},), got {which.shape}"
                    )
                mask = which.copy()
            else:
                mask[self._indices("which", which)] = True
        self._resume_pending |= mask & self.stopped

    def _indices(self, name: str, value: ArrayLike) -> NDArray[np.intp]:
        """Distinct run indices in [0, n) as a 1-D integer array (no negative indices from the
        end, no repeats: each run advances at most once a tick)."""
        idx = np.asarray(value)
        if idx.ndim != 1 or (idx.size and idx.dtype.kind not in "iu"):
            raise ValueError(
                f"{name} must be a 1-D sequence of run indices (integers in [0, {self.n})), "
                f"got {_checks._short(idx)}"
            )
        idx = idx.astype(np.intp)
        if idx.size and (idx.min() < 0 or idx.max() >= self.n):
            raise ValueError(f"{name} holds indices outside [0, {self.n}): {_checks._short(idx)}")
        if np.unique(idx).size != idx.size:
            raise ValueError(f"{name} repeats a run index: {_checks._short(idx)}")
        return idx

    def step(
        self,
        p_r: ArrayLike,
        v_r: ArrayLike,
        p_h: ArrayLike,
        v_h: ArrayLike,
        active: ArrayLike | None = None,
    ) -> BatchOutput:
        """One tick: vectors of shape (n, 3), or (len(active), 3) for the runs in ``active``
        (integer indices; the other runs are not evaluated and keep their state). Outputs have
        the shape of the evaluated runs."""
        decision = self.shield.decide_batch(p_r, v_r, p_h, v_h)
        return self._advance(decision, active)

    def step_sets(
        self, robot: SphereSet, human: SphereSet, active: ArrayLike | None = None
    ) -> BatchOutput:
        """One tick over sphere sets with a leading batch axis of n (or len(active))."""
        return self._advance(self.shield.decide_sets(robot, human), active)

    def _advance(self, decision: BatchDecision, active: ArrayLike | None) -> BatchOutput:
        idx = slice(None) if active is None else self._indices("active", active)
        expected = (self.n,) if active is None else idx.shape
        if decision.stop.shape != expected:
            raise ValueError(f"expected a batch of shape {expected}, got {decision.stop.shape}")
        stopped = self.stopped[idx].copy()  # the output must not alias the state
        asked = stopped if self.resume == "automatic" else self._resume_pending[idx]
        resumed = asked & ~decision.stop
        stopped &= ~resumed
        self._resume_pending[idx] = False
        stop_issued = ~stopped & decision.stop
        stopped |= stop_issued
        self.stopped[idx] = stopped
        self.n_stops[idx] += stop_issued
        speed = np.where(stopped, 0.0, self.nominal_speed_mps * decision.scale)
        return BatchOutput(speed, stopped, stop_issued, resumed, decision)
