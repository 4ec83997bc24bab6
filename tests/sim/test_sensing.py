"""Sensing: the sphere sets' velocities from MuJoCo's body velocities match finite differences."""

import mujoco
import numpy as np
import pytest

from ttc_gym.sim.cell import Cell, SimConfig
from ttc_gym.sim.sensing import (
    ROBOT_SPHERE_NAMES,
    EffectorSensing,
    WholeBodySensing,
    make_sensing,
)

FAR, STILL = np.array([1.3, 0.6, 0.3]), np.zeros(3)


@pytest.fixture(scope="module")
def moving():
    """A cell mid-move, with the joints all turning (the arm's state, kinematics current)."""
    cell = Cell("none", sim=SimConfig(sphere_set="whole_body"))
    cell.move_to([0.35, 0.35, 0.15])
    for _ in range(40):
        cell.tick(FAR, STILL)
    return cell


def test_robot_sphere_velocities_match_finite_differences(moving):
    m = moving.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, moving.data)
    mujoco.mj_forward(m, d)
    sensing = make_sensing("whole_body", m, d, moving.human, 0.01)
    p0, v0 = (a.copy() for a in sensing.robot())
    h = 1e-6  # integrate the positions by qvel for a tiny time: the exact kinematic derivative
    qpos = d.qpos.copy()
    mujoco.mj_integratePos(m, d.qpos, d.qvel, h)
    mujoco.mj_kinematics(m, d)
    p1, _ = sensing.robot()
    np.testing.assert_allclose(v0, (p1 - p0) / h, atol=1e-5)
    assert np.linalg.norm(v0[0]) > 0.05  # the TCP is really moving
    d.qpos[:] = qpos


def test_tcp_is_sphere_zero_of_the_whole_body_set(moving):
    p, v = moving.sensing.tcp()
    ps, vs = moving.sensing.robot()
    np.testing.assert_allclose(p, ps[0])
    np.testing.assert_allclose(v, vs[0])
    s = moving.sensing.robot_set()
    assert s.names == ROBOT_SPHERE_NAMES and s.radii[0] == 0.05
    np.testing.assert_allclose(p, moving.data.site_xpos[moving.model.site("tcp").id])


def test_human_set_velocities_are_differences_and_the_hand_is_reported():
    cell = Cell("none", sim=SimConfig(sphere_set="whole_body"))
    s = cell.sensing
    a = np.arange(15.0).reshape(5, 3) / 10
    first = s.human_set(a, np.array([0.1, 0.2, 0.3]))
    np.testing.assert_allclose(first.velocities[1:], 0.0)
    np.testing.assert_allclose(first.velocities[0], [0.1, 0.2, 0.3])
    second = s.human_set(a + 0.001, np.zeros(3))
    np.testing.assert_allclose(second.velocities[1:], 0.1)
    np.testing.assert_allclose(second.velocities[0], 0.0)
    assert first.radii[0] == 0.05


def test_the_sphere_set_is_a_strategy_chosen_once():
    assert type(Cell("none").sensing) is EffectorSensing
    whole = Cell("none", sim=SimConfig(sphere_set="whole_body")).sensing
    assert type(whole) is WholeBodySensing and whole.name == "whole_body"
    assert len(whole.robot_radii) == len(ROBOT_SPHERE_NAMES) and len(whole.human_radii) == 5


def test_unknown_sphere_set_is_named():
    cell = Cell("none")
    with pytest.raises(ValueError, match="sphere_set must be one of 'effector', 'whole_body'"):
        make_sensing("skeleton", cell.model, cell.data, cell.human, 0.01)
    with pytest.raises(ValueError, match="sphere_set"):
        SimConfig(sphere_set="skeleton")
