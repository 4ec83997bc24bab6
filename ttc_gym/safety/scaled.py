"""Speed-scaling shields: slow the robot instead of only stopping it.

``"ttc_scaled"``, ``"iso_scaled"`` and ``"fuzzy_iso_scaled"`` (built by name with
:func:`~ttc_gym.safety.registry.make_shield`) decide, per tick, the largest fraction ``k`` of the
nominal speed that keeps their criterion clear (:mod:`~ttc_gym.safety.scaling`): TTC above
tt_stop; ISO/TS 15066's protective distance within the separation; the same with Fuzzy ISO's
alpha (evaluated at the nominal motion). A decision reports ``value = k``, ``threshold =
floor`` and ``margin = k - floor``, so the rule of every shield holds: the robot stops exactly
when the margin is <= 0 or not a number, and ``speed_scale`` is ``k`` while it moves.

**The robot's velocity they take is its velocity at nominal speed**: the direction it is moving
(or about to move) times the nominal speed, not the speed it has been slowed to. A scale is
relative to nominal; fed the slowed velocity, the shield would give a scale relative to the
slowed speed and speed the robot up again.

**The floor** (default 0.05): below 5 % of nominal speed (0.01 m/s at the chapter's 0.2 m/s,
the env's threshold for "moving") the robot counts as stopped: the stop is issued and latched as
Algorithm 1's, so that a robot is either moving or stopped, never creeping on indefinitely.

How the stop is resumed is the monitor's choice (:class:`~ttc_gym.safety.monitor.SafetyMonitor`'s
``resume``): on the human's command, as Algorithm 1 (the default, for every shield, so that a
scaled shield and its stop-only twin differ by the scaling alone), or automatically once the
criterion clears, which ISO/TS 15066 allows for speed and separation monitoring.
"""

from __future__ import annotations

import math

import numpy as np

from ttc_gym.safety import _checks
from ttc_gym.safety._vec import dot3
from ttc_gym.safety.base import Shield
from ttc_gym.safety.iso import directed_speeds_pair
from ttc_gym.safety.scaling import iso_scale_kernel, ttc_scale_kernel, ttc_scale_pair
from ttc_gym.safety.shields import FuzzyISOShield, ISOShield

__all__ = ["SCALED_SHIELD_NAMES", "FuzzyISOScaledShield", "ISOScaledShield", "TTCScaledShield"]

DEFAULT_FLOOR = 0.05
"""Below this fraction of nominal speed a scaling shield stops (module docstring)."""


def _floor(value: float) -> float:
    if not (isinstance(value, int | float) and not isinstance(value, bool) and 0 <= value < 1):
        raise ValueError(f"floor must be a number in [0, 1), got {value!r}")
    return float(value)


class TTCScaledShield(Shield):
    """The largest scale of the nominal velocity that keeps TTC above ``ttstop_s``.

    Args:
        ttstop_s: the TTC threshold, s, > 0 (chapter: 0.5 s).
        floor: the scale at or below which the robot stops, in [0, 1).
        tol: the resolution of the bisection on the scale, in (0, 0.1].
        robot_radius_m, human_radius_m: sphere radii, m, > 0.
    """

    name, unit, scales = "ttc_scaled", "fraction of nominal speed", True

    def __init__(
        self,
        ttstop_s: float = 0.5,
        floor: float = DEFAULT_FLOOR,
        tol: float = 1e-4,
        robot_radius_m: float = 0.05,
        human_radius_m: float = 0.05,
    ):
        super().__init__(robot_radius_m, human_radius_m)
        self.ttstop_s = _checks.positive("ttstop_s", ttstop_s)
        self.floor = _floor(floor)
        if not (isinstance(tol, int | float) and 0.0 < tol <= 0.1):
            raise ValueError(f"tol must be a number in (0, 0.1], got {tol!r}")
        self.tol = float(tol)
        self._iterations = math.ceil(math.log2(1.0 / tol))

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        k = ttc_scale_pair(p_r, v_r, p_h, v_h, radius_sum, self.ttstop_s, self._iterations)
        return k, self.floor

    def _batch(self, p, v, v_r, v_h, radius):
        k = ttc_scale_kernel(p, v_r, v_h, radius, self.ttstop_s, self._iterations)
        return k, self.floor

    def _clear_scale(self, value):
        return value

    def _clear_scale_batch(self, value):
        return value

    def _params(self):
        return f"ttstop_s={self.ttstop_s}, floor={self.floor}, tol={self.tol}, " + (
            super()._params()
        )


