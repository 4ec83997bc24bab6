"""Compiled kernels of the cell's 100 Hz tick (Numba): the controller's damped least squares,
the separation of the person's spheres from the robot's, and the whole-body sphere sets.

Each runs once per tick on a handful of floats, where the interpreter, not the arithmetic, is
the cost: a profile of ``TrayCollab-v0`` (py-spy) put the controller at about 15 % and the
separations at about 15 % of the env's wall time before they were compiled (3-vectors as plain
floats, already). A kernel takes preallocated arrays and plain floats, writes its results into
arrays it is handed, and allocates nothing.

Numba compiles a kernel at its first call (about 1.7 s for all of them) and caches the machine
code (:func:`ttc_gym.utils.jit.njit`), so that a later process loads it in about 0.3 s.
"""

from __future__ import annotations

import math

import numpy as np

from ttc_gym.utils.jit import njit as _jit

__all__ = [
    "advance_path",
    "dls_track",
    "elbow_xyz",
    "person_separation",
    "tcp_state",
    "whole_body_sets",
]


@_jit
def elbow_xyz(sx, sy, sz, hx, hy, hz, px, py, pz, upper, fore):
    """The elbow (m) of a two-link arm from the shoulder ``s`` to the hand ``h``, bent toward the
    unit vector ``p``, with an upper arm and a forearm ``upper`` and ``fore`` long (m): the one
    implementation, which :func:`~ttc_gym.sim.human_body.elbow_position` calls (its docstring
    has the clamping of a hand out of reach)."""
    dx, dy, dz = hx - sx, hy - sy, hz - sz
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist > 1e-9:
        ux, uy, uz = dx / dist, dy / dist, dz / dist
    else:
        ux, uy, uz = -px, -py, -pz
    dist = min(max(dist, abs(upper - fore) + 1e-6), upper + fore - 1e-6)
    cos_a = (upper * upper + dist * dist - fore * fore) / (2.0 * upper * dist)
    a = math.acos(min(1.0, max(-1.0, cos_a)))
    k = px * ux + py * uy + pz * uz
    wx, wy, wz = px - k * ux, py - k * uy, pz - k * uz
    n = math.sqrt(wx * wx + wy * wy + wz * wz)
    if n < 1e-9:  # pole along the line: bend sideways (u x z)
        wx, wy, wz = uy, -ux, 0.0
        n = math.sqrt(wx * wx + wy * wy)
        if n == 0.0:
            n = 1.0
    wx, wy, wz = wx / n, wy / n, wz / n
    c, s = upper * math.cos(a), upper * math.sin(a)
    return sx + c * ux + s * wx, sy + c * uy + s * wy, sz + c * uz + s * wz


@_jit
def advance_path(path: np.ndarray, speed_limit: float, nominal: float, accel: float, dt: float):
    """The controller's path speed for one tick (:meth:`Gen3Controller.tick
    <ttc_gym.sim.controller.Gen3Controller.tick>`): toward ``min(speed_limit, nominal)`` at the
    bounded acceleration ``accel`` (m/s^2), and slow enough to stop at the segment's end.

    Args:
        path: ``[s, length, speed]``: distance travelled along the segment and its length (m),
            and the path speed (m/s); ``s`` and ``speed`` are advanced in place.
        speed_limit: the speed Algorithm 1 published, m/s.
        nominal: the controller's nominal speed, m/s.
        accel: the path's acceleration, m/s^2.
        dt: the control period, s.

    Written as Python's ``min`` and ``max`` compare (the first of equal values wins), so that
    the numbers are those of the plain-float code it replaced, bit for bit.
    """
    s, length, speed = path[0], path[1], path[2]
    remaining = length - s
    if remaining < 0.0:
        remaining = 0.0
    target = speed_limit
    if nominal < target:
        target = nominal
    brake = math.sqrt(2.0 * accel * remaining)
    if brake < target:
        target = brake
    step = accel * dt
    if target >= speed:
        up = speed + step
        speed = up if up < target else target
    else:
        down = speed - step
        speed = down if down > target else target
    moved = s + speed * dt
    s = length if length < moved else moved
    if length - s <= 1e-9 and speed < step:
        speed = 0.0
    path[0], path[2] = s, speed


