"""Simulation: the kinematic two-sphere simulator of Evaluation I (pure NumPy) and, in later
modules, the MuJoCo cell. Import submodules directly; this package imports nothing heavy."""
