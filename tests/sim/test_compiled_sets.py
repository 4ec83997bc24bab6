"""The whole-body cell's compiled shield decision against the safety layer's own
``decide_sets_one``, to the bit, and the cell deciding with it as without it."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.safety.test_fuzzy import _systems
from ttc_gym.safety import DEFAULT_FUZZY_ISO, SafetyMonitor, SphereSet, make_shield
from ttc_gym.safety.fuzzy import fuzzy_iso_system
from ttc_gym.safety.mamdani import FuzzyRule, FuzzyVariable, MamdaniSystem, Trapezoid
from ttc_gym.safety.scaled import SCALED_SHIELD_NAMES
from ttc_gym.sim import compiled_sets
from ttc_gym.sim.cell import Cell, SimConfig
from ttc_gym.sim.compiled_sets import CompiledSets, mamdani_one, work_size
from ttc_gym.sim.sensing import HUMAN_SPHERE_RADII, ROBOT_SPHERE_RADII

R_R, R_H = ROBOT_SPHERE_RADII, HUMAN_SPHERE_RADII
SHIELDS = {
    "ttc": dict(),
    "ttc_1s": dict(ttstop_s=1.0),
    "iso": dict(),
    "iso_clamped_centres": dict(speed_mode="directed_clamped", surface_distance=False),
    "iso_magnitude_terms": dict(
        speed_mode="magnitude", intrusion_m=0.02, sensor_uncertainty_m=0.01
    ),
    "iso_stopping_speed": dict(stopping_speed_mps=0.3, reaction_time_s=0.1),
    "fuzzy_iso": dict(),
    "fuzzy_iso_clamped": dict(speed_mode="directed_clamped"),
    "fuzzy_iso_centres": dict(surface_distance=False, intrusion_m=0.05),
}


def _shield(key):
    return make_shield(key.split("_")[0] if not key.startswith("fuzzy") else "fuzzy_iso",
                       **SHIELDS[key])  # fmt: skip


def _scene(rng):
    """12 robot and 5 human spheres at scales from touching to far apart, some at rest."""
    scale = 10 ** rng.uniform(-2.0, 0.5)
    p_r = rng.normal(size=(12, 3)) * 0.3
    p_h = rng.normal(size=(5, 3)) * 0.3 + rng.normal(size=3) * scale
    v_r = rng.normal(size=(12, 3)) * 0.3 * rng.integers(0, 2)
    v_h = rng.normal(size=(5, 3)) * rng.uniform(0.0, 2.0)
    return p_r, v_r, p_h, v_h


def _agree_on_scenes(shield, twin, rng, n):
    """The twin decides as the shield on ``n`` random scenes, every field to the bit."""
    for _ in range(n):
        p_r, v_r, p_h, v_h = _scene(rng)
        want = shield.decide_sets_one(SphereSet(p_r, v_r, R_R), SphereSet(p_h, v_h, R_H))
        assert tuple(twin.decide(shield, p_r, v_r, p_h, v_h)) == tuple(want)


def _both(shield, p_r, v_r, p_h, v_h):
    want = shield.decide_sets_one(SphereSet(p_r, v_r, R_R), SphereSet(p_h, v_h, R_H))
    got = CompiledSets(R_R, R_H).decide(shield, p_r, v_r, p_h, v_h)
    return want, got


@pytest.mark.parametrize("key", sorted(SHIELDS))
def test_the_twin_is_the_shields_decision_to_the_bit_on_random_scenes(key):
    shield, twin, rng = _shield(key), CompiledSets(R_R, R_H), np.random.default_rng(7)
    stops = 0
    for _ in range(400):
        p_r, v_r, p_h, v_h = _scene(rng)
        want = shield.decide_sets_one(SphereSet(p_r, v_r, R_R), SphereSet(p_h, v_h, R_H))
        got = twin.decide(shield, p_r, v_r, p_h, v_h)
        assert got is not None
        assert tuple(got) == tuple(want)  # value, threshold and margin to the bit, the pair
        stops += want.stop
    assert 40 < stops < 360  # the scenes hold both verdicts


@pytest.mark.parametrize("key", ["ttc", "iso", "iso_magnitude_terms", "fuzzy_iso"])
@settings(max_examples=60, deadline=None)
@given(
    r=st.integers(0, 11),
    h=st.integers(0, 4),
    gap=st.sampled_from([-0.2, -0.05, 0.0, 1e-12, 0.01, 0.3]),
    speed=st.sampled_from([0.0, 0.2, 1.6]),
    seed=st.integers(0, 2**31),
)
def test_the_twin_agrees_on_contact_rest_ties_and_coincident_centres(key, r, h, gap, speed, seed):
    """One pair placed at a chosen gap (overlapping, touching, just clear), everything else far,
    duplicated spheres that tie, and a human sphere on a robot sphere's centre."""
    rng = np.random.default_rng(seed)
    p_r = rng.normal(size=(12, 3)) * 0.1
    p_h = p_r[rng.integers(0, 12, 5)] + 2.0  # far
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    p_h[h] = p_r[r] + direction * (R_R[r] + R_H[h] + gap)
    p_r[(r + 1) % 12] = p_r[r]  # a tie: the first of the pairs with the smallest margin decides
    v_r = np.zeros((12, 3))
    v_r[r] = -direction * speed
    v_h = np.zeros((5, 3))
    v_h[h] = direction * speed * rng.uniform(-1.0, 1.0)
    if gap == 0.0:
        p_h[(h + 1) % 5] = p_r[(r + 5) % 12]  # coincident centres
    want, got = _both(_shield(key), p_r, v_r, p_h, v_h)
    assert got is not None and tuple(got) == tuple(want)


