"""The cell's tick compiled (Numba, calling MuJoCo's C library through :mod:`ttc_gym.sim.mjc`):
one call a tick, the shield's decision and Algorithm 1 included.

:meth:`Cell.tick <ttc_gym.sim.cell.Cell.tick>` runs, in this order: place the hand, MuJoCo's
``mj_step1``, read the TCP and the robot's spheres, let the shield decide and Algorithm 1
publish the speed, advance the controller's path, MuJoCo's Jacobian, the controller's solve,
``mj_step2`` (and further substeps), and measure the person's separation from the robot.

- :data:`WHOLE` is all of it, for the stop shields the :data:`CRITERIA` decide for on the
  effector pair or on the whole-body sets (made by
  :func:`~ttc_gym.sim.kernels.whole_body_sets`): ``ttc``, ``iso``, ``fuzzy_iso`` and, on
  the effector pair, ``none``. Their criteria are the kernels of
  :mod:`~ttc_gym.sim.compiled_sets`, which are the shields' own operations in their order;
  :func:`monitor_advance` is :meth:`SafetyMonitor.advance
  <ttc_gym.safety.SafetyMonitor.advance>`'s rule.
- Where the shield's own path must decide (a reading or an intermediate that is not finite),
  :data:`WHOLE` stops after the beginning (or, on the whole body, after the sets) and says
  so; the cell lets the shield decide in Python and calls :func:`finish`.
- Other shields (the speed-scaling ones, a subclass, a fuzzy system without flat arrays) take
  the two halves, :func:`begin` and :func:`finish`, with the shield in Python between them.

They call the same kernels as the Python path (:func:`~ttc_gym.sim.kernels.tcp_state`,
through :meth:`Sensing.tcp_floats <ttc_gym.sim.sensing.Sensing.tcp_floats>` there,
:func:`~ttc_gym.sim.kernels.advance_path`, :func:`~ttc_gym.sim.kernels.dls_track`,
:func:`~ttc_gym.sim.kernels.person_separation`) and the same MuJoCo functions, in the same
order, so every path gives the same states and decisions bit for bit
(``tests/sim/test_compiled_tick.py``). The kernels take the cell's forty arrays as one
:func:`~ttc_gym.utils.jit.array_table` (a call that takes them one by one spends about 4 us
checking them). Measured side by side against the code before (two halves around the
shield in Python, each taking its arrays one by one): the cell's tick 1.12-1.35x as fast
(TTC on the effector pair the least, Fuzzy ISO on the whole body the most), the env 1.09x
(``ttc-gym perf against``), and the env 1.22x its Python tick
(``python -m ttc_gym.benchmarks.perf_env``).

The cell takes this path when :func:`enabled`: where :data:`ttc_gym.sim.mjc.AVAILABLE` and the
environment variable ``TTC_GYM_COMPILED_TICK`` is not ``0`` (set it to ``0`` for the Python
path, for instance to step through a tick in a debugger).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ttc_gym.safety import FuzzyISOShield, ISOShield, NoShield, Shield, TTCShield
from ttc_gym.safety.iso import SPEED_MODES
from ttc_gym.sim.compiled_sets import fuzzy_iso_grid, iso_grid, ttc_grid, work_size
from ttc_gym.sim.kernels import (
    advance_path,
    dls_track,
    person_separation,
    tcp_state,
    whole_body_sets,
)
from ttc_gym.sim.mjc import AVAILABLE, mj_jacSite, mj_step, mj_step1, mj_step2
from ttc_gym.utils.jit import f8_1, f8_2, f8_3, i8_1, i8_2, specialize
from ttc_gym.utils.jit import njit as _jit

__all__ = [
    "BEGUN",
    "CELL_ARRAYS",
    "CELL_INTS",
    "CRITERIA",
    "DONE",
    "ENV_VAR",
    "KIND_FUZZY_ISO",
    "KIND_ISO",
    "KIND_NONE",
    "KIND_TTC",
    "SETS_ARRAYS",
    "SETS_MADE",
    "SHIELD_ARRAYS",
    "WHOLE",
    "begin",
    "enabled",
    "finish",
    "monitor_advance",
    "pair_decision",
    "shield_args",
    "tick_begin",
    "tick_finish",
]

KIND_TTC, KIND_ISO, KIND_FUZZY_ISO, KIND_NONE = 0, 1, 2, 3
"""The shields :func:`pair_decision` decides for (``TTCShield``, ``ISOShield``,
``FuzzyISOShield``, ``NoShield``, exactly these classes)."""

_KINDS = {
    TTCShield: KIND_TTC,
    ISOShield: KIND_ISO,
    FuzzyISOShield: KIND_FUZZY_ISO,
    NoShield: KIND_NONE,
}

EVENT_NONE, EVENT_STOP_ISSUED, EVENT_RESUMED, EVENT_RESUME_REFUSED = 0, 1, 2, 3
""":func:`monitor_advance`'s events, in the order of :class:`~ttc_gym.safety.MonitorEvent`."""

