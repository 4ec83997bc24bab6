"""The cell's tick compiled (Numba, calling MuJoCo's C library through :mod:`ttc_gym.sim.mjc`):
one call a tick, the shield's decision and Algorithm 1 included.

:meth:`Cell.tick <ttc_gym.sim.cell.Cell.tick>` runs, in this order: place the hand, MuJoCo's
``mj_step1``, read the TCP and the robot's spheres, let the shield decide and Algorithm 1
publish the speed, advance the controller's path, MuJoCo's Jacobian, the controller's solve,
``mj_step2`` (and further substeps), and measure the person's separation from the robot.

- :func:`whole` is all of it, for the stop shields :func:`pair_decision` (the effector pair)
  and :func:`grid_decision` (the whole-body sets, made by
  :func:`~ttc_gym.sim.kernels.whole_body_sets`) decide for: ``ttc``, ``iso``,
  ``fuzzy_iso`` and, on the effector pair, ``none``. Their criteria are the kernels of
  :mod:`~ttc_gym.sim.compiled_sets`, which are the shields' own operations in their order;
  :func:`monitor_advance` is :meth:`SafetyMonitor.advance
  <ttc_gym.safety.SafetyMonitor.advance>`'s rule.
- Where the shield's own path must decide (a reading or an intermediate that is not finite),
  :func:`whole` stops after the beginning (or, on the whole body, after the sets) and says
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
from ttc_gym.utils.jit import f8_1, f8_2, f8_3, i8_1, i8_2
from ttc_gym.utils.jit import njit as _jit

__all__ = [
    "BEGUN",
    "CELL_ARRAYS",
    "CELL_INTS",
    "DONE",
    "ENV_VAR",
    "KIND_FUZZY_ISO",
    "KIND_ISO",
    "KIND_NONE",
    "KIND_TTC",
    "SETS_ARRAYS",
    "SETS_MADE",
    "SHIELD_ARRAYS",
    "begin",
    "enabled",
    "finish",
    "grid_decision",
    "monitor_advance",
    "pair_decision",
    "shield_args",
    "shield_key",
    "tick_begin",
    "tick_finish",
    "whole",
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


def shield_key(shield: Shield) -> tuple | None:
    """What :func:`shield_args` reads of ``shield``: equal keys, the same arguments (a
    shield's ``params`` and ``fuzzy`` are frozen, so ones of the same identity hold the same
    numbers); None for a shield :func:`pair_decision` does not decide for."""
    kind = _KINDS.get(type(shield))
    if kind is None:
        return None
    if kind == KIND_TTC:
        return (shield, kind, shield.ttstop_s, shield._radius_sum)
    if kind == KIND_NONE:
        return (shield, kind, shield._radius_sum)
    fuzzy = shield.fuzzy if kind == KIND_FUZZY_ISO else None
    return (shield, kind, shield.params, shield.surface_distance, shield._radius_sum, fuzzy)


_NO_FUZZY = (np.zeros((1, 1, 6)), np.zeros((1, 1), dtype=np.int64), np.zeros((1, 5, 1)))
"""Arrays of the fuzzy system's types, for a shield without one."""