@pytest.mark.parametrize("key", ["ttc", "iso", "fuzzy_iso"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e155, 1e200, 1e300])
@pytest.mark.parametrize("where", ["p_r", "v_r", "p_h", "v_h"])
def test_readings_that_are_not_finite_go_to_the_shields_own_path_and_huge_ones_agree(
    key, bad, where
):
    """A reading that is not finite leaves the decision to the shield's own path, which stops;
    a huge finite one (whose squares may overflow) is decided the same by both, or left to it."""
    arrays = dict(zip(("p_r", "v_r", "p_h", "v_h"), _scene(np.random.default_rng(3)), strict=True))
    arrays[where][2, 1] = bad
    want, got = _both(_shield(key), *arrays.values())
    if math.isfinite(bad):
        assert got is None or tuple(got) == tuple(want)
    else:
        assert got is None and want.stop


@pytest.mark.parametrize("name", ["none", *SCALED_SHIELD_NAMES])
def test_shields_it_does_not_twin_are_left_to_their_own_path(name):
    shield = make_shield(name)
    p_r, v_r, p_h, v_h = _scene(np.random.default_rng(0))
    assert not CompiledSets.twins(shield)
    assert CompiledSets(R_R, R_H).decide(shield, p_r, v_r, p_h, v_h) is None


def test_a_subclass_of_a_twinned_shield_is_not_twinned():
    class Stricter(type(make_shield("ttc"))):
        def _pair(self, *args):
            value, threshold = super()._pair(*args)
            return value, 2 * threshold

    assert not CompiledSets.twins(Stricter())
    assert CompiledSets.twins(make_shield("fuzzy_iso"))


def test_the_twin_reads_the_shields_parameters_at_every_call():
    shield, twin, rng = make_shield("ttc"), CompiledSets(R_R, R_H), np.random.default_rng(11)
    first = None
    while first is None or first.stop or not math.isfinite(first.value):  # clear, approaching
        p_r, v_r, p_h, v_h = _scene(rng)
        first = twin.decide(shield, p_r, v_r, p_h, v_h)
    shield.ttstop_s = first.value + 0.1  # now the deciding pair stops
    second = twin.decide(shield, p_r, v_r, p_h, v_h)
    assert second.threshold == shield.ttstop_s and second.stop and not first.stop


