"""Argument checks shared by the safety layer.

Every error names the parameter, the value received and what is allowed, so that a mistake in a
control loop or a study script is found at the call that made it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _short(value: object) -> str:
    """A bounded repr, so that an error about a million-row array stays one readable line."""
    text = np.array2string(value, threshold=6) if isinstance(value, np.ndarray) else repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def positive(name: str, value: float) -> float:
    """A finite number > 0 (a radius, a time constant, a speed)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0, got {_short(value)}") from None
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {_short(value)}")
    return number


def non_negative(name: str, value: float) -> float:
    """A finite number >= 0 (a time, a distance margin)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number >= 0, got {_short(value)}") from None
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {_short(value)}")
    return number


def positive_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An array (or scalar) of finite numbers > 0, for radii that may vary per sphere."""
    array = np.asarray(value, dtype=np.float64)
    if array.size == 0 or not np.all(np.isfinite(array) & (array > 0.0)):
        raise ValueError(f"{name} must be finite and > 0 everywhere, got {_short(array)}")
    return array


def vec3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An array whose trailing axis has length 3 (x, y, z). Values are not checked here:
    non-finite sensor data is the shields' business (they stop), not an exception."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise ValueError(
            f"{name} must have a trailing axis of length 3 (x, y, z), got shape {array.shape}"
        )
    return array


def broadcast_batch(**arrays: NDArray[np.float64]) -> tuple[int, ...]:
    """The broadcast batch shape of several (..., 3) arrays, or a ValueError naming them all."""
    try:
        return np.broadcast_shapes(*(a.shape[:-1] for a in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k}{tuple(a.shape)}" for k, a in arrays.items())
        raise ValueError(f"shapes do not broadcast over the batch axes: {shapes}") from None


def choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    """One of a fixed set of names."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value
