"""Argument checks shared by the safety layer.

Every error names the parameter, the value received and what is allowed, so that a mistake in a
control loop or a study script is found at the call that made it.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _short(value: object) -> str:
    """A bounded repr, so that an error about a million-row array stays one readable line."""
    text = np.array2string(value, threshold=6) if isinstance(value, np.ndarray) else repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def real(name: str, value: object, allowed: str = "a finite number") -> float:
    """A real number as a float: int, float or NumPy's, never a string, a bool or None (which
    ``float()`` would turn into a number silently, or fail on without naming the parameter)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be {allowed}, got {_short(value)}")
    return float(value)


def positive(name: str, value: float) -> float:
    """A finite number > 0 (a radius, a time constant, a speed)."""
    number = real(name, value, "a finite number > 0")
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {_short(value)}")
    return number


def non_negative(name: str, value: float) -> float:
    """A finite number >= 0 (a time, a distance margin)."""
    number = real(name, value, "a finite number >= 0")
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {_short(value)}")
    return number


def integer(name: str, value: object, minimum: int) -> int:
    """An integer >= ``minimum`` (Python's or NumPy's; not a bool, a float or a string)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {_short(value)}")
    return int(value)


def boolean(name: str, value: object) -> bool:
    """True or False (a string such as "no" would otherwise read as True)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {_short(value)}")
    return bool(value)


def _float_array(name: str, value: ArrayLike, allowed: str) -> NDArray[np.float64]:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {allowed}, got {_short(value)}") from None


def positive_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An array (or scalar) of finite numbers > 0, for radii that may vary per sphere."""
    array = _float_array(name, value, "finite numbers > 0")
    if array.size == 0 or not np.all(np.isfinite(array) & (array > 0.0)):
        raise ValueError(f"{name} must be finite and > 0 everywhere, got {_short(array)}")
    return array


def non_negative_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An array (or scalar) of finite numbers >= 0 (speeds that may vary per run)."""
    array = _float_array(name, value, "finite numbers >= 0")
    if not np.all(np.isfinite(array) & (array >= 0.0)):
        raise ValueError(f"{name} must be finite and >= 0 everywhere, got {_short(array)}")
    return array


def vec3(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """An array whose trailing axis has length 3 (x, y, z). Values are not checked here:
    non-finite sensor data is the shields' business (they stop), not an exception."""
    array = _float_array(name, value, "numbers with a trailing axis of length 3 (x, y, z)")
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


def with_radii(shape: tuple[int, ...], radius: NDArray[np.float64]) -> tuple[int, ...]:
    """The batch shape broadcast with the radii's, or a ValueError saying which do not fit."""
    try:
        return np.broadcast_shapes(shape, radius.shape)
    except ValueError:
        raise ValueError(
            f"radii of shape {radius.shape} do not broadcast with the batch shape {shape}"
        ) from None


def choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    """One of a fixed set of names."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value
