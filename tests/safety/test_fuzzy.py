"""The Fuzzy ISO engine: membership shapes, alpha's range and intent, scikit-fuzzy agreement."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttc_gym.safety import (
    DEFAULT_FUZZY_ISO,
    FuzzyRule,
    FuzzyVariable,
    MamdaniSystem,
    Trapezoid,
    fuzzy_alpha,
)
from ttc_gym.safety.mamdani import MIN_STRENGTH

INF = math.inf


def test_trapezoid_values():
    t = Trapezoid(0.0, 1.0, 2.0, 4.0)
    xs = [-1, 0, 0.5, 1, 1.5, 2, 3, 4, 5]
    expected = [0, 0, 0.5, 1, 1, 1, 0.5, 0, 0]
    np.testing.assert_allclose(t(xs), expected)
    assert [t.one(x) for x in xs] == pytest.approx(expected)
    left, right = Trapezoid(-INF, -INF, -1.0, 0.0), Trapezoid(0.0, 1.0, INF, INF)
    np.testing.assert_allclose(left([-1e9, -1, -0.5, 0, 1]), [1, 1, 0.5, 0, 0])
    np.testing.assert_allclose(right([-1, 0, 0.25, 1, 1e9]), [0, 0, 0.25, 1, 1])
    step = Trapezoid(0.0, 0.0, 1.0, 1.0)  # vertical edges
    np.testing.assert_allclose(step([-0.1, 0, 0.5, 1, 1.1]), [0, 1, 1, 1, 0])
    assert [step.one(x) for x in (-0.1, 0, 0.5, 1, 1.1)] == [0, 1, 1, 1, 0]


@pytest.mark.parametrize("abcd", [(1, 0, 2, 3), (0, 1, 2, np.nan), (-INF, 0, 1, 2), (0, 1, 2, INF)])
def test_trapezoid_rejects_bad_shapes(abcd):
    with pytest.raises(ValueError, match="Trapezoid"):
        Trapezoid(*abcd)


@settings(max_examples=300, deadline=None)
@given(st.floats(-3, 3), st.floats(-1, 1))
def test_alpha_in_unit_interval_and_single_agrees_with_batch(d_dot, v_dot):
    a = fuzzy_alpha(d_dot, v_dot)
    assert 0.0 < a <= 1.0
    assert DEFAULT_FUZZY_ISO.evaluate_one(d_dot, v_dot) == pytest.approx(a, abs=1e-12)


def test_closing_gives_larger_alpha_than_moving_apart():
    v_dots = np.linspace(-0.2, 0.2, 41)
    closing, steady, apart = (fuzzy_alpha(d, v_dots) for d in (-0.5, 0.0, 0.5))
    assert np.all(closing > steady) and np.all(steady >= apart) and np.all(closing > apart)
    # the largest alpha on a grid (least relaxation of ISO) is found while closing in
    d_grid, v_grid = np.meshgrid(np.linspace(-1, 1, 41), v_dots)
    alpha = fuzzy_alpha(d_grid, v_grid)
    assert d_grid.flat[np.argmax(alpha)] < 0


def test_vectorised_shapes_and_nan():
    out = fuzzy_alpha(np.zeros((2, 3)), np.array([0.0, 0.1, np.nan]))
    assert out.shape == (2, 3) and np.isnan(out[:, 2]).all() and np.isfinite(out[:, :2]).all()
    assert math.isnan(DEFAULT_FUZZY_ISO.evaluate_one(np.nan, 0.0))


def test_no_rule_fires_gives_no_relaxation():
    system = MamdaniSystem(
        inputs=(FuzzyVariable("x", {"pos": Trapezoid(0, 1, INF, INF)}),),
        output=FuzzyVariable("alpha", {"low": Trapezoid(0, 0.2, 0.2, 0.4)}),
        rules=(FuzzyRule(("pos",), "low"),),
    )
    assert system.evaluate(-1.0) == 1.0 and system.evaluate_one(-1.0) == 1.0
    assert system.evaluate(2.0) == pytest.approx(0.2)  # symmetric triangle: centroid at its peak


def test_rule_validation_names_the_problem():
    var = FuzzyVariable("x", {"a": Trapezoid(0, 1, 1, 2)})
    out = FuzzyVariable("y", {"lo": Trapezoid(0, 0, 0.5, 1)})
    with pytest.raises(ValueError, match=r"rules\[0\] uses term 'b' of input 'x'"):
        MamdaniSystem((var,), out, (FuzzyRule(("b",), "lo"),))
    with pytest.raises(ValueError, match=r"rules\[0\] concludes 'hi'"):
        MamdaniSystem((var,), out, (FuzzyRule(("a",), "hi"),))
    with pytest.raises(ValueError, match=r"rules\[0\] has 2 antecedents"):
        MamdaniSystem((var,), out, (FuzzyRule(("a", "a"), "lo"),))
    with pytest.raises(ValueError, match="resolution must be an integer >= 3"):
        MamdaniSystem((var,), out, (FuzzyRule(("a",), "lo"),), resolution=2)


@pytest.mark.filterwarnings("ignore::DeprecationWarning:skfuzzy")
def test_agrees_with_scikit_fuzzy():
    """The same memberships and rules in scikit-fuzzy's control API give the same alpha."""
    import skfuzzy as fuzz  # a test dependency: a missing one fails the test, never skips it
    from skfuzzy import control as ctrl

    system = DEFAULT_FUZZY_ISO
    lo, hi = -2.0, 2.0  # input universes wide enough that the shoulders are flat past them
    antecedents = []
    for var in system.inputs:
        universe = np.round(np.arange(lo, hi + 1e-9, 0.01), 10)
        a = ctrl.Antecedent(universe, var.name)
        for term, mf in var.terms.items():
            a[term] = fuzz.trapmf(
                universe, [max(mf.a, lo), max(mf.b, lo), min(mf.c, hi), min(mf.d, hi)]
            )
        antecedents.append(a)
    y = np.linspace(*system.universe, system.resolution)
    out = ctrl.Consequent(y, system.output.name, defuzzify_method="centroid")
    for term, mf in system.output.terms.items():
        out[term] = fuzz.trapmf(y, [mf.a, mf.b, mf.c, mf.d])
    rules = []
    for rule in system.rules:
        terms = [a[t] for a, t in zip(antecedents, rule.when, strict=True) if t is not None]
        condition = terms[0]
        for t in terms[1:]:
            condition = condition & t
        rules.append(ctrl.Rule(condition, out[rule.then]))
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    ours, theirs = [], []
    for d_dot in np.linspace(-1.0, 1.0, 17):
        for v_dot in np.linspace(-0.2, 0.2, 13):
            sim.input[system.inputs[0].name] = d_dot
            sim.input[system.inputs[1].name] = v_dot
            sim.compute()
            theirs.append(sim.output[system.output.name])
            ours.append(fuzzy_alpha(d_dot, v_dot))
    np.testing.assert_allclose(ours, theirs, atol=1e-3)
    assert np.ptp(ours) > 0.3  # the grid exercises more than one rule


