"""The shields' interface: a decision per control tick, for one pair, arrays of pairs, or
sphere sets (the rule and its fail-safe on bad data: :mod:`ttc_gym.safety.shields`)."""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.spheres import SphereSet

__all__ = ["BatchDecision", "Shield", "ShieldDecision", "verdict"]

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
        speed_scale: the fraction of the nominal speed the robot may move at, in [0, 1]: 1
            while a stop-only shield is clear, 0 when any shield stops, the criterion's scale
            for a speed-scaling shield (:mod:`~ttc_gym.safety.scaled`).
    """

    stop: bool
    value: float
    threshold: float
    margin: float
    reason: str
    robot_index: int = 0
    human_index: int = 0
    speed_scale: float = 1.0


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
    speed_scale: NDArray[np.float64] | None = None
    """The fraction of nominal speed per entry; None: 1 where clear, 0 where stopped."""

    @property
    def scale(self) -> NDArray[np.float64]:
        """:attr:`speed_scale` with the batch shape (0 wherever the robot stops)."""
        clear = np.where(self.stop, 0.0, 1.0)
        return clear if self.speed_scale is None else np.where(self.stop, 0.0, self.speed_scale)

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
            speed_scale=float(np.broadcast_to(self.scale, self.stop.shape)[index]),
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


def verdict(value: float, threshold: float, clear_scale: float, r: int, h: int) -> ShieldDecision:
    """The decision for one pair's value and threshold (the rule of the module docstring of
    :mod:`~ttc_gym.safety.shields`), the speed scale it has when clear, and the indices of
    the pair in its sets (0, 0 for a single pair). Built with ``tuple.__new__``: a NamedTuple's own
    constructor is Python code, a third of a single decision's cost."""
    margin = value - threshold
    if margin > 0.0:
        fields = (False, value, threshold, margin, CLEAR, r, h, clear_scale)
    elif margin <= 0.0:
        fields = (True, value, threshold, margin, THRESHOLD, r, h, 0.0)
    else:
        fields = (True, value, threshold, math.nan, INVALID, r, h, 0.0)
    return _new_tuple(ShieldDecision, fields)


_new_tuple = tuple.__new__


def _item(x, k: int) -> float:
    """Entry k (flat) of a criterion's grid, or the criterion's scalar (a fixed threshold)."""
    return x.item(k) if type(x) is np.ndarray and x.ndim else float(x)