@pytest.mark.parametrize("name", ["iso", "fuzzy_iso"])
def test_the_twin_follows_a_shields_new_params_and_distance(name):
    """The twin keeps its kernel's arguments between calls, made again when the shield's
    (frozen) params are replaced or its surface_distance changes: decided as the shield
    decides after each change."""
    from dataclasses import replace

    shield, twin, rng = make_shield(name), CompiledSets(R_R, R_H), np.random.default_rng(19)
    scenes = [_scene(rng) for _ in range(60)]

    def agree():
        total = 0
        for p_r, v_r, p_h, v_h in scenes:
            want = shield.decide_sets_one(SphereSet(p_r, v_r, R_R), SphereSet(p_h, v_h, R_H))
            got = twin.decide(shield, p_r, v_r, p_h, v_h)
            assert tuple(got) == tuple(want)
            total += got.threshold
        return total

    before = agree()
    shield.params = replace(shield.params, reaction_time_s=0.9, speed_mode="magnitude")
    after_params = agree()
    shield.surface_distance = False
    after_surface = agree()
    assert len({before, after_params, after_surface}) == 3  # each change changed decisions


def test_the_dot_product_is_added_in_the_order_the_twin_adds_it():
    """What makes the twin exact: the safety layer's dot products are (x + y) + z on every path
    (einsum adds them in an order of its own, and moves some values by an ulp here)."""
    from ttc_gym.safety._vec import dot3

    rng = np.random.default_rng(5)
    p = rng.normal(size=(400, 12, 5, 3)) * 10 ** rng.uniform(-3, 1, size=(400, 1, 1, 1))
    x, y, z = (p[..., i] * p[..., i] for i in range(3))
    assert np.array_equal(dot3(p, p), (x + y) + z)
    assert not np.array_equal((x + z) + y, (x + y) + z)  # the order matters on these numbers
    assert compiled_sets._dot3.py_func(1e16, 1.0, -1e16, 1.0, 1.0, 1.0) == 0.0  # (x + y) + z


@pytest.mark.parametrize("shield", ["ttc", "iso", "fuzzy_iso"])
def test_a_whole_body_cell_ticks_the_same_with_and_without_the_twin(shield, monkeypatch):
    """The hand walks into the moving arm: clear ticks, warnings and a latched stop, with the
    compiled decision inside the cell's compiled tick, with the twin called from the Python
    between its two halves, and with the shield's own, tick for tick."""

    def run(compiled, whole=False):
        cell = Cell(shield, sim=SimConfig(sphere_set="whole_body"))
        cell.sensing.compiled = compiled
        cell.compiled_shield = whole
        cell.reset()
        cell.move_to((0.20, 0.30, 0.20))
        hand, velocity = np.array([0.75, 0.1, 0.25]), np.array([-0.25, 0.05, 0.0])
        ticks = []
        for _ in range(160):
            hand = hand + velocity * cell.sim_cfg.dt_s
            t = cell.tick(hand, velocity)
            ticks.append((t.decision, t.event, t.speed_mps, t.tcp_m.tolist()))
        return ticks

    calls = []
    decide = CompiledSets.decide
    monkeypatch.setattr(CompiledSets, "decide", lambda *a: calls.append(1) or decide(*a))
    with_twin = run(True)
    assert len(calls) == 160
    without = run(False)
    assert len(calls) == 160
    inside = run(True, whole=True)
    assert len(calls) == 160  # the compiled tick decided by itself
    assert with_twin == without == inside
    assert any(d.stop for d, *_ in with_twin) and not with_twin[0][0].stop


