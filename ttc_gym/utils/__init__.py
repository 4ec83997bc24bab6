"""Helpers every layer may use: whole-file writes, one-line command-line errors, confidence
intervals, the compiled kernels' ``njit`` (:mod:`~ttc_gym.utils.jit`, which imports Numba).
The rest the standard library and NumPy only (SciPy is imported where an interval needs it)."""
