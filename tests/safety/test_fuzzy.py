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
