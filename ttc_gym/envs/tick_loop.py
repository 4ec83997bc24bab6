"""Runs of the env's ordinary ticks in one compiled call, the same states to the bit.

Most of an episode's 100 Hz ticks change nothing but numbers: the reactive co-worker follows
its path (or holds still), its velocity noise moves the hand, the cell ticks with the shield
clear, and the metrics, the fluency counters and the partner history add up. Measured over
``nearest`` episodes at high and medium interaction (TTC), 79-80 % of the ticks are such, in
runs of 9.5-10 ticks on average; the rest are the person's looks at the robot (every 0.1-0.3
s), a reach that starts or ends, a stop and the ticks while stopped, the lamp changing, and the
ticks after the TCP arrives. :func:`run_ticks` runs such a run in one call; the env's Python
takes every other tick, and the last tick of a run wherever what follows it needs Python (an
event of the monitor, the lamp, a contact, an arrival, the end of a wait). A run also takes a
tick that begins with the person's look: the look is Python's
(:meth:`~ttc_gym.humans.reactive.ReactiveCoWorker.perceive`, done before the run), the rest of
the tick the run's where the look left the person on a path, holding, or waiting for a free
path between two looks; a look that changes only numbers is the kernel's
(:func:`look_in_run`). The ticks of a safety stop are run too (the monitor's state handed to
the whole tick, the person's resume command held back as its ``wants_resume`` holds it; the
command itself, the lamp seen and the resume are Python's). With these, about 97 % of the
ticks of ``perf_env``'s episodes are in runs.

Each step of a tick is the Python path's operation for operation, in its order (the
co-worker's :meth:`~ttc_gym.humans.reactive.ReactiveCoWorker.step` on its path or holding, its
noise, :class:`~ttc_gym.humans.paths.PathFollower`'s minimum-jerk timing, the cell's whole tick
of :data:`~ttc_gym.sim.compiled_tick.WHOLE`, :meth:`~ttc_gym.envs.metrics.EpisodeMetrics.record`,
the fluency records and :meth:`~ttc_gym.envs.partner.PartnerHistory.update`), so the states are
the Python path's to the bit; ``tests/envs/test_tick_loop.py`` checks whole episodes against it.
The simulated time is advanced as MuJoCo advances it (the timestep added once a substep) and
checked against MuJoCo's after each run.

:class:`TickLoop` decides when a run may start (the reactive co-worker itself, a tracker
without noise or latency, the cell's tick in one compiled call, no ``on_tick`` callback, an env
and a cell whose tick is not overridden), packs the states into arrays and writes them back.
``TrayCollabEnv.tick_loop = False`` (or ``TTC_GYM_COMPILED_TICK=0``) keeps every tick in
Python.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from ttc_gym.envs.partner import SAMPLE_TICKS
from ttc_gym.humans.base import HumanStep
from ttc_gym.humans.kernels import look_at_spheres, polyline_clearance, robot_heading
from ttc_gym.humans.reactive import (
    LOOKAHEAD_S,
    MOVING_MPS,
    PATIENCE_S,
    PAUSE_FRACTION,
    RAMP_S,
    STARTLE_RANGE_M,
    ReactiveCoWorker,
)
from ttc_gym.safety.monitor import MonitorEvent
from ttc_gym.sim import compiled_tick
from ttc_gym.sim.compiled_tick import CELL_ARRAYS, DONE, EVENT_NONE
from ttc_gym.utils.jit import f8_1, specialize
from ttc_gym.utils.jit import njit as _jit

__all__ = ["TickLoop", "run_ticks"]

_PATH = CELL_ARRAYS.index("path")
_SEPS = CELL_ARRAYS.index("seps")

# why a run ended (run_ticks' second result)
NOT_ORDINARY, AFTER_LAST, TIME_UP, FULL, MOVE_DONE, LOOK_DUE = 0, 1, 2, 3, 4, 5
"""The next tick needs Python; the last tick run needs Python after it (returned undone: the
caller completes it); the time limit is reached (the caller's checks end the decision); the
run reached its length; the move settled at its goal (the plan's step is done); the next tick
begins with the person's look (Python's, then another run may take the tick)."""

# cw: the co-worker's numbers
_POS, _OFF, _FACTOR, _GOAL, _TAU, _LEN, _DUR, _DT = 0, 3, 6, 7, 8, 9, 10, 11
_LOOK, _STARTLE, _HOLD_T, _HOLD_S, _STD, _LEAK, _FDT, _RAMP = 12, 13, 14, 15, 16, 17, 18, 19
_WAITED, _SEEN_T, _CAUTION, _COMFORT, _COMFORT_V, _GAIN, _LATENCY, _HAND_R = range(20, 28)
_MARGIN, _PATH_CLEAR, _UX, _UY, _SEG_LEN, _ROBOT_V = range(28, 34)
_SINCE, _LAST_SEP, _REACTION, _WITHDRAW_M = range(34, 38)
_CW = 38
# ci: its flags
_MODE, _BLOCKED, _LAPSE, _WITHDRAW, _SLOWED, _HOLD_ACTIVE, _NOISE_K, _KIND = range(8)
_HAS_SEEN, _ENCOUNTER, _TARGET, _FILLED, _CONTENDED, _LOOKED = range(8, 14)
_IN_STOP, _BESIDE, _HAS_SINCE = range(14, 17)
_CI = 17
KIND_NONE, KIND_COMPARTMENT, KIND_WITHDRAW, KIND_OTHER = 0, 1, 2, 3
"""The kind of the plan's head as a look reads it: a hold, a reach for a compartment, a
withdrawal, another reach (the feeder, the rest)."""
NO_CONTENTION = -2  # ci[_CONTENDED] with no compartment contended (a target is >= -1)
REACH, HOLD, WAIT = 1, 2, 3
"""The co-worker's modes a run takes: on its path, holding, and waiting for a free path (a reach
with no path, between two looks)."""
# acc: the env's numbers
_TIME, _STEP, _LIMIT, _END, _MOVING, _TICK_S, _T_MOVING, _MIN_MOVING, _STEP_MIN = range(9)
_PERSON, _FLU, _STEP_FLU, _ARM_REACH, _SETTLED, _GOAL_P, _TOL2, _SETTLE_MAX = (
    9,
    10,
    16,
    22,
    23,
    24,
    27,
    28,
)
_T_STOPPED = 29
_ACC = 30
# ai: its flags
_IS_MOVE, _BUSY, _PENDING, _HAVE_PREV, _LAMP, _P_TICK, _N, _SAMPLE = range(8)
_AI = 8
# last: the last tick's numbers
_HAND, _HAND_V, _TCP, _TCP_V, _VALUE, _THRESHOLD, _SPEED, _T0 = 0, 3, 6, 9, 12, 13, 14, 15
_LAST = 16
# lasti: its integers
_OUTCOME, _RI, _HI, _STOPPED, _PEND, _EVENT, _LAMP_OUT, _ACTIVE, _WAITING = range(9)
_LASTI = 9


@_jit
def _on_path(cum, length, tau):
    """Where :class:`~ttc_gym.humans.paths.PathFollower`'s ``at`` finds phase ``tau`` on its
    path of ``length`` (m, cumulative lengths ``cum``): ``(i, right, f)``, the point
    ``pts[i] + (pts[i + 1] - pts[i]) * f``, ``right`` the ``bisect_right`` of its arc length
    in ``cum`` (its minimum-jerk timing, as the follower computes it)."""
    u = tau if not (tau < 0.0) else 0.0
    u = 1.0 if u > 1.0 else u
    s = length * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    k = cum.shape[0]
    right = 0  # bisect_right(cum, s)
    while right < k and not (s < cum[right]):
        right += 1
    i = right - 1
    i = 0 if i < 0 else i
    i = k - 2 if k - 2 < i else i
    seg = cum[i + 1] - cum[i]
    f = (s - cum[i]) / seg if seg > 1e-12 else 0.0
    return i, right, f


@_jit
def _remaining(pts, cum, length, tau):
    """:attr:`~ttc_gym.humans.paths.PathFollower.remaining`: the path ahead from the point at
    phase ``tau`` (its ``at``), (j, 3)."""
    i, right, f = _on_path(cum, length, tau)
    k = cum.shape[0]
    first = right if right < k - 1 else k - 1
    rem = np.empty((k - first + 1, 3))
    for j in range(3):
        rem[0, j] = pts[i, j] + (pts[i + 1, j] - pts[i, j]) * f
    for r in range(first, k):
        for j in range(3):
            rem[r - first + 1, j] = pts[r, j]
    return rem


@_jit
def look_in_run(cw, ci, c, last, radii, comps, seen, both_out, bubble_out, bare_out, pts, cum, t):
    """The person's look at the robot (:meth:`~ttc_gym.humans.reactive.ReactiveCoWorker._look`,
    the robot not stopped, no startle under way) where it changes only numbers: its state
    advanced and True, or False with nothing changed where the look needs Python (a
    compartment filled meanwhile, a chance of a startle, giving way, the robot heading for
    the person's compartment, no robot spheres, a wait's look). ``c``: the robot's spheres at
    the last tick (its ``Tick.robot_spheres_m``), ``last``: that tick's numbers (its TCP)."""
    mode, kind = ci[_MODE], ci[_KIND]
    m = radii.shape[0]
    if mode == WAIT or m == 0 or c.shape[0] != m or ci[_IN_STOP]:
        return False
    if kind == KIND_COMPARTMENT and ci[_FILLED]:
        return False
    fresh = ci[_HAS_SEEN] != 0 and t > cw[_SEEN_T]
    o = _OFF
    hand = np.empty(3)
    hand[0], hand[1], hand[2] = cw[0] + cw[o], cw[1] + cw[o + 1], cw[2] + cw[o + 2]
    gain = cw[_GAIN] if t < cw[_CAUTION] else 1.0
    both, bubble, bare, robot_v, comfort, i, gap, _, _, _, closing = look_at_spheres(
        c, seen if fresh else c, t - cw[_SEEN_T] if fresh else 0.0, radii, hand, cw[_HAND_R],
        cw[_COMFORT], cw[_COMFORT_V], gain, MOVING_MPS, PAUSE_FRACTION, LOOKAHEAD_S,
    )  # fmt: skip
    encounter = ci[_ENCOUNTER] != 0
    if gap > 1.5 * STARTLE_RANGE_M:
        encounter = False
    elif gap < STARTLE_RANGE_M and closing > MOVING_MPS and not encounter:
        return False  # a chance of a startle: the person's generator draws
    blocked, factor_goal = ci[_BLOCKED] != 0, cw[_GOAL]
    slowed = ci[_SLOWED] != 0
    if ci[_LAPSE] or kind == KIND_WITHDRAW:
        slowed = False
    elif closing > MOVING_MPS and gap < 0.6 * comfort:
        return False  # giving way: a withdrawal
    elif kind == KIND_NONE:
        slowed = False
    else:
        if kind == KIND_COMPARTMENT and ci[_CONTENDED] != ci[_TARGET]:
            heading = robot_heading(
                cw[_UX], cw[_UY], last[_TCP], last[_TCP + 1], comps, cw[_SEG_LEN]
            )
            if heading == ci[_TARGET]:
                return False  # contention: to insist or to yield, drawn
        # a reach (a hold's kind is none, a wait's look is Python's): its path ahead
        rem = _remaining(pts, cum, cw[_LEN], cw[_TAU])
        if not blocked:
            a, b = cw[_HAND_R] + 0.5 * cw[_MARGIN], cw[_PATH_CLEAR] - 0.005
            need = b if b < a else a  # Python's min(a, b)
            if polyline_clearance(rem, both, bubble) < need:
                blocked = True
        near = robot_v > MOVING_MPS and gap < comfort
        heading_to = False
        if near and rem.shape[0] >= 2:
            dx, dy, dz = rem[1, 0] - rem[0, 0], rem[1, 1] - rem[0, 1], rem[1, 2] - rem[0, 2]
            ex, ey, ez = c[i, 0] - rem[0, 0], c[i, 1] - rem[0, 1], c[i, 2] - rem[0, 2]
            heading_to = (dx * ex + dy * ey) + dz * ez > 0.0
        if heading_to:
            pause = PAUSE_FRACTION * comfort
            g = (gap - pause) / (comfort - pause)
            g = 0.0 if g < 0.0 else g  # Python's max(g, 0.0)
            factor_goal = 1.0 if g > 1.0 else g  # Python's min(g, 1.0)
        else:
            factor_goal = 1.0
        slowed = factor_goal < 1.0
    # committed
    ci[_LOOKED] += 1
    cw[_LOOK] = t + cw[_LATENCY]
    _copy_rows(c, seen)
    ci[_HAS_SEEN], cw[_SEEN_T] = 1, t
    _copy_rows(both, both_out)
    for j in range(both.shape[0]):
        bubble_out[j], bare_out[j] = bubble[j], bare[j]
    cw[_ROBOT_V], ci[_ENCOUNTER] = robot_v, encounter
    ci[_BLOCKED], ci[_SLOWED], cw[_GOAL] = blocked, slowed, factor_goal
    return True


