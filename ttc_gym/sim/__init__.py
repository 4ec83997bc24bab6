"""Simulation: the kinematic two-sphere simulator of Evaluation I (pure NumPy) and the MuJoCo
cell. ``from ttc_gym.sim import Cell`` works; MuJoCo is imported only when a cell name is first
used, so the two-sphere simulator stays light."""

from __future__ import annotations

import importlib

_LAZY = {
    "Cell": "ttc_gym.sim.cell",
    "SimConfig": "ttc_gym.sim.cell",
    "Tick": "ttc_gym.sim.cell",
    "CellConfig": "ttc_gym.sim.scene",
    "ControllerConfig": "ttc_gym.sim.controller",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'ttc_gym.sim' has no attribute {name!r}")