ENV_VAR = "TTC_GYM_COMPILED_TICK"


def enabled() -> bool:
    """Whether a cell built now takes the compiled path (module docstring)."""
    return AVAILABLE and os.environ.get(ENV_VAR, "1").strip() != "0"


@_jit
def tick_begin(
    m: int,
    d: int,
    mocap_pos: np.ndarray,
    hand_row: int,
    site_xpos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    ids: np.ndarray,
    tcp: np.ndarray,
    hx: float,
    hy: float,
    hz: float,
    valid: bool,
):
    """The tick up to the shield: the hand's mocap body to ``(hx, hy, hz)`` when ``valid``,
    ``mj_step1``, then the TCP's position and velocity (into ``tcp``, (6,)) and a copy of the
    robot's sphere centres. Returns ``(spheres (n, 3), px, py, pz, vx, vy, vz)``.

    Args:
        m, d: the ``mjModel*`` and ``mjData*`` (:func:`ttc_gym.sim.mjc.addresses`).
        mocap_pos: ``data.mocap_pos``; ``hand_row`` the hand's mocap row.
        site_xpos, cvel, subtree_com: ``data``'s arrays of the same names.
        ids: the TCP's site, body and subtree root, then the robot spheres' sites, (3 + n,).

    The arguments before ``hx`` stay the same for the life of a cell, which binds them once
    (:class:`~ttc_gym.sim.cell.Cell`).
    """
    if valid:
        mocap_pos[hand_row, 0] = hx
        mocap_pos[hand_row, 1] = hy
        mocap_pos[hand_row, 2] = hz
    mj_step1(m, d)
    tcp_state(site_xpos, cvel, subtree_com, ids[0], ids[1], ids[2], tcp)
    n = ids.shape[0] - 3
    body = np.empty((n, 3))
    for k in range(n):
        site = ids[3 + k]
        body[k, 0] = site_xpos[site, 0]
        body[k, 1] = site_xpos[site, 1]
        body[k, 2] = site_xpos[site, 2]
    return body, tcp[0], tcp[1], tcp[2], tcp[3], tcp[4], tcp[5]