@st.composite
def _systems(draw):
    """Random systems: one or two inputs of 1-3 terms, 1-8 output terms that overlap on a
    universe inside [0, 1] (beyond 6 terms the single path builds its tables on first use),
    and random rules, some with an input left out."""

    def tri(lo, hi):
        a, b, c, d = sorted(draw(st.floats(lo, hi)) for _ in range(4))
        return Trapezoid(a, b, c, d)

    n_in = draw(st.integers(1, 2))
    inputs = tuple(
        FuzzyVariable(f"x{i}", {f"t{j}": tri(-1.0, 1.0) for j in range(draw(st.integers(1, 3)))})
        for i in range(n_in)
    )
    n_out = draw(st.integers(1, 8))
    output = FuzzyVariable("y", {f"o{j}": tri(0.0, 1.0) for j in range(n_out)})
    rules = tuple(
        FuzzyRule(
            tuple(draw(st.sampled_from([None, *v.terms])) for v in inputs),
            draw(st.sampled_from(list(output.terms))),
        )
        for _ in range(draw(st.integers(1, 6)))
    )
    return MamdaniSystem(inputs, output, rules, resolution=draw(st.integers(3, 101)))


@settings(max_examples=150, deadline=None)
@given(_systems(), st.lists(st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2)), min_size=1,
                            max_size=8))  # fmt: skip
