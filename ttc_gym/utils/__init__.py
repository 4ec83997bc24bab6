"""Helpers every layer may use: whole-file writes, one-line command-line errors, confidence
intervals. The standard library and NumPy only (SciPy is imported where an interval needs it)."""
