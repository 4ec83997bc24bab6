"""The running cell: the shield inside the tick, the lamp, grasping, determinism, rendering."""

import dataclasses

import mujoco
import numpy as np
import pytest

from ttc_gym.safety import ISOShield
from ttc_gym.sim.cell import LAMP_COLOURS, Cell, SimConfig

FAR, STILL = np.array([1.3, 0.6, 0.3]), np.zeros(3)


def approach(cell, ticks, hand0, hand_v):
    hand = np.array(hand0, float)
    out = []
    for _ in range(ticks):
        out.append(cell.tick(hand, hand_v))
        hand = hand + hand_v * cell.sim_cfg.dt_s
    return out


def test_same_calls_give_bit_identical_states():
    runs = []
    for _ in range(2):
        cell = Cell("fuzzy_iso")
        cell.move_to([0.4, 0.3, 0.15])
        approach(cell, 150, [0.9, 0.3, 0.15], np.array([-0.2, 0.0, 0.0]))
        runs.append(cell.data.qpos.copy())
    np.testing.assert_array_equal(runs[0], runs[1])


def _forward(cell):
    """The current state's kinematics and velocities, computed on a copy of the data."""
    ref = mujoco.MjData(cell.model)
    mujoco.mj_copyData(ref, cell.model, cell.data)
    mujoco.mj_forward(cell.model, ref)
    return ref


def test_a_tick_leaves_the_kinematics_a_step_old_and_every_reader_brings_them_to_now():
    cell = Cell("ttc", sim=SimConfig(sphere_set="whole_body"))
    cell.move_to([0.40, 0.30, 0.15])
    approach(cell, 40, FAR, STILL)  # the arm is on its way: every tick moves it
    d = cell.data
    ref = _forward(cell)
    # as mj_step leaves them: of the state the tick started from, not of qpos now
    assert not np.array_equal(d.site_xpos, ref.site_xpos)
    cell.sync_kinematics()
    for name in ("xpos", "xquat", "site_xpos", "site_xmat", "cvel", "subtree_com"):
        np.testing.assert_array_equal(getattr(d, name), getattr(ref, name), err_msg=name)
    # the readers between ticks sync by themselves, to the same numbers
    tick = cell.tick(FAR, STILL)
    ref = _forward(cell)
    p, v = cell.tcp()
    tcp = cell.model.site("tcp").id
    np.testing.assert_array_equal(p, ref.site_xpos[tcp])
    np.testing.assert_array_equal(cell.robot_spheres(), ref.site_xpos[cell._body_sites])
    token = cell.token_position("token_robot_3")
    np.testing.assert_array_equal(token, ref.xpos[cell.model.body("token_robot_3").id])
    # and the next tick senses the very state they read: its mj_step1 computes the same
    nxt = cell.tick(FAR, STILL)
    np.testing.assert_array_equal(nxt.tcp_m, p)
    np.testing.assert_array_equal(nxt.tcp_velocity_mps, v)
    np.testing.assert_array_equal(nxt.robot_spheres_m, ref.site_xpos[cell._body_sites])
    assert not np.array_equal(tick.tcp_m, nxt.tcp_m)


def test_an_approaching_hand_stops_the_robot_and_the_lamp_goes_amber_then_red():
    cell = Cell("ttc")
    cell.settle_at([0.40, -0.10, 0.15])
    cell.move_to([0.40, 0.40, 0.15])
    ticks = approach(cell, 300, [0.40, 0.65, 0.15], np.array([0.0, -0.25, 0.0]))
    lamps = [t.lamp for t in ticks]
    first_stop = next(i for i, t in enumerate(ticks) if t.stopped)
    assert ticks[first_stop].event == "stop_issued"
    assert ticks[first_stop].decision.value <= 0.5  # TTC under tt_stop
    assert "warning" in lamps[:first_stop] and lamps[0] == "clear"
    assert set(lamps[first_stop:]) == {"stopped"}
    np.testing.assert_allclose(
        cell.model.geom_rgba[cell.model.geom("lamp").id], LAMP_COLOURS["stopped"]
    )
    assert min(t.surface_distance_m for t in ticks[:first_stop]) > 0.0
    assert all(t.speed_mps == 0.0 for t in ticks[first_stop:])


