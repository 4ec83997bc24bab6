"""The Gen3 controller in the cell: straight lines at 0.2 m/s, gripper down, limits, the stop."""

import mujoco
import numpy as np
import pytest

from ttc_gym.sim.cell import Cell
from ttc_gym.sim.controller import DOWN, JOINT_SPEED_LIMITS, ControllerConfig

FAR = np.array([1.3, 0.6, 0.3])  # a hand far away: the shield stays clear
STILL = np.zeros(3)


def drive(cell, goal, max_ticks=1000):
    cell.move_to(goal)
    log = []
    for _ in range(max_ticks):
        t = cell.tick(FAR, STILL)
        log.append(
            (t.tcp_m, t.tcp_velocity_mps, cell.controller.point(), cell.data.qvel[:7].copy())
        )
        if cell.controller.arrived:
            break
    return log


@pytest.fixture(scope="module")
def cell():
    c = Cell("ttc")
    c.settle_at([0.40, -0.20, 0.20])  # from home to a down-pointing start, at rest
    return c


def test_tracks_a_straight_line_at_0_2_mps_within_millimetres(cell):
    start, goal = cell.tcp()[0], np.array([0.55, 0.20, 0.12])
    log = drive(cell, goal)
    u = (goal - start) / np.linalg.norm(goal - start)
    tcp = np.array([r[0] for r in log])
    off_line = np.linalg.norm((tcp - start) - ((tcp - start) @ u)[:, None] * u, axis=1)
    assert off_line.max() < 2e-3
    lag = np.linalg.norm(tcp - np.array([r[2] for r in log]), axis=1)
    assert lag.max() < 3e-3  # behind the commanded path point by at most 3 mm
    speed = np.linalg.norm([r[1] for r in log], axis=1)
    cruise = speed[40:-40]  # between the acceleration and the braking
    np.testing.assert_allclose(cruise, 0.2, atol=0.005)
    assert np.linalg.norm(cell.tcp()[0] - goal) < 1e-3
    # the gripper points down all along (its z axis along world -z)
    z_axis = cell.data.site_xmat[cell.controller.site].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(z_axis, [0, 0, -1], atol=2e-3)


def test_joint_speed_limits_hold(cell):
    log = drive(cell, [0.30, 0.35, 0.25])
    qvel = np.abs(np.array([r[3] for r in log]))
    assert (qvel <= JOINT_SPEED_LIMITS * 1.05).all()


def test_stop_brings_the_tcp_to_rest_within_the_stopping_time_and_holds_it():
    cfg = ControllerConfig(stopping_time_s=0.3)
    cell = Cell("ttc", controller=cfg)
    cell.settle_at([0.40, -0.20, 0.20])
    cell.move_to([0.40, 0.30, 0.20])
    for _ in range(60):  # cruising
        cell.tick(FAR, STILL)
    assert np.linalg.norm(cell.tcp()[1]) == pytest.approx(0.2, abs=0.01)
    # a hand right in front of the TCP fires the shield
    ticks = []
    for _ in range(150):
        p, _ = cell.tcp()
        ticks.append(cell.tick(p + np.array([0, 0.12, 0]), STILL))
    assert ticks[0].event == "stop_issued" and all(t.stopped for t in ticks)
    speed = np.linalg.norm([t.tcp_velocity_mps for t in ticks], axis=1)
    n_stop = round(cfg.stopping_time_s * 100) + 1  # the tick after the stopping time
    assert speed[:n_stop].max() <= 0.2 + 0.01  # it only slows down
    assert speed[n_stop:].max() < 5e-3  # at rest from the stopping time on
    held = np.array([t.tcp_m for t in ticks[n_stop:]])
    assert np.linalg.norm(held - held[0], axis=1).max() < 1e-3  # and held there
    assert ticks[-1].lamp == "stopped"


