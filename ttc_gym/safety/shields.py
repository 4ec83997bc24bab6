"""The three stop criteria behind one interface, built by name with
:func:`~ttc_gym.safety.registry.make_shield`.

A shield looks at one control tick's robot and human state and decides whether the robot must
stop. Every decision reports the criterion's ``value`` (TTC in s, or the distance in m), the
``threshold`` it is held against (tt_stop in s, or the protective distance S in m) and the
``margin = value - threshold``; the robot stops exactly when the margin is <= 0 or not a number.

Three entry points, the same rule:

* :meth:`Shield.decide`: one sphere pair, plain Python, for a 100 Hz control loop (a few us);
* :meth:`Shield.decide_batch`: arrays of pairs (..., 3), vectorised, for simulating many runs;
* :meth:`Shield.decide_sets`: all pairs of two :class:`~.spheres.SphereSet` (whole-body), reduced
  to the pair with the smallest margin.

Non-finite sensor data (NaN or inf in any position or velocity) makes every shield but ``"none"``
stop, with ``reason == "invalid_input"``: a shield never passes data it cannot read. So does
finite data the criterion cannot compute (a distance or protective distance that overflows, a
TTC whose discriminant overflows): each criterion reports such a value or threshold as NaN, and
a NaN value, threshold or margin stops with ``"invalid_input"`` on the single and the batch path
alike. (TTC's +inf, "no contact ahead", is a result, not a failure.)
"""

from __future__ import annotations

import math

import numpy as np

from ttc_gym.safety import _checks
from ttc_gym.safety._vec import dot3
from ttc_gym.safety.base import (
    DISABLED,
    BatchDecision,
    Shield,
    ShieldDecision,
    _as3,
    _item,
    _numbers12,
)
from ttc_gym.safety.fuzzy import DEFAULT_FUZZY_ISO, MamdaniSystem
from ttc_gym.safety.iso import ISOParams, directed_speeds_pair
from ttc_gym.safety.ttc import time_to_contact_pair, ttc_relative

__all__ = [
    "SHIELD_NAMES",
    "BatchDecision",
    "FuzzyISOShield",
    "ISOShield",
    "NoShield",
    "Shield",
    "ShieldDecision",
    "TTCShield",
]


class TTCShield(Shield):
    """The chapter's criterion (Algorithm 1, line 6): stop when TTC <= tt_stop.

    Args:
        ttstop_s: the time-to-stop threshold tt_stop, s, > 0 (chapter: 0.5 s = T_b).
        robot_radius_m, human_radius_m: sphere radii, m, > 0 (chapter: 0.05 m each).
    """

    name, unit = "ttc", "s"

    def __init__(
        self, ttstop_s: float = 0.5, robot_radius_m: float = 0.05, human_radius_m: float = 0.05
    ):
        super().__init__(robot_radius_m, human_radius_m)
        self.ttstop_s = _checks.positive("ttstop_s", ttstop_s)

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        return time_to_contact_pair(p_r, v_r, p_h, v_h, radius_sum), self.ttstop_s

    def _batch(self, p, v, v_r, v_h, radius):
        ttc = ttc_relative(p.reshape(-1, 3), v.reshape(-1, 3), radius.reshape(-1))
        return ttc.reshape(radius.shape), self.ttstop_s

    def _params(self):
        return f"ttstop_s={self.ttstop_s}, " + super()._params()