def shield_args(
    shield: Shield, robot_radii: np.ndarray | None = None, human_radii: np.ndarray | None = None
) -> tuple | None:
    """:func:`grid_decision`'s arguments but the sets' centres and velocities, for ``shield``
    over sets of spheres of these radii (m; default one pair of the shield's own radii, as
    its single-pair ``decide`` sees it: the effector against the hand): ``kind`` first, then
    the arrays (:data:`SHIELD_ARRAYS`, each call's own scratch room); or None where the
    shield's own path decides (a shield it does not decide for, ``"none"`` over sets, a fuzzy
    system with no arrays of its single path:
    :meth:`~ttc_gym.safety.mamdani.MamdaniSystem.flat`)."""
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
def grid_decision(
    kind: int,
    sf: np.ndarray,
    p_r: np.ndarray,
    v_r: np.ndarray,
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_r: np.ndarray,
    r_h: np.ndarray,
    terms: np.ndarray,
    rules: np.ndarray,
    levels: np.ndarray,
    grid: np.ndarray,
    floor: np.ndarray,
    order: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
):
    """A stop shield's decision over the pairs of two sets (centres and velocities (n, 3) and
    (m, 3), radii ``r_r``, ``r_h``), as ``decide_sets_one`` makes it: returns ``(k, value,
    threshold)``, ``k`` the flat index ``i * m + j`` of the deciding pair, or -1 where the
    shield's own path must decide (a reading or an intermediate that is not finite). The
    criteria are :mod:`~ttc_gym.sim.compiled_sets`' grids (the same numbers to the bit).

    Args:
        kind: :data:`KIND_TTC`, :data:`KIND_ISO` or :data:`KIND_FUZZY_ISO`.
        sf: tt_stop (s), the ISO speed reading's index, surface distances (1.0) or centres
            (0.0), T_r, T_s (s), v_s (m/s, NaN for the robot's directed speed), the constant
            part of S (m), the fuzzy output range's low and high ends, the system's
            no-fire value and minimum strength; then the cell's (:func:`whole` reads them):
            the monitor's nominal speed (m/s), 1.0 where the cell's shield is an enforcing
            one, and the lamp's warning factor, (14,).
        terms, rules, levels: the fuzzy system's arrays
            (:class:`~ttc_gym.safety.mamdani.FlatMamdani`; any of the same types otherwise).
        grid, floor, order, work, out: scratch room of :func:`fuzzy_iso_grid` and
            :func:`ttc_grid` ((7, n m), contact per pair (n m,), (n m,) int64, its work size,
            (1,)).
    """
    if kind == KIND_TTC:
        k = ttc_grid(p_r, v_r, p_h, v_h, r_r, r_h, sf[0], out)
        return k, out[0], sf[0]
    mode, surface = int(sf[1]), sf[2] != 0.0
    if kind == KIND_ISO:
        k = iso_grid(
            p_r, v_r, p_h, v_h, r_r, r_h, mode, surface, sf[3], sf[4], sf[5], sf[6],
            1.0, 1.0, grid, order[:0],
        )  # fmt: skip
    else:
        k = fuzzy_iso_grid(
            p_r, v_r, p_h, v_h, r_r, r_h, mode, surface, sf[3], sf[4], sf[5], sf[6],
            sf[7], sf[8], grid, floor, order, work, terms, rules, levels, sf[9], sf[10],
        )  # fmt: skip
    if k < 0:
        return -1, math.nan, math.nan
    return k, grid[0, k], grid[1, k]


@_jit
def pair_decision(
    kind: int,
    sf: np.ndarray,
    pair: np.ndarray,
    r_r: np.ndarray,
    r_h: np.ndarray,
    terms: np.ndarray,
    rules: np.ndarray,
    levels: np.ndarray,
    grid: np.ndarray,
    floor: np.ndarray,
    order: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
):
    """A shield's decision for one pair (the rows p_r, v_r, p_h, v_h of ``pair``, (4, 3)), as
    its single-pair ``decide`` makes it (:func:`grid_decision` over a grid of one pair, whose
    operations are the single-pair code's, in its order; ``"none"``'s sphere distance too):
    returns ``(ok, value, threshold)``, ``ok`` False where the shield's own path must decide.
    The arguments after ``pair`` are :func:`shield_args`'s for one pair."""
    if kind == KIND_NONE:  # the sphere distance, reported as it is (NaN included)
        dx, dy, dz = pair[0, 0] - pair[2, 0], pair[0, 1] - pair[2, 1], pair[0, 2] - pair[2, 2]
        return True, math.sqrt((dx * dx + dy * dy) + dz * dz) - r_r[0], -math.inf
    k, value, threshold = grid_decision(
        kind, sf, pair[0:1], pair[1:2], pair[2:3], pair[3:4], r_r, r_h, terms, rules, levels,
        grid, floor, order, work, out,
    )  # fmt: skip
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
"""The shield's arrays (:func:`shield_args`), in the rows after the cell's (:func:`whole`)."""
SETS_ARRAYS = ("site_ids", "body_ids", "root_ids", "arm_shoulder", "arm_pole", "arm_prev", "sets")
"""The whole-body sets' arrays (:func:`~ttc_gym.sim.kernels.whole_body_sets`), in the rows
after the shield's (:func:`whole` on the whole body); then (3,): the arm's upper and fore
lengths (m) and the tick (s)."""
CELL_INTS = ("m", "d", "hand_row", "substeps", "site", "dof0", "kind", "automatic", "sets")
"""The integers' order (the last three :func:`whole`'s; ``sets``: 1 on the whole body)."""
_S = len(CELL_ARRAYS)
_W = _S + len(SHIELD_ARRAYS)