def test_the_monitor_advances_on_a_decision_as_step_sets_does():
    shield = make_shield("iso")
    p_r, v_r, p_h, v_h = _scene(np.random.default_rng(2))
    sets = SphereSet(p_r, v_r, R_R), SphereSet(p_h, v_h, R_H)
    a, b = SafetyMonitor(shield), SafetyMonitor(shield)
    for _ in range(3):
        assert a.step_sets(*sets) == b.advance(shield.decide_sets_one(*sets))
    assert a.n_stops == b.n_stops


def _compiled(system, x):
    flat = system.flat()
    work = np.full(work_size(flat), np.nan)  # what was there before does not matter
    return mamdani_one(np.array(x, dtype=np.float64), *flat, work)


def _edges(system):
    """Every input term's corners, and a hair either side: where a membership's branch turns."""
    points = set()
    for var in system.inputs:
        for mf in var.terms.values():
            for corner in (mf.a, mf.b, mf.c, mf.d):
                if math.isfinite(corner):
                    points.update((corner, math.nextafter(corner, -math.inf),
                                   math.nextafter(corner, math.inf)))  # fmt: skip
    return sorted(points)


@settings(max_examples=200, deadline=None)
@given(
    _systems(),
    st.lists(st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2)), min_size=1, max_size=8),
    st.randoms(use_true_random=False),
)
def test_the_compiled_engine_is_the_single_path_to_the_bit_for_any_system(system, points, rnd):
    """Random systems (one or two inputs, up to 8 output terms, rules that leave an input out):
    the compiled engine against ``_evaluate_finite``, on random inputs and on the inputs'
    corners (ties of 1.0 between output terms are common there: the order of ties matters to
    the last bit); beyond 6 output terms the system has no flat tables (its own engine decides)."""
    if len(system.output.terms) > 6:
        assert system.flat() is None
        return
    edges = _edges(system)
    points = points + [(rnd.choice(edges), rnd.choice(edges)) for _ in range(8)]
    for x in points:
        x = x[: len(system.inputs)]
        assert _compiled(system, x) == system._evaluate_finite(x), x


def test_the_compiled_engine_on_the_shipped_system_and_hand_built_ties():
    """The shipped Fuzzy ISO system on a dense grid of its inputs' range, and a system whose
    three output terms always fire together at the same strength (a tie on every input), where
    the order in which the single path adds the bands decides the last bits."""
    d_dot = np.concatenate((np.linspace(-0.05, 0.05, 301), np.linspace(-2.0, 2.0, 101)))
    v_dot = np.concatenate((np.linspace(-0.3, 0.3, 61), np.linspace(-3.0, 3.0, 31)))
    for a in d_dot.tolist():
        for b in v_dot.tolist():
            assert _compiled(DEFAULT_FUZZY_ISO, (a, b)) == DEFAULT_FUZZY_ISO._evaluate_finite(
                (a, b)
            ), (a, b)
    x = FuzzyVariable("x", {"near": Trapezoid(-1.0, 0.0, 0.0, 1.0)})
    out = FuzzyVariable(
        "y",
        {
            "a": Trapezoid(0.0, 0.3, 0.3, 0.7),
            "b": Trapezoid(0.1, 0.5, 0.5, 0.9),
            "c": Trapezoid(0.4, 0.8, 0.8, 1.0),
        },
    )
    tied = MamdaniSystem(
        (x,), out, (FuzzyRule(("near",), "a"), FuzzyRule(("near",), "b"),
                    FuzzyRule(("near",), "c")), resolution=57,
    )  # fmt: skip
    values = [_compiled(tied, (v,)) for v in np.linspace(-0.999, 0.999, 201).tolist()]
    assert values == [tied._evaluate_finite((v,)) for v in np.linspace(-0.999, 0.999, 201)]