@_jit
def tcp_state(
    site_xpos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    site: int,
    body: int,
    root: int,
    out: np.ndarray,
) -> None:
    """A site's position and linear velocity (v + w x r of its body's spatial velocity about
    the subtree's centre of mass, ``cvel`` and ``subtree_com`` as ``mj_step1`` leaves them),
    written into ``out`` (6,): the TCP as :meth:`~ttc_gym.sim.sensing.Sensing.tcp` senses it."""
    px, py, pz = site_xpos[site, 0], site_xpos[site, 1], site_xpos[site, 2]
    r0, r1, r2 = px - subtree_com[root, 0], py - subtree_com[root, 1], pz - subtree_com[root, 2]
    w0, w1, w2 = cvel[body, 0], cvel[body, 1], cvel[body, 2]
    out[0], out[1], out[2] = px, py, pz
    out[3] = cvel[body, 3] + w1 * r2 - w2 * r1
    out[4] = cvel[body, 4] + w2 * r0 - w0 * r2
    out[5] = cvel[body, 5] + w0 * r1 - w1 * r0


@_jit
def dls_track(
    jac: np.ndarray,
    dof0: int,
    pos: np.ndarray,
    mat: np.ndarray,
    orient: np.ndarray,
    line: np.ndarray,
    s: float,
    speed: float,
    position_gain: float,
    half_orientation_gain: float,
    damping2: float,
    joints: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    ctrl: np.ndarray,
    dt: float,
) -> None:
    """One tick of :class:`~ttc_gym.sim.controller.Gen3Controller` after its path speed: the
    TCP twist that follows the segment, damped least squares to joint rates, the joint speed
    limits, the joint ranges and the servo commands.

    Args:
        jac: the TCP site's Jacobian, translation rows over rotation rows, (6, nv).
        dof0: the first of the arm's seven contiguous dofs in ``jac``'s columns.
        pos, mat: the TCP site's position (3,) and rotation matrix, row-major (9,).
        orient: the commanded TCP rotation, row-major (9,).
        line: the segment's start and unit direction, (6,).
        s, speed: distance travelled along the segment (m) and the path speed (m/s).
        position_gain, half_orientation_gain: 1/s (the latter halved: the rotation vector of
            a small rotation is half the skew part of ``orient @ mat.T``).
        damping2: the least-squares damping squared, m^2.
        joints: per joint (7, 4): 1 / speed limit, lower and upper command bound (+-inf for
            a continuous joint), servo feed-forward kv / kp.
        q: the commanded joint positions, rad (7,), advanced in place.
        qdot: written: the commanded joint rates, rad/s (7,).
        ctrl: written: the position servos' commands (7,).
        dt: the control period, s.

    A rate that is NaN scales nothing and a NaN position passes both bounds, so that a bad
    Jacobian shows in the commands instead of being hidden.
    """
    tw = np.empty(6)
    k = position_gain
    tw[0] = line[3] * speed + k * (line[0] + line[3] * s - pos[0])
    tw[1] = line[4] * speed + k * (line[1] + line[4] * s - pos[1])
    tw[2] = line[5] * speed + k * (line[2] + line[5] * s - pos[2])
    # S_ij = row i of orient . row j of mat; the rotation vector is g (S - S^T)'s axial part
    s01 = orient[0] * mat[3] + orient[1] * mat[4] + orient[2] * mat[5]
    s10 = orient[3] * mat[0] + orient[4] * mat[1] + orient[5] * mat[2]
    s02 = orient[0] * mat[6] + orient[1] * mat[7] + orient[2] * mat[8]
    s20 = orient[6] * mat[0] + orient[7] * mat[1] + orient[8] * mat[2]
    s12 = orient[3] * mat[6] + orient[4] * mat[7] + orient[5] * mat[8]
    s21 = orient[6] * mat[3] + orient[7] * mat[4] + orient[8] * mat[5]
    g = half_orientation_gain
    tw[3] = g * (s21 - s12)
    tw[4] = g * (s02 - s20)
    tw[5] = g * (s10 - s01)
    # A = J J^T + damping^2 I over the arm's columns, its Cholesky factor L (lower), then
    # y = A^-1 twist by two triangular solves and qdot = J^T y
    a = np.empty((6, 6))
    for i in range(6):
        for j in range(i + 1):
            acc = 0.0
            for c in range(7):
                acc += jac[i, dof0 + c] * jac[j, dof0 + c]
            a[i, j] = acc
        a[i, i] += damping2
    for j in range(6):
        acc = a[j, j]
        for c in range(j):
            acc -= a[j, c] * a[j, c]
        d = math.sqrt(acc)
        a[j, j] = d
        for i in range(j + 1, 6):
            acc = a[i, j]
            for c in range(j):
                acc -= a[i, c] * a[j, c]
            a[i, j] = acc / d
    y = np.empty(6)
    for i in range(6):
        acc = tw[i]
        for c in range(i):
            acc -= a[i, c] * y[c]
        y[i] = acc / a[i, i]
    for i in range(5, -1, -1):
        acc = y[i]
        for c in range(i + 1, 6):
            acc -= a[c, i] * y[c]
        y[i] = acc / a[i, i]
    w = np.empty(7)
    over = 0.0
    nan = False
    for c in range(7):
        acc = 0.0
        for i in range(6):
            acc += jac[i, dof0 + c] * y[i]
        w[c] = acc
        rate = abs(acc) * joints[c, 0]
        if rate != rate:
            nan = True
        elif rate > over:
            over = rate
    if over > 1.0 and not nan:
        for c in range(7):
            w[c] = w[c] / over
    inv_dt = 1.0 / dt
    for c in range(7):
        qc = q[c]
        qn = qc + w[c] * dt
        if qn > joints[c, 2]:
            qn = joints[c, 2]
        if qn < joints[c, 1]:
            qn = joints[c, 1]
        qd = (qn - qc) * inv_dt
        q[c] = qn
        qdot[c] = qd
        ctrl[c] = qn + joints[c, 3] * qd