def test_resume_is_refused_while_the_hand_is_close_and_accepted_when_it_left():
    cell = Cell("iso")
    cell.settle_at([0.40, 0.0, 0.15])
    cell.move_to([0.40, 0.30, 0.15])
    p, _ = cell.tcp()
    toward = np.array([0.0, -0.3, 0.0])  # S = 0.3 m/s x 0.5 s = 0.15 m > 0.05 m between surfaces
    assert cell.tick(p + np.array([0, 0.15, 0]), toward).stopped
    cell.request_resume()
    assert cell.tick(p + np.array([0, 0.15, 0]), toward).event == "resume_refused"
    cell.request_resume()
    t = cell.tick(FAR, STILL)
    assert t.event == "resumed" and not t.stopped and t.lamp == "clear"
    moved = approach(cell, 50, FAR, STILL)
    assert np.linalg.norm(moved[-1].tcp_velocity_mps) > 0.1  # under way again


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.2, 0.1]), np.array([0.5, np.inf, 0.1])])
def test_invalid_hand_data_stops_the_robot_and_moves_nothing(bad):
    cell = Cell("ttc")
    cell.move_to([0.4, 0.3, 0.15])
    approach(cell, 20, FAR, STILL)
    before = cell.data.mocap_pos.copy()
    t = cell.tick(bad, STILL)
    assert t.stopped and t.decision.reason == "invalid_input"
    np.testing.assert_array_equal(cell.data.mocap_pos, before)
    assert np.isfinite(cell.data.qpos).all()


def test_whole_body_after_an_invalid_hand_the_arm_velocities_stay_invalid_one_tick():
    # the arm's velocities are differences of its centres: the tick after a reading that was not
    # finite has none to take, so the shield still sees invalid input, and then clear again
    cell = Cell("ttc", sim=SimConfig(sphere_set="whole_body"))
    cell.move_to([0.4, 0.3, 0.15])
    approach(cell, 20, FAR, STILL)
    bad = np.array([np.nan, 0.2, 0.1])
    reasons = [cell.tick(h, STILL).decision.reason for h in (bad, FAR, FAR)]
    assert reasons == ["invalid_input", "invalid_input", "clear"]


def test_bad_shapes_are_named():
    cell = Cell("ttc")
    with pytest.raises(ValueError, match="hand_m"):
        cell.tick([0.1, 0.2], STILL)
    with pytest.raises(ValueError, match="arm_q"):
        cell.reset(arm_q=[0.0] * 6)
    with pytest.raises(ValueError, match="token"):
        cell.grasp("token_nobody")


def test_grasp_carries_a_token_and_release_drops_it_into_a_compartment():
    cell = Cell("none")
    m, d = cell.model, cell.data
    token = d.xpos[m.body("token_robot_0").id].copy()
    assert not cell.grasp("token_robot_0")  # too far from the TCP
    cell.settle_at(token + np.array([0, 0, 0.08]))
    cell.settle_at(token + np.array([0, 0, 0.004]))
    assert cell.grasp("token_robot_0") and cell.holding == "token_robot_0"
    assert not cell.grasp("token_robot_1")  # one at a time
    target = cell.cell_cfg.compartment_centers()[5]
    cell.settle_at(target + np.array([0, 0, 0.12]))
    body = d.xpos[m.body("token_robot_0").id]
    assert body[2] > 0.08  # lifted with the gripper
    cell.settle_at(target + np.array([0, 0, 0.02]))
    assert cell.release() == "token_robot_0" and cell.holding == ""
    approach(cell, 100, FAR, STILL)
    cell.sync_kinematics()
    rest = d.xpos[m.body("token_robot_0").id]
    assert np.linalg.norm(rest[:2] - target[:2]) < cell.cell_cfg.pitch_m / 2  # in the compartment
    assert rest[2] < 0.03  # on the tray's floor


def test_human_tokens_can_be_carried_by_the_hand():
    cell = Cell("none")
    cell.attach("token_human_0")
    hand = np.array([0.6, 0.1, 0.12])
    approach(cell, 30, hand, STILL)
    cell.sync_kinematics()
    np.testing.assert_allclose(cell.data.xpos[cell.model.body("token_human_0").id], hand, atol=2e-3)
    cell.detach("token_human_0")


def test_whole_body_set_is_never_less_cautious_than_the_effector_pair():
    shield = ISOShield()
    cells = {s: Cell(shield, sim=SimConfig(sphere_set=s)) for s in ("effector", "whole_body")}
    for c in cells.values():
        c.move_to([0.4, 0.25, 0.2])
    for k in range(120):
        hand = np.array([0.95 - 0.004 * k, 0.2, 0.25])
        t = {s: c.tick(hand, np.array([-0.4, 0, 0])) for s, c in cells.items()}
        assert t["whole_body"].decision.margin <= t["effector"].decision.margin + 1e-12
    assert cells["whole_body"].monitor.stopped


def test_sim_config_names_bad_values():
    with pytest.raises(ValueError, match="substeps"):
        SimConfig(substeps=0)
    with pytest.raises(ValueError, match="warning_factor"):
        SimConfig(warning_factor=0.5)
    assert dataclasses.replace(SimConfig(), substeps=10).timestep_s == pytest.approx(0.001)


def test_render_is_not_blank():
    cell = Cell("ttc")
    try:
        image = cell.render("overview", 160, 120)
    except Exception as exc:  # pragma: no cover - depends on the machine's OpenGL
        pytest.fail(f"offscreen rendering failed (MUJOCO_GL=egl needs libEGL): {exc}")
    finally:
        cell.close()
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    assert image.std() > 10  # not one flat colour
    # the lamp's colour shows: recolour it and the picture changes
    cell = Cell("ttc")
    a = cell.render("overview", 160, 120).astype(int)
    cell._set_lamp("stopped")
    b = cell.render("overview", 160, 120).astype(int)
    cell.close()
    assert np.abs(a - b).sum() > 0


