"""The whole-body cell's shield decision, compiled: the built-in shields' criteria over the
sphere grid (12 robot spheres x 5 of the person's, 60 pairs) in one Numba call a tick.

:meth:`Shield.decide_sets_one <ttc_gym.safety.Shield.decide_sets_one>` stays the rule, in
NumPy as the safety layer has it (usable on a real robot's control loop as it is); on 60 pairs
each of its two dozen NumPy calls costs more than its arithmetic, so that a whole-body tick cost
about twice an effector tick. :class:`CompiledSets` is its twin for the cell: the very IEEE
operations in the very order, pair by pair (the safety layer adds a dot product's three
products in the single-pair code's order, (x + y) + z, on every path), so the decision is the
same to the bit.
``tests/sim/test_compiled_sets.py`` holds the two together on random and edge-case scenes for
every built-in shield and speed reading, and a whole-body cell tick for tick. It twins
:class:`~ttc_gym.safety.TTCShield`, :class:`~ttc_gym.safety.ISOShield` and
:class:`~ttc_gym.safety.FuzzyISOShield` (whose alpha is still evaluated by the shield's own
single-pair engine, on the pairs its branch and bound visits,
:meth:`~ttc_gym.safety.FuzzyISOShield.tighten`); any other shield, and any grid with a value
that is not finite, goes to the shield's own ``decide_sets_one``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ttc_gym.safety import FuzzyISOShield, ISOShield, Shield, ShieldDecision, TTCShield
from ttc_gym.safety.base import verdict
from ttc_gym.safety.iso import SPEED_MODES
from ttc_gym.utils.jit import njit as _jit

__all__ = ["CompiledSets", "first_min", "iso_grid", "ttc_grid"]


@_jit
def _dot3(ax, ay, az, bx, by, bz):
    """a . b as the safety layer adds it, (x + y) + z (:func:`ttc_gym.safety._vec.dot3`)."""
    return (ax * bx + ay * by) + az * bz


@_jit
def ttc_grid(
    p_r: np.ndarray,
    v_r: np.ndarray,
    r_r: np.ndarray,
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_h: np.ndarray,
    ttstop: float,
    out: np.ndarray,
) -> int:
    """The TTC shield over all pairs (:func:`~ttc_gym.safety.ttc.ttc_relative`'s cases): the
    flat index ``i * len(p_h) + j`` of the first pair with the smallest margin, its TTC (s)
    written to ``out[0]``; -1 when a reading or an intermediate is not finite (the shield's
    own path decides then)."""
    n_h = p_h.shape[0]
    best_k, best, best_t = -1, math.inf, math.inf
    for i in range(p_r.shape[0]):
        for j in range(n_h):
            px, py, pz = p_r[i, 0] - p_h[j, 0], p_r[i, 1] - p_h[j, 1], p_r[i, 2] - p_h[j, 2]
            vx, vy, vz = v_r[i, 0] - v_h[j, 0], v_r[i, 1] - v_h[j, 1], v_r[i, 2] - v_h[j, 2]
            a = _dot3(vx, vy, vz, vx, vy, vz)
            beta = _dot3(px, py, pz, vx, vy, vz)
            radius = r_r[i] + r_h[j]
            c = _dot3(px, py, pz, px, py, pz) - radius * radius
            disc = beta * beta - a * c
            # a finite disc means finite a, beta and c, and so finite readings
            if not math.isfinite(disc + px + py + pz + vx + vy + vz):
                return -1
            if c <= 0.0:
                t = 0.0
            elif beta < 0.0 and disc >= 0.0:
                t = c / (math.sqrt(disc) - beta)
            else:
                t = math.inf
            margin = t - ttstop
            if best_k < 0 or margin < best:
                best_k, best, best_t = i * n_h + j, margin, t
    out[0] = best_t
    return best_k


@_jit
def iso_grid(
    p_r: np.ndarray,
    v_r: np.ndarray,
    r_r: np.ndarray,
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_h: np.ndarray,
    mode: int,
    surface: bool,
    t_r: float,
    t_s: float,
    v_s: float,
    constant: float,
    low: float,
    high: float,
    value: np.ndarray,
    threshold: np.ndarray,
    part: np.ndarray,
    bound: np.ndarray,
    centre: np.ndarray,
    pv: np.ndarray,
    vv: np.ndarray,
    visit: np.ndarray,
) -> int:
    """The ISO shield's grid (:meth:`ISOShield._batch <ttc_gym.safety.ISOShield>`), flat over
    the pairs ``i * len(p_h) + j``.

    Args:
        mode: the index of the speed reading in :data:`~ttc_gym.safety.iso.SPEED_MODES`
            (0 directed, 1 directed_clamped, 2 magnitude).
        surface: distances between surfaces (True) or centres.
        t_r, t_s: reaction and stopping time, s; ``v_s``: the stopping speed (m/s), NaN for
            the robot's directed speed; ``constant``: C + Z_d + Z_r + ..., m.
        low, high: the fuzzy system's output range (both 1 for plain ISO).
        value, threshold, part: written: the distance (m), the protective distance S with
            alpha = 1 (ISO), or the larger S of alpha = low and high (Fuzzy ISO's bound), never
            below contact, and S's speed part (m).
        bound, centre, pv, vv: written: value - threshold, the centre distance (m), p . v
            and v_r . v_h (Fuzzy ISO's inputs).
        visit: written unless empty (Fuzzy ISO's): the pairs by increasing ``bound``, ties
            in flat order (a stable sort, as ``np.argsort(bound, kind="stable")``).

    Returns:
        The first pair with the smallest ``value - threshold``; -1 when anything is not finite.
    """
    n_h = p_h.shape[0]
    t_rs = t_r + t_s
    best_k, best = -1, math.inf
    for i in range(p_r.shape[0]):
        vrx, vry, vrz = v_r[i, 0], v_r[i, 1], v_r[i, 2]
        for j in range(n_h):
            k = i * n_h + j
            vhx, vhy, vhz = v_h[j, 0], v_h[j, 1], v_h[j, 2]
            px, py, pz = p_r[i, 0] - p_h[j, 0], p_r[i, 1] - p_h[j, 1], p_r[i, 2] - p_h[j, 2]
            vx, vy, vz = vrx - vhx, vry - vhy, vrz - vhz
            c = math.sqrt(_dot3(px, py, pz, px, py, pz))
            radius = r_r[i] + r_h[j]
            d, floor = (c - radius, 0.0) if surface else (c, radius)
            if mode == 2:  # magnitude
                vh = math.sqrt(_dot3(vhx, vhy, vhz, vhx, vhy, vhz))
                vr = math.sqrt(_dot3(vrx, vry, vrz, vrx, vry, vrz))
            else:
                vr = 0.0 if c == 0.0 else -_dot3(vrx, vry, vrz, px, py, pz) / c
                vh = 0.0 if c == 0.0 else _dot3(vhx, vhy, vhz, px, py, pz) / c
                if mode == 1:  # directed_clamped, as np.maximum(x, 0.0) on numbers
                    vr = vr if vr >= 0.0 else 0.0
                    vh = vh if vh >= 0.0 else 0.0
            s_part = vh * t_rs + vr * t_r + (vr if math.isnan(v_s) else v_s) * t_s
            hi, lo = high * s_part, low * s_part
            s = (hi if hi >= lo else lo) + constant
            s = s if s >= floor else floor
            margin = d - s
            # any reading or result not finite, or a margin so large that a sum of the grid's
            # could overflow (the shield's own path checks one sum, and decides those)
            if not (abs(margin) <= 1e300 and math.isfinite(vx + vy + vz + vhx + vhy + vhz)):
                return -1
            value[k], threshold[k], part[k], bound[k], centre[k] = d, s, s_part, margin, c
            pv[k] = _dot3(px, py, pz, vx, vy, vz)
            vv[k] = _dot3(vrx, vry, vrz, vhx, vhy, vhz)
            if best_k < 0 or margin < best:
                best_k, best = k, margin
    if visit.shape[0]:
        visit[:] = np.argsort(bound, kind="mergesort")
    return best_k


@_jit
def first_min(value: np.ndarray, threshold: np.ndarray) -> int:
    """``int(np.subtract(value, threshold).argmin())`` for finite arrays: the first smallest."""
    best_k, best = 0, value[0] - threshold[0]
    for k in range(1, value.shape[0]):
        margin = value[k] - threshold[k]
        if margin < best:
            best_k, best = k, margin
    return best_k


_TWINNED = (TTCShield, ISOShield, FuzzyISOShield)
"""The shield classes the twin computes (exactly these: a subclass may decide otherwise)."""


class CompiledSets:
    """The compiled twin of ``shield.decide_sets_one`` for sets of fixed sizes and radii.

    Args:
        robot_radii: the robot spheres' radii (n,), m.
        human_radii: the person's spheres' radii (m,), m.

    :meth:`decide` reads the shield's parameters at every call (a shield is a plain object a
    user may change between ticks), so one instance serves whichever shield it is handed.
    """

    def __init__(self, robot_radii: NDArray[np.float64], human_radii: NDArray[np.float64]):
        self.r_r = np.ascontiguousarray(robot_radii, dtype=np.float64)
        self.r_h = np.ascontiguousarray(human_radii, dtype=np.float64)
        self.n_h = len(self.r_h)
        n = len(self.r_r) * self.n_h
        self._grid = tuple(np.empty(n) for _ in range(7))
        self._radius = (self.r_r[:, None] + self.r_h[None, :]).ravel()
        self._out = np.empty(1)
        self._visit, self._no_visit = np.empty(n, dtype=np.int64), np.empty(0, dtype=np.int64)

    @staticmethod
    def twins(shield: Shield) -> bool:
        """Whether :meth:`decide` twins this shield: its exact class is a built-in one."""
        return type(shield) in _TWINNED

    def decide(
        self,
        shield: Shield,
        p_r: NDArray[np.float64],
        v_r: NDArray[np.float64],
        p_h: NDArray[np.float64],
        v_h: NDArray[np.float64],
    ) -> ShieldDecision | None:
        """``shield.decide_sets_one`` on the sets with these centres and velocities ((n, 3) and
        (m, 3), C-contiguous), or None when the shield's own path must decide (a shield it
        does not twin, a value that is not finite)."""
        kind = type(shield)
        if kind not in _TWINNED:
            return None
        if kind is TTCShield:
            k = ttc_grid(p_r, v_r, self.r_r, p_h, v_h, self.r_h, shield.ttstop_s, self._out)
            if k < 0:
                return None
            return verdict(self._out.item(0), float(shield.ttstop_s), 1.0, *divmod(k, self.n_h))
        params = shield.params
        low, high = shield.fuzzy.output_range if kind is FuzzyISOShield else (1.0, 1.0)
        v_s = params.stopping_speed_mps
        visit = self._visit if kind is FuzzyISOShield else self._no_visit
        value, threshold, part, bound, centre, pv, vv = self._grid
        k = iso_grid(
            p_r, v_r, self.r_r, p_h, v_h, self.r_h, SPEED_MODES.index(params.speed_mode),
            shield.surface_distance, params.reaction_time_s, params.stopping_time_s,
            math.nan if v_s is None else float(v_s), params.constant_m, low, high,
            value, threshold, part, bound, centre, pv, vv, visit,
        )  # fmt: skip
        if k < 0:
            return None
        if kind is FuzzyISOShield:
            floor = 0.0 if shield.surface_distance else self._radius
            if not shield.tighten(
                visit.tolist(), value, part, bound, centre, pv, vv, floor, threshold
            ):
                return None
            k = first_min(value, threshold)
        return verdict(value.item(k), threshold.item(k), 1.0, *divmod(k, self.n_h))
