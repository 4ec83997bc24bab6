"""Summary statistics shared by the planners' evaluation and the benchmark suite."""

from __future__ import annotations

import math

import numpy as np


def mean_ci95(values) -> dict[str, float | list[float]]:
    """Mean and the 95 % Student-t interval of the mean (None and NaN dropped; all None when
    nothing is left)."""
    from scipy import stats

    x = np.asarray([v for v in values if v is not None and not math.isnan(v)], dtype=float)
    if x.size == 0:
        return {"mean": None, "ci95": [None, None], "n": 0}
    m = float(x.mean())
    if x.size < 2 or x.std() == 0:
        return {"mean": m, "ci95": [m, m], "n": int(x.size)}
    half = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return {"mean": m, "ci95": [m - half, m + half], "n": int(x.size)}
