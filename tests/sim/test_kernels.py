"""The tick's compiled kernels against plain NumPy oracles written from their definitions."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.sim.human_body import FOREARM_M, POLE, SHOULDER, UPPER_ARM_M, HumanBody
from ttc_gym.sim.kernels import dls_track, person_separation
from ttc_gym.sim.scene import CellConfig, build_model


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _oracle(jac, dof0, pos, mat, orient, line, s, speed, k, g, damping2, joints, q, dt):
    """The controller's tick from its definition: twist = segment velocity + k (path point -
    TCP) and the small-angle rotation vector of orient R^T; qdot = J^T (J J^T + l^2 I)^-1
    twist, scaled into the speed limits, integrated, clipped, with the servo feed-forward."""
    start, u = line[:3], line[3:]
    twist = np.empty(6)
    twist[:3] = u * speed + k * (start + u * s - pos)
    big_s = orient.reshape(3, 3) @ mat.reshape(3, 3).T
    skew = big_s - big_s.T
    twist[3:] = g * np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    j = jac[:, dof0 : dof0 + 7]
    w = j.T @ np.linalg.solve(j @ j.T + damping2 * np.eye(6), twist)
    over = np.max(np.abs(w) * joints[:, 0])
    if over > 1.0:
        w = w / over
    qn = np.clip(q + w * dt, joints[:, 1], joints[:, 2])
    qd = (qn - q) / dt
    return qn, qd, qn + joints[:, 3] * qd


def _case(rng, nv=12, dof0=3):
    jac = np.zeros((6, nv))
    jac[:, dof0 : dof0 + 7] = rng.normal(scale=0.5, size=(6, 7))
    joints = np.stack(
        [
            1.0 / rng.uniform(0.5, 2.0, 7),
            np.where(rng.random(7) < 0.5, -np.inf, rng.uniform(-2.0, -0.1, 7)),
            np.where(rng.random(7) < 0.5, np.inf, rng.uniform(0.1, 2.0, 7)),
            rng.uniform(0.0, 0.2, 7),
        ],
        axis=1,
    )
    line = np.concatenate([rng.normal(size=3), _rotation(rng)[0]])
    return dict(
        jac=jac,
        dof0=dof0,
        pos=rng.normal(size=3),
        mat=_rotation(rng).ravel(),
        orient=_rotation(rng).ravel(),
        line=line,
        s=float(rng.uniform(0, 0.5)),
        speed=float(rng.uniform(0, 0.2)),
        k=float(rng.uniform(1, 30)),
        g=float(rng.uniform(1, 10)),
        damping2=float(rng.uniform(1e-5, 1e-3)),
        joints=np.ascontiguousarray(joints),
        q=rng.uniform(-1.5, 1.5, 7),
        dt=0.01,
    )


def _run(c):
    q, qdot, ctrl = c["q"].copy(), np.full(7, np.nan), np.full(7, np.nan)
    dls_track(
        c["jac"],
        c["dof0"],
        c["pos"],
        c["mat"],
        c["orient"],
        c["line"],
        c["s"],
        c["speed"],
        c["k"],
        c["g"],
        c["damping2"],
        c["joints"],
        q,
        qdot,
        ctrl,
        c["dt"],
    )
    return q, qdot, ctrl


def test_dls_track_matches_the_numpy_definition_on_random_states():
    rng = np.random.default_rng(7)
    clipped = scaled = 0
    for _ in range(300):
        c = _case(rng)
        got = _run(c)
        want = _oracle(**c)
        for g_, w_ in zip(got, want, strict=True):
            np.testing.assert_allclose(g_, w_, rtol=1e-9, atol=1e-12)
        clipped += int(np.any((want[0] == c["joints"][:, 1]) | (want[0] == c["joints"][:, 2])))
        scaled += int(np.max(np.abs(want[1]) * c["joints"][:, 0]) > 1.0 - 1e-9)
    # the random states exercise the joint ranges and the speed limits, not only the free solve
    assert clipped > 20 and scaled > 20


def test_dls_track_reads_only_the_arm_columns_it_is_given():
    rng = np.random.default_rng(3)
    c = _case(rng, nv=14, dof0=5)
    a = _run(c)
    c["jac"][:, :5] = rng.normal(size=(6, 5))  # other dofs' columns change nothing
    c["jac"][:, 12:] = np.nan
    b = _run(c)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_dls_track_lets_a_nan_jacobian_show_in_the_commands():
    rng = np.random.default_rng(4)
    c = _case(rng)
    c["jac"][2, c["dof0"] + 1] = np.nan
    q, qdot, ctrl = _run(c)
    assert np.isnan(ctrl).any() and np.isnan(qdot).any()


def _brute_separation(spheres, hand, radii, reach):
    body = object.__new__(HumanBody)
    body._s = SHOULDER
    person = body.spheres(hand, _elbow_of(hand))
    gaps = np.linalg.norm(spheres[None, :, :] - person[:, None, :], axis=2) - radii
    hand_sep = float(np.min(gaps[0]))
    arm = float(np.min(gaps[1:])) if hand_sep < reach else math.inf
    return hand_sep, arm


@pytest.fixture(scope="module")
def radii():
    from ttc_gym.sim.sensing import HUMAN_SPHERE_RADII, ROBOT_SPHERE_RADII

    return np.ascontiguousarray(HUMAN_SPHERE_RADII[:, None] + ROBOT_SPHERE_RADII[None, :])


def test_person_separation_matches_brute_force_over_hand_positions(radii):
    rng = np.random.default_rng(11)
    n = radii.shape[1]
    reach = UPPER_ARM_M + FOREARM_M + 0.06
    shoulder, pole = np.array(SHOULDER), np.array(POLE)
    far = 0
    for _ in range(400):
        spheres = rng.uniform([0.0, -0.5, 0.0], [1.0, 0.5, 0.8], size=(n, 3))
        # hands near and far, a hand at the shoulder (the arm folds), one beyond reach
        hand = rng.choice(
            [rng.uniform([0.2, -0.4, 0.0], [1.2, 0.6, 0.6]), shoulder, shoulder + (-2.0, 0, 0)]
        )
        out = np.zeros(2)
        person_separation(spheres, hand, shoulder, pole, UPPER_ARM_M, FOREARM_M, radii, reach, out)
        want = _brute_separation(spheres, hand, radii, reach)
        assert out[0] == pytest.approx(want[0], abs=1e-12)
        if math.isinf(want[1]):
            far += 1
            assert math.isinf(out[1])
        else:
            assert out[1] == pytest.approx(want[1], abs=1e-12)
    assert 0 < far < 400


def test_person_separation_is_nan_when_a_robot_sphere_is(radii):
    n = radii.shape[1]
    spheres = np.full((n, 3), 0.5)
    spheres[3, 1] = np.nan
    out = np.zeros(2)
    hand, shoulder, pole = np.array([0.5, 0.5, 0.6]), np.array(SHOULDER), np.array(POLE)
    person_separation(spheres, hand, shoulder, pole, UPPER_ARM_M, FOREARM_M, radii, 1.0, out)
    assert math.isnan(out[0]) and math.isinf(out[1])


def test_the_cells_model_keeps_the_arms_dofs_contiguous():
    # the compiled controller reads the arm's seven Jacobian columns from the first one on
    from ttc_gym.sim.scene import ARM_JOINTS

    model = build_model(CellConfig())
    dofs = [int(model.joint(j).dofadr[0]) for j in ARM_JOINTS]
    assert dofs == list(range(dofs[0], dofs[0] + 7))


def test_whole_body_sets_equal_the_numpy_path_bit_for_bit():
    from ttc_gym.sim.cell import Cell, SimConfig
    from ttc_gym.sim.kernels import whole_body_sets

    cell = Cell("ttc", sim=SimConfig(sphere_set="whole_body"))
    cell.move_to([0.3, 0.25, 0.25])
    rng = np.random.default_rng(5)
    sensing, d = cell.sensing, cell.data
    prev = None
    for tick in range(60):
        hand = rng.uniform([0.3, -0.3, 0.05], [1.1, 0.5, 0.6])
        hand_v = rng.normal(scale=0.3, size=3)
        cell.tick(np.array([1.3, 0.6, 0.3]), np.zeros(3))  # the arm moves; the shield is clear
        if tick % 10:
            continue
        p_r, v_r = sensing.robot()  # the NumPy path
        arm = HumanBody.spheres(cell.human, hand, _elbow_of(hand))
        want_v = np.zeros((5, 3)) if prev is None else (arm - prev) / sensing.dt_s
        want_v[0] = hand_v
        out = np.full((34, 3), np.nan)
        arm_prev = np.zeros((5, 3)) if prev is None else prev.copy()
        whole_body_sets(
            d.site_xpos, d.cvel, d.subtree_com, *sensing._ids, *hand, *hand_v, *sensing._arm,
            UPPER_ARM_M, FOREARM_M, arm_prev, prev is not None, sensing.dt_s, out,
        )  # fmt: skip
        got = out[:12], out[12:24], out[24:29], out[29:]
        for g_, w_ in zip(got, (p_r, v_r, arm, want_v), strict=True):
            np.testing.assert_array_equal(g_, w_)
        np.testing.assert_array_equal(arm_prev, arm)  # kept for the next tick's velocities
        assert np.abs(v_r).max() > 0.01  # the robot was moving: its velocities were tested
        prev = arm


def _elbow_of(hand):
    from ttc_gym.sim.human_body import elbow_position

    return elbow_position(SHOULDER, hand)


@settings(max_examples=200, deadline=None)
@given(st.tuples(*[st.floats(-1.5, 1.5, allow_nan=False)] * 3))
def test_the_compiled_arm_is_the_spheres_to_the_bit(offset):
    # in reach, folded at the shoulder, or stretched beyond reach
    from ttc_gym.sim.kernels import whole_body_sets

    hand = np.array(SHOULDER) + offset
    body = object.__new__(HumanBody)
    body._s = SHOULDER
    none, ids = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    out, prev = np.full((10, 3), np.nan), np.zeros((5, 3))
    whole_body_sets(
        none, np.zeros((0, 6)), none, ids, ids, ids, *hand, 0.0, 0.0, 0.0, np.array(SHOULDER),
        np.array(POLE), UPPER_ARM_M, FOREARM_M, prev, False, 0.01, out,
    )  # fmt: skip
    p_h, v_h = out[:5], out[5:]
    np.testing.assert_array_equal(p_h, body.spheres(hand, _elbow_of(hand)))
    np.testing.assert_array_equal(v_h[1:], 0.0)


def test_the_kernels_work_where_no_cache_can_be_written(tmp_path):
    # a read-only installation and home: Numba finds no place for its cache, and the kernels
    # compile in the process instead of failing at import
    import subprocess
    import sys

    import ttc_gym.sim.kernels as kernels

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "kernels_copy.py").write_text(Path(kernels.__file__).read_text())
    (pkg / "__pycache__").write_text("")  # a file: no __pycache__ directory can be made here
    blocked = tmp_path / "not_a_dir"
    blocked.write_text("")
    env = {
        "PATH": "/usr/bin:/bin",
        "HOME": str(blocked / "home"),
        "XDG_CACHE_HOME": str(blocked / "cache"),
        "PYTHONPATH": str(pkg),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    code = (
        "import math, numpy as np, kernels_copy as k\n"
        "print(k.elbow_xyz.__class__.__name__, k.elbow_xyz._cache.__class__.__name__)\n"
        "e = k.elbow_xyz(0.98, 0.16, 0.33, 0.6, 0.1, 0.2, 0.0, 0.0, -1.0, 0.3, 0.27)\n"
        "print(all(map(math.isfinite, e)))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["CPUDispatcher", "NullCache", "True"]
