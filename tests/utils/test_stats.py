"""ttc_gym.utils.stats: the mean and its Student-t interval, by hand."""

import math

import pytest

from ttc_gym.utils.stats import mean_ci95


def test_mean_ci95_by_hand():
    r = mean_ci95([1.0, 2.0, 3.0])
    # t(0.975, 2) = 4.3027; sd = 1; half width = 4.3027 / sqrt(3)
    assert r["mean"] == 2.0 and r["ci95"][1] - 2.0 == pytest.approx(4.3027 / 3**0.5, rel=1e-4)


def test_mean_ci95_drops_none_and_nan_and_degenerates_cleanly():
    assert mean_ci95([None, math.nan]) == {"mean": None, "ci95": [None, None], "n": 0}
    assert mean_ci95([4.0, None]) == {"mean": 4.0, "ci95": [4.0, 4.0], "n": 1}
    assert mean_ci95([2.0, 2.0, math.nan]) == {"mean": 2.0, "ci95": [2.0, 2.0], "n": 2}