DONE, BEGUN, SETS_MADE = 0, 1, 2
""":func:`whole`'s outcomes: the tick done; only begun (the caller decides and finishes);
begun and the whole-body sets made (the caller decides on them and finishes)."""


@_jit
def begin(tab: np.ndarray, iv: np.ndarray, hx: float, hy: float, hz: float, valid: bool):
    """:func:`tick_begin` on a cell's array table and integers (module comment above)."""
    return tick_begin(
        iv[0], iv[1], f8_2(tab, 0), iv[2], f8_2(tab, 1), f8_2(tab, 2), f8_2(tab, 3),
        i8_1(tab, 4), f8_1(tab, 5), hx, hy, hz, valid,
    )  # fmt: skip


@_jit
def finish(
    tab: np.ndarray, iv: np.ndarray, speed: float, body: np.ndarray, valid: bool, arm_reach: float
) -> None:
    """:func:`tick_finish` on a cell's array table and integers, with the hand of the mocap
    body when ``valid``, else the cell's record of the bad reading."""
    hand = f8_2(tab, 0)[iv[2]] if valid else f8_1(tab, 22)
    tick_finish(
        iv[0], iv[1], iv[3], f8_1(tab, 6), f8_1(tab, 7), f8_2(tab, 8), iv[4], iv[5],
        f8_1(tab, 9), f8_1(tab, 10), f8_1(tab, 11), f8_1(tab, 12), f8_2(tab, 13),
        f8_1(tab, 14), f8_1(tab, 15), f8_1(tab, 16), f8_1(tab, 17), f8_1(tab, 18),
        f8_2(tab, 19), f8_1(tab, 20), speed, body, hand, arm_reach,
    )  # fmt: skip