def test_limited_joints_are_clipped_and_continuous_ones_are_not():
    cell = Cell("none")
    ctl = cell.controller
    drive(cell, [0.35, 0.0, 0.30])
    cell.move_to([2.0, 0.0, 0.3])  # far out of reach: the arm stretches to its limits
    for _ in range(600):
        cell.tick(FAR, STILL)
    assert np.all(ctl.q_cmd[ctl.limited] <= ctl.hi[ctl.limited] + 1e-12)
    assert np.all(ctl.q_cmd[ctl.limited] >= ctl.lo[ctl.limited] - 1e-12)
    assert np.isinf(ctl.lo[~ctl.limited]).all()  # joints 1, 3, 5, 7 are continuous
    assert np.isfinite(cell.data.qpos).all()


def test_orientation_must_be_a_rotation():
    cell = Cell("none")
    with pytest.raises(ValueError, match="orientation"):
        cell.controller.reset(orientation=np.ones((3, 3)))
    cell.controller.reset(orientation=DOWN)


@pytest.mark.parametrize(
    "field", ["nominal_speed_mps", "stopping_time_s", "position_gain", "damping_m"]
)
def test_config_names_bad_values(field):
    with pytest.raises(ValueError, match=field):
        ControllerConfig(**{field: 0.0})


def test_goal_must_be_a_finite_point():
    cell = Cell("none")
    with pytest.raises(ValueError, match="goal"):
        cell.move_to([0.4, np.nan, 0.2])
    with pytest.raises(ValueError, match="goal"):
        cell.move_to([0.4, 0.2])


def test_mujoco_step_split_is_what_the_cell_uses():
    """mj_step1 + mj_step2 is mj_step for this integrator (the tick relies on it)."""
    cell = Cell("none")
    m = cell.model
    a, b = mujoco.MjData(m), mujoco.MjData(m)
    for d in (a, b):
        mujoco.mj_copyData(d, m, cell.data)
        d.ctrl[1] += 0.2
    for _ in range(50):
        mujoco.mj_step(m, a)
        mujoco.mj_step1(m, b)
        mujoco.mj_step2(m, b)
    np.testing.assert_array_equal(a.qpos, b.qpos)


def test_a_speed_scale_step_and_back_keeps_the_acceleration_limit_and_the_line():
    """The speed a scaling shield publishes, stepped 1 -> 0.2 -> 1 and then 0: the path speed
    follows within the arm's acceleration limit (no jump), the TCP stays on its line, and a
    scale of 0 brings it to rest within the stopping time."""
    cell = Cell("none")
    ctl, cfg = cell.controller, cell.controller_cfg
    cell.settle_at([0.40, -0.25, 0.20])
    start = cell.tcp()[0]
    cell.move_to([0.40, 0.35, 0.20])
    nominal = cfg.nominal_speed_mps
    plan = [1.0] * 60 + [0.2] * 60 + [1.0] * 60 + [0.0] * 60
    speeds, tcp = [], []
    for scale in plan:
        ctl.tick(nominal * scale)  # as Cell.tick does with the published speed
        m, d = cell.model, cell.data
        mujoco.mj_step(m, d, nstep=cell.sim_cfg.substeps)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        speeds.append(ctl.path_speed)
        tcp.append(cell.tcp()[0].copy())
    speeds = np.array(speeds)
    step = cfg.max_accel_mps2 * cell.sim_cfg.dt_s
    assert np.abs(np.diff(speeds)).max() <= step + 1e-12
    assert speeds[100:120] == pytest.approx(0.2 * nominal)  # settled at the scaled speed
    assert speeds[170:180] == pytest.approx(nominal)  # and back
    n_stop = round(cfg.stopping_time_s / cell.sim_cfg.dt_s)
    assert speeds[180 + n_stop :].max() == 0.0  # at rest within the stopping time
    tcp = np.array(tcp)
    u = np.array([0.0, 1.0, 0.0])
    off = np.linalg.norm((tcp - start) - ((tcp - start) @ u)[:, None] * u, axis=1)
    assert off.max() < 3e-3
