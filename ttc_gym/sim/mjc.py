"""MuJoCo's C functions, callable from the project's compiled kernels (Numba).

The 100 Hz tick calls a few of MuJoCo's functions between its own compiled kernels. Called
through the Python bindings, each call and each kernel's dispatch costs the interpreter about a
microsecond, and the Python between them more. This module lets a kernel call MuJoCo's C
library itself, so that the physics half of a tick runs as one compiled call
(:mod:`ttc_gym.sim.compiled_tick`).

How: the wheel of ``mujoco`` ships its C library (``libmujoco.so.*`` on Linux,
``libmujoco.*.dylib`` on macOS, ``mujoco.dll`` on Windows) beside its Python package.
llvmlite loads it into the symbol table Numba links against, and each function is declared to
Numba by name (``numba.types.ExternalFunction``), so a kernel that calls it caches like any
other. A kernel passes the ``mjModel*`` and ``mjData*`` as integers: the bindings' ``_address``
of :class:`mujoco.MjModel` and :class:`mujoco.MjData` (a private attribute:
:func:`addresses` checks it, and ``tests/sim/test_compiled_tick.py`` fails clearly if a MuJoCo
release renames it).

Where the library is not found or cannot be loaded, or the addresses are missing,
:data:`AVAILABLE` is False, :data:`UNAVAILABLE_REASON` says why, and the cell keeps its
Python path (the same physics, bit for bit; only slower).

One difference from the bindings: an error inside MuJoCo (``mju_error``: not one a valid cell
can reach; warnings such as a full contact buffer are not errors) raises
:class:`mujoco.FatalError` through the bindings, while from a kernel it ends the process with
MuJoCo's message, as MuJoCo does in a C program.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
from numba import types

__all__ = [
    "AVAILABLE",
    "UNAVAILABLE_REASON",
    "addresses",
    "library_path",
    "mj_jacSite",
    "mj_step",
    "mj_step1",
    "mj_step2",
]

_PATTERNS = {"linux": "libmujoco.so*", "darwin": "libmujoco*.dylib", "win32": "mujoco*.dll"}


def library_path() -> Path | None:
    """MuJoCo's C library inside the installed ``mujoco`` package (the one the bindings use),
    or None."""
    pattern = _PATTERNS.get(sys.platform, "libmujoco.so*")
    found = sorted(Path(mujoco.__file__).parent.glob(pattern))
    return found[0] if found else None


def _load() -> str:
    """Load the library for Numba; returns "" or why it cannot be used."""
    if not (hasattr(mujoco.MjModel, "_address") and hasattr(mujoco.MjData, "_address")):
        return f"mujoco {mujoco.__version__}'s MjModel and MjData have no _address"
    path = library_path()
    if path is None:
        where = Path(mujoco.__file__).parent
        return f"no {_PATTERNS.get(sys.platform, 'libmujoco.so*')} in {where}"
    try:
        from llvmlite import binding

        binding.load_library_permanently(str(path))
    except Exception as exc:  # any failure means: keep the Python path
        return f"llvmlite could not load {path}: {exc}"
    return ""


UNAVAILABLE_REASON: str = _load()
"""Why the compiled physics is not available here ("" when it is)."""
AVAILABLE: bool = not UNAVAILABLE_REASON
"""Whether kernels may call the functions below."""

_ptr = types.uintp
mj_step1 = types.ExternalFunction("mj_step1", types.void(_ptr, _ptr))
"""``void mj_step1(const mjModel* m, mjData* d)``: kinematics and velocities of the state."""
mj_step2 = types.ExternalFunction("mj_step2", types.void(_ptr, _ptr))
"""``void mj_step2(const mjModel* m, mjData* d)``: forces, constraints, integration."""
mj_step = types.ExternalFunction("mj_step", types.void(_ptr, _ptr))
"""``void mj_step(const mjModel* m, mjData* d)``: a whole physics step."""
mj_jacSite = types.ExternalFunction("mj_jacSite", types.void(_ptr, _ptr, _ptr, _ptr, types.intc))
"""``void mj_jacSite(const mjModel* m, const mjData* d, mjtNum* jacp, mjtNum* jacr, int site)``."""


def addresses(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """The ``mjModel*`` and ``mjData*`` of a model and its data, as integers for a kernel.

    An integer does not keep its object alive: the caller holds the model and the data for as
    long as a kernel may use their addresses (the cell holds its own for its whole life)."""
    return int(model._address), int(data._address)
