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
:class:`~ttc_gym.safety.FuzzyISOShield`. Fuzzy ISO's alpha, on the pairs its branch and bound
visits (:meth:`~ttc_gym.safety.FuzzyISOShield.tighten`), comes from :func:`mamdani_one`, a
twin of the fuzzy system's single path on its arrays
(:meth:`~ttc_gym.safety.mamdani.MamdaniSystem.flat`), held to it bit for bit on random systems
as well; a system of more than six output terms, which has no such arrays, is evaluated by the
shield's own engine. Any other shield, and any grid with a value that is not finite, goes to
the shield's own ``decide_sets_one``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ttc_gym.safety import FuzzyISOShield, ISOShield, Shield, ShieldDecision, TTCShield
from ttc_gym.safety.base import verdict
from ttc_gym.safety.iso import SPEED_MODES
from ttc_gym.safety.mamdani import FlatMamdani
from ttc_gym.utils.jit import njit as _jit

__all__ = [
    "CompiledSets",
    "first_min",
    "fuzzy_iso_grid",
    "iso_grid",
    "mamdani_one",
    "ttc_grid",
    "work_size",
]


@_jit
def _dot3(ax, ay, az, bx, by, bz):
    """a . b as the safety layer adds it, (x + y) + z (:func:`ttc_gym.safety._vec.dot3`)."""
    return (ax * bx + ay * by) + az * bz


