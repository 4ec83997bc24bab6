"""The three stop criteria behind one interface, built by name with :func:`make_shield`.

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
import numbers
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.fuzzy import DEFAULT_FUZZY_ISO, MamdaniSystem
from ttc_gym.safety.iso import ISOParams, directed_speeds_pair
from ttc_gym.safety.spheres import SphereSet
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
    "make_shield",
]

CLEAR, THRESHOLD, INVALID, DISABLED = "clear", "threshold", "invalid_input", "disabled"


class ShieldDecision(NamedTuple):
    """A shield's verdict for one control tick.

    Attributes:
        stop: True when the robot must stop.
        value: the criterion: TTC in s (``ttc``), or the sphere distance in m (``iso``,
            ``fuzzy_iso``, and ``none``, which reports it without acting on it).
        threshold: what ``value`` is held against: tt_stop in s, or the protective distance in m.
        margin: ``value - threshold`` in the criterion's unit; <= 0 (or NaN) stops.
        reason: ``"clear"``, ``"threshold"`` (the criterion fired), ``"invalid_input"``
            (non-finite sensor data: fail-safe stop) or ``"disabled"`` (shield ``"none"``).
        robot_index: the robot sphere of the deciding pair (0 for a single pair).
        human_index: the human sphere of the deciding pair.
    """

    stop: bool
    value: float
    threshold: float
    margin: float
    reason: str
    robot_index: int = 0
    human_index: int = 0


class BatchDecision(NamedTuple):
    """:class:`ShieldDecision` for a batch: arrays with the batch shape; ``valid`` is False where
    the sensor data was not finite (those entries stop)."""

    stop: NDArray[np.bool_]
    value: NDArray[np.float64]
    threshold: NDArray[np.float64]
    margin: NDArray[np.float64]
    valid: NDArray[np.bool_]
    robot_index: NDArray[np.intp] | int = 0
    human_index: NDArray[np.intp] | int = 0

    def at(self, index=()) -> ShieldDecision:
        """One entry as a :class:`ShieldDecision`."""
        stop, valid = bool(self.stop[index]), bool(self.valid[index])
        return ShieldDecision(
            stop=stop,
            value=float(self.value[index]),
            threshold=float(self.threshold[index]),
            margin=float(self.margin[index]),
            reason=INVALID if not valid else (THRESHOLD if stop else CLEAR),
            robot_index=int(np.broadcast_to(self.robot_index, self.stop.shape)[index]),
            human_index=int(np.broadcast_to(self.human_index, self.stop.shape)[index]),
        )


def _as3(name: str, x) -> list[float] | tuple[float, ...]:
    """A 3-vector as a Python sequence (plain floats are several times faster than numpy's
    scalars in the single-pair path). Its elements are checked by :func:`_finite12`."""
    if type(x) is np.ndarray:
        if x.shape != (3,):
            raise ValueError(f"{name} must have shape (3,) for a single pair, got {x.shape}")
        return x.tolist()
    try:
        n = len(x)
    except TypeError:
        n = None
    if n != 3 or isinstance(x, (str, bytes)):
        raise ValueError(f"{name} must be 3 numbers (x, y, z), got {_checks._short(x)}")
    return x


def _numbers12(p_r, v_r, p_h, v_h) -> bool:
    """:func:`_finite12`, or a ValueError naming the first vector that holds something other
    than numbers (a string, None)."""
    try:
        return _finite12(p_r, v_r, p_h, v_h)
    except TypeError:
        for name, vec in (("p_r", p_r), ("v_r", v_r), ("p_h", p_h), ("v_h", v_h)):
            if not all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in vec):
                raise ValueError(
                    f"{name} must be 3 numbers (x, y, z), got {_checks._short(vec)}"
                ) from None
        raise


def _finite12(p_r, v_r, p_h, v_h) -> bool:
    # One sum: any NaN or inf among the twelve numbers makes it non-finite. A sum of huge finite
    # numbers can overflow too, so a non-finite sum is checked number by number before it counts.
    total = (
        p_r[0]
        + p_r[1]
        + p_r[2]
        + v_r[0]
        + v_r[1]
        + v_r[2]
        + p_h[0]
        + p_h[1]
        + p_h[2]
        + v_h[0]
        + v_h[1]
        + v_h[2]
    )
    if math.isfinite(total):
        return True
    return all(math.isfinite(x) for vec in (p_r, v_r, p_h, v_h) for x in vec)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


class Shield(ABC):
    """The interface of all shields (see the module docstring)."""

    name: str = ""
    unit: str = ""  # the unit of value, threshold and margin: "s" or "m"

    def __init__(self, robot_radius_m: float = 0.05, human_radius_m: float = 0.05) -> None:
        self.robot_radius_m = _checks.positive("robot_radius_m", robot_radius_m)
        """Radius of the robot sphere (the end effector) for single pairs, m."""
        self.human_radius_m = _checks.positive("human_radius_m", human_radius_m)
        """Radius of the human sphere (the hand) for single pairs, m."""
        self._radius_sum = self.robot_radius_m + self.human_radius_m

    # -- one pair, plain Python ------------------------------------------------------------
    def decide(
        self, p_r: ArrayLike, v_r: ArrayLike, p_h: ArrayLike, v_h: ArrayLike
    ) -> ShieldDecision:
        """Decide one tick for the robot sphere (centre p_r in m, velocity v_r in m/s) and the
        human sphere (p_h, v_h), with this shield's radii."""
        p_r, v_r = _as3("p_r", p_r), _as3("v_r", v_r)
        p_h, v_h = _as3("p_h", p_h), _as3("v_h", v_h)
        if not _numbers12(p_r, v_r, p_h, v_h):
            return ShieldDecision(True, math.nan, math.nan, math.nan, INVALID)
        value, threshold = self._pair(p_r, v_r, p_h, v_h, self._radius_sum)
        margin = value - threshold
        if margin > 0.0:
            return ShieldDecision(False, value, threshold, margin, CLEAR)
        if margin <= 0.0:
            return ShieldDecision(True, value, threshold, margin, THRESHOLD)
        return ShieldDecision(True, value, threshold, math.nan, INVALID)

    # -- arrays of pairs ---------------------------------------------------------------------
    def decide_batch(
        self,
        p_r: ArrayLike,
        v_r: ArrayLike,
        p_h: ArrayLike,
        v_h: ArrayLike,
        r_r: ArrayLike | None = None,
        r_h: ArrayLike | None = None,
    ) -> BatchDecision:
        """Decide for a batch of pairs: vectors of shape (..., 3) broadcasting together; radii in
        m default to this shield's and may be arrays broadcasting with the batch."""
        p_r, v_r = _checks.vec3("p_r", p_r), _checks.vec3("v_r", v_r)
        p_h, v_h = _checks.vec3("p_h", p_h), _checks.vec3("v_h", v_h)
        shape = _checks.broadcast_batch(p_r=p_r, v_r=v_r, p_h=p_h, v_h=v_h)
        r_r = self.robot_radius_m if r_r is None else _checks.positive_array("r_r", r_r)
        r_h = self.human_radius_m if r_h is None else _checks.positive_array("r_h", r_h)
        radius = np.asarray(r_r + r_h, dtype=np.float64)
        try:
            shape = np.broadcast_shapes(shape, radius.shape)
        except ValueError:
            raise ValueError(
                f"radii of shape {radius.shape} do not broadcast with the batch shape {shape}"
            ) from None
        full = (*shape, 3)  # every operand at the full batch shape (views, no copies)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            p = np.broadcast_to(p_r - p_h, full)  # an overflow here is caught as invalid below
            v = np.broadcast_to(v_r - v_h, full)
            v_r, v_h = np.broadcast_to(v_r, full), np.broadcast_to(v_h, full)
            radius = np.broadcast_to(radius, shape)
            valid = np.isfinite(p.sum(-1) + v.sum(-1) + v_r.sum(-1) + v_h.sum(-1))
            if not valid.all():  # a sum of huge finite numbers overflows too: look closer
                valid = np.isfinite(np.concatenate([p, v, v_r, v_h], axis=-1)).all(axis=-1)
            value, threshold = self._batch(p, v, v_r, v_h, radius)
        value = np.broadcast_to(value, shape)
        threshold = np.broadcast_to(threshold, shape)
        with np.errstate(invalid="ignore"):  # inf - inf is NaN, which is flagged just below
            margin = value - threshold
        valid = valid & ~np.isnan(margin)  # the criterion could not be computed: stop
        stop = ~(margin > 0.0) | ~valid
        margin = np.where(valid, margin, np.nan)
        return BatchDecision(stop, value, threshold, margin, valid)

    # -- sphere sets -------------------------------------------------------------------------
    def decide_sets(self, robot: SphereSet, human: SphereSet) -> BatchDecision:
        """Decide over all robot-human sphere pairs; reports the pair with the smallest margin
        (an invalid pair first). Batch shape: the sets' leading axes (0-d arrays for a single
        instant; ``.at()`` turns that into a :class:`ShieldDecision`)."""
        p_r, v_r, r_r, p_h, v_h, r_h = robot.pairs_with(human)
        grid = self.decide_batch(p_r, v_r, p_h, v_h, r_r, r_h)
        key = np.where(grid.valid, grid.margin, -np.inf)
        flat = key.reshape(*key.shape[:-2], -1)
        k = np.argmin(flat, axis=-1)[..., None]

        def pick(a):
            return np.take_along_axis(a.reshape(*a.shape[:-2], -1), k, axis=-1)[..., 0]

        r, h = np.divmod(k[..., 0], len(human))
        return BatchDecision(
            stop=grid.stop.reshape(*grid.stop.shape[:-2], -1).any(axis=-1),
            value=pick(grid.value),
            threshold=pick(grid.threshold),
            margin=pick(grid.margin),
            valid=grid.valid.reshape(*grid.valid.shape[:-2], -1).all(axis=-1),
            robot_index=r,
            human_index=h,
        )

    # -- what each criterion computes --------------------------------------------------------
    @abstractmethod
    def _pair(self, p_r, v_r, p_h, v_h, radius_sum: float) -> tuple[float, float]:
        """(value, threshold) for one pair of finite Python 3-sequences."""

    @abstractmethod
    def _batch(self, p, v, v_r, v_h, radius) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(value, threshold) arrays from p = p_r - p_h, v = v_r - v_h (..., 3) and radius sums."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._params()})"

    def _params(self) -> str:
        return f"robot_radius_m={self.robot_radius_m}, human_radius_m={self.human_radius_m}"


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
        centre = np.sqrt(_dot(p, p))
        value, floor = (centre - radius, 0.0) if self.surface_distance else (centre, radius)
        mode = self.params.speed_mode
        if mode == "magnitude":
            vh, vr = np.sqrt(_dot(v_h, v_h)), np.sqrt(_dot(v_r, v_r))
        else:
            inv = np.where(centre == 0.0, 0.0, 1.0 / centre)  # u = -p / |p| points robot -> human
            vr, vh = -_dot(v_r, p) * inv, _dot(v_h, p) * inv
            if mode == "directed_clamped":
                vr, vh = np.maximum(vr, 0.0), np.maximum(vh, 0.0)
        s = (
            self._scale_batch(p, v, v_r, v_h) * self.params.speed_part(vh, vr)
            + self.params.constant_m
        )
        bad = ~(np.isfinite(value) & np.isfinite(s))  # overflow: invalid, never the floor
        return np.where(bad, np.nan, value), np.where(bad, np.nan, np.maximum(s, floor))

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
        return self.fuzzy.evaluate_one(d_dot, v_dot)

    def _scale_batch(self, p, v, v_r, v_h):
        norm = np.sqrt(_dot(p, p))
        d_dot = np.where(norm > 0.0, _dot(p, v) / np.where(norm > 0.0, norm, 1.0), 0.0)
        return self.fuzzy.evaluate(d_dot, _dot(v_r, v_h))

    def alpha(self, p_r, v_r, p_h, v_h) -> float:
        """The alpha this shield applies for one pair (for plots and logs)."""
        p_r, v_r, p_h, v_h = _as3("p_r", p_r), _as3("v_r", v_r), _as3("p_h", p_h), _as3("v_h", v_h)
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        return self._scale(dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz), v_r, v_h)


