"""The falsification simulator and its motion space: hand-computed stops and braking, the human
limits held tick by tick, latency, and the space's mapping."""

import numpy as np
import pytest

from ttc_gym.humans.adversary import PARAMETERS, HandMotionSpace
from ttc_gym.safety import make_shield
from ttc_gym.sim.adversarial import AdversaryConfig, simulate_motions

SPACE = HandMotionSpace()


def _motion(**values):
    base = {name: lo for name, lo, _, _ in PARAMETERS}
    base |= {"start_azimuth_rad": 0.0, "start_elevation_rad": 0.0, "switch_s": 3.0}
    base |= values
    return SPACE.decode(SPACE.encode(base)[None, :])


def test_decode_inverts_encode_and_keeps_the_bounds():
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.5, 1.5, size=(200, SPACE.dim))  # outside the cube: clipped
    m = SPACE.decode(x)
    for name, lo, hi, _ in PARAMETERS:
        v = getattr(m, name)
        assert (v >= lo).all() and (v <= hi).all(), name
    inside = np.clip(x, 0, 1)
    back = np.array([SPACE.encode(m.at(i)) for i in range(200)])
    np.testing.assert_allclose(back, inside, atol=1e-12)
    with pytest.raises(ValueError, match=r"x must have shape \(n, 11\)"):
        SPACE.decode(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="x must be finite"):
        SPACE.decode(np.full((1, SPACE.dim), np.nan))


def test_a_still_hand_ahead_is_hit_at_full_speed_without_a_shield():
    # the hand's surface 0.3 m ahead on +x, still: the robot at 0.2 m/s closes it in 1.5 s
    r = simulate_motions(make_shield("none"), _motion(start_gap_m=0.3), AdversaryConfig())
    assert r.contact_speed_mps[0] == pytest.approx(0.2)
    assert r.min_separation_moving_m[0] < 0.0


@pytest.mark.parametrize("name", ["ttc", "iso"])
def test_a_still_hand_ahead_stops_the_robot_at_the_threshold_then_it_brakes(name):
    """TTC = gap / 0.2 <= 0.5 s and ISO's S = 0.2 * 0.5 = 0.1 m fire at the same gap, 0.1 m
    (chapter defaults); braking from 0.2 m/s at 0.8 m/s^2 covers 0.2^2 / 1.6 = 0.025 m more
    (to a tick), so the robot comes to rest about 0.075 m from the hand, without contact."""
    cfg = AdversaryConfig()
    r = simulate_motions(make_shield(name), _motion(start_gap_m=0.3), cfg, record=0)
    assert r.contact_speed_mps[0] == 0.0
    assert r.stop_time_s[0] == pytest.approx((0.3 - 0.1) / 0.2, abs=0.011)
    gap = np.linalg.norm(r.robot_path - r.hand_path, axis=1) - 0.1
    assert gap.min() == pytest.approx(0.075, abs=0.003)
    assert r.min_separation_moving_m[0] == pytest.approx(gap.min(), abs=0.003)


def test_latency_delays_the_stop_by_its_ticks():
    late = AdversaryConfig(sensor_latency_s=0.1)
    on_time = simulate_motions(make_shield("ttc"), _motion(start_gap_m=0.3), AdversaryConfig())
    delayed = simulate_motions(make_shield("ttc"), _motion(start_gap_m=0.3), late)
    # a still hand: the late reading is the same place, so the stop is not later
    assert delayed.stop_time_s[0] == on_time.stop_time_s[0]
    # a hand coming at 0.5 m/s from 0.6 m: ISO's S = (0.5 + 0.2) 0.5 = 0.35 m. On time the gap
    # 0.6 - 0.7 t reaches it at 0.357 s; seen 0.1 s late the hand is 0.05 m further, the gap
    # read is 0.65 - 0.7 t, and the stop comes at 0.429 s
    m = _motion(start_gap_m=0.6, speed0_mps=0.5)
    t0 = simulate_motions(make_shield("iso"), m, AdversaryConfig()).stop_time_s[0]
    t1 = simulate_motions(make_shield("iso"), m, late).stop_time_s[0]
    assert t0 == pytest.approx(0.25 / 0.7, abs=0.011)
    assert t1 == pytest.approx(0.30 / 0.7, abs=0.011)


def test_the_hand_keeps_within_its_speed_and_acceleration():
    rng = np.random.default_rng(3)
    cfg = AdversaryConfig()
    for i in range(20):
        m = SPACE.decode(rng.uniform(size=(1, SPACE.dim)))
        r = simulate_motions(make_shield("ttc"), m, cfg, record=0)
        v = np.diff(r.hand_path, axis=0) / cfg.dt_s
        assert (np.linalg.norm(v, axis=1) <= 2.0 + 1e-9).all(), i
        a = np.linalg.norm(np.diff(v, axis=0), axis=1) / cfg.dt_s
        assert (a <= m.accel_mps2[0] + 1e-6).all(), i
        assert np.isfinite(r.min_separation_moving_m).all()


def test_a_scaled_shield_slows_within_the_arm_acceleration():
    cfg = AdversaryConfig()
    r = simulate_motions(make_shield("ttc_scaled"), _motion(start_gap_m=0.3), cfg, record=0)
    speed = np.linalg.norm(np.diff(r.robot_path, axis=0), axis=1) / cfg.dt_s
    assert (np.abs(np.diff(speed)) <= 0.2 / 0.25 * cfg.dt_s + 1e-9).all()
    assert speed.max() <= 0.2 + 1e-12 and r.contact_speed_mps[0] == 0.0


def test_bad_config_is_named():
    with pytest.raises(ValueError, match="stopping_time_s"):
        AdversaryConfig(stopping_time_s=0.0)
    with pytest.raises(ValueError, match="sensor_latency_s"):
        AdversaryConfig(sensor_latency_s=-1.0)