@_jit
def tick_finish(
    m: int,
    d: int,
    substeps: int,
    path: np.ndarray,
    params: np.ndarray,
    jac: np.ndarray,
    site: int,
    dof0: int,
    tcp_pos: np.ndarray,
    tcp_mat: np.ndarray,
    orient: np.ndarray,
    line: np.ndarray,
    joints: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    ctrl: np.ndarray,
    shoulder: np.ndarray,
    pole: np.ndarray,
    radii: np.ndarray,
    seps: np.ndarray,
    speed_limit: float,
    body: np.ndarray,
    hand: np.ndarray,
    arm_reach: float,
) -> None:
    """The tick after the shield: the controller's path at up to ``speed_limit``, the TCP's
    Jacobian and the solve to the servos, ``mj_step2`` and ``substeps - 1`` whole steps, and
    the person's separations from the robot's spheres ``body`` (of the tick's start) into
    ``seps`` (2,).

    Args:
        path: the controller's ``[s, length, speed]``, advanced in place.
        params: the controller's nominal speed, acceleration, period, position gain, half
            orientation gain and damping squared, then the arm's upper and fore lengths, (8,).
        jac .. ctrl: as :func:`~ttc_gym.sim.kernels.dls_track` takes them (``jac`` written
            here by ``mj_jacSite`` of ``site``, translation rows over rotation rows).
        shoulder, pole, radii, hand, arm_reach: as
            :func:`~ttc_gym.sim.kernels.person_separation` takes them.

    The arguments before ``speed_limit`` stay the same for the life of a cell, which binds
    them once (:class:`~ttc_gym.sim.cell.Cell`).
    """
    dt = params[2]
    advance_path(path, speed_limit, params[0], params[1], dt)
    mj_jacSite(m, d, jac.ctypes.data, jac[3:].ctypes.data, site)
    dls_track(
        jac, dof0, tcp_pos, tcp_mat, orient, line, path[0], path[2],
        params[3], params[4], params[5], joints, q, qdot, ctrl, dt,
    )  # fmt: skip
    mj_step2(m, d)
    for _ in range(substeps - 1):
        mj_step(m, d)
    person_separation(body, hand, shoulder, pole, params[6], params[7], radii, arm_reach, seps)


_NO_FUZZY = (np.zeros((1, 1, 6)), np.zeros((1, 1), dtype=np.int64), np.zeros((1, 5, 1)))
"""Arrays of the fuzzy system's types, for a shield without one."""


def shield_args(
    shield: Shield, robot_radii: np.ndarray | None = None, human_radii: np.ndarray | None = None
) -> tuple | None:
    """:data:`CRITERIA`' arguments but the sets' centres and velocities, for ``shield``
    over sets of spheres of these radii (m; default one pair of the shield's own radii, as
    its single-pair ``decide`` sees it: the effector against the hand): ``kind`` first, then
    the arrays (:data:`SHIELD_ARRAYS`, each call's own scratch room); or None where the
    shield's own path decides (a shield it does not decide for, ``"none"`` over sets, a fuzzy
    system with no arrays of its single path:
    :meth:`~ttc_gym.safety.mamdani.MamdaniSystem.flat`).

    The arrays: ``sf``, tt_stop (s), the ISO speed reading's index, surface distances (1.0)
    or centres (0.0), T_r, T_s (s), v_s (m/s, NaN for the robot's directed speed), the
    constant part of S (m), the fuzzy output range's low and high ends, the system's no-fire
    value and minimum strength, then three the cell writes (the tick reads them): the
    monitor's nominal speed (m/s), 1.0 where the cell's shield is an enforcing one, and the
    lamp's warning factor, (14,); the radii ``r_r`` and ``r_h``; the fuzzy system's
    ``terms``, ``rules`` and ``levels`` (:class:`~ttc_gym.safety.mamdani.FlatMamdani`; arrays
    of the same types for another shield); and the scratch room of :func:`fuzzy_iso_grid`
    and :func:`ttc_grid`: ``grid`` (7, n m), ``floor`` (contact per pair, n m), ``order``
    (n m, int64), ``work`` and ``out`` (1,)."""
    kind = _KINDS.get(type(shield))
    pair = robot_radii is None
    if kind is None or (kind == KIND_NONE and not pair):
        return None
    if pair:  # the radius sum as the single-pair path adds it, once, plus 0
        r_r, r_h = np.array([shield._radius_sum]), np.zeros(1)
    else:
        r_r = np.ascontiguousarray(robot_radii, dtype=np.float64).copy()
        r_h = np.ascontiguousarray(human_radii, dtype=np.float64).copy()
    n = len(r_r) * len(r_h)
    sf = np.zeros(14)  # the last three the cell's: the nominal speed, the lamp's (whole)
    terms, rules, levels = _NO_FUZZY
    work = np.zeros(2)
    if kind == KIND_TTC:
        sf[0] = shield.ttstop_s
    elif kind != KIND_NONE:
        p = shield.params
        v_s = p.stopping_speed_mps
        sf[1:7] = (
            SPEED_MODES.index(p.speed_mode), 1.0 if shield.surface_distance else 0.0,
            p.reaction_time_s, p.stopping_time_s, math.nan if v_s is None else v_s, p.constant_m,
        )  # fmt: skip
        sf[7:9] = 1.0
        if kind == KIND_FUZZY_ISO:
            flat = shield.fuzzy.flat()
            if flat is None:
                return None
            terms, rules, levels = flat.terms, flat.rules, flat.levels
            sf[7:11] = (*shield.fuzzy.output_range, flat.no_fire_value, flat.min_strength)
            work = np.zeros(2 + work_size(flat))
    # contact per pair, Fuzzy ISO's floor: 0 between surfaces, the radius sum between centres
    floor = np.zeros(n)
    if kind == KIND_FUZZY_ISO and not shield.surface_distance:
        floor[:] = (r_r[:, None] + r_h[None, :]).ravel()
    return (
        kind, sf, r_r, r_h, terms, rules, levels, np.zeros((7, n)), floor,
        np.zeros(n, dtype=np.int64), work, np.zeros(1),
    )  # fmt: skip