@_jit
def coworker_tick(cw, ci, pts, cum, noise, t):
    """The reactive co-worker's tick on its path, holding or waiting (and, in a stop, its
    resume command held back), where it is ordinary: ``(True,
    hand (3), velocity (3), active, waiting)`` with its state advanced, or ``(False, ...)`` with
    nothing changed where the tick needs its Python (a look, a startle, a reach that ends or is
    given up, a hold that ends, a wait that runs out of patience, a new block of noise)."""
    z = (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False)
    if t >= cw[_LOOK] - 1e-9 or t >= cw[_STARTLE]:
        return z
    mode, dt = ci[_MODE], cw[_DT]
    if cw[_STD] > 0 and ci[_NOISE_K] == noise.shape[0]:
        return z
    if mode == REACH:
        if ci[_BLOCKED]:
            goal = 0.0
        elif ci[_LAPSE] or ci[_WITHDRAW]:
            goal = 1.0
        else:
            goal = cw[_GOAL]
        step = dt / cw[_RAMP]
        d = goal - cw[_FACTOR]
        d = -step if -step > d else d  # max(d, -step)
        d = step if step < d else d  # min(.., step)
        factor = cw[_FACTOR] + d
        waiting = ci[_WITHDRAW] != 0 or (
            (ci[_BLOCKED] != 0 or ci[_SLOWED] != 0) and ci[_LAPSE] == 0
        )  # fmt: skip
        if ci[_BLOCKED] and factor <= 0.05:
            return z
        x = cw[_TAU] + factor * cw[_FDT] / cw[_DUR]  # the path's own tick
        tau = x if x < 1.0 else 1.0
        if tau >= 1.0 - 1e-12:
            return z
        # PathFollower.at(tau), then advance's velocity
        length = cw[_LEN]
        i, _, f = _on_path(cum, length, tau)
        ax, ay, az = pts[i, 0], pts[i, 1], pts[i, 2]
        dx, dy, dz = pts[i + 1, 0] - ax, pts[i + 1, 1] - ay, pts[i + 1, 2] - az
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        n = 1.0 if n == 0.0 else n
        px, py, pz = ax + dx * f, ay + dy * f, az + dz * f
        speed = length * 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) * factor / cw[_DUR]
        vx, vy, vz = dx / n * speed, dy / n * speed, dz / n * speed
        active = True
    elif mode == HOLD:
        hold_t = cw[_HOLD_T] + dt
        if hold_t >= cw[_HOLD_S] - 1e-9:
            return z
        px, py, pz = cw[_POS], cw[_POS + 1], cw[_POS + 2]
        vx, vy, vz = 0.0, 0.0, 0.0
        active, waiting = ci[_HOLD_ACTIVE] != 0, False
    elif mode == WAIT:  # no free path: waiting in place until the next look tries again
        waited = cw[_WAITED] + dt
        if waited > PATIENCE_S and ci[_KIND] == KIND_COMPARTMENT:
            return z
        px, py, pz = cw[_POS], cw[_POS + 1], cw[_POS + 2]
        vx, vy, vz = 0.0, 0.0, 0.0
        active, waiting = False, True
    else:
        return z
    has_since, since = ci[_HAS_SINCE], cw[_SINCE]
    if ci[_IN_STOP]:  # wants_resume: the resume command (ResumePolicy), which needs Python
        if ci[_BESIDE] or cw[_LAST_SEP] < cw[_WITHDRAW_M]:  # work beside it, or too near
            has_since = 0
        else:
            since = since if has_since else t
            if t - since >= cw[_REACTION] - 1e-9:
                return z  # the command given
            has_since = 1
    # committed: the tick is ordinary
    ci[_HAS_SINCE], cw[_SINCE] = has_since, since
    if mode == REACH:
        cw[_FACTOR], cw[_TAU] = factor, tau
    elif mode == HOLD:
        cw[_HOLD_T] = hold_t
    else:
        cw[_WAITED] = waited
    cw[_POS], cw[_POS + 1], cw[_POS + 2] = px, py, pz
    nx = ny = nz = 0.0
    if cw[_STD] > 0:
        j = ci[_NOISE_K]
        nx, ny, nz = noise[j, 0], noise[j, 1], noise[j, 2]
        ci[_NOISE_K] = j + 1
        leak = cw[_LEAK]
        ox, oy, oz = cw[_OFF], cw[_OFF + 1], cw[_OFF + 2]
        cw[_OFF] = ox + (nx - leak * ox) * dt
        cw[_OFF + 1] = oy + (ny - leak * oy) * dt
        cw[_OFF + 2] = oz + (nz - leak * oz) * dt
    hx, hy, hz = px + cw[_OFF], py + cw[_OFF + 1], pz + cw[_OFF + 2]
    return True, hx, hy, hz, vx + nx, vy + ny, vz + nz, active, waiting