class ISOShield(Shield):
    """ISO/TS 15066 speed and separation monitoring: stop when the distance <= S (Eq. 1.6/1.7).

    Args:
        params: the cell's terms of Eq. 1.6 and the speed reading (:class:`~.iso.ISOParams`);
            the default is the chapter's S = (v_h + v_r) T_b with T_b = 0.5 s, directed speeds.
        surface_distance: measure between sphere surfaces (default) or centres (False).
        robot_radius_m, human_radius_m: sphere radii, m, > 0.

    The protective distance in use is never below contact (0 between surfaces, the radius sum
    between centres): spheres that touch always stop, whatever the signed speeds say.
    """

    name, unit = "iso", "m"

    def __init__(
        self,
        params: ISOParams | None = None,
        *,
        surface_distance: bool = True,
        robot_radius_m: float = 0.05,
        human_radius_m: float = 0.05,
        **iso_fields,
    ):
        super().__init__(robot_radius_m, human_radius_m)
        if params is not None and iso_fields:
            raise ValueError(
                f"give params or ISOParams fields, not both (got {sorted(iso_fields)})"
            )
        try:
            self.params = params if params is not None else ISOParams(**iso_fields)
        except TypeError as exc:
            raise ValueError(
                f"{exc}; allowed: {', '.join(ISOParams.__dataclass_fields__)}"
            ) from None
        self.surface_distance = _checks.boolean("surface_distance", surface_distance)

    def _scale(self, dx, dy, dz, centre, v_r, v_h) -> float:
        """The factor on S's speed part for one pair; (dx, dy, dz) = p_r - p_h, centre = |p|."""
        return 1.0

    def _scale_batch(self, p, v, v_r, v_h):
        return 1.0

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        centre = math.sqrt(dx * dx + dy * dy + dz * dz)
        value, floor = (centre - radius_sum, 0.0) if self.surface_distance else (centre, radius_sum)
        vh, vr = directed_speeds_pair(p_r, v_r, p_h, v_h, self.params.speed_mode)
        s = (
            self._scale(dx, dy, dz, centre, v_r, v_h) * self.params.speed_part(vh, vr)
            + self.params.constant_m
        )
        if not (math.isfinite(value) and math.isfinite(s)):
            return math.nan, math.nan  # overflow: a stop for invalid input, never the floor
        return value, (s if s > floor else floor)

    def _batch(self, p, v, v_r, v_h, radius):
        centre = np.sqrt(dot3(p, p))
        value, floor = (centre - radius, 0.0) if self.surface_distance else (centre, radius)
        vh, vr = self._speeds_batch(p, v_r, v_h, centre)
        s = (
            self._scale_batch(p, v, v_r, v_h) * self.params.speed_part(vh, vr)
            + self.params.constant_m
        )
        bad = ~(np.isfinite(value) & np.isfinite(s))  # overflow: invalid, never the floor
        return np.where(bad, np.nan, value), np.where(bad, np.nan, np.maximum(s, floor))

    def _speeds_batch(self, p, v_r, v_h, centre):
        """The directed speeds (v_h, v_r) of a batch in this shield's speed reading."""
        mode = self.params.speed_mode
        if mode == "magnitude":
            return np.sqrt(dot3(v_h, v_h)), np.sqrt(dot3(v_r, v_r))
        # u = -p / |p| points robot -> human; divided as the single-pair path divides
        zero = centre == 0.0
        vr = np.where(zero, 0.0, -dot3(v_r, p) / centre)
        vh = np.where(zero, 0.0, dot3(v_h, p) / centre)
        if mode == "directed_clamped":
            vr, vh = np.maximum(vr, 0.0), np.maximum(vh, 0.0)
        return vh, vr

    def _params(self):
        return (
            f"params={self.params!r}, surface_distance={self.surface_distance}, "
            + super()._params()
        )