@pytest.mark.parametrize(
    "fuzzy",
    [
        fuzzy_iso_system(),  # the reconstruction's knobs before the fit
        fuzzy_iso_system(
            d_dot_scale_mps=0.5,
            v_dot_scale_m2ps2=0.01,
            alpha_low=0.05,
            alpha_medium=0.5,
            alpha_high=1.0,
            spread=0.3,
            resolution=41,
        ),
    ],
)
def test_a_shield_with_its_own_fuzzy_system_is_twinned_to_the_bit(fuzzy):
    shield, twin = make_shield("fuzzy_iso", fuzzy=fuzzy), CompiledSets(R_R, R_H)
    rng = np.random.default_rng(13)
    _agree_on_scenes(shield, twin, rng, 200)
    shield.fuzzy = DEFAULT_FUZZY_ISO  # another system on the same twin: its tables follow
    _agree_on_scenes(shield, twin, rng, 50)


def eight_output_terms() -> MamdaniSystem:
    """A system of eight output terms (more than six: no flat form), three of which fire."""
    x = FuzzyVariable("x", {"any": Trapezoid(-math.inf, -math.inf, math.inf, math.inf)})
    out = FuzzyVariable(
        "alpha", {f"o{j}": Trapezoid(0.1 * j, 0.1 * j + 0.05, 0.1 * j + 0.05, 0.1 * j + 0.1)
                  for j in range(8)},
    )  # fmt: skip
    rules = tuple(FuzzyRule(("any", None), f"o{j}") for j in (2, 5, 7))
    return MamdaniSystem((x, FuzzyVariable("v", {"any": x.terms["any"]})), out, rules)


def test_a_fuzzy_system_of_more_than_six_output_terms_uses_the_shields_own_engine():
    """Its level tables are built on first use, so it has no flat form: the twin's grid with
    the shield's own branch and bound decides, to the bit as well."""
    fuzzy = eight_output_terms()
    assert fuzzy.flat() is None
    shield, twin = make_shield("fuzzy_iso", fuzzy=fuzzy), CompiledSets(R_R, R_H)
    _agree_on_scenes(shield, twin, np.random.default_rng(17), 50)


def test_an_edge_of_subnormal_width_is_vertical_on_both_paths():
    """The case the random systems found: an edge 4.5e-311 wide, whose slope overflows to inf
    (a membership of inf beside it, NaN on the compiled path). Both paths now take the edge as
    vertical: the rule does not fire at 0, and both give the no-fire value."""
    tiny = 2.225073858507e-311
    zero = Trapezoid(0.0, 0.0, 0.0, 0.0)
    system = MamdaniSystem(
        inputs=(
            FuzzyVariable("x0", {"t0": zero}),
            FuzzyVariable("x1", {"t0": zero, "t1": zero, "t2": Trapezoid(-tiny, tiny, 1.0, 1.0)}),
        ),
        output=FuzzyVariable("y", {"o0": zero}),
        rules=(FuzzyRule(when=(None, "t2"), then="o0"),),
        resolution=3,
    )
    assert math.isinf(1 / (2 * tiny))
    for x in [(0.0, 0.0), (0.0, tiny), (0.0, 0.5), (0.0, -tiny)]:
        assert _compiled(system, x) == system._evaluate_finite(x), x
    assert system._evaluate_finite((0.0, 0.0)) == system.no_fire_value


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.sampled_from([0.0, -0.0, 1.0, -2.5, math.inf, -math.inf]),
            st.floats(allow_nan=False, width=64),
        ),
        max_size=140,
    )
)
def test_the_visit_order_is_numpys_stable_argsort(keys):
    """The bounds' order the Fuzzy ISO kernel visits, written out in the kernel (stable_order),
    is ``np.argsort(kind="stable")``'s, ties (0.0 and -0.0 included) in flat order, for any
    length (runs of the merge that are not powers of two)."""
    k = np.array(keys, dtype=np.float64)
    out = np.full(k.shape[0], -1, dtype=np.int64)
    compiled_sets.stable_order(k, out)
    assert out.tolist() == np.argsort(k, kind="stable").tolist()