@_jit
def person_separation(
    spheres: np.ndarray,
    hand: np.ndarray,
    shoulder: np.ndarray,
    pole: np.ndarray,
    upper: float,
    fore: float,
    radii: np.ndarray,
    arm_reach: float,
    out: np.ndarray,
) -> None:
    """The surface separation of the person's hand, and of its arm, from the robot's spheres.

    Args:
        spheres: the robot's sphere centres, (n, 3).
        hand: the hand sphere's centre, (3,).
        shoulder, pole, upper, fore: the arm (:func:`~ttc_gym.sim.human_body.elbow_position`).
        radii: the person's sphere radius plus each robot sphere's, person spheres in the order
            of :meth:`~ttc_gym.sim.human_body.HumanBody.spheres` (hand first), (5, n).
        arm_reach: beyond this hand separation the arm's spheres are not measured, m.
        out: written: the hand's separation, the arm's four spheres' (inf when not
            measured), m; NaN when a distance is NaN.
    """
    n = spheres.shape[0]
    hx, hy, hz = hand[0], hand[1], hand[2]
    best, nan = math.inf, False
    for i in range(n):
        dx, dy, dz = spheres[i, 0] - hx, spheres[i, 1] - hy, spheres[i, 2] - hz
        gap = math.sqrt(dx * dx + dy * dy + dz * dz) - radii[0, i]
        if gap != gap:
            nan = True
        elif gap < best:
            best = gap
    out[0] = math.nan if nan else best
    out[1] = math.inf
    if not best < arm_reach or nan:
        return
    sx, sy, sz = shoulder[0], shoulder[1], shoulder[2]
    ex, ey, ez = elbow_xyz(sx, sy, sz, hx, hy, hz, pole[0], pole[1], pole[2], upper, fore)
    fx, fy, fz = ex - hx, ey - hy, ez - hz
    vx, vy, vz = ex - sx, ey - sy, ez - sz
    best = math.inf
    for r in range(4):
        if r < 2:
            t = 0.4 if r == 0 else 0.8
            cx, cy, cz = hx + fx * t, hy + fy * t, hz + fz * t
        else:
            t = 0.75 if r == 2 else 0.3
            cx, cy, cz = sx + vx * t, sy + vy * t, sz + vz * t
        for i in range(n):
            dx, dy, dz = spheres[i, 0] - cx, spheres[i, 1] - cy, spheres[i, 2] - cz
            gap = math.sqrt(dx * dx + dy * dy + dz * dz) - radii[r + 1, i]
            if gap != gap:
                nan = True
            elif gap < best:
                best = gap
    out[1] = math.nan if nan else best