class FuzzyISOShield(ISOShield):
    """Fuzzy ISO (Campomaggiore et al. 2019, chapter Eq. 1.8): the ISO shield with its speed part
    scaled by alpha in (0, 1] from a Mamdani system of d_dot (m/s) and v_r . v_h (m^2/s^2).

    Args:
        fuzzy: the inference system; the default is the documented reconstruction
            :data:`~.fuzzy.DEFAULT_FUZZY_ISO` (the original's rules are unpublished).
        params, surface_distance, radii: as for :class:`ISOShield`.
    """

    name = "fuzzy_iso"

    def __init__(
        self, params: ISOParams | None = None, *, fuzzy: MamdaniSystem | None = None, **kw
    ):
        super().__init__(params, **kw)
        self.fuzzy = DEFAULT_FUZZY_ISO if fuzzy is None else fuzzy
        if not isinstance(self.fuzzy, MamdaniSystem) or len(self.fuzzy.inputs) != 2:
            raise ValueError(f"fuzzy must be a MamdaniSystem with 2 inputs, got {self.fuzzy!r}")
        lo, hi = self.fuzzy.universe
        if not (lo >= 0.0 and hi <= 1.0 and 0.0 < self.fuzzy.no_fire_value <= 1.0):
            raise ValueError(
                f"fuzzy's output universe must lie in [0, 1] and no_fire_value in (0, 1], got "
                f"universe={self.fuzzy.universe}, no_fire_value={self.fuzzy.no_fire_value}"
            )

    def _scale(self, dx, dy, dz, centre, v_r, v_h) -> float:
        vr0, vr1, vr2 = v_r
        vh0, vh1, vh2 = v_h
        d_dot = (
            (dx * (vr0 - vh0) + dy * (vr1 - vh1) + dz * (vr2 - vh2)) / centre
            if centre > 0.0
            else 0.0
        )
        v_dot = vr0 * vh0 + vr1 * vh1 + vr2 * vh2
        # finite inputs can still overflow d_dot or v_dot: then alpha, and so S, is NaN (a stop)
        if math.isfinite(d_dot + v_dot):  # NaN when one is inf: one test for both
            return self.fuzzy._evaluate_finite((d_dot, v_dot))
        return math.nan

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        """:meth:`ISOShield._pair` with :meth:`_scale` and :meth:`~.iso.ISOParams.speed_part`
        written out: their very operations, in their order, in one call (each call saved on
        this 100 Hz path is a tenth of a microsecond; a test holds the two to the bit)."""
        params = self.params
        vr0, vr1, vr2 = v_r
        vh0, vh1, vh2 = v_h
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        centre = math.sqrt(dx * dx + dy * dy + dz * dz)
        value, floor = (centre - radius_sum, 0.0) if self.surface_distance else (centre, radius_sum)
        if params.speed_mode == "directed" and centre > 0.0:
            # directed_speeds_pair's directed reading, on -(dx, dy, dz) (negation is exact)
            vr = -(vr0 * dx + vr1 * dy + vr2 * dz) / centre
            vh = (vh0 * dx + vh1 * dy + vh2 * dz) / centre
        else:
            vh, vr = directed_speeds_pair(p_r, v_r, p_h, v_h, params.speed_mode)
        d_dot = (
            (dx * (vr0 - vh0) + dy * (vr1 - vh1) + dz * (vr2 - vh2)) / centre
            if centre > 0.0
            else 0.0
        )
        v_dot = vr0 * vh0 + vr1 * vh1 + vr2 * vh2
        # finite inputs can still overflow d_dot or v_dot: then alpha, and so S, is NaN (a stop)
        alpha = (
            self.fuzzy._evaluate_finite((d_dot, v_dot))
            if math.isfinite(d_dot + v_dot)
            else math.nan
        )
        v_s = vr if params.stopping_speed_mps is None else params.stopping_speed_mps
        t_r, t_s = params.reaction_time_s, params.stopping_time_s
        s = alpha * (vh * (t_r + t_s) + vr * t_r + v_s * t_s) + (
            params.intrusion_m + params.robot_uncertainty_m + params.sensor_uncertainty_m
        )
        if not (math.isfinite(value) and math.isfinite(s)):
            return math.nan, math.nan  # overflow: a stop for invalid input, never the floor
        return value, (s if s > floor else floor)

    def _scale_batch(self, p, v, v_r, v_h):
        norm = np.sqrt(dot3(p, p))
        d_dot = np.where(norm > 0.0, dot3(p, v) / np.where(norm > 0.0, norm, 1.0), 0.0)
        return self.fuzzy.evaluate(d_dot, dot3(v_r, v_h))

    def _instant(self, p, v, v_r, v_h, radius):
        """Branch and bound over the pairs: S with alpha at either end of the system's
        :attr:`~.mamdani.MamdaniSystem.output_range` bounds each pair's margin from below (the
        rounding of every step is monotonic, so the bound holds for the computed numbers too);
        pairs are visited by increasing bound, alpha is evaluated (the single-pair engine) until
        the next bound exceeds the smallest margin found. In the whole-body cell, 1.1 evaluations
        per tick on average instead of a batch inference over all 60 pairs."""
        centre = np.sqrt(dot3(p, p))
        value, floor = (centre - radius, 0.0) if self.surface_distance else (centre, radius)
        vh, vr = self._speeds_batch(p, v_r, v_h, centre)
        part = self.params.speed_part(vh, vr)
        c = self.params.constant_m
        low, high = self.fuzzy.output_range
        # the larger of S at alpha = low and at alpha = high (max(a, b) + c rounds as the max
        # of the sums), never below contact
        threshold = np.maximum(np.maximum(high * part, low * part) + c, floor)
        bound = value - threshold
        if not math.isfinite(bound.sum()):  # an overflow somewhere: the batch path decides
            return self._batch(p, v, v_r, v_h, radius)
        bounds = bound.ravel()
        order = np.argsort(bounds, kind="stable").tolist()
        flat = threshold.ravel()  # a view: the visited pairs get their exact threshold
        args = (value.ravel(), part.ravel(), bounds, centre.ravel())
        if not self.tighten(order, *args, dot3(p, v).ravel(), dot3(v_r, v_h).ravel(), floor, flat):
            return self._batch(p, v, v_r, v_h, radius)  # invalid: the batch path names the pair
        return value, threshold

    def tighten(self, order, values, parts, bounds, centres, pv, vv, floor, threshold) -> bool:
        """The branch and bound of :meth:`decide_sets_one` (flat arrays over the pairs): visit
        the pairs in ``order`` (of increasing ``bounds``, the margins at the worse end of
        alpha), write each visited pair's exact S into ``threshold`` (which holds the bounds'
        S), and stop at the first bound above the smallest margin found. ``values``: the
        distances (m); ``parts``: S's speed parts (m); ``centres``: the centre distances (m);
        ``pv``, ``vv``: p . v and v_r . v_h; ``floor``: contact (0, or the radius sums).
        False when a visited pair's margin is not a number (then the batch path decides).
        The whole-body cell's compiled twin (:mod:`ttc_gym.sim.compiled_sets`) calls it too."""
        evaluate, best, c = self.fuzzy._evaluate_finite, math.inf, self.params.constant_m
        for k in order:
            if bounds.item(k) > best:
                break
            centre_k, v_dot = centres.item(k), vv.item(k)
            d_dot = pv.item(k) / centre_k if centre_k > 0.0 else 0.0
            alpha = evaluate((d_dot, v_dot)) if math.isfinite(d_dot + v_dot) else math.nan
            s, floor_k = alpha * parts.item(k) + c, _item(floor, k)
            s = s if s > floor_k else (floor_k if s <= floor_k else math.nan)
            threshold[k] = s
            margin = values.item(k) - s
            if margin < best:
                best = margin
            elif math.isnan(margin):
                return False
        return True

    def alpha(self, p_r, v_r, p_h, v_h) -> float:
        """The alpha this shield applies for one pair (for plots and logs)."""
        p_r, v_r, p_h, v_h = _as3("p_r", p_r), _as3("v_r", v_r), _as3("p_h", p_h), _as3("v_h", v_h)
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        return self._scale(dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz), v_r, v_h)