def test_with_sleeping_islands_resting_tokens_stay_put_and_wake_when_grasped():
    """``SimConfig(sleep=True)``: the feeders' tokens fall asleep and do not drift over a minute
    of simulated time; a grasped token wakes and goes with the gripper."""
    cell = Cell("none", sim=SimConfig(sleep=True))
    d = cell.data
    for _ in range(100):  # 1 s: the tokens settle into their contacts (0.4 mm, as without)
        cell.tick([1.3, 0.6, 0.3], [0.0, 0.0, 0.0])
    start = {t: cell.token_position(t).copy() for t in ("token_robot_0", "token_human_3")}
    for _ in range(6000):  # 60 s, the arm at rest, the hand away
        cell.tick([1.3, 0.6, 0.3], [0.0, 0.0, 0.0])
    assert d.ntree_awake < cell.model.ntree  # something sleeps
    for token, p0 in start.items():
        assert np.abs(cell.token_position(token) - p0).max() < 1e-6, token
    token = "token_robot_0"
    cell.settle_at(cell.token_position(token) + (0.0, 0.0, 0.004))
    assert cell.grasp(token)
    z0 = float(cell.token_position(token)[2])
    cell.move_to(cell.tcp()[0] + (0.0, 0.0, 0.1))
    for _ in range(150):
        cell.tick([1.3, 0.6, 0.3], [0.0, 0.0, 0.0])
    assert float(cell.token_position(token)[2]) > z0 + 0.08  # carried up with the gripper


def test_with_sleeping_islands_the_physics_is_deterministic():
    def run():
        cell = Cell("ttc", sim=SimConfig(sleep=True))
        cell.move_to([0.45, 0.1, 0.15])
        for k in range(300):
            cell.tick([0.9 - 0.001 * k, 0.2, 0.15], [-0.1, 0.0, 0.0])
        return cell.data.qpos.copy(), cell.data.qvel.copy()

    (q1, v1), (q2, v2) = run(), run()
    assert np.array_equal(q1, q2) and np.array_equal(v1, v2)
    with pytest.raises(ValueError, match="sleep must be True or False"):
        SimConfig(sleep="yes")


def test_joint_friction_gives_the_arm_the_friction_of_the_results_recorded_before():
    plain, rough = Cell("none"), Cell("none", sim=SimConfig(joint_friction=True))
    dofs = [plain.model.joint(f"joint_{i}").dofadr[0] for i in range(1, 8)]
    assert not plain.model.dof_frictionloss.any()  # the default: none anywhere, as in Menagerie
    np.testing.assert_array_equal(
        rough.model.dof_frictionloss[dofs], (0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05)
    )
    assert np.count_nonzero(rough.model.dof_frictionloss) == 7  # on the arm's joints only


def test_a_scaling_shield_slows_the_robot_smoothly_on_its_line_instead_of_stopping_it():
    # the robot heads at a still hand; at tt_stop = 3 s the stop-only TTC stops it, the
    # scaling TTC slows it (TTC(k) = gap / (0.2 k) > 3 s) and lets it arrive
    runs = {}
    for name in ("ttc", "ttc_scaled"):
        cell = Cell(name if name == "ttc" else "ttc_scaled")
        cell.monitor.shield.ttstop_s = 3.0
        cell.settle_at([0.40, -0.10, 0.15])
        cell.move_to([0.40, 0.40, 0.15])
        runs[name] = (cell, approach(cell, 500, [0.40, 0.65, 0.15], STILL))
    assert any(t.stopped for t in runs["ttc"][1])
    cell, ticks = runs["ttc_scaled"]
    assert not any(t.stopped for t in ticks) and cell.controller.arrived
    scales = np.array([t.decision.speed_scale for t in ticks])
    np.testing.assert_allclose([t.speed_mps for t in ticks], 0.2 * scales)
    slowed = (scales > 0.05) & (scales < 0.9)
    assert slowed.sum() > 50
    assert {t.lamp for t, s in zip(ticks, slowed, strict=True) if s} == {"warning"}
    # within the arm's acceleration limit (no jumps), and on its line while slowed
    v = np.array([t.tcp_speed_mps for t in ticks])
    a = cell.controller_cfg.max_accel_mps2 * cell.sim_cfg.dt_s
    assert np.abs(np.diff(v)).max() <= 1.5 * a
    tcp = np.array([t.tcp_m for t in ticks])
    assert np.abs(tcp[:, 0] - 0.40).max() < 0.01 and np.abs(tcp[:, 2] - 0.15).max() < 0.01


def test_the_cell_takes_a_scaling_shield_on_the_effector_pair_only():
    with pytest.raises(ValueError, match="effector pair only"):
        Cell("iso_scaled", sim=SimConfig(sphere_set="whole_body"))
