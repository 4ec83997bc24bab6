"""The physics half of the cell's tick as two compiled calls (Numba, calling MuJoCo's C library
through :mod:`ttc_gym.sim.mjc`).

:meth:`Cell.tick <ttc_gym.sim.cell.Cell.tick>` runs, in this order: place the hand, MuJoCo's
``mj_step1``, read the TCP and the robot's spheres, let the shield decide, advance the
controller's path, MuJoCo's Jacobian, the controller's solve, ``mj_step2`` (and further
substeps), and measure the person's separation from the robot. The shield is Python; everything
before it is :func:`tick_begin`, everything after it :func:`tick_finish`. They call the same
kernels as the Python path (:func:`~ttc_gym.sim.kernels.tcp_state`, through
:meth:`Sensing.tcp_floats <ttc_gym.sim.sensing.Sensing.tcp_floats>` there,
:func:`~ttc_gym.sim.kernels.advance_path`, :func:`~ttc_gym.sim.kernels.dls_track`,
:func:`~ttc_gym.sim.kernels.person_separation`) and the same MuJoCo functions, in the same
order, so the two paths give the same states bit for bit (``tests/sim/test_compiled_tick.py``).
Measured side by side, they make the cell's tick 0.99-1.16x as fast as the Python path
(``python -m ttc_gym.benchmarks.perf_cell``) and the env about 1.05x
(``python -m ttc_gym.benchmarks.perf_env``).

The cell takes this path when :func:`enabled`: where :data:`ttc_gym.sim.mjc.AVAILABLE` and the
environment variable ``TTC_GYM_COMPILED_TICK`` is not ``0`` (set it to ``0`` for the Python
path, for instance to step through a tick in a debugger).
"""

from __future__ import annotations

import os

import numpy as np

from ttc_gym.sim.kernels import advance_path, dls_track, person_separation, tcp_state
from ttc_gym.sim.mjc import AVAILABLE, mj_jacSite, mj_step, mj_step1, mj_step2
from ttc_gym.utils.jit import njit as _jit

__all__ = ["ENV_VAR", "enabled", "tick_begin", "tick_finish"]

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
