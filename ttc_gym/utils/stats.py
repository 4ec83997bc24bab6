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


def rate_upper95(k: int, n: int) -> float | None:
    """The one-sided 95 % upper confidence bound on the rate of an event seen in ``k`` of ``n``
    independent trials (Clopper and Pearson, Biometrika 26(4) 1934: exact, from the binomial
    distribution). For ``k = 0`` it is ``1 - 0.05 ** (1 / n)``, which the "rule of three"
    approximates as ``3 / n`` (Hanley and Lippman-Hand, JAMA 249(13) 1983): no contact in 810
    episodes bounds the rate at 0.37 % per episode. None for ``n = 0``."""
    if not (isinstance(k, int | np.integer) and isinstance(n, int | np.integer)) or not 0 <= k <= n:
        raise ValueError(f"need integers 0 <= k <= n, got k={k!r}, n={n!r}")
    if n == 0:
        return None
    if k == n:
        return 1.0
    from scipy import stats

    return float(stats.beta.ppf(0.95, k + 1, n - k))


def rate_ci95(k: int, n: int) -> dict[str, float | list[float]] | None:
    """The rate ``k / n`` of an event with its two-sided 95 % Clopper-Pearson interval (as
    :func:`rate_upper95`, with 2.5 % in each tail): ``{"mean": k / n, "ci95": [lo, hi]}``, the
    shape of :func:`mean_ci95`. None for ``n = 0``."""
    if not (isinstance(k, int | np.integer) and isinstance(n, int | np.integer)) or not 0 <= k <= n:
        raise ValueError(f"need integers 0 <= k <= n, got k={k!r}, n={n!r}")
    if n == 0:
        return None
    from scipy import stats

    lo = 0.0 if k == 0 else float(stats.beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(0.975, k + 1, n - k))
    return {"mean": k / n, "ci95": [lo, hi]}