@_jit
def ttc_grid(
    p_r: np.ndarray,
    v_r: np.ndarray,
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_r: np.ndarray,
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
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_r: np.ndarray,
    r_h: np.ndarray,
    mode: int,
    surface: bool,
    t_r: float,
    t_s: float,
    v_s: float,
    constant: float,
    low: float,
    high: float,
    grid: np.ndarray,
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
        grid: (7, pairs), written row by row (one array: each array a compiled call takes
            costs about 0.1 us to pass): ``value``, ``threshold`` and ``part``, the distance
            (m), the protective distance S with alpha = 1 (ISO), or the larger S of alpha =
            low and high (Fuzzy ISO's bound), never below contact, and S's speed part (m);
            ``bound``, ``centre``, ``pv`` and ``vv``, value - threshold, the centre distance
            (m), p . v and v_r . v_h (Fuzzy ISO's inputs).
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
            grid[0, k], grid[1, k], grid[2, k], grid[3, k], grid[4, k] = d, s, s_part, margin, c
            grid[5, k] = _dot3(px, py, pz, vx, vy, vz)
            grid[6, k] = _dot3(vrx, vry, vrz, vhx, vhy, vhz)
            if best_k < 0 or margin < best:
                best_k, best = k, margin
    if visit.shape[0]:
        stable_order(grid[3], visit)
    return best_k


@_jit
def stable_order(keys: np.ndarray, out: np.ndarray) -> None:
    """``out[:] = np.argsort(keys, kind="stable")`` for keys without NaN: a bottom-up merge
    sort of the indices (written out: Numba's own sort and slice assignment compile for
    seconds in every kernel that calls them, and a stable sort has one answer)."""
    n = keys.shape[0]
    for i in range(n):
        out[i] = i
    buf = np.empty(n, dtype=np.int64)
    src, dst = out, buf
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, hi):
                # the left run's first on ties: stable
                if i < mid and (j >= hi or keys[src[i]] <= keys[src[j]]):
                    dst[k] = src[i]
                    i += 1
                else:
                    dst[k] = src[j]
                    j += 1
        src, dst = dst, src
        width *= 2
    if src is not out:
        for i in range(n):
            out[i] = src[i]


@_jit
def first_min(value: np.ndarray, threshold: np.ndarray) -> int:
    """``int(np.subtract(value, threshold).argmin())`` for finite arrays: the first smallest."""
    best_k, best = 0, value[0] - threshold[0]
    for k in range(1, value.shape[0]):
        margin = value[k] - threshold[k]
        if margin < best:
            best_k, best = k, margin
    return best_k


@_jit
def _bisect_right(levels: np.ndarray, mask: int, t: float) -> int:
    """``bisect.bisect_right(values, t)`` on ``mask``'s sorted levels (padded with +inf)."""
    lo, hi = 0, levels.shape[2]
    while lo < hi:
        mid = (lo + hi) // 2
        if t < levels[mask, 0, mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@_jit
def mamdani_one(
    x: np.ndarray,
    terms: np.ndarray,
    rules: np.ndarray,
    levels: np.ndarray,
    no_fire_value: float,
    min_strength: float,
    work: np.ndarray,
) -> float:
    """The single path of a :class:`~ttc_gym.safety.mamdani.MamdaniSystem` for finite inputs
    ``x`` (``MamdaniSystem._evaluate_finite``), on its arrays
    (:class:`~ttc_gym.safety.mamdani.FlatMamdani`): the same memberships, minima and maxima,
    the fired terms in the same order (strongest first, ties by the later term first, as
    ``list.sort(reverse=True)`` orders (strength, term)) and the level tables' sums in the same
    order, so the same number to the bit. ``work``: scratch room for n_inputs x most terms +
    2 x n_out numbers (:func:`work_size`; none is allocated in the call)."""
    n_in, n_out, most = x.shape[0], 0, terms.shape[1]
    while (1 << n_out) < levels.shape[0]:
        n_out += 1
    mu = work[: n_in * most].reshape((n_in, most))
    strength = work[n_in * most : n_in * most + n_out]
    term = work[n_in * most + n_out : n_in * most + 2 * n_out]  # term indices, as floats
    for i in range(n_in):
        xi = x[i]
        for j in range(most):
            a, b, c, d = terms[i, j, 0], terms[i, j, 1], terms[i, j, 2], terms[i, j, 3]
            if xi < b:
                m = 0.0 if (a == b or xi <= a) else (xi - a) * terms[i, j, 4]
            elif xi > c:
                m = 0.0 if (c == d or xi >= d) else (d - xi) * terms[i, j, 5]
            else:
                m = 1.0
            mu[i, j] = m
    n = 0
    for j in range(n_out):
        o = 0.0
        for k in range(rules.shape[0]):
            if rules[k, n_in] != j:
                continue
            r, first = 1.0, True
            for i in range(n_in):
                t = rules[k, i]
                if t >= 0:
                    m = mu[i, t]
                    if first or m < r:
                        r, first = m, False
            if r > o:
                o = r
        if o >= min_strength:
            # insert, strongest first; a tie goes before the earlier (smaller) terms
            q = n
            while q > 0 and strength[q - 1] <= o:
                strength[q], term[q] = strength[q - 1], term[q - 1]
                q -= 1
            strength[q], term[q] = o, j
            n += 1
    if n == 0:
        return no_fire_value
    t = strength[0]
    mask = 1 << int(term[0])
    i = _bisect_right(levels, mask, t)
    den = levels[mask, 1, i] + t * levels[mask, 3, i]
    num = levels[mask, 2, i] + t * levels[mask, 4, i]
    for f in range(1, n):
        t = strength[f]
        i = _bisect_right(levels, mask, t)  # the band of the terms so far ends at this level
        den -= levels[mask, 1, i] + t * levels[mask, 3, i]
        num -= levels[mask, 2, i] + t * levels[mask, 4, i]
        mask |= 1 << int(term[f])
        i = _bisect_right(levels, mask, t)
        den += levels[mask, 1, i] + t * levels[mask, 3, i]
        num += levels[mask, 2, i] + t * levels[mask, 4, i]
    return num / den if den > 0.0 else no_fire_value


def work_size(flat: FlatMamdani) -> int:
    """How much scratch room :func:`mamdani_one` needs for this system."""
    n_in, most = flat.terms.shape[:2]
    return n_in * most + 2 * (flat.levels.shape[0].bit_length() - 1)


_SELECT = 4
"""How many pairs :func:`fuzzy_iso_grid` picks in turn by a scan before it sorts them all."""


@_jit
def fuzzy_iso_grid(
    p_r: np.ndarray,
    v_r: np.ndarray,
    p_h: np.ndarray,
    v_h: np.ndarray,
    r_r: np.ndarray,
    r_h: np.ndarray,
    mode: int,
    surface: bool,
    t_r: float,
    t_s: float,
    v_s: float,
    constant: float,
    low: float,
    high: float,
    grid: np.ndarray,
    floor: np.ndarray,
    order: np.ndarray,
    work: np.ndarray,
    terms: np.ndarray,
    rules: np.ndarray,
    levels: np.ndarray,
    no_fire_value: float,
    min_strength: float,
) -> int:
    """The Fuzzy ISO shield's whole decision in one call: :func:`iso_grid` with the bounds of
    alpha in [low, high], then the branch and bound of
    :meth:`FuzzyISOShield.tighten <ttc_gym.safety.FuzzyISOShield.tighten>` with the system's
    single path compiled (:func:`mamdani_one`), then the first pair with the smallest margin.
    ``floor``: contact per pair (zeros, or the radius sums for centre distances); ``order``:
    room for the pairs' order (int64, one per pair); ``work``: scratch room for 2 inputs and
    :func:`mamdani_one`'s; the rest as :func:`iso_grid` and
    :class:`~ttc_gym.safety.mamdani.FlatMamdani`.

    The pairs are visited in the order of a stable sort of the bounds, as the shield's own
    path visits them; as it usually stops after one or two, the first :data:`_SELECT` are
    picked by a scan for the next (bound, index), and only a longer visit sorts.
    Returns -1 when anything is not finite (the shield's own path decides then)."""
    first = iso_grid(
        p_r, v_r, p_h, v_h, r_r, r_h, mode, surface, t_r, t_s, v_s, constant, low, high,
        grid, order[:0],
    )  # fmt: skip
    if first < 0:
        return -1
    value, threshold, part, bound = grid[0], grid[1], grid[2], grid[3]
    centre, pv, vv = grid[4], grid[5], grid[6]
    n = bound.shape[0]
    x, scratch = work[:2], work[2:]
    best, k = math.inf, first  # the first in the order: the first smallest bound
    for q in range(n):
        if q == _SELECT:
            stable_order(bound, order)
        if q >= _SELECT:
            k = order[q]
        elif q > 0:  # the next (bound, index) after the last one visited
            last_b, last_k, k = bound[k], k, -1
            for j in range(n):
                b = bound[j]
                if (b > last_b or (b == last_b and j > last_k)) and (k < 0 or b < bound[k]):
                    k = j
        if bound[k] > best:
            break
        centre_k, v_dot = centre[k], vv[k]
        d_dot = pv[k] / centre_k if centre_k > 0.0 else 0.0
        if math.isfinite(d_dot + v_dot):
            x[0], x[1] = d_dot, v_dot
            alpha = mamdani_one(x, terms, rules, levels, no_fire_value, min_strength, scratch)
        else:
            alpha = math.nan
        s, floor_k = alpha * part[k] + constant, floor[k]
        s = s if s > floor_k else (floor_k if s <= floor_k else math.nan)
        threshold[k] = s
        margin = value[k] - s
        if margin < best:
            best = margin
        elif math.isnan(margin):
            return -1
    return first_min(value, threshold)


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
        self._grid = np.empty((7, n))
        self._radius = (self.r_r[:, None] + self.r_h[None, :]).ravel()
        self._zeros = np.zeros(n)
        self._key: tuple | None = None  # the parameters self._kernel and _args were made for
        self._kernel, self._args = None, ()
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
            k = ttc_grid(p_r, v_r, p_h, v_h, self.r_r, self.r_h, shield.ttstop_s, self._out)
            if k < 0:
                return None
            return verdict(self._out.item(0), float(shield.ttstop_s), 1.0, *divmod(k, self.n_h))
        kernel, tail = self._tail(shield, kind)
        if kernel is not None:
            k = kernel(p_r, v_r, p_h, v_h, *tail)
        else:  # a fuzzy system whose tables are built on first use: the shield's own engine
            k = self._tighten(shield, (p_r, v_r, p_h, v_h, *tail))
        if k < 0:
            return None
        value, threshold = self._grid[0], self._grid[1]
        return verdict(value.item(k), threshold.item(k), 1.0, *divmod(k, self.n_h))

    def _tail(self, shield: ISOShield, kind: type) -> tuple:
        """The kernel for this shield (None: :meth:`_tighten`) and its arguments after the
        four sets' arrays, for the shield's parameters: made again only when they are others
        (its ``params`` and ``fuzzy`` are frozen, so ones of the same identity hold the same
        numbers; ``surface_distance`` is compared)."""
        fuzzy = shield.fuzzy if kind is FuzzyISOShield else None
        key = self._key
        if (
            key is not None
            and key[0] is shield.params
            and key[1] is fuzzy
            and key[2] == shield.surface_distance
            and key[3] is kind
        ):
            return self._kernel, self._args
        params = shield.params
        low, high = (1.0, 1.0) if fuzzy is None else fuzzy.output_range
        v_s = params.stopping_speed_mps
        args = (
            self.r_r, self.r_h, SPEED_MODES.index(params.speed_mode), shield.surface_distance,
            params.reaction_time_s, params.stopping_time_s,
            math.nan if v_s is None else float(v_s), params.constant_m, low, high, self._grid,
        )  # fmt: skip
        kernel = None
        if fuzzy is None:
            kernel, args = iso_grid, args + (self._no_visit,)
        elif (flat := fuzzy.flat()) is not None:
            floor = self._zeros if shield.surface_distance else self._radius
            work = np.empty(2 + work_size(flat))
            kernel, args = fuzzy_iso_grid, args + (floor, self._visit, work, *flat)
        self._key = (params, fuzzy, shield.surface_distance, kind)
        self._kernel, self._args = kernel, args
        return kernel, args

    def _tighten(self, shield: FuzzyISOShield, args: tuple) -> int:
        """Fuzzy ISO with the shield's own single-path engine on the visited pairs."""
        visit = self._visit
        if iso_grid(*args, visit) < 0:
            return -1
        value, threshold, part, bound, centre, pv, vv = self._grid
        floor = 0.0 if shield.surface_distance else self._radius
        if not shield.tighten(visit.tolist(), value, part, bound, centre, pv, vv, floor, threshold):
            return -1
        return first_min(value, threshold)
