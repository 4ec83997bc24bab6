"""Shields: the factory, hand-computed decisions, fail-safe on bad data, and path agreement."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ttc_gym.safety import (
    DEFAULT_FUZZY_ISO,
    SHIELD_NAMES,
    FuzzyISOShield,
    ISOParams,
    ISOShield,
    SphereSet,
    TTCShield,
    fuzzy_alpha,
    make_shield,
)


def test_factory_builds_each_name():
    assert SHIELD_NAMES == ("ttc", "iso", "fuzzy_iso", "none")
    for name in SHIELD_NAMES:
        assert make_shield(name).name == name


def test_unknown_name_lists_valid_ones():
    with pytest.raises(
        ValueError,
        match=r"shield must be one of 'ttc', 'iso', 'fuzzy_iso', 'none', 'ttc_scaled', "
        r"'iso_scaled', 'fuzzy_iso_scaled', got 'ISO'",
    ):
        make_shield("ISO")


def test_bad_parameters_are_value_errors_naming_them():
    with pytest.raises(ValueError, match=r"ttstop_s must be a finite number > 0, got -0\.5"):
        make_shield("ttc", ttstop_s=-0.5)
    with pytest.raises(ValueError, match="robot_radius_m must be a finite number > 0, got 0"):
        make_shield("iso", robot_radius_m=0)
    with pytest.raises(ValueError, match=r"invalid parameter for shield 'ttc'.*tt_stop"):
        make_shield("ttc", tt_stop=0.5)
    with pytest.raises(ValueError, match="reaction_time_s must be a finite number >= 0"):
        make_shield("iso", reaction_time_s=-1.0)
    with pytest.raises(ValueError, match="allowed: reaction_time_s"):
        make_shield("iso", reaction_s=1.0)


def test_ttc_decision_by_hand():
    shield = TTCShield(ttstop_s=0.5)
    # head-on: gap 0.3 m at 0.5 m/s closing -> TTC 0.6 s: clear by 0.1 s
    d = shield.decide((0, 0, 0), (0.2, 0, 0), (0.4, 0, 0), (-0.3, 0, 0))
    assert (d.stop, d.reason) == (False, "clear")
    assert (d.value, d.threshold, d.margin) == pytest.approx((0.6, 0.5, 0.1))
    # gap 0.25 m at 0.5 m/s -> exactly tt_stop: Algorithm 1 stops on equality (ttc <= ttstop)
    d = shield.decide((0, 0, 0), (0.2, 0, 0), (0.35, 0, 0), (-0.3, 0, 0))
    assert d.stop and d.reason == "threshold" and d.value == pytest.approx(0.5)
    # moving apart, however close: no contact ahead
    d = shield.decide((0, 0, 0), (-0.2, 0, 0), (0.11, 0, 0), (0.3, 0, 0))
    assert not d.stop and d.value == math.inf and d.margin == math.inf


def test_iso_decision_by_hand_for_each_speed_reading():
    # human 0.4 m away (surface distance 0.3 m), walking away at 0.3 m/s, robot following at 0.2
    state = ((0, 0, 0), (0.2, 0, 0), (0.4, 0, 0), (0.3, 0, 0))
    expected_s = {"directed": 0.0, "directed_clamped": 0.1, "magnitude": 0.25}
    for mode, s in expected_s.items():
        d = ISOShield(speed_mode=mode).decide(*state)
        # directed: S = (-0.3 + 0.2) 0.5 = -0.05, floored at contact (0 between surfaces)
        assert d.value == pytest.approx(0.3) and d.threshold == pytest.approx(s), mode
        assert not d.stop
    # centre distances: value 0.4, the floor is the radius sum 0.1
    d = ISOShield(surface_distance=False).decide(*state)
    assert (d.value, d.threshold) == pytest.approx((0.4, 0.1))


def test_iso_full_terms_in_the_shield():
    params = ISOParams(
        reaction_time_s=0.1, stopping_time_s=0.3, stopping_speed_mps=0.1, intrusion_m=0.05
    )
    d = ISOShield(params).decide((0, 0, 0), (0.2, 0, 0), (0.6, 0, 0), (-1.0, 0, 0))
    # S = 1.0 * 0.4 + 0.2 * 0.1 + 0.1 * 0.3 + 0.05 = 0.5 > 0.5 m surface distance? equal: stop
    assert d.threshold == pytest.approx(0.5) and d.value == pytest.approx(0.5) and d.stop


def test_touching_always_stops_even_when_speeds_say_apart():
    for name in ("ttc", "iso", "fuzzy_iso"):
        d = make_shield(name).decide((0, 0, 0), (-0.5, 0, 0), (0.09, 0, 0), (0.5, 0, 0))
        assert d.stop, name


def test_fuzzy_iso_scales_the_iso_distance():
    state = ((0, 0, 0), (0.2, 0, 0), (0.6, 0, 0), (0.1, 0, 0))  # robot following a slower human
    iso, fuzzy = ISOShield(), FuzzyISOShield()
    d_iso, d_fuzzy = iso.decide(*state), fuzzy.decide(*state)
    alpha = fuzzy.alpha(*state)
    assert alpha == pytest.approx(fuzzy_alpha(-0.1, 0.02))  # d_dot = -(0.2 - 0.1), v_r.v_h = 0.02
    assert d_fuzzy.threshold == pytest.approx(alpha * d_iso.threshold)
    assert 0 < alpha < 1


@pytest.mark.parametrize("name", ["ttc", "iso", "fuzzy_iso"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("slot", range(12))
def test_invalid_sensor_data_stops_and_says_why(name, bad, slot):
    state = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # far, clear
    shield = make_shield(name)
    assert not shield.decide(*state).stop
    state[slot // 3][slot % 3] = bad
    d = shield.decide(*state)
    assert d.stop and d.reason == "invalid_input"
    batch = shield.decide_batch(*(np.array([s, s]) for s in state))
    assert batch.stop.all() and not batch.valid.any()


def test_none_never_stops_and_reports_distance():
    d = make_shield("none").decide((0, 0, 0), (1, 0, 0), (0.05, 0, 0), (-1, 0, 0))
    assert not d.stop and d.reason == "disabled" and d.value == pytest.approx(-0.05)
    b = make_shield("none").decide_batch(np.zeros((3, 3)), (1, 0, 0), (0.05, 0, 0), (-1, 0, 0))
    assert not b.stop.any()


def test_decide_validates_shapes():
    shield = make_shield("ttc")
    with pytest.raises(ValueError, match=r"v_h must have shape \(3,\) for a single pair"):
        shield.decide(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"p_r must be 3 numbers \(x, y, z\), got \(0, 0\)"):
        shield.decide((0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="do not broadcast"):
        shield.decide_batch(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3))


coord = st.floats(-1.0, 1.0, allow_nan=False)
speed = st.floats(-0.8, 0.8, allow_nan=False)
state = st.tuples(*(st.tuples(c, c, c) for c in (coord, speed, coord, speed)))


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(SHIELD_NAMES), state)
def test_single_and_batch_paths_agree(name, s):
    shield = make_shield(name)
    one = shield.decide(*s)
    many = shield.decide_batch(*(np.array([v, v]) for v in s)).at(1)
    assert one.stop == many.stop
    for field in ("value", "threshold", "margin"):
        a, b = getattr(one, field), getattr(many, field)
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12) or (math.isinf(a) and a == b), field


@pytest.mark.parametrize("name", ["ttc", "iso", "fuzzy_iso"])
def test_sphere_sets_pick_the_worst_pair(name):
    rng = np.random.default_rng(3)
    shield = make_shield(name)
    for _ in range(30):
        robot = SphereSet(
            rng.uniform(-0.5, 0.5, (4, 3)), rng.normal(0, 0.3, (4, 3)), rng.uniform(0.03, 0.08, 4)
        )
        human = SphereSet(
            rng.uniform(-0.5, 0.5, (3, 3)), rng.normal(0, 0.3, (3, 3)), rng.uniform(0.03, 0.08, 3)
        )
        got = shield.decide_sets(robot, human).at()
        pairs = {}
        for i in range(4):
            for j in range(3):
                one = type(shield)(robot_radius_m=robot.radii[i], human_radius_m=human.radii[j])
                pairs[i, j] = one.decide(
                    robot.positions[i], robot.velocities[i], human.positions[j], human.velocities[j]
                )
        worst = min(pairs, key=lambda k: pairs[k].margin)
        assert got.stop == any(p.stop for p in pairs.values())
        assert got.margin == pytest.approx(pairs[worst].margin)
        assert pairs[got.robot_index, got.human_index].margin == pytest.approx(pairs[worst].margin)


def test_sphere_set_with_one_bad_sphere_stops():
    robot = SphereSet(np.array([[0, 0, 0], [0.3, 0, 0.0]]), np.zeros((2, 3)), 0.05)
    human = SphereSet(np.array([[2.0, 0, 0], [2.0, np.nan, 0]]), np.zeros((2, 3)), 0.05)
    d = make_shield("ttc").decide_sets(robot, human).at()
    assert d.stop and d.reason == "invalid_input" and d.human_index == 1


# -- finite input the criteria cannot compute (issue: overflow turned into "clear") -----------


def test_overflowing_protective_distance_stops_for_invalid_input():
    """Once, by hand: |v_r| = 2e300 makes S overflow to NaN; it used to be turned into the
    contact floor, and the robot was told "clear"."""
    args = ([0, 0, 0], [2e300, 0, 0], [1e10, 0, 0], [1e300, 0, 0])
    for name in ("ttc", "iso", "fuzzy_iso"):
        shield = make_shield(name)
        single, batch = shield.decide(*args), shield.decide_batch(*args).at()
        assert single.stop and single.reason == "invalid_input", (name, single)
        assert batch.stop and batch.reason == "invalid_input", (name, batch)
        assert math.isnan(single.margin) and math.isnan(batch.margin)
    # far apart, huge but finite distance: ISO's distance itself overflows (|p|^2 = inf)
    assert make_shield("iso").decide([0, 0, 0], [0, 0, 0], [1e200, 0, 0], [0, 0, 0]).reason == (
        "invalid_input"
    )


extreme = st.floats(allow_nan=False, allow_infinity=False)  # the whole finite range, 1e308 too
vector = st.tuples(extreme, extreme, extreme)
mixed = st.one_of(st.floats(-2.0, 2.0), extreme)  # the cell's range, and beyond


@settings(max_examples=400, deadline=None)
@given(vector, vector, vector, vector, st.sampled_from(["ttc", "iso", "fuzzy_iso"]))
# found by hypothesis: the spheres at one place, the relative velocity overflows; the pair path
# read it as a threshold stop (directed speeds 0), the batch path as invalid input
@example((0, 0, 1e291), (0, 0, 1e291), (0, 0, 1e291), (0, 0, -1.7976931348623157e308), "iso")
# found by hypothesis: a huge finite hand speed; the pair path divided its dot product by the
# distance, the batch path multiplied it by the distance's inverse, which overflowed (both
# paths now divide, and add the three products in one order)
@example((0.45, 0, 0.45), (0, 0, 0), (0.45, 0.45, 0.45), (0, 1.7976931348623157e308, 0), "iso")
@example(
    (0.45, 0, 0.45), (0, 0, 0), (0.45, 0.45, 0.45), (0, 1.7976931348623157e308, 0), "fuzzy_iso"
)
def test_a_shield_never_clears_on_anything_it_could_not_compute(p_r, v_r, p_h, v_h, name):
    """Over the whole finite range, on both paths: "clear" only with a real margin > 0 (and for
    the distance criteria a finite distance and protective distance); any NaN among value,
    threshold and margin is a stop for ``invalid_input``; the paths agree on when that is."""
    shield = make_shield(name)
    single = shield.decide(p_r, v_r, p_h, v_h)
    batch = shield.decide_batch(p_r, v_r, p_h, v_h).at()
    for d in (single, batch):
        numbers = (d.value, d.threshold, d.margin)
        if not d.stop:
            assert d.reason == "clear" and d.margin > 0.0 and not any(map(math.isnan, numbers))
            if name != "ttc":
                assert math.isfinite(d.value) and math.isfinite(d.threshold)
        if any(map(math.isnan, numbers)):
            assert d.stop and d.reason == "invalid_input"
    assert (single.reason == "invalid_input") == (batch.reason == "invalid_input"), (single, batch)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(["ttc", "iso", "none"]),
    st.sampled_from(["directed", "directed_clamped", "magnitude"]),
    st.tuples(*(st.tuples(c, c, c) for c in (mixed, mixed) * 2)),
)
# found by hypothesis in a clean clone: the relative position overflows (the largest double less
# a tiny negative one rounds to inf); the pair path gave an invalid decision no threshold, the
# batch path TTC's constant tt_stop (both give NaN now, and "none" -inf)
@example("ttc", "directed", ((1.7976931348623157e308, 0.0, 0.0), (0.0, 0.0, 0.0),
                             (-9.9792015476736e291, 0.0, 0.0), (0.0, 0.0, 0.0)))  # fmt: skip
@example("none", "directed", ((1.7976931348623157e308, 0.0, 0.0), (0.0, 0.0, 0.0),
                              (-9.9792015476736e291, 0.0, 0.0), (0.0, 0.0, 0.0)))  # fmt: skip
# and again: coincident centres, a relative velocity that overflows; the pair path gave the
# value NaN, the batch path the distance of the coincident spheres (NaN on both now; "none"
# reports its distance on both)
@example("iso", "directed", ((-9.9792015476736e291, 0.0, 0.0), (1.7976931348623157e308, 0.0, 0.0),
                             (-9.9792015476736e291, 0.0, 0.0),
                             (-9.9792015476736e291, 0.0, 0.0)))  # fmt: skip
@example("none", "directed", ((-9.9792015476736e291, 0.0, 0.0), (1.7976931348623157e308, 0.0, 0.0),
                              (-9.9792015476736e291, 0.0, 0.0),
                              (-9.9792015476736e291, 0.0, 0.0)))  # fmt: skip
def test_the_two_paths_compute_the_same_numbers_to_the_bit(name, mode, s):
    """TTC, ISO (each speed reading) and "none" compute the very numbers on the single-pair and
    the batch path (the same operations in the same order, each dot product (x + y) + z), over
    small and extreme finite readings; Fuzzy ISO differs only by its two inference engines."""
    shield = make_shield(name, speed_mode=mode) if name == "iso" else make_shield(name)
    one = shield.decide(*s)
    many = shield.decide_batch(*(np.array([v] * 7) for v in s)).at(3)  # a batch, as used
    for field in ("value", "threshold", "margin"):
        a, b = getattr(one, field), getattr(many, field)
        assert a == b or (math.isnan(a) and math.isnan(b)), (field, a, b)
    assert one.stop == many.stop and (name == "none" or one.reason == many.reason)


@pytest.mark.parametrize("mode", ["directed", "directed_clamped", "magnitude"])
@pytest.mark.parametrize("name", ["ttc", "iso", "none"])
def test_the_two_paths_are_the_same_to_the_bit_on_random_states(name, mode):
    """The same on 2000 random states of the cell's scale (hypothesis favours round numbers,
    whose dot products round alike in any order)."""
    shield = make_shield(name, speed_mode=mode) if name == "iso" else make_shield(name)
    rng = np.random.default_rng(17)
    p_r, p_h = rng.normal(scale=0.4, size=(2, 2000, 3))
    v_r, v_h = rng.normal(scale=0.3, size=(2, 2000, 3))
    batch = shield.decide_batch(p_r, v_r, p_h, v_h)
    for k in range(0, 2000, 7):
        one, many = shield.decide(p_r[k], v_r[k], p_h[k], v_h[k]), batch.at(k)
        assert (one.value, one.threshold, one.margin) == (many.value, many.threshold, many.margin)


# -- whole-body sets at one instant: the control loop's path (decide_sets_one) ---------------

ALL_SHIELDS = (*SHIELD_NAMES, "ttc_scaled", "iso_scaled", "fuzzy_iso_scaled")


def _random_sets(rng, n=12, m=5, spread=0.5):
    robot = SphereSet(
        rng.uniform(-spread, spread, (n, 3)), rng.normal(0, 0.3, (n, 3)), rng.uniform(0.04, 0.08, n)
    )
    human = SphereSet(
        rng.uniform(-spread, spread, (m, 3)) + (0.2, 0, 0),
        rng.normal(0, 0.4, (m, 3)),
        rng.uniform(0.04, 0.06, m),
    )
    return robot, human


@pytest.mark.parametrize("name", ALL_SHIELDS)
def test_instant_path_is_the_general_path(name):
    """decide_sets_one against decide_sets(...).at() on random 12 x 5 sets (near and far, so
    that some stop and some do not): bit for bit, but Fuzzy ISO's alpha (the single-pair
    engine), which may differ in its last bits; then the pair, the stop and the reason agree."""
    shield, rng = make_shield(name), np.random.default_rng(7)
    stops = 0
    for spread in (0.3, 1.0) * 100:
        robot, human = _random_sets(rng, spread=spread)
        want, got = shield.decide_sets(robot, human).at(), shield.decide_sets_one(robot, human)
        stops += got.stop
        if name != "fuzzy_iso":
            assert got == want
        else:
            assert got[:1] + got[4:] == want[:1] + want[4:]  # stop, reason, pair, scale
            assert got[1:4] == pytest.approx(want[1:4], rel=1e-12, abs=1e-15)
    assert (0 < stops < 200) if shield.enforcing else stops == 0


def test_fuzzy_instant_path_is_its_worst_pair_decided_alone():
    """The brute-force oracle: Fuzzy ISO's decision on each pair alone (decide, the same
    single-pair engine), the smallest margin first, the lowest index on a tie. The branch and
    bound must give that pair and its very numbers."""
    rng = np.random.default_rng(11)
    for _ in range(60):
        robot, human = _random_sets(rng, spread=0.6)
        got = make_shield("fuzzy_iso").decide_sets_one(robot, human)
        pairs = [
            (
                i,
                j,
                make_shield(
                    "fuzzy_iso", robot_radius_m=robot.radii[i], human_radius_m=human.radii[j]
                ),
            )
            for i in range(12)
            for j in range(5)
        ]
        alone = [
            (
                s.decide(
                    robot.positions[i], robot.velocities[i], human.positions[j], human.velocities[j]
                ),
                i,
                j,
            )
            for i, j, s in pairs
        ]
        worst, i, j = min(alone, key=lambda x: (x[0].margin, x[1], x[2]))
        assert (got.robot_index, got.human_index, got.stop) == (i, j, worst.stop)
        assert got.margin == pytest.approx(worst.margin, rel=1e-12, abs=1e-15)


def test_ttc_instant_path_hands_an_overflow_to_the_general_path():
    # finite readings whose squares overflow: the lean path must not decide on an inf or a NaN
    shield = make_shield("ttc")
    robot = SphereSet(
        np.array([[0, 0, 0], [1e200, 0, 0.0]]), np.array([[0.1, 0, 0], [0, 0, 0]]), 0.05
    )
    human = SphereSet(np.array([[0.5, 0, 0.0]]), np.array([[-1e200, 0, 0.0]]), 0.05)
    want, got = shield.decide_sets(robot, human).at(), shield.decide_sets_one(robot, human)
    assert got.stop and got.reason == want.reason == "invalid_input"
    assert (got.robot_index, got.human_index) == (want.robot_index, want.human_index)
    # without the overflow: decided on the lean path, as the general one does (1.333 s ahead)
    robot = SphereSet(robot.positions.clip(max=1.0), robot.velocities, 0.05)
    calm = SphereSet(np.array([[0.5, 0, 0.0]]), np.array([[-0.2, 0, 0.0]]), 0.05)
    want, got = shield.decide_sets(robot, calm).at(), shield.decide_sets_one(robot, calm)
    assert tuple(got) == tuple(want) and not got.stop
    assert got.value == pytest.approx(0.4 / 0.3, rel=1e-12)


def test_instant_path_bad_data_and_batches_take_the_general_path():
    shield = make_shield("fuzzy_iso")
    robot = SphereSet(np.array([[0, 0, 0], [0.3, 0, 0.0]]), np.zeros((2, 3)), 0.05)
    human = SphereSet(np.array([[2.0, 0, 0], [2.0, np.nan, 0]]), np.zeros((2, 3)), 0.05)
    d = shield.decide_sets_one(robot, human)
    assert d.stop and d.reason == "invalid_input" and d.human_index == 1
    huge = SphereSet(np.array([[0, 0, 0.0]]), np.array([[2e300, 0, 0]]), 0.05)
    far = SphereSet(np.array([[1e10, 0, 0.0]]), np.array([[1e300, 0, 0]]), 0.05)
    assert shield.decide_sets_one(huge, far).reason == "invalid_input"
    rng = np.random.default_rng(0)
    batch = SphereSet(rng.normal(size=(2, 4, 3)), rng.normal(size=(2, 4, 3)), 0.05)
    one = SphereSet(rng.normal(size=(2, 3, 3)), rng.normal(size=(2, 3, 3)), 0.05)
    with pytest.raises(
        ValueError, match=r"one instant \(centres of shape \(n, 3\)\), got \(2, 4, 3\)"
    ):
        shield.decide_sets_one(batch, one)


@settings(max_examples=200, deadline=None)
@given(st.floats(-2, 2), st.floats(-2, 2))
def test_fuzzy_output_range_bounds_every_alpha(d_dot, v_dot):
    low, high = DEFAULT_FUZZY_ISO.output_range
    assert low <= DEFAULT_FUZZY_ISO.evaluate_one(d_dot, v_dot) <= high
    assert low <= DEFAULT_FUZZY_ISO.evaluate(d_dot, v_dot) <= high
    assert 0.2 < low < 0.26 and high == pytest.approx(1.0)  # the low set's foot, no relaxation


_vec = st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=3, max_size=3)


@settings(max_examples=300, deadline=None)
@given(
    p_r=_vec,
    v_r=_vec,
    p_h=_vec,
    v_h=_vec,
    mode=st.sampled_from(("directed", "directed_clamped", "magnitude")),
    surface=st.booleans(),
    stopping_speed=st.sampled_from((None, 0.3)),
    same_place=st.booleans(),
)
def test_fuzzy_single_pair_is_iso_with_its_alpha_to_the_bit(
    p_r, v_r, p_h, v_h, mode, surface, stopping_speed, same_place
):
    # FuzzyISOShield._pair writes out ISOShield._pair with _scale and speed_part (the hot path):
    # ISOShield._pair on the same shield composes them as they were, and must agree exactly
    params = ISOParams(speed_mode=mode, stopping_speed_mps=stopping_speed, intrusion_m=0.01)
    shield = FuzzyISOShield(params, surface_distance=surface)
    if same_place:
        p_h = list(p_r)  # the robot's and the hand's centres coincide: no direction
    want = ISOShield._pair(shield, p_r, v_r, p_h, v_h, 0.1)
    got = shield._pair(p_r, v_r, p_h, v_h, 0.1)
    assert np.array_equal(np.array(got), np.array(want), equal_nan=True)