class NoShield(Shield):
    """No safety stop: the baseline that lets a study see contacts happen. It reports the sphere
    distance (m) as its value and never stops, not even on invalid sensor data."""

    name, unit, enforcing = "none", "m", False
    _invalid_value_is_nan = False

    def decide(self, p_r, v_r, p_h, v_h) -> ShieldDecision:
        p_r, v_r = _as3("p_r", p_r), _as3("v_r", v_r)
        p_h, v_h = _as3("p_h", p_h), _as3("v_h", v_h)
        _numbers12(p_r, v_r, p_h, v_h)  # names a vector of non-numbers; NaN is reported as is
        value, _ = self._pair(p_r, v_r, p_h, v_h, self._radius_sum)
        return ShieldDecision(False, value, -math.inf, math.inf, DISABLED)

    def decide_batch(self, p_r, v_r, p_h, v_h, r_r=None, r_h=None) -> BatchDecision:
        d = super().decide_batch(p_r, v_r, p_h, v_h, r_r, r_h)
        never = np.zeros_like(d.stop)
        inf = np.full_like(d.value, np.inf)
        return BatchDecision(never, d.value, -inf, inf, d.valid)  # -inf, as decide says

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        return math.sqrt(dx * dx + dy * dy + dz * dz) - radius_sum, -math.inf

    def _batch(self, p, v, v_r, v_h, radius):
        value = np.sqrt(dot3(p, p)) - radius
        return value, np.full_like(value, -np.inf)


STOP_SHIELDS: dict[str, type[Shield]] = {
    "ttc": TTCShield,
    "iso": ISOShield,
    "fuzzy_iso": FuzzyISOShield,
    "none": NoShield,
}
SHIELD_NAMES: tuple[str, ...] = tuple(STOP_SHIELDS)