@_jit
def whole_body_sets(
    site_xpos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    site_ids: np.ndarray,
    body_ids: np.ndarray,
    root_ids: np.ndarray,
    hx: float,
    hy: float,
    hz: float,
    hvx: float,
    hvy: float,
    hvz: float,
    shoulder: np.ndarray,
    pole: np.ndarray,
    upper: float,
    fore: float,
    arm_prev: np.ndarray,
    have_prev: bool,
    dt: float,
    out: np.ndarray,
) -> None:
    """The whole-body sphere sets of one tick (:class:`~ttc_gym.sim.sensing.WholeBodySensing`).

    Args:
        site_xpos, cvel, subtree_com: MuJoCo's ``data`` arrays of the same names.
        site_ids, body_ids, root_ids: each robot sphere's site, its body and that body's
            subtree root, (n,).
        hx, hy, hz, hvx, hvy, hvz: the sensed hand's centre (m) and velocity (m/s).
        shoulder, pole, upper, fore: the arm (:func:`~ttc_gym.sim.human_body.elbow_position`).
        arm_prev: the person's five sphere centres of the previous tick, (5, 3); overwritten
            with this tick's.
        have_prev: False on the first tick of a run (the arm's velocities are then 0).
        dt: the control period, s.
        out: written, (2 n + 10, 3), in rows: the robot spheres' centres and velocities (v + w
            x r of their bodies' spatial velocities about the subtree's centre of mass), n
            each; the person's sphere centres (hand, two on the forearm, two on the upper arm)
            and velocities (the hand's as given, the arm's differenced), 5 each.

    The same IEEE operations in the same order as the NumPy path they replace
    (:meth:`~ttc_gym.sim.sensing.Sensing.robot`,
    :meth:`~ttc_gym.sim.human_body.HumanBody.spheres` at
    :func:`~ttc_gym.sim.human_body.elbow_position`), bit for bit.
    """
    n = site_ids.shape[0]
    p_r, v_r, p_h, v_h = out[:n], out[n : 2 * n], out[2 * n : 2 * n + 5], out[2 * n + 5 :]
    for k in range(site_ids.shape[0]):
        s, b, root = site_ids[k], body_ids[k], root_ids[k]
        px, py, pz = site_xpos[s, 0], site_xpos[s, 1], site_xpos[s, 2]
        r0, r1, r2 = px - subtree_com[root, 0], py - subtree_com[root, 1], pz - subtree_com[root, 2]
        w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
        p_r[k, 0], p_r[k, 1], p_r[k, 2] = px, py, pz
        v_r[k, 0] = cvel[b, 3] + w1 * r2 - w2 * r1
        v_r[k, 1] = cvel[b, 4] + w2 * r0 - w0 * r2
        v_r[k, 2] = cvel[b, 5] + w0 * r1 - w1 * r0
    sx, sy, sz = shoulder[0], shoulder[1], shoulder[2]
    ex, ey, ez = elbow_xyz(sx, sy, sz, hx, hy, hz, pole[0], pole[1], pole[2], upper, fore)
    fx, fy, fz = ex - hx, ey - hy, ez - hz
    ux, uy, uz = ex - sx, ey - sy, ez - sz
    p_h[0, 0], p_h[0, 1], p_h[0, 2] = hx, hy, hz
    p_h[1, 0], p_h[1, 1], p_h[1, 2] = hx + fx * 0.4, hy + fy * 0.4, hz + fz * 0.4
    p_h[2, 0], p_h[2, 1], p_h[2, 2] = hx + fx * 0.8, hy + fy * 0.8, hz + fz * 0.8
    p_h[3, 0], p_h[3, 1], p_h[3, 2] = sx + ux * 0.75, sy + uy * 0.75, sz + uz * 0.75
    p_h[4, 0], p_h[4, 1], p_h[4, 2] = sx + ux * 0.3, sy + uy * 0.3, sz + uz * 0.3
    for i in range(5):
        for j in range(3):
            v_h[i, j] = (p_h[i, j] - arm_prev[i, j]) / dt if have_prev else 0.0
            arm_prev[i, j] = p_h[i, j]
    v_h[0, 0], v_h[0, 1], v_h[0, 2] = hvx, hvy, hvz