@_jit
def _copy_rows(src, dst):
    """``dst[:, :] = src`` for two (n, 3) arrays (written out: a slice assignment compiles its
    shape checks and their error, about 0.7 s)."""
    for i in range(dst.shape[0]):
        dst[i, 0], dst[i, 1], dst[i, 2] = src[i, 0], src[i, 1], src[i, 2]


@_jit
def _fluency(acc, at, busy, active, waiting, dt):
    """:meth:`~ttc_gym.envs.metrics.Fluency.record` on acc[at:at + 6]: total, robot idle,
    human idle, concurrent, functional delay, human wait."""
    acc[at] += dt
    if busy:
        if active:
            acc[at + 3] += dt
        else:
            acc[at + 2] += dt
    else:
        acc[at + 1] += dt
        if not active:
            acc[at + 2] += dt
            acc[at + 4] += dt
    if waiting:
        acc[at + 5] += dt


_WHOLE_TICK = None  # each entry's own (RUN_TICKS)


def _run(
    tab, iv, cw, ci, pts, cum, noise, acc, ai, last, lasti, body, samples, radii, comps, seen,
    both, bubble, bare,
):  # fmt: skip
    """Up to ``ai[_N]`` ordinary ticks (module docstring) through the cell's whole tick
    ``whole`` (an entry of :data:`~ttc_gym.sim.compiled_tick.WHOLE`, with its ``tab`` and
    ``iv``; :data:`RUN_TICKS` holds one kernel for each). Returns ``(ticks, why, n_samples)``:
    the ticks run, why the run ended (:data:`NOT_ORDINARY` ...), the partner history's
    samples written to ``samples``. With :data:`AFTER_LAST` the last tick is done in the
    kernel up to the cell's result (``last``, ``lasti``, ``body``); its bookkeeping is the
    caller's."""
    n_samples = 0
    dt, substeps = acc[_TICK_S], iv[3]
    seps, path = f8_1(tab, _SEPS), f8_1(tab, _PATH)
    for n in range(ai[_N]):
        t = acc[_TIME]
        if t >= acc[_LIMIT]:
            return n, TIME_UP, n_samples
        look = n > 0 and t >= cw[_LOOK] - 1e-9 and t < cw[_STARTLE]  # (at 0: Python's)
        if look and not look_in_run(
            cw, ci, body, last, radii, comps, seen, both, bubble, bare, pts, cum, t
        ):  # a look that needs Python
            return n, LOOK_DUE, n_samples
        ok, hx, hy, hz, hvx, hvy, hvz, active, waiting = coworker_tick(cw, ci, pts, cum, noise, t)
        if not ok:
            return n, NOT_ORDINARY, n_samples
        stopped = ci[_IN_STOP] != 0  # the run's ticks are all in a stop, or none is
        r = _WHOLE_TICK(
            tab, iv, hx, hy, hz, True, hx, hy, hz, hvx, hvy, hvz, stopped, ai[_PENDING] != 0,
            ai[_HAVE_PREV] != 0, acc[_ARM_REACH],
        )  # fmt: skip
        outcome = r[0]
        if outcome != compiled_tick.BEGUN:
            ai[_HAVE_PREV] = 1  # the kernel made this tick's sets (on the whole body)
        after = t
        for _ in range(substeps):
            after += acc[_STEP]
        acc[_TIME] = after
        px, py, pz, vx, vy, vz = r[2], r[3], r[4], r[5], r[6], r[7]
        sep, arm = seps[0], seps[1]
        cw[_LAST_SEP] = sep  # what the person sees of this tick at the next
        plain = (
            outcome == DONE and r[14] == EVENT_NONE and r[12] == stopped
            and r[13] == (ai[_PENDING] != 0) and r[16] == ai[_LAMP] and sep > 0.0 and arm > 0.0
        )  # fmt: skip
        settled = False
        if plain and not stopped:  # the plan's checks (skipped in a stop, as the plan does)
            if ai[_IS_MOVE]:
                if path[1] - path[0] <= 1e-9 and path[2] == 0.0:  # arrived: the plan's check
                    acc[_SETTLED] += dt
                    ex, ey, ez = px - acc[_GOAL_P], py - acc[_GOAL_P + 1], pz - acc[_GOAL_P + 2]
                    close = ex * ex + ey * ey + ez * ez < acc[_TOL2]
                    settled = close or acc[_SETTLED] > acc[_SETTLE_MAX]
            else:
                plain = not (after >= acc[_END] - 1e-9)
        # the last tick run, for the env's record of it (or for the caller to complete)
        last[_HAND], last[_HAND + 1], last[_HAND + 2] = hx, hy, hz
        last[_HAND_V], last[_HAND_V + 1], last[_HAND_V + 2] = hvx, hvy, hvz
        last[_TCP], last[_TCP + 1], last[_TCP + 2] = px, py, pz
        last[_TCP_V], last[_TCP_V + 1], last[_TCP_V + 2] = vx, vy, vz
        last[_VALUE], last[_THRESHOLD], last[_SPEED], last[_T0] = r[8], r[9], r[15], t
        lasti[_RI], lasti[_HI] = r[10], r[11]
        _copy_rows(r[1], body)
        if not plain:  # the caller completes this tick
            lasti[_OUTCOME] = outcome
            lasti[_STOPPED], lasti[_PEND], lasti[_EVENT] = r[12], r[13], r[14]
            lasti[_LAMP_OUT], lasti[_ACTIVE], lasti[_WAITING] = r[16], active, waiting
            return n + 1, AFTER_LAST, n_samples
        # EpisodeMetrics.record: no event, no contact
        if stopped:
            acc[_T_STOPPED] += dt
        moving = math.sqrt(vx * vx + vy * vy + vz * vz) > acc[_MOVING]
        if moving:
            acc[_T_MOVING] += dt
            if sep < acc[_MIN_MOVING]:
                acc[_MIN_MOVING] = sep
        if sep < acc[_STEP_MIN]:
            acc[_STEP_MIN] = sep
        person = sep if sep < arm else arm
        if person < acc[_PERSON]:
            acc[_PERSON] = person
        # record_team: the episode's fluency, then the step's
        busy = ai[_BUSY] != 0 and not stopped
        _fluency(acc, _FLU, busy, active, waiting, dt)
        _fluency(acc, _STEP_FLU, busy, active, waiting, dt)
        # PartnerHistory.update (the sensed hand: the tracker passes it through)
        ai[_P_TICK] += 1
        if ai[_P_TICK] == ai[_SAMPLE]:
            ai[_P_TICK] = 0
            samples[n_samples, 0], samples[n_samples, 1], samples[n_samples, 2] = hx, hy, hz
            n_samples += 1
        if settled:
            return n + 1, MOVE_DONE, n_samples
    return ai[_N], FULL, n_samples