@_jit
def _ttc(sf, p_r, v_r, p_h, v_h, r_r, r_h, terms, rules, levels, grid, floor, order, work, out):
    k = ttc_grid(p_r, v_r, p_h, v_h, r_r, r_h, sf[0], out)
    return k, out[0], sf[0]


@_jit
def _iso(sf, p_r, v_r, p_h, v_h, r_r, r_h, terms, rules, levels, grid, floor, order, work, out):
    k = iso_grid(
        p_r, v_r, p_h, v_h, r_r, r_h, int(sf[1]), sf[2] != 0.0, sf[3], sf[4], sf[5], sf[6],
        1.0, 1.0, grid, order[:0],
    )  # fmt: skip
    return (k, grid[0, k], grid[1, k]) if k >= 0 else (-1, math.nan, math.nan)


@_jit
def _fuzzy_iso(
    sf, p_r, v_r, p_h, v_h, r_r, r_h, terms, rules, levels, grid, floor, order, work, out
):
    k = fuzzy_iso_grid(
        p_r, v_r, p_h, v_h, r_r, r_h, int(sf[1]), sf[2] != 0.0, sf[3], sf[4], sf[5], sf[6],
        sf[7], sf[8], grid, floor, order, work, terms, rules, levels, sf[9], sf[10],
    )  # fmt: skip
    return (k, grid[0, k], grid[1, k]) if k >= 0 else (-1, math.nan, math.nan)


@_jit
def _none(sf, p_r, v_r, p_h, v_h, r_r, r_h, terms, rules, levels, grid, floor, order, work, out):
    """``"none"``'s value for one pair: the sphere distance, reported as it is (NaN too)."""
    dx, dy, dz = p_r[0, 0] - p_h[0, 0], p_r[0, 1] - p_h[0, 1], p_r[0, 2] - p_h[0, 2]
    return 0, math.sqrt((dx * dx + dy * dy) + dz * dz) - r_r[0], -math.inf


@_jit
def _finite_pair(pair):
    """Whether the single-pair path would decide: every difference of ``pair``'s rows
    (p_r, v_r, p_h, v_h) finite (one sum, as ``Shield.decide`` tests)."""
    total = (
        (pair[0, 0] - pair[2, 0]) + (pair[0, 1] - pair[2, 1]) + (pair[0, 2] - pair[2, 2])
        + (pair[1, 0] - pair[3, 0]) + (pair[1, 1] - pair[3, 1]) + (pair[1, 2] - pair[3, 2])
    )  # fmt: skip
    return math.isfinite(total)