class Shield(ABC):
    """The interface of all shields (see the module docstring)."""

    name: str = ""
    unit: str = ""  # the unit of value, threshold and margin: "s" or "m"
    enforcing: bool = True  # whether the shield ever stops the robot ("none" does not)
    # an invalid reading's value is NaN on both paths ("none" reports its distance as it is)
    _invalid_value_is_nan: bool = True
    scales: bool = False  # whether it scales the speed (and takes the nominal velocity)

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
        # lists of three (the cell's tick) pass as they are, as _as3 would pass them; NumPy
        # 3-vectors become lists here; anything else goes through _as3
        if not (type(p_r) is type(v_r) is type(p_h) is type(v_h) is list) or (
            len(p_r) != 3 or len(v_r) != 3 or len(p_h) != 3 or len(v_h) != 3
        ):
            nd = np.ndarray
            p_r = p_r.tolist() if type(p_r) is nd and p_r.shape == (3,) else _as3("p_r", p_r)
            v_r = v_r.tolist() if type(v_r) is nd and v_r.shape == (3,) else _as3("v_r", v_r)
            p_h = p_h.tolist() if type(p_h) is nd and p_h.shape == (3,) else _as3("p_h", p_h)
            v_h = v_h.tolist() if type(v_h) is nd and v_h.shape == (3,) else _as3("v_h", v_h)
        try:
            total = (p_r[0] - p_h[0]) + (p_r[1] - p_h[1]) + (p_r[2] - p_h[2]) + (
                v_r[0] - v_h[0]) + (v_r[1] - v_h[1]) + (v_r[2] - v_h[2])  # fmt: skip
        except TypeError:
            _numbers12(p_r, v_r, p_h, v_h)  # a ValueError naming the vector with a non-number
            raise
        if not math.isfinite(total) and not all(
            math.isfinite(a - b) for a, b in zip((*p_r, *v_r), (*p_h, *v_h), strict=True)
        ):
            # a reading that is not finite makes its difference not finite (inf - inf is NaN),
            # and finite readings whose relative position or velocity overflows are invalid
            # too, as in decide_batch (which works on the relative vectors), whatever the
            # criterion reads; the sum is the fast test, each difference is looked at only then
            return ShieldDecision(True, math.nan, math.nan, math.nan, INVALID, speed_scale=0.0)
        value, threshold = self._pair(p_r, v_r, p_h, v_h, self._radius_sum)
        return verdict(value, threshold, self._clear_scale(value), 0, 0)

    def _clear_scale(self, value: float) -> float:
        """The speed scale of a clear decision: 1 (a stop-only shield); a speed-scaling
        shield's value is its scale."""
        return 1.0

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
        shape = _checks.with_radii(shape, radius)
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
        if not valid.all():
            # a reading that is not finite, or whose difference overflows, has no threshold
            # and no value, as on the single-pair path (TTC's threshold would otherwise be its
            # constant tt_stop, and a distance of coincident centres a number)
            threshold = np.where(valid, threshold, np.nan)
            if self._invalid_value_is_nan:
                value = np.where(valid, value, np.nan)
        with np.errstate(invalid="ignore"):  # inf - inf is NaN, which is flagged just below
            margin = value - threshold
        valid = valid & ~np.isnan(margin)  # the criterion could not be computed: stop
        stop = ~(margin > 0.0) | ~valid
        margin = np.where(valid, margin, np.nan)
        scale = self._clear_scale_batch(value)
        scale = None if scale is None else np.where(stop, 0.0, scale)
        return BatchDecision(stop, value, threshold, margin, valid, speed_scale=scale)

    def _clear_scale_batch(self, value) -> NDArray[np.float64] | None:
        """:meth:`_clear_scale` for a batch; None for 1 wherever clear."""
        return None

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
        stop = grid.stop.reshape(*grid.stop.shape[:-2], -1).any(axis=-1)
        # the most restrictive pair's scale (the smallest margin is the smallest scale)
        scale = None if grid.speed_scale is None else np.where(stop, 0.0, pick(grid.scale))
        return BatchDecision(
            stop=stop,
            value=pick(grid.value),
            threshold=pick(grid.threshold),
            margin=pick(grid.margin),
            valid=grid.valid.reshape(*grid.valid.shape[:-2], -1).all(axis=-1),
            robot_index=r,
            human_index=h,
            speed_scale=scale,
        )

    def decide_sets_one(self, robot: SphereSet, human: SphereSet) -> ShieldDecision:
        """:meth:`decide_sets` for sets at one instant (centres of shape (n, 3)), as a
        :class:`ShieldDecision`: the control loop's call, several times faster on small sets
        (the whole-body cell's 12 x 5 pairs). The same decision as ``decide_sets(robot,
        human).at()``, bit for bit, but for Fuzzy ISO, whose alpha comes from the single-pair
        engine (:meth:`~.mamdani.MamdaniSystem.evaluate_one`, as :meth:`decide` uses) on the
        pairs that can decide. Data that is not finite (or that overflows) takes the general
        path; sets with a batch axis are refused with a ``ValueError`` (``decide_sets`` takes
        those)."""
        p_r, v_r, p_h, v_h = robot.positions, robot.velocities, human.positions, human.velocities
        n_h = len(p_h)
        if p_r.ndim != 2 or p_h.ndim != 2:
            raise ValueError(
                "decide_sets_one takes sets at one instant (centres of shape (n, 3)), got "
                f"{p_r.shape} and {p_h.shape}; decide_sets takes batches"
            )
        if v_r.shape != p_r.shape or v_h.shape != p_h.shape:  # velocities that broadcast
            return self.decide_sets(robot, human).at()
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            p = p_r[:, None, :] - p_h[None, :, :]
            v = v_r[:, None, :] - v_h[None, :, :]
            # finite sums only if every reading and difference is (a non-finite velocity makes
            # v non-finite): else, or on an overflow, the general path looks closer
            if not math.isfinite(p.sum() + v.sum()):
                return self.decide_sets(robot, human).at()
            radius = robot.radii[:, None] + human.radii[None, :]
            value, threshold = self._instant(p, v, v_r[:, None, :], v_h[None, :, :], radius)
            margin = np.subtract(value, threshold)
        k = int(margin.argmin())  # the first NaN if there is one: invalid, as decide_sets says
        value, threshold = _item(value, k), _item(threshold, k)
        scale = 1.0
        if self.scales:  # the batch rule's scale, for the very same number
            scale = float(self._clear_scale_batch(np.array([value]))[0])
        r, h = divmod(k, n_h)
        return verdict(value, threshold, scale, r, h)

    def _instant(self, p, v, v_r, v_h, radius):
        """(value, threshold) on a grid of pairs at one instant, for :meth:`decide_sets_one`:
        exact for the pair with the smallest margin and for every pair that ties it; the others'
        margins may be bounds below their own but above that smallest one. Finite input only;
        ``v_r`` (n, 1, 3) and ``v_h`` (1, m, 3) broadcast with p and v (n, m, 3).
        Default: :meth:`_batch`, exact everywhere."""
        return self._batch(p, v, v_r, v_h, radius)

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