RUN_TICKS = {
    whole: specialize(
        _run,
        f"ticks_{whole.__name__[len('whole_') :]}",
        f":func:`run_ticks` through :func:`~ttc_gym.sim.compiled_tick.{whole.__name__}`.",
        _WHOLE_TICK=whole,
    )
    for whole in compiled_tick.WHOLE.values()
}
"""The run of ordinary ticks for each of the cell's whole ticks
(:data:`~ttc_gym.sim.compiled_tick.WHOLE`): :func:`_run` with its own whole tick
(:func:`~ttc_gym.utils.jit.specialize`)."""


def run_ticks(whole, tab, iv, *arrays):
    """Up to ``ai[_N]`` ordinary ticks through the cell's whole tick ``whole`` (an entry of
    :data:`~ttc_gym.sim.compiled_tick.WHOLE`, with its ``tab`` and ``iv``): :data:`RUN_TICKS`'
    kernel for it. Returns ``(ticks, why, n_samples)``."""
    return RUN_TICKS[whole](tab, iv, *arrays)


_LAMP_CODES = {"clear": 0, "warning": 1, "stopped": 2}
_KINDS = {"compartment": KIND_COMPARTMENT, "withdraw": KIND_WITHDRAW}
AGAIN = object()
"""What :meth:`TickLoop.run` returns when it ran ticks and ended before one that needs Python:
the caller's checks come first, then a tick in Python."""
SETTLED = object()
"""What :meth:`TickLoop.run` returns when its last tick settled the move at its goal."""
LOOK = object()
"""What :meth:`TickLoop.run` returns when it ran ticks and the next begins with the person's
look: the caller's checks come first, then another run (which looks first)."""