CRITERIA = {KIND_TTC: _ttc, KIND_ISO: _iso, KIND_FUZZY_ISO: _fuzzy_iso, KIND_NONE: _none}
"""Each kind's criterion, compiled: ``(sf, p_r, v_r, p_h, v_h, r_r, r_h, terms, rules, levels,
grid, floor, order, work, out) -> (k, value, threshold)`` over the pairs of two sets
(centres and velocities (n, 3) and (m, 3), radii ``r_r`` and ``r_h``), as
``decide_sets_one`` decides (one pair: as ``decide``); ``k`` the flat index ``i * m + j`` of
the deciding pair, -1 where the shield's own path must decide (a reading or an intermediate
that is not finite). They are :mod:`~ttc_gym.sim.compiled_sets`' grids, the same numbers to
the bit; the arguments after the sets are :func:`shield_args`'s. Each of :data:`WHOLE`'s
entries calls its own, so that a process compiles only the criterion its shield needs."""


def pair_decision(kind: int, sf: np.ndarray, pair: np.ndarray, *args):
    """A shield's decision for one pair (the rows p_r, v_r, p_h, v_h of ``pair``, (4, 3)), as
    its single-pair ``decide`` makes it, by the criterion the tick calls (:data:`CRITERIA`):
    returns ``(ok, value, threshold)``, ``ok`` False where the shield's own path must decide.
    The arguments after ``pair`` are :func:`shield_args`'s for one pair. (``"none"`` reports
    any reading; the tick leaves one that is not finite to the shield, which reports it
    too.)"""
    if kind != KIND_NONE and not _finite_pair(pair):
        return False, math.nan, math.nan
    k, value, threshold = CRITERIA[kind](sf, pair[0:1], pair[1:2], pair[2:3], pair[3:4], *args)
    return k >= 0, value, threshold


@_jit
def monitor_advance(stopped: bool, pending: bool, automatic: bool, stop: bool):
    """One tick of Algorithm 1 on a decision that stops (``stop``) or not:
    :meth:`SafetyMonitor.advance <ttc_gym.safety.SafetyMonitor.advance>`'s rule. Returns the
    latch, the pending resume command and the event (``EVENT_*``)."""
    event = EVENT_NONE
    if stopped:
        if automatic:
            if not stop:
                stopped, event = False, EVENT_RESUMED
        elif pending:
            pending = False
            if stop:
                event = EVENT_RESUME_REFUSED
            else:
                stopped, event = False, EVENT_RESUMED
    elif stop:
        stopped, event = True, EVENT_STOP_ISSUED
    return stopped, pending, event


# The rows of a cell's array table (ttc_gym.utils.jit.array_table) and its integers, which
# begin, finish and whole read; Cell._link builds them in this order.
CELL_ARRAYS = (
    "mocap_pos", "site_xpos", "cvel", "subtree_com", "ids", "tcp", "path", "params", "jac",
    "tcp_pos", "tcp_mat", "orient", "line", "joints", "q", "qdot", "ctrl", "shoulder", "pole",
    "radii", "seps", "pair", "bad_hand",
)  # fmt: skip
"""The cell's arrays, in their rows of the table (:func:`begin`, :func:`finish`)."""
SHIELD_ARRAYS = (
    "sf", "r_r", "r_h", "terms", "rules", "levels", "grid", "floor", "order", "work", "out"
)  # fmt: skip
"""The shield's arrays (:func:`shield_args`), in the rows after the cell's (:data:`WHOLE`)."""
SETS_ARRAYS = ("site_ids", "body_ids", "root_ids", "arm_shoulder", "arm_pole", "arm_prev", "sets")
"""The whole-body sets' arrays (:func:`~ttc_gym.sim.kernels.whole_body_sets`), in the rows
after the shield's (:data:`WHOLE` on the whole body); then (3,): the arm's upper and fore
lengths (m) and the tick (s)."""
CELL_INTS = ("m", "d", "hand_row", "substeps", "site", "dof0", "automatic", "sets")
"""The integers' order (the last two :data:`WHOLE`'s: the resume mode, 1 automatic; ``sets``, 1
on the whole body)."""
_S = len(CELL_ARRAYS)
_W = _S + len(SHIELD_ARRAYS)

