"""The kinematic human arm: two-link IK from shoulder and hand, and the mocap placement."""

import functools

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.sim.cell import Cell
from ttc_gym.sim.human_body import FOREARM_M, POLE, SHOULDER, UPPER_ARM_M, elbow_position, quat_z_to

coords = st.floats(-0.6, 0.6, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(coords, coords, coords)
def test_elbow_keeps_the_link_lengths_when_the_hand_is_in_reach(dx, dy, dz):
    shoulder = np.array(SHOULDER)
    hand = shoulder + np.array([dx, dy, dz])
    dist = np.linalg.norm(hand - shoulder)
    elbow = elbow_position(shoulder, hand)
    assert np.linalg.norm(elbow - shoulder) == pytest.approx(UPPER_ARM_M, abs=1e-9)
    if abs(UPPER_ARM_M - FOREARM_M) + 1e-3 < dist < UPPER_ARM_M + FOREARM_M - 1e-3:
        assert np.linalg.norm(hand - elbow) == pytest.approx(FOREARM_M, abs=1e-9)
    elif dist >= UPPER_ARM_M + FOREARM_M - 1e-3:  # out of reach: stretched toward the hand
        u = (hand - shoulder) / dist
        assert np.dot((elbow - shoulder) / UPPER_ARM_M, u) > 0.99


def test_elbow_bends_toward_the_pole():
    shoulder = np.array(SHOULDER)
    hand = shoulder + np.array([-0.45, 0.0, 0.0])
    elbow = elbow_position(shoulder, hand)
    mid = 0.5 * (shoulder + hand)
    assert np.dot(elbow - mid, POLE) > 0  # down and out, not up
    assert elbow[2] < shoulder[2]


@pytest.mark.parametrize(
    "d", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0.3, -0.4, 0.2), (-1e-3, 2e-3, -1)]
)
def test_quat_z_to_rotates_z_onto_the_direction(d):
    q = np.array(quat_z_to(*d))
    assert np.linalg.norm(q) == pytest.approx(1.0)
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.array([0.0, 0.0, 1.0]), q)
    np.testing.assert_allclose(out, np.array(d) / np.linalg.norm(d), atol=1e-9)


def test_place_moves_the_segments_between_shoulder_elbow_and_hand():
    cell = Cell("none")
    m, d = cell.model, cell.data
    hand = np.array([0.7, 0.1, 0.15])
    elbow = cell.human.place(hand)
    mujoco.mj_kinematics(m, d)
    np.testing.assert_allclose(d.xpos[m.body("human_hand").id], hand)
    for name, (a, b) in (
        ("human_upper_arm", (np.array(SHOULDER), elbow)),
        ("human_forearm", (elbow, hand)),
    ):
        g = m.geom(name).id
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(d.geom_xpos[g], 0.5 * (a + b), atol=1e-12)
        np.testing.assert_allclose(abs(axis @ (b - a)) / np.linalg.norm(b - a), 1.0, atol=1e-9)
    spheres = cell.human.spheres(hand, elbow)
    assert spheres.shape == (5, 3)
    np.testing.assert_allclose(spheres[0], hand)


@functools.cache
def _body():
    return Cell("none").human


@settings(max_examples=200, deadline=None)
@given(
    st.tuples(*[st.floats(-1.5, 1.5, allow_nan=False)] * 3),
)
def test_the_arm_spheres_of_the_tick_are_the_spheres_to_the_bit(offset):
    body = _body()
    hand = [SHOULDER[i] + offset[i] for i in range(3)]  # in reach, folded, or stretched
    expected = body.spheres(hand, elbow_position(body.shoulder, hand))[1:]
    got = body.arm_spheres(hand)
    assert got.shape == (4, 3) and np.array_equal(got, expected)
