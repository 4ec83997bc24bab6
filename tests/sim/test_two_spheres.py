"""The Evaluation I simulator: closed-form stop times, the reference loop, settings."""

import dataclasses
import math

import numpy as np
import pytest

from ttc_gym.humans import scenario
from ttc_gym.safety import fuzzy_alpha
from ttc_gym.sim.two_spheres import (
    PRESETS,
    TwoSphereConfig,
    draw_noise,
    make_method_shields,
    simulate,
    simulate_loop,
)

NOISE_FREE = dataclasses.replace(PRESETS["paper"], noise_on="none")


def closed_form(key: str, method: str, v_h: np.ndarray, cfg: TwoSphereConfig):
    """First tick at which each criterion fires on a straight noise-free approach, by hand.

    Paper preset: initial distances between surfaces, ISO with speed magnitudes. The surface gap
    closes at w per second: A: v_h + v_r, C: v_r - v_h, E: v_h - v_r."""
    v_r = cfg.robot_speed_mps
    gap0 = scenario(key).initial_distance_m
    w = {"A": v_h + v_r, "C": v_r - v_h, "E": v_h - v_r}[key]
    if method == "ttc":
        fire_gap = w * cfg.ttstop_s  # gap / w <= tt_stop
    else:
        alpha = 1.0
        if method == "fuzzy_iso":  # d_dot = -w, v_r . v_h = +-v_r v_h, constant along the run
            alpha = fuzzy_alpha(-w, (-1 if key == "A" else 1) * v_r * v_h)
        fire_gap = alpha * (v_h + v_r) * cfg.brake_time_s  # gap <= S
    ticks = np.maximum(np.ceil((gap0 - fire_gap) / (w * cfg.dt_s) - 1e-9), 0)
    exact = (gap0 - fire_gap) / (w * cfg.dt_s)
    return ticks * cfg.dt_s, gap0 - w * ticks * cfg.dt_s, exact


@pytest.mark.parametrize("key", ["A", "C", "E"])
@pytest.mark.parametrize("method", ["ttc", "iso", "fuzzy_iso"])
def test_noise_free_runs_stop_at_the_closed_form_tick(key, method):
    sc = scenario(key)
    speeds = sc.human_speeds(np.random.default_rng(1), 200)
    if key == "C":
        speeds = np.clip(speeds, 0.01, None)
    noise = draw_noise(np.random.default_rng(0), len(speeds), NOISE_FREE)
    res = simulate(sc, make_method_shields(NOISE_FREE)[method], speeds, noise, NOISE_FREE)
    t, d, exact = closed_form(key, method, speeds, NOISE_FREE)
    # a crossing within rounding of a tick may fall on either side of it: leave those out
    clear = np.abs(exact - np.round(exact)) > 1e-6
    assert clear.sum() > 150
    np.testing.assert_allclose(res.time_moving_s[clear], t[clear], atol=1e-9)
    np.testing.assert_allclose(res.final_distance_m[clear], d[clear], atol=1e-9)
    assert res.stopped.all() and not res.collided.any()