DONE, BEGUN, SETS_MADE = 0, 1, 2
""":data:`WHOLE`'s outcomes: the tick done; only begun (the caller decides and finishes);
begun and the whole-body sets made (the caller decides on them and finishes)."""


@_jit
def begin(tab: np.ndarray, iv: np.ndarray, hx: float, hy: float, hz: float, valid: bool):
    """:func:`tick_begin` on a cell's array table and integers (module comment above)."""
    return tick_begin(
        iv[0], iv[1], f8_2(tab, 0), iv[2], f8_2(tab, 1), f8_2(tab, 2), f8_2(tab, 3),
        i8_1(tab, 4), f8_1(tab, 5), hx, hy, hz, valid,
    )  # fmt: skip


@_jit
def _finish_args(tab, iv, valid):
    """:func:`tick_finish`'s arguments before the speed from a cell's table and integers, and
    the hand the separations read: the mocap body's when ``valid``, else the cell's record of
    the bad reading."""
    hand = f8_2(tab, 0)[iv[2]] if valid else f8_1(tab, 22)
    return (
        iv[0], iv[1], iv[3], f8_1(tab, 6), f8_1(tab, 7), f8_2(tab, 8), iv[4], iv[5],
        f8_1(tab, 9), f8_1(tab, 10), f8_1(tab, 11), f8_1(tab, 12), f8_2(tab, 13),
        f8_1(tab, 14), f8_1(tab, 15), f8_1(tab, 16), f8_1(tab, 17), f8_1(tab, 18),
        f8_2(tab, 19), f8_1(tab, 20),
    ), hand  # fmt: skip


@_jit
def finish(
    tab: np.ndarray, iv: np.ndarray, speed: float, body: np.ndarray, valid: bool, arm_reach: float
) -> None:
    """:func:`tick_finish` on a cell's array table and integers, with the hand of the mocap
    body when ``valid``, else the cell's record of the bad reading."""
    args, hand = _finish_args(tab, iv, valid)
    tick_finish(*args, speed, body, hand, arm_reach)


@_jit
def _pair_rows(tab, px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, valid, have_prev):
    """The effector pair's rows (the TCP, the sensed hand), written into the cell's ``pair``;
    False where the single-pair path decides (a difference that is not finite)."""
    pair = f8_2(tab, 21)
    pair[0, 0], pair[0, 1], pair[0, 2] = px, py, pz
    pair[1, 0], pair[1, 1], pair[1, 2] = vx, vy, vz
    pair[2, 0], pair[2, 1], pair[2, 2] = sx, sy, sz
    pair[3, 0], pair[3, 1], pair[3, 2] = svx, svy, svz
    return _finite_pair(pair), pair[0:1], pair[1:2], pair[2:3], pair[3:4]


@_jit
def _set_rows(tab, px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, valid, have_prev):
    """The whole-body sets (:func:`~ttc_gym.sim.kernels.whole_body_sets`, from the sensed
    hand and the arm's centres of the last tick if ``have_prev``) into the sensing's ``sets``;
    False, and no sets made, for a bad reading (the sensing's own path decides it)."""
    sets, wb = f8_2(tab, _W + 6), f8_1(tab, _W + 7)
    n_r, n_h = f8_1(tab, _S + 1).shape[0], f8_1(tab, _S + 2).shape[0]
    ok = valid and math.isfinite(sx + sy + sz)
    if ok:
        whole_body_sets(
            f8_2(tab, 1), f8_2(tab, 2), f8_2(tab, 3), i8_1(tab, _W), i8_1(tab, _W + 1),
            i8_1(tab, _W + 2), sx, sy, sz, svx, svy, svz, f8_1(tab, _W + 3), f8_1(tab, _W + 4),
            wb[0], wb[1], f8_2(tab, _W + 5), have_prev, wb[2], sets,
        )  # fmt: skip
    return (
        ok, sets[:n_r], sets[n_r : 2 * n_r], sets[2 * n_r : 2 * n_r + n_h],
        sets[2 * n_r + n_h :],
    )  # fmt: skip