class _ScaledISO:
    """The scaling rule on an ISO shield: ``self._scale`` gives alpha (1 for plain ISO)."""

    scales = True

    def __init__(self, *args, floor: float = DEFAULT_FLOOR, **kw):
        super().__init__(*args, **kw)
        self.floor = _floor(floor)

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        centre = math.sqrt(dx * dx + dy * dy + dz * dz)
        value, floor = (centre - radius_sum, 0.0) if self.surface_distance else (centre, radius_sum)
        vh, vr = directed_speeds_pair(p_r, v_r, p_h, v_h, self.params.speed_mode)
        alpha = self._scale(dx, dy, dz, centre, v_r, v_h)
        if not math.isfinite(value + vh + vr + alpha):
            return math.nan, self.floor  # an overflow: a stop for invalid input
        return float(iso_scale_kernel(value, floor, vh, vr, self.params, alpha)), self.floor

    def _batch(self, p, v, v_r, v_h, radius):
        centre = np.sqrt(dot3(p, p))
        value, floor = (centre - radius, 0.0) if self.surface_distance else (centre, radius)
        vh, vr = self._speeds_batch(p, v_r, v_h, centre)
        alpha = self._scale_batch(p, v, v_r, v_h)
        bad = ~(np.isfinite(value) & np.isfinite(vh) & np.isfinite(vr) & np.isfinite(alpha))
        k = iso_scale_kernel(value, floor, vh, vr, self.params, alpha)
        return np.where(bad, np.nan, k), self.floor

    def _instant(self, p, v, v_r, v_h, radius):
        # the scale is not S at one alpha: no bound of Fuzzy ISO's prunes it, every pair counts
        return self._batch(p, v, v_r, v_h, radius)

    def _clear_scale(self, value):
        return value

    def _clear_scale_batch(self, value):
        return value

    def _params(self):
        return f"floor={self.floor}, " + super()._params()


class ISOScaledShield(_ScaledISO, ISOShield):
    """The largest scale of the nominal velocity whose ISO/TS 15066 protective distance S stays
    within the separation (every term and speed reading of :class:`~.iso.ISOParams`).

    Args:
        params, surface_distance, robot_radius_m, human_radius_m, ISOParams fields: as
            :class:`~ttc_gym.safety.shields.ISOShield`.
        floor: the scale at or below which the robot stops, in [0, 1).
    """

    name, unit = "iso_scaled", "fraction of nominal speed"


class FuzzyISOScaledShield(_ScaledISO, FuzzyISOShield):
    """:class:`ISOScaledShield` with Fuzzy ISO's alpha on S's speed part (alpha evaluated at the
    nominal motion).

    Args:
        params, fuzzy, surface_distance, radii: as :class:`~ttc_gym.safety.shields.FuzzyISOShield`.
        floor: the scale at or below which the robot stops, in [0, 1).
    """

    name, unit = "fuzzy_iso_scaled", "fraction of nominal speed"


SCALED: dict[str, type[Shield]] = {
    "ttc_scaled": TTCScaledShield,
    "iso_scaled": ISOScaledShield,
    "fuzzy_iso_scaled": FuzzyISOScaledShield,
}
SCALED_SHIELD_NAMES: tuple[str, ...] = tuple(SCALED)
"""The speed-scaling shields, by name (:data:`~.shields.SHIELD_NAMES` holds the stop-only ones,
the benchmark presets' four)."""