@pytest.mark.parametrize("preset", ["paper", "literal"])
@pytest.mark.parametrize("key", ["A", "C", "E"])
def test_vectorised_simulator_equals_the_per_run_loop(preset, key):
    cfg = PRESETS[preset]
    sc = scenario(key)
    rng = np.random.default_rng(9)
    speeds = sc.human_speeds(rng, 12)
    noise = draw_noise(rng, 12, cfg)
    for name, shield in (make_method_shields(cfg) | make_method_shields(cfg, scaled=True)).items():
        a = simulate(sc, shield, speeds, noise, cfg)
        b = simulate_loop(sc, shield, speeds, noise, cfg)
        np.testing.assert_allclose(a.travelled_m, b.travelled_m, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(a.time_moving_s, b.time_moving_s, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(a.final_distance_m, b.final_distance_m, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(a.min_surface_distance_m, b.min_surface_distance_m, atol=1e-12)
        np.testing.assert_array_equal(a.stopped, b.stopped)


def test_without_a_stop_the_run_lasts_the_horizon():
    cfg = dataclasses.replace(NOISE_FREE, horizon_s=1.0)
    sc = scenario("G")  # agents getting away: nothing fires
    res = simulate(
        sc,
        make_method_shields(cfg)["ttc"],
        np.array([0.4, 0.5]),
        draw_noise(np.random.default_rng(0), 2, cfg),
        cfg,
    )
    np.testing.assert_allclose(res.time_moving_s, 1.0)
    # surfaces 0.4 m apart at the start, opening at v_h + v_r for 1 s
    np.testing.assert_allclose(res.final_distance_m, 0.4 + np.array([0.6, 0.7]))
    assert not res.stopped.any()


def test_noise_power_and_targets():
    cfg = PRESETS["paper"]
    assert cfg.noise_std_mps == pytest.approx(0.1)  # -20 dBW: variance 0.01 (m/s)^2
    r, h = draw_noise(np.random.default_rng(0), 500, cfg)
    assert not r.any() and abs(h.std() - 0.1) < 0.001
    r, h = draw_noise(np.random.default_rng(0), 50, dataclasses.replace(cfg, noise_on="both"))
    assert r.any() and h.any()


def test_recorded_path_follows_the_run():
    cfg = PRESETS["paper"]
    sc = scenario("A")
    rng = np.random.default_rng(2)
    speeds = sc.human_speeds(rng, 5)
    res = simulate(
        sc, make_method_shields(cfg)["ttc"], speeds, draw_noise(rng, 5, cfg), cfg, record=3
    )
    assert res.path.shape == (round(res.time_moving_s[3] / cfg.dt_s) + 1, 3)
    assert res.path[0, 0] == pytest.approx(1.0)  # 0.9 m between surfaces: centre at 1.0 m


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("noise_on", "hand", "noise_on must be one of 'both', 'human', 'robot', 'none'"),
        ("speed_mode", "abs", "speed_mode must be one of"),
        ("distance", "edge", "distance must be one of 'surface', 'centre'"),
        ("dt_s", 0.0, "dt_s must be a finite number > 0"),
        ("noise_dbw", math.nan, "noise_dbw must be finite"),
    ],
)
def test_config_validation(field, value, match):
    with pytest.raises(ValueError, match=match):
        TwoSphereConfig(**{field: value})


def test_noise_shape_checked():
    cfg = PRESETS["paper"]
    with pytest.raises(ValueError, match="noise must have shape"):
        simulate(
            scenario("A"),
            make_method_shields(cfg)["ttc"],
            np.array([0.4]),
            (np.zeros((3, 1, 3)), np.zeros((3, 1, 3))),
            cfg,
        )


def test_a_stop_only_robot_travels_at_full_speed_and_a_scaled_one_slower():
    """Noise-free case A (head-on): the stop-only robot's path is its speed times its time
    moving; the TTC-scaled robot slows before it stops, so it covers less than full speed would
    in its (longer) time, and it never touches the hand."""
    sc = scenario("A")
    speeds = sc.human_speeds(np.random.default_rng(3), 50)
    noise = draw_noise(np.random.default_rng(0), 50, NOISE_FREE)
    v = NOISE_FREE.robot_speed_mps
    stop = simulate(sc, make_method_shields(NOISE_FREE)["ttc"], speeds, noise, NOISE_FREE)
    np.testing.assert_allclose(stop.travelled_m, v * stop.time_moving_s, atol=1e-12)
    ttc_scaled = make_method_shields(NOISE_FREE, scaled=True)["ttc_scaled"]
    scaled = simulate(sc, ttc_scaled, speeds, noise, NOISE_FREE)
    assert (scaled.time_moving_s >= stop.time_moving_s).all()
    assert (scaled.travelled_m < v * scaled.time_moving_s - 1e-6).all()
    assert scaled.stopped.all() and not scaled.collided.any()