@_jit
def _pair_begin(
    tab, iv, hx, hy, hz, valid, sx, sy, sz, svx, svy, svz, stopped, pending, have_prev, arm_reach
):  # fmt: skip
    """:func:`begin`, then the effector pair's rows (:func:`_pair_rows`): ``(ok, spheres, px,
    py, pz, vx, vy, vz, p_r, v_r, p_h, v_h)``."""
    body, px, py, pz, vx, vy, vz = begin(tab, iv, hx, hy, hz, valid)
    ok, p_r, v_r, p_h, v_h = _pair_rows(
        tab, px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, valid, have_prev
    )
    return ok, body, px, py, pz, vx, vy, vz, p_r, v_r, p_h, v_h


@_jit
def _sets_begin(
    tab, iv, hx, hy, hz, valid, sx, sy, sz, svx, svy, svz, stopped, pending, have_prev, arm_reach
):  # fmt: skip
    """:func:`begin`, then the whole-body sets (:func:`_set_rows`), as :func:`_pair_begin`."""
    body, px, py, pz, vx, vy, vz = begin(tab, iv, hx, hy, hz, valid)
    ok, p_r, v_r, p_h, v_h = _set_rows(
        tab, px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, valid, have_prev
    )
    return ok, body, px, py, pz, vx, vy, vz, p_r, v_r, p_h, v_h


@_jit
def _criterion(tab, b):
    """A criterion's arguments (:func:`_ttc` and the others) for the rows ``b`` has made."""
    return (
        f8_1(tab, _S), b[8], b[9], b[10], b[11], f8_1(tab, _S + 1), f8_1(tab, _S + 2),
        f8_3(tab, _S + 3), i8_2(tab, _S + 4), f8_3(tab, _S + 5), f8_2(tab, _S + 6),
        f8_1(tab, _S + 7), i8_1(tab, _S + 8), f8_1(tab, _S + 9), f8_1(tab, _S + 10),
    )  # fmt: skip


@_jit
def _decided(
    tab, iv, b, decision, none, hx, hy, hz, valid, sx, sy, sz, svx, svy, svz, stopped, pending,
    have_prev, arm_reach,
):  # fmt: skip
    """The tick after the criterion (``decision``: ``(k, value, threshold)``, ``k`` -1 where
    the shield's own path decides): Algorithm 1 and the lamp; the tick's result
    (:data:`WHOLE`), which :func:`_finished` completes."""
    ok, body, px, py, pz, vx, vy, vz = b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]
    k, value, threshold = decision
    ri, hi, event, speed, lamp = 0, 0, EVENT_NONE, 0.0, 0
    if not ok:
        outcome = BEGUN
    elif k < 0:  # the shield's own path decides (on the sets, if they were made)
        outcome = BEGUN if iv[7] == 0 else SETS_MADE
    else:
        outcome = DONE
        sf, n_h = f8_1(tab, _S), f8_1(tab, _S + 2).shape[0]
        ri, hi = k // n_h, k % n_h
        stop = not none and not (value - threshold > 0.0)  # a NaN margin stops
        stopped, pending, event = monitor_advance(stopped, pending, iv[6] != 0, stop)
        speed = 0.0 if stopped else sf[11] * 1.0  # a stop-only shield's clear scale is 1
        # the lamp as Cell._lamp_state sets it for a stop-only shield
        lamp = 2 if stopped else (1 if sf[12] != 0.0 and value < sf[13] * threshold else 0)
    return (
        outcome, body, px, py, pz, vx, vy, vz, value, threshold, ri, hi, stopped, pending,
        event, speed, lamp,
    )  # fmt: skip