class NoShield(Shield):
    """No safety stop: the baseline that lets a study see contacts happen. It reports the sphere
    distance (m) as its value and never stops, not even on invalid sensor data."""

    name, unit = "none", "m"

    def decide(self, p_r, v_r, p_h, v_h) -> ShieldDecision:
        p_r, v_r = _as3("p_r", p_r), _as3("v_r", v_r)
        p_h, v_h = _as3("p_h", p_h), _as3("v_h", v_h)
        _numbers12(p_r, v_r, p_h, v_h)  # names a vector of non-numbers; NaN is reported as is
        value, _ = self._pair(p_r, v_r, p_h, v_h, self._radius_sum)
        return ShieldDecision(False, value, -math.inf, math.inf, DISABLED)

    def decide_batch(self, p_r, v_r, p_h, v_h, r_r=None, r_h=None) -> BatchDecision:
        d = super().decide_batch(p_r, v_r, p_h, v_h, r_r, r_h)
        never = np.zeros_like(d.stop)
        return BatchDecision(never, d.value, d.threshold, np.full_like(d.value, np.inf), d.valid)

    def _pair(self, p_r, v_r, p_h, v_h, radius_sum):
        dx, dy, dz = p_r[0] - p_h[0], p_r[1] - p_h[1], p_r[2] - p_h[2]
        return math.sqrt(dx * dx + dy * dy + dz * dz) - radius_sum, -math.inf

    def _batch(self, p, v, v_r, v_h, radius):
        value = np.sqrt(_dot(p, p)) - radius
        return value, np.full_like(value, -np.inf)


_REGISTRY: dict[str, type[Shield]] = {
    "ttc": TTCShield,
    "iso": ISOShield,
    "fuzzy_iso": FuzzyISOShield,
    "none": NoShield,
}
SHIELD_NAMES: tuple[str, ...] = tuple(_REGISTRY)


def make_shield(name: str, **params) -> Shield:
    """Build a shield by name: ``"ttc"``, ``"iso"``, ``"fuzzy_iso"`` or ``"none"``.

    Keyword arguments go to the shield's constructor (for instance ``ttstop_s=0.5`` for TTC,
    ``reaction_time_s=0.3, speed_mode="directed_clamped"`` for ISO).

    Raises:
        ValueError: an unknown name (the message lists the valid ones) or an invalid parameter.
    """
    try:
        cls = _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"shield must be one of {', '.join(map(repr, SHIELD_NAMES))}, got {name!r}"
        ) from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise ValueError(f"invalid parameter for shield {name!r}: {exc}") from None