class TickLoop:
    """Runs of ordinary ticks for one env (module docstring): :meth:`run` in the plan's tick
    loop, in place of the env's ``_tick``."""

    def __init__(self, env, base_tick, max_ticks: int = 256):
        self.env = env
        self._base_tick = base_tick  # the env class's own _tick
        self.enabled = compiled_tick.enabled()
        self.max_ticks = max_ticks
        self.cw, self.ci = np.zeros(_CW), np.zeros(_CI, dtype=np.int64)
        self.acc, self.ai = np.zeros(_ACC), np.zeros(_AI, dtype=np.int64)
        self.last, self.lasti = np.zeros(_LAST), np.zeros(_LASTI, dtype=np.int64)
        self.samples = np.zeros((max_ticks // SAMPLE_TICKS + 1, 3))
        self.body = np.zeros((len(env.cell._body_sites), 3))
        self._no_noise = np.zeros((0, 3))
        self._one = np.zeros(1)
        self._no_path = np.zeros((2, 3))
        self._radii_of = None  # the layout's robot radii the look's buffers are for
        self._radii_f64 = np.zeros(0)  # (they, as the kernel reads them)
        self.seen = np.zeros((0, 3))  # the look's buffers: the spheres seen, the obstacles
        self.both, self.bubble, self.bare = np.zeros((0, 3)), np.zeros(0), np.zeros(0)
        from ttc_gym.envs import plan  # (which imports this module)

        self._settle = (plan.SETTLE_TOL_M**2, plan.SETTLE_MAX_S)
        self.ticks = 0
        """The ticks run in compiled runs so far (for benchmarks and tests)."""

    def _radii(self, hm) -> np.ndarray:
        """The robot's sphere radii the person sees (its layout's), the look's buffers sized
        for them."""
        radii = hm.layout.robot_radii_m
        if radii is not self._radii_of:
            self._radii_of = radii
            self._radii_f64 = np.ascontiguousarray(radii, dtype=np.float64)
            m = len(radii)
            self.seen = np.zeros((m, 3))
            self.both, self.bubble = np.zeros((2 * m, 3)), np.zeros(2 * m)
            self.bare = np.zeros(2 * m)
        return self._radii_f64

    def _eligible(self):
        """The cell's whole-tick call where a run may start now, else None."""
        env = self.env
        cell, hm = env.cell, env.human_model
        if not (
            self.enabled
            and type(hm) is ReactiveCoWorker
            and env.on_tick is None
            and env.tracker.noise_std_m == 0.0
            and env.tracker.latency_ticks == 0
            and type(env)._tick is self._base_tick  # the env's own tick, not a stand-in
            and type(cell).tick is _CELL_TICK
            and not env.metrics.in_contact
            and not env.metrics.arm_in_contact
            and hm.startle is None
        ):
            return None
        whole = cell._whole_tick(cell.monitor)
        return whole if type(whole) is partial else None  # not a benchmark's timed stand-in

    def run(self, step, goal, end: float, time_limit: float):
        """Run ordinary ticks of a move to ``goal`` (m; None: a wait until ``end``, s) before
        ``time_limit`` (s). A look of the person's due now is taken first (Python's, as the
        co-worker's step begins with it). Returns the last tick
        (:class:`~ttc_gym.sim.tick.Tick`) when the run ended on one whose aftermath needs
        Python (completed here, as the env's own tick would); :data:`SETTLED` when its last
        tick settled the move (the plan's ``settled_s`` advanced as its own check does);
        :data:`LOOK` when it ran ticks and the next begins with a look; :data:`AGAIN` when it
        ran ticks and the next needs Python or the time is up; None when it ran none (the
        caller ticks in Python)."""
        whole = self._eligible()
        if whole is None:
            return None
        env = self.env
        hm, cell = env.human_model, env.cell
        stopped = cell.monitor.stopped
        if env.data.time >= hm.next_look - 1e-9 or hm.lamp != stopped:
            # the tick's look (and the lamp seen), as the co-worker's step begins with them
            # (Python's: the look may replan, yield, withdraw or startle); the rest of the tick
            # may be a run's
            hm.perceive(env._world())
        item = hm.plan[0]
        follower = hm.follower
        cw, ci = self.cw, self.ci
        if item[0] == "reach":
            ci[_KIND] = _KINDS.get(item[2], KIND_OTHER)
        else:
            ci[_KIND] = KIND_NONE
        if item[0] == "reach" and follower is None:
            if hm.looks != hm.failed_look:  # a new look: the reach tries to start (Python)
                return None
            ci[_MODE] = WAIT
            cw[_WAITED] = hm.waited_s
            pts, cum = self._no_path, self._one
        elif item[0] == "reach":
            ci[_MODE] = REACH
            pts, cum = follower._array, follower._cum
            cw[_TAU], cw[_LEN], cw[_DUR], cw[_FDT] = (
                follower.tau,
                follower.length,
                follower.duration_s,
                follower.dt_s,
            )
            ci[_WITHDRAW] = item[2] == "withdraw"
            cw[_FACTOR] = hm.factor
        else:
            ci[_MODE] = HOLD
            pts, cum = self._no_path, self._one
            cw[_HOLD_T], cw[_HOLD_S] = hm.hold_t, item[1]
            ci[_HOLD_ACTIVE] = item[2] != "choose"
        ci[_BLOCKED], ci[_LAPSE], ci[_SLOWED] = hm.blocked, hm.lapse, hm.slowed
        cw[_GOAL] = hm.factor_goal
        # in a stop: what the resume command waits for (wants_resume)
        ci[_IN_STOP] = stopped
        if stopped:
            clock, last_tick = hm._resume, env._last_tick
            ci[_BESIDE] = hm._work_beside_robot()  # (constant while the plan's head is)
            ci[_HAS_SINCE] = clock.since is not None
            cw[_SINCE] = 0.0 if clock.since is None else clock.since
            cw[_LAST_SEP] = math.inf if last_tick is None else last_tick.separation_m
            cw[_REACTION], cw[_WITHDRAW_M] = clock.policy.reaction_time_s, clock.policy.withdraw_m
        # what a look reads (look_in_run)
        radii = self._radii(hm)
        p, ctl = hm.person, cell.controller
        target = hm.target
        ci[_LOOKED], ci[_ENCOUNTER] = 0, hm.encounter
        ci[_TARGET], ci[_FILLED] = target, target >= 0 and bool(env.tray.occupancy[target])
        ci[_CONTENDED] = NO_CONTENTION if hm.contended is None else hm.contended[0]
        if hm.seen is not None and len(hm.seen) == len(self.seen):
            ci[_HAS_SEEN] = 1
            self.seen[:] = hm.seen
        else:
            ci[_HAS_SEEN] = 0
        u = ctl.direction
        cw[_SEEN_T : _ROBOT_V + 1] = (
            hm.seen_t, hm.caution_until, p.comfort_m, p.comfort_speed_s, p.caution_gain,
            p.correction_latency_s, hm.layout.hand_radius_m, p.margin_m, hm.path_clear,
            float(u[0]), float(u[1]), float(ctl.length), hm.robot_speed,
        )  # fmt: skip
        pos, off = hm.pos, hm.offset
        cw[0:6] = (pos[0], pos[1], pos[2], off[0], off[1], off[2])
        cw[_DT], cw[_LOOK], cw[_STARTLE] = hm.dt_s, hm.next_look, hm.startle_at
        cw[_STD], cw[_LEAK], cw[_RAMP] = hm.noise_std_mps, hm.noise_leak_per_s, RAMP_S
        noise = self._no_noise
        if hm.noise_std_mps > 0:
            noise = hm._noise_array
            ci[_NOISE_K] = hm._noise_k
        met, partner, data, mon = env.metrics, env.partner, env.data, cell.monitor
        acc, ai = self.acc, self.ai
        acc[0:10] = (
            data.time, env.model.opt.timestep, time_limit, end, env.moving_threshold_mps,
            env.dt_s, met.time_moving_s, met.min_separation_moving_m, step.min_separation_m,
            met.episode_min_separation_person_m,
        )  # fmt: skip
        f, g = met.fluency, step.fluency
        if goal is not None:
            acc[_GOAL_P : _GOAL_P + 3] = (float(goal[0]), float(goal[1]), float(goal[2]))
        acc[_SETTLED], acc[_TOL2], acc[_SETTLE_MAX] = env.plan.settled_s, *self._settle
        acc[_T_STOPPED] = met.time_stopped_s
        acc[_FLU : _ARM_REACH + 1] = (
            f.total_s, f.robot_idle_s, f.human_idle_s, f.concurrent_s, f.functional_delay_s,
            f.human_wait_s, g.total_s, g.robot_idle_s, g.human_idle_s, g.concurrent_s,
            g.functional_delay_s, g.human_wait_s, cell._arm_reach,
        )  # fmt: skip
        ai[:] = (
            goal is not None, env.plan.busy, mon._resume_pending,
            cell._effector or cell.sensing._have_prev, _LAMP_CODES[cell.lamp], partner._tick,
            self.max_ticks, SAMPLE_TICKS,
        )  # fmt: skip
        ticks, why, n_samples = RUN_TICKS[whole.func](
            *whole.args, cw, ci, pts, cum, noise, acc, ai, self.last, self.lasti,
            self.body, self.samples, radii, hm._compartments_xy, self.seen, self.both,
            self.bubble, self.bare,
        )  # fmt: skip
        if ticks == 0:  # (a run looks from its second tick on: none here)
            return None
        self.ticks += ticks
        self._write_back(step, ticks, why, n_samples)
        if why == MOVE_DONE:
            return SETTLED
        if why == LOOK_DUE:
            return LOOK
        if why != AFTER_LAST:
            return AGAIN
        return self._finish_last(step)

    def _write_back(self, step, ticks: int, why: int, n_samples: int) -> None:
        """The states after the run, into the env's objects."""
        env = self.env
        hm, cell, cw, ci, acc, ai = env.human_model, env.cell, self.cw, self.ci, self.acc, self.ai
        data = env.data
        if acc[_TIME] != data.time:
            raise RuntimeError(
                f"the compiled ticks' time {acc[_TIME]!r} is not MuJoCo's {data.time!r}"
            )
        # the co-worker
        hm.pos = cw[0:3].tolist()
        hm.offset = cw[3:6].tolist()
        if ci[_MODE] == REACH:
            hm.factor = float(cw[_FACTOR])
            hm.follower.tau = float(cw[_TAU])
        elif ci[_MODE] == HOLD:
            hm.hold_t = float(cw[_HOLD_T])
        else:
            hm.waited_s = float(cw[_WAITED])
            hm._event = ""
        if ci[_LOOKED]:  # the looks the run took (look_in_run)
            hm.looks += int(ci[_LOOKED])
            hm.next_look = float(cw[_LOOK])
            hm.seen, hm.seen_t = self.seen.copy(), float(cw[_SEEN_T])
            both = self.both.copy()
            hm.obstacles, hm.bodies = (both, self.bubble.copy()), (both, self.bare.copy())
            hm.robot_speed, hm.encounter = float(cw[_ROBOT_V]), bool(ci[_ENCOUNTER])
            hm.was_stopped = False
            hm.blocked, hm.slowed = bool(ci[_BLOCKED]), bool(ci[_SLOWED])
            hm.factor_goal = float(cw[_GOAL])
        if hm.noise_std_mps > 0:
            hm._noise_k = int(ci[_NOISE_K])
        stopped = bool(ci[_IN_STOP])
        hm.lamp = stopped
        hm._resume.since = float(cw[_SINCE]) if stopped and ci[_HAS_SINCE] else None
        env.plan.settled_s = float(acc[_SETTLED])
        # the metrics
        met = env.metrics
        met.time_moving_s = float(acc[_T_MOVING])
        met.time_stopped_s = float(acc[_T_STOPPED])
        met.min_separation_moving_m = float(acc[_MIN_MOVING])
        met.episode_min_separation_person_m = float(acc[_PERSON])
        step.min_separation_m = float(acc[_STEP_MIN])
        f, g = met.fluency, step.fluency
        (
            f.total_s, f.robot_idle_s, f.human_idle_s, f.concurrent_s, f.functional_delay_s,
            f.human_wait_s, g.total_s, g.robot_idle_s, g.human_idle_s, g.concurrent_s,
            g.functional_delay_s, g.human_wait_s,
        ) = acc[_FLU:_ARM_REACH].tolist()  # fmt: skip
        # the partner history
        partner = env.partner
        partner._tick = int(ai[_P_TICK])
        partner._was_stopped = stopped
        for k in range(n_samples):
            partner._last = self.samples[k].tolist()
            partner._ring.append(partner._last)
        booked = ticks - (why == AFTER_LAST)
        if why != AFTER_LAST:
            partner._time = float(acc[_TIME])  # else the last tick's record sets it
        if booked:
            last = self.last.tolist()
            hand, hand_v = last[_HAND : _HAND + 3], last[_HAND_V : _HAND_V + 3]
            position, velocity = np.array(hand), np.array(hand_v)
            env.tracker.reading = (position, velocity)
            cell._hand_list = hand
            cell._arm_stale = True
            if not cell._effector:
                cell.sensing._have_prev = True
            if why != AFTER_LAST:
                decision = cell._whole_decision(
                    last[_VALUE], last[_THRESHOLD], int(self.lasti[_RI]), int(self.lasti[_HI])
                )
                env._last_tick = cell._ticked(
                    last[_T0], last[_SPEED], stopped, MonitorEvent.NONE, decision,
                    last[_TCP : _TCP + 3], last[_TCP_V : _TCP_V + 3], hand, self.body.copy(),
                )  # fmt: skip

    def _finish_last(self, step):
        """The run's last tick, done in the kernel up to the cell's result: the cell's, the
        tracker's and the env's bookkeeping of it, as the env's own tick does them."""
        env = self.env
        hm, cell = env.human_model, env.cell
        last, lasti = self.last.tolist(), self.lasti.tolist()
        hand, hand_v = last[_HAND : _HAND + 3], last[_HAND_V : _HAND_V + 3]
        hs = HumanStep(
            np.array(hand), np.array(hand_v), -1, False, hm.target, bool(lasti[_ACTIVE]),
            bool(lasti[_WAITING]), "",
        )  # fmt: skip
        p, _ = env.tracker.read(hs.position, hs.velocity)
        cell._hand_list = hand
        cell._arm_stale = True
        r = (
            lasti[_OUTCOME], self.body.copy(), *last[_TCP : _TCP + 3], *last[_TCP_V : _TCP_V + 3],
            last[_VALUE], last[_THRESHOLD], lasti[_RI], lasti[_HI], bool(lasti[_STOPPED]),
            bool(lasti[_PEND]), lasti[_EVENT], last[_SPEED], lasti[_LAMP_OUT],
        )  # fmt: skip
        t = cell._tick_rest(r, last[_T0], hand, hand, hand_v, True, cell._arm_reach)
        return env._record(t, hs, p, step)


from ttc_gym.sim.cell import Cell  # noqa: E402

_CELL_TICK = Cell.tick