@_jit
def whole(
    tab: np.ndarray,
    iv: np.ndarray,
    hx: float,
    hy: float,
    hz: float,
    valid: bool,
    sx: float,
    sy: float,
    sz: float,
    svx: float,
    svy: float,
    svz: float,
    stopped: bool,
    pending: bool,
    have_prev: bool,
    arm_reach: float,
):
    """The whole tick in one call: :func:`begin`, the shield's decision on the TCP (the
    effector pair: :func:`pair_decision`) or on the robot's spheres and the person's arm
    (the whole body: :func:`~ttc_gym.sim.kernels.whole_body_sets` from the sensed hand, its
    arm's centres of the last tick if ``have_prev``, then :func:`grid_decision`) against the
    sensed hand ``(sx, sy, sz)`` moving at ``(svx, svy, svz)``, Algorithm 1
    (:func:`monitor_advance`, from the latch ``stopped`` and the pending command
    ``pending``), and :func:`finish` at the speed it publishes (the nominal speed, the
    shield's ``sf[11]``, while clear).

    Returns ``(outcome, spheres, px, py, pz, vx, vy, vz, value, threshold, r, h, stopped,
    pending, event, speed, lamp)``: ``r``, ``h`` the deciding pair's robot and human sphere
    (0, 0 for one pair), ``lamp`` the cell's lamp (0 clear, 1 warning: an enforcing shield,
    ``sf[12]`` 1, whose value is below ``sf[13]`` times its threshold; 2 stopped); the fields
    after the TCP's are undefined unless ``outcome`` is :data:`DONE` (the caller decides,
    then calls :func:`finish`).

    ``tab``: the cell's arrays, the shield's (:data:`SHIELD_ARRAYS`), then on the whole body
    the sets' (:data:`SETS_ARRAYS`); ``iv``: :data:`CELL_INTS`.
    """
    body, px, py, pz, vx, vy, vz = begin(tab, iv, hx, hy, hz, valid)
    kind, sf = iv[6], f8_1(tab, _S)
    r_r, r_h = f8_1(tab, _S + 1), f8_1(tab, _S + 2)
    terms, rules, levels = f8_3(tab, _S + 3), i8_2(tab, _S + 4), f8_3(tab, _S + 5)
    grid, floor, order = f8_2(tab, _S + 6), f8_1(tab, _S + 7), i8_1(tab, _S + 8)
    work, out = f8_1(tab, _S + 9), f8_1(tab, _S + 10)
    outcome, value, threshold = DONE, math.nan, math.nan
    ri, hi, event, speed, lamp = 0, 0, EVENT_NONE, 0.0, 0
    if iv[8] == 0:
        pair = f8_2(tab, 21)
        pair[0, 0], pair[0, 1], pair[0, 2] = px, py, pz
        pair[1, 0], pair[1, 1], pair[1, 2] = vx, vy, vz
        pair[2, 0], pair[2, 1], pair[2, 2] = sx, sy, sz
        pair[3, 0], pair[3, 1], pair[3, 2] = svx, svy, svz
        ok, value, threshold = pair_decision(
            kind, sf, pair, r_r, r_h, terms, rules, levels, grid, floor, order, work, out
        )
        if not ok:
            outcome = BEGUN
    elif not (valid and math.isfinite(sx + sy + sz)):  # a bad reading: the shield's own path
        outcome = BEGUN
    else:
        sets, wb = f8_2(tab, _W + 6), f8_1(tab, _W + 7)
        whole_body_sets(
            f8_2(tab, 1), f8_2(tab, 2), f8_2(tab, 3), i8_1(tab, _W), i8_1(tab, _W + 1),
            i8_1(tab, _W + 2), sx, sy, sz, svx, svy, svz, f8_1(tab, _W + 3), f8_1(tab, _W + 4),
            wb[0], wb[1], f8_2(tab, _W + 5), have_prev, wb[2], sets,
        )  # fmt: skip
        n_r, n_h = r_r.shape[0], r_h.shape[0]
        k, value, threshold = grid_decision(
            kind, sf, sets[:n_r], sets[n_r : 2 * n_r], sets[2 * n_r : 2 * n_r + n_h],
            sets[2 * n_r + n_h :], r_r, r_h, terms, rules, levels, grid, floor, order, work, out,
        )  # fmt: skip
        if k < 0:
            outcome = SETS_MADE
        else:
            ri, hi = k // n_h, k % n_h
    if outcome == DONE:
        stop = kind != KIND_NONE and not (value - threshold > 0.0)  # a NaN margin stops
        stopped, pending, event = monitor_advance(stopped, pending, iv[7] != 0, stop)
        speed = 0.0 if stopped else sf[11] * 1.0  # a stop-only shield's clear scale is 1
        finish(tab, iv, speed, body, valid, arm_reach)
        # the lamp as Cell._lamp_state sets it for a stop-only shield
        lamp = 2 if stopped else (1 if sf[12] != 0.0 and value < sf[13] * threshold else 0)
    return (
        outcome, body, px, py, pz, vx, vy, vz, value, threshold, ri, hi, stopped, pending,
        event, speed, lamp,
    )  # fmt: skip