@_jit
def _finished(
    tab, iv, r, hx, hy, hz, valid, sx, sy, sz, svx, svy, svz, stopped, pending, have_prev,
    arm_reach,
):  # fmt: skip
    """:func:`tick_finish` at the published speed once the tick is decided (``r``, the result
    of :func:`_decided`); ``r``. (Called from each entry rather than from :func:`_decided`:
    each level of calls around the controller's kernels costs seconds of compilation.)"""
    if r[0] == DONE:
        args, hand = _finish_args(tab, iv, valid)
        tick_finish(*args, r[15], r[1], hand, arm_reach)
    return r


_NOT_DECIDED = (-1, math.nan, math.nan)


_BEGIN = _CRITERION = _DISABLED = None  # each entry's own (WHOLE)


def _whole(tab, iv, *a):
    """The whole tick in one call: the first half (``_BEGIN``: the effector pair's or the
    sets'), the criterion ``_CRITERION``, Algorithm 1 (never stopping where ``_DISABLED``),
    the second half; one copy for each entry of :data:`WHOLE`."""
    b = _BEGIN(tab, iv, *a)
    decision = _CRITERION(*_criterion(tab, b)) if b[0] else _NOT_DECIDED
    r = _decided(tab, iv, b, decision, _DISABLED, *a)
    return _finished(tab, iv, r, *a)


_NAMES = {KIND_TTC: "ttc", KIND_ISO: "iso", KIND_FUZZY_ISO: "fuzzy_iso", KIND_NONE: "none"}
_LABELS = {KIND_TTC: "TTC", KIND_ISO: "ISO", KIND_FUZZY_ISO: "Fuzzy ISO", KIND_NONE: "no shield"}


def _entry(kind: int, sets: bool):
    where = "sets" if sets else "pair"
    return specialize(
        _whole,
        f"whole_{_NAMES[kind]}_{where}",
        f":data:`WHOLE`: {_LABELS[kind]}, {'whole-body sets' if sets else 'effector pair'}.",
        _BEGIN=_sets_begin if sets else _pair_begin,
        _CRITERION=CRITERIA[kind],
        _DISABLED=kind == KIND_NONE,
    )


WHOLE = {
    (kind, sets): _entry(kind, sets)
    for kind, sets in (
        (KIND_TTC, False), (KIND_ISO, False), (KIND_FUZZY_ISO, False), (KIND_NONE, False),
        (KIND_TTC, True), (KIND_ISO, True), (KIND_FUZZY_ISO, True),
    )
}  # fmt: skip
"""The whole tick in one call, for each kind of shield on the effector pair or (True) the
whole-body sets: :func:`begin`; the shield's decision (:data:`CRITERIA`) on the TCP (the
effector pair) or on the robot's spheres and the person's arm (the whole body:
:func:`~ttc_gym.sim.kernels.whole_body_sets` from the sensed hand, its arm's centres of the
last tick if ``have_prev``) against the sensed hand; Algorithm 1 (:func:`monitor_advance`,
from the latch ``stopped`` and the pending command ``pending``); and :func:`finish` at the
speed it publishes (the nominal speed, the shield's ``sf[11]``, while clear). Each is a
compiled function of ``(tab, iv, hx, hy, hz, valid, sx, sy, sz, svx, svy, svz, stopped,
pending, have_prev, arm_reach)``, one for each kind and set, so that a process compiles only
its shield's.

It returns ``(outcome, spheres, px, py, pz, vx, vy, vz, value, threshold, r, h, stopped,
pending, event, speed, lamp)``: ``r``, ``h`` the deciding pair's robot and human sphere (0, 0
for one pair), ``lamp`` the cell's lamp (0 clear, 1 warning: an enforcing shield, ``sf[12]``
1, whose value is below ``sf[13]`` times its threshold; 2 stopped); the fields after the TCP's
are undefined unless ``outcome`` is :data:`DONE` (the caller decides, then calls
:func:`finish`).

``tab``: the cell's arrays, the shield's (:data:`SHIELD_ARRAYS`), then on the whole body the
sets' (:data:`SETS_ARRAYS`); ``iv``: :data:`CELL_INTS`."""
