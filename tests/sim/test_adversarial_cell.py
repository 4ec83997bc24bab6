"""A hand motion played in the MuJoCo cell: the TCP cruises on its segment, the hand starts where
the motion says relative to it, and hand-computed cases come out as the two-sphere simulator
says (a still hand ahead is hit at full speed without a shield and is not hit under TTC)."""

import numpy as np
import pytest

from ttc_gym.humans.adversary import HandMotion, HandMotionSpace
from ttc_gym.safety import make_shield
from ttc_gym.sim.adversarial import AdversaryConfig, simulate_motions
from ttc_gym.sim.adversarial_cell import RADIUS_SUM_M, CellStage

CFG = AdversaryConfig()


def _still(gap_m: float, azimuth_rad: float = 0.0) -> dict:
    """A hand that stays where it starts, ``gap_m`` (surfaces) from the TCP."""
    return {
        "start_gap_m": gap_m, "start_azimuth_rad": azimuth_rad, "start_elevation_rad": 0.0,
        "speed0_mps": 0.0, "aim0_rad": 0.0, "roll0_rad": 0.0, "switch_s": 3.0,
        "speed1_mps": 0.0, "aim1_rad": 0.0, "roll1_rad": 0.0, "accel_mps2": 2.0,
    }  # fmt: skip


@pytest.fixture(scope="module")
def stages():
    return {name: CellStage(make_shield(name), CFG) for name in ("none", "ttc")}


def test_the_tcp_cruises_on_its_line_and_the_hand_starts_where_the_motion_says(stages):
    motion = HandMotion.one(_still(1.0, np.pi))  # behind the robot: it moves away
    r = stages["ttc"].run(motion)
    tcp, hand = r.tcp_path_m, r.hand_path_m
    assert np.abs(tcp[:, 1:]).max() < 5e-3  # on the segment's line (the frame's x axis)
    speed = np.diff(tcp[:, 0]) / CFG.dt_s
    assert speed.min() > 0.19 and speed.max() < 0.21
    offset, _ = HandMotionSpace.hand_start(motion, np.zeros((1, 3)), RADIUS_SUM_M)
    np.testing.assert_allclose(hand[0] - tcp[0], offset[0], atol=1e-9)
    np.testing.assert_allclose(hand, np.repeat(hand[:1], len(hand), axis=0), atol=1e-12)
    assert r.stop_time_s == CFG.horizon_s and r.contact_speed_mps == 0.0
    assert r.min_separation_moving_m == pytest.approx(1.0, abs=1e-3)
    assert not r.hand_below_table


def test_a_still_hand_ahead_is_hit_at_full_speed_without_a_shield(stages):
    params = _still(0.3)
    r = stages["none"].run(HandMotion.one(params))
    sim = simulate_motions(make_shield("none"), HandMotion.one(params), CFG)
    assert sim.contact_speed_mps[0] == pytest.approx(0.2)
    assert r.contact_speed_mps == pytest.approx(0.2, rel=0.03)
    assert r.body_contact_speed_mps == pytest.approx(0.2, rel=0.03)
    assert r.min_separation_moving_m < -0.05  # it drives on into the hand


def test_a_still_hand_ahead_stops_ttc_as_in_the_simulator(stages):
    params = _still(0.3)
    r = stages["ttc"].run(HandMotion.one(params))
    sim = simulate_motions(make_shield("ttc"), HandMotion.one(params), CFG)
    # TTC = gap / 0.2 m/s reaches tt_stop = 0.5 s at a gap of 0.1 m, 1.0 s in; then it brakes
    assert r.stop_time_s == pytest.approx(1.0, abs=0.03)
    assert r.stop_time_s == pytest.approx(sim.stop_time_s[0], abs=0.03)
    assert r.contact_speed_mps == 0.0
    assert r.min_separation_moving_m == pytest.approx(sim.min_separation_moving_m[0], abs=0.01)
    assert 0.05 < r.min_separation_moving_m < 0.1


def test_a_run_repeats_exactly(stages):
    params = {**_still(0.4, 0.3), "speed0_mps": 1.2, "aim0_rad": 0.2, "switch_s": 0.2,
              "speed1_mps": 2.0, "accel_mps2": 30.0}  # fmt: skip
    a = stages["ttc"].run(HandMotion.one(params))
    b = stages["ttc"].run(HandMotion.one(params))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_darting_hand_moves_relative_to_the_tcp_as_in_the_simulator(stages):
    # out of the way at first, then a dart at where the robot is at the switch (no contact:
    # aimed 0.6 rad off); no shield, so both robots cruise along the segment all the way
    params = {**_still(0.5, 2.0), "start_elevation_rad": 0.4, "speed0_mps": 0.6,
              "aim0_rad": 2.5, "roll0_rad": 1.0, "switch_s": 0.8, "speed1_mps": 1.5,
              "aim1_rad": 0.6, "roll1_rad": -0.7, "accel_mps2": 25.0}  # fmt: skip
    r = stages["none"].run(HandMotion.one(params))
    sim = simulate_motions(make_shield("none"), HandMotion.one(params), CFG, record=0)
    cell_rel = r.hand_path_m - r.tcp_path_m
    sim_rel = sim.hand_path - sim.robot_path
    assert np.abs(cell_rel - sim_rel).max() < 1e-3
    assert np.linalg.norm(np.diff(cell_rel, axis=0), axis=1).max() > 0.01  # it moved


def test_a_hand_diving_at_the_table_slides_on_it_in_the_cell_as_in_the_simulator():
    cfg = AdversaryConfig(table_below_m=0.10)  # the cell's own table under the TCP
    params = {**_still(0.3, 0.0), "start_elevation_rad": -0.5, "speed0_mps": 1.0,
              "aim0_rad": 1.2, "roll0_rad": 0.0}  # fmt: skip
    stage = CellStage(make_shield("none"), cfg)
    r = stage.run(HandMotion.one(params))
    sim = simulate_motions(make_shield("none"), HandMotion.one(params), cfg, record=0)
    assert not r.hand_below_table
    tcp_z = r.tcp_path_m[0, 2]
    assert r.hand_path_m[:, 2].min() == pytest.approx(tcp_z - 0.10 + 0.05, abs=1e-9)
    assert sim.hand_path[:, 2].min() == pytest.approx(-0.05, abs=1e-12)
    np.testing.assert_allclose(
        r.hand_path_m - r.tcp_path_m, sim.hand_path - sim.robot_path, atol=1e-3
    )
