"""ttc_gym.utils.stats: the mean and its Student-t interval, by hand; the bound on a rate against
the binomial sum."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ttc_gym.utils.stats import mean_ci95, rate_upper95


def test_mean_ci95_by_hand():
    r = mean_ci95([1.0, 2.0, 3.0])
    # t(0.975, 2) = 4.3027; sd = 1; half width = 4.3027 / sqrt(3)
    assert r["mean"] == 2.0 and r["ci95"][1] - 2.0 == pytest.approx(4.3027 / 3**0.5, rel=1e-4)


def test_mean_ci95_drops_none_and_nan_and_degenerates_cleanly():
    assert mean_ci95([None, math.nan]) == {"mean": None, "ci95": [None, None], "n": 0}
    assert mean_ci95([4.0, None]) == {"mean": 4.0, "ci95": [4.0, 4.0], "n": 1}
    assert mean_ci95([2.0, 2.0, math.nan]) == {"mean": 2.0, "ci95": [2.0, 2.0], "n": 2}


def test_rate_upper95_by_hand_and_the_rule_of_three():
    assert rate_upper95(0, 810) == pytest.approx(1 - 0.05 ** (1 / 810))
    assert rate_upper95(0, 810) == pytest.approx(3 / 810, rel=0.01)  # about 0.37 %
    assert rate_upper95(0, 1) == pytest.approx(0.95)
    assert rate_upper95(3, 3) == 1.0 and rate_upper95(0, 0) is None
    for k, n in ((-1, 3), (4, 3), (1.5, 3)):
        with pytest.raises(ValueError, match="0 <= k <= n"):
            rate_upper95(k, n)


@given(st.integers(1, 60).flatmap(lambda n: st.tuples(st.integers(0, n - 1), st.just(n))))
def test_rate_upper95_is_where_seeing_k_or_fewer_has_5_percent_chance(kn):
    # the oracle: the upper bound p solves P(X <= k | n, p) = 0.05, summed term by term
    k, n = kn
    p = rate_upper95(k, n)
    below = sum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(k + 1))
    assert below == pytest.approx(0.05, abs=1e-9)