def test_single_path_agrees_with_the_aggregate_for_any_system(system, points):
    """The single path's level-set sums against the batch path's sampled aggregate (the
    oracle: clip, max, trapezoid centroid), on random systems and inputs."""
    for x in points:
        x = x[: len(system.inputs)]
        want = system.evaluate(*x)
        assert system.evaluate_one(*x) == pytest.approx(want, rel=1e-12, abs=1e-12), x


@pytest.mark.parametrize(("x", "want"), [(1e-299, 7 / 18), (5e-324, 1.0), (1e-310, 1.0)])
def test_a_rule_firing_weaker_than_min_strength_does_not_fire_on_either_path(x, want):
    """Found by the property test above: a membership of 5e-324 (the smallest subnormal) fired
    the rule, and its clipped set underflowed differently on each path (0.0 against 1.0). Output
    samples y = 0, 0.5, 1 with memberships 1, 0.5, 0 (o = (0, 0, 0, 1)); clipped at t, the
    aggregate is t, t, 0, linear between: the exact centroid is (t/8 + t/6) / (t/2 + t/4) =
    7/18 for t = 1e-299 >= MIN_STRENGTH; below it nothing fires, the no-fire value 1."""
    system = MamdaniSystem(
        (FuzzyVariable("x0", {"t1": Trapezoid(0.0, 1.0, 1.0, 1.0)}),),
        FuzzyVariable("y", {"o0": Trapezoid(0.0, 0.0, 0.0, 1.0)}),
        (FuzzyRule(("t1",), "o0"),),
        resolution=3,
    )
    assert (x >= MIN_STRENGTH) == (want != 1.0)
    assert system.evaluate(x) == pytest.approx(want, rel=1e-12)
    assert system.evaluate_one(x) == pytest.approx(want, rel=1e-12)


def test_single_path_hand_computed_centroid():
    """Universe sampled at y = 0, 0.25, 0.5, 0.75, 1; 'lo' = triangle (0, 0.25, 0.75) has the
    samples (0, 1, 0.5, 0, 0), 'hi' = (0.25, 0.75, 1) has (0, 0, 0.5, 1, 0). At x = 1/3 'lo'
    fires at 2/3 and 'hi' at 1/3: the aggregate's samples are (0, 2/3, max(1/2, 1/3), 1/3, 0).
    Its interpolant is a sum of hats of width 0.25 each side: area 0.25 (2/3 + 1/2 + 1/3) =
    3/8, moment 0.25 (2/3 0.25 + 1/2 0.5 + 1/3 0.75) = 1/6, centroid 4/9."""
    out = FuzzyVariable(
        "y", {"lo": Trapezoid(0, 0.25, 0.25, 0.75), "hi": Trapezoid(0.25, 0.75, 0.75, 1)}
    )
    x = FuzzyVariable("x", {"a": Trapezoid(-INF, -INF, 0, 1), "b": Trapezoid(0, 1, INF, INF)})
    rules = (FuzzyRule(("a",), "lo"), FuzzyRule(("b",), "hi"))
    system = MamdaniSystem((x,), out, rules, resolution=5)
    assert system.evaluate_one(1 / 3) == pytest.approx(4 / 9, rel=1e-14)
    assert system.evaluate(1 / 3) == pytest.approx(4 / 9, rel=1e-14)
    # 'lo' alone at 1 (x <= 0), samples (0, 1, 0.5, 0, 0): moment 0.25 (0.25 + 0.25) over 3/8
    assert system.evaluate_one(-1.0) == pytest.approx(1 / 3, rel=1e-14)
