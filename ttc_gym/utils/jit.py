"""Numba's ``njit`` as the project's compiled kernels use it (``ttc_gym.sim.kernels``,
``ttc_gym.sim.compiled_sets``, ``ttc_gym.humans.kernels``).

A kernel compiles at its first call and its machine code is cached beside its module
(``__pycache__``), or in Numba's user cache or ``NUMBA_CACHE_DIR`` where that is not
writable, so that a later process loads it instead of compiling. With no writable place at all
(a read-only installation and home), the kernels compile in every process instead of failing
at import. ``error_model="numpy"``: a division by zero gives inf or NaN, as NumPy's does, instead
of raising."""

from __future__ import annotations

import numba

__all__ = ["njit"]


def njit(fn):
    """``numba.njit``, cached where Numba finds a writable place for its cache."""
    try:
        return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return numba.njit(cache=False, nogil=True, error_model="numpy")(fn)
