"""The safety layer's one dot product of 3-vectors, for every batch path."""

from __future__ import annotations

import numpy as np


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a . b over the last axis of three, added in the single-pair paths' order, (x + y) + z:
    the batch paths then compute the very numbers the single-pair paths do (``einsum`` adds
    the three products in an order of its own, so that the two paths could differ by an ulp,
    and on which inputs overflow)."""
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]
