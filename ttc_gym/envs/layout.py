"""The observation of ``TrayCollab-v0`` as named blocks: the one source of its indices, names
and bounds for the env, the planners and the tests (``obs[layout.hand]``, not ``obs[8:11]``)."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["ObsLayout"]

_XYZ = ("x", "y", "z")
_SCALARS = (
    "gripper_opening", "holding", "stopped", "criterion", "margin", "time_left",
    "partner_speed", "partner_peak_speed", "partner_still", "partner_pace",
    "partner_since_stop", "partner_tcp_closing",
)  # fmt: skip
BASE_END = "time_left"
"""The last block of the observation before the ``partner_*`` blocks were added after it
(models trained on it see this prefix, ``ObsLayout.base_size`` long)."""


def _blocks(n: int) -> tuple[tuple[str, int, float, float, tuple[str, ...]], ...]:
    """(block, width, low, high, element names) in order, for a tray of ``n`` compartments."""
    per = tuple(range(n))
    return (
        ("tcp", 3, -2.0, 2.0, tuple(f"tcp_{a}" for a in _XYZ)),
        ("tcp_velocity", 3, -5.0, 5.0, tuple(f"tcp_v{a}" for a in _XYZ)),
        ("gripper_opening", 1, 0.0, 1.0, ("gripper_opening",)),
        ("holding", 1, 0.0, 1.0, ("holding",)),
        ("hand", 3, -2.0, 2.0, tuple(f"hand_{a}" for a in _XYZ)),
        ("hand_velocity", 3, -5.0, 5.0, tuple(f"hand_v{a}" for a in _XYZ)),
        ("filled", n, 0.0, 1.0, tuple(f"filled_{k}" for k in per)),
        ("robot_may_fill", n, 0.0, 1.0, tuple(f"robot_may_fill_{k}" for k in per)),
        ("robot_target", n, 0.0, 1.0, tuple(f"robot_target_{k}" for k in per)),
        ("human_target", n, 0.0, 1.0, tuple(f"human_target_{k}" for k in per)),
        ("stopped", 1, 0.0, 1.0, ("stopped",)),
        ("criterion", 1, 0.0, 1.0, ("criterion",)),
        ("margin", 1, -1.0, 1.0, ("margin",)),
        ("time_left", 1, 0.0, 1.0, ("time_left",)),
        # what the robot knows of its partner (:mod:`ttc_gym.envs.partner`)
        ("partner_speed", 1, 0.0, 5.0, ("partner_speed",)),
        ("partner_peak_speed", 1, 0.0, 5.0, ("partner_peak_speed",)),
        ("partner_still", 1, 0.0, 1.0, ("partner_still",)),
        ("partner_pace", 1, 0.0, 1.0, ("partner_pace",)),
        ("partner_since_stop", 1, 0.0, 1.0, ("partner_since_stop",)),
        ("partner_tcp_closing", 1, -5.0, 5.0, ("partner_tcp_closing",)),
        ("partner_closing", n, -5.0, 5.0, tuple(f"partner_closing_{k}" for k in per)),
    )


@dataclass(frozen=True)
class ObsLayout:
    """Where each element of the observation lies, for a tray of ``n`` compartments.

    Each block is an attribute: a ``slice`` for vectors (``tcp``, ``tcp_velocity``, ``hand``,
    ``hand_velocity``, ``filled``, ``robot_may_fill``, ``robot_target``, ``human_target``), an
    ``int`` index for single elements (``gripper_opening``, ``holding``, ``stopped``,
    ``criterion``, ``margin``, ``time_left`` and the ``partner_*`` scalars), and
    ``partner_closing`` a slice again. The env's class docstring says what each means.
    ``base_size`` is the length of the prefix before the ``partner_*`` blocks (``18 + 4 n``).
    """

    n: int
    size: int = field(init=False)
    base_size: int = field(init=False)
    names: tuple[str, ...] = field(init=False)
    low: NDArray[np.float32] = field(init=False, repr=False, compare=False)
    high: NDArray[np.float32] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        start, names, low, high = 0, [], [], []
        for block, width, lo, hi, element_names in _blocks(self.n):
            scalar = block in _SCALARS  # a vector block stays a slice, one element or more
            where = start if scalar else slice(start, start + width)
            object.__setattr__(self, block, where)
            start += width
            if block == BASE_END:
                object.__setattr__(self, "base_size", start)
            names += element_names
            low += [lo] * width
            high += [hi] * width
        object.__setattr__(self, "size", start)
        object.__setattr__(self, "names", tuple(names))
        object.__setattr__(self, "low", np.array(low, dtype=np.float32))
        object.__setattr__(self, "high", np.array(high, dtype=np.float32))

    @staticmethod
    @functools.cache
    def of_size(size: int) -> ObsLayout | None:
        """The layout whose observation has ``size`` elements (``24 + 5 n``), or None when no
        tray gives that many (one object per size: a policy may ask at every forward pass)."""
        n, rest = divmod(int(size) - 24, 5)
        layout = ObsLayout(n) if n >= 1 and rest == 0 else None
        return layout if layout is not None and layout.size == size else None
