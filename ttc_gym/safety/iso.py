"""ISO/TS 15066 speed and separation monitoring: the protective separation distance.

The linear form (chapter Eq. 1.6)::

    S = v_h (T_r + T_s) + v_r T_r + v_s T_s + C + Z_r + Z_s

and the chapter's simplification (Eq. 1.7, with v_s = v_r and no uncertainty terms)::

    S = (v_h + v_r) T_b,   T_b = T_r + T_s

Fuzzy ISO (Eq. 1.8) multiplies the speed part by alpha in (0, 1], see :mod:`.fuzzy`.

Speeds are *directed*: the rate at which each agent travels toward the other. The standard does
not say how to measure them and the chapter does not say which reading it used, so the reading is
an explicit option (:data:`SPEED_MODES`), with u = (p_h - p_r) / |p_h - p_r|:

* ``"directed"``: v_r,dir = v_r . u and v_h,dir = -v_h . u, signed (negative = moving away);
* ``"directed_clamped"``: the same, clamped at zero (moving away counts as standing still);
* ``"magnitude"``: |v_r| and |v_h|, direction ignored (the most conservative).

Distances are between sphere *surfaces* (centre distance minus both radii) unless a caller asks
for centre distances, and a protective distance below zero is never used: touching spheres stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety._vec import dot3

__all__ = [
    "SPEED_MODES",
    "ISOParams",
    "directed_speeds",
    "protective_distance",
    "separation_distance",
    "simplified_protective_distance",
]

SPEED_MODES: tuple[str, ...] = ("directed", "directed_clamped", "magnitude")


@dataclass(frozen=True)
class ISOParams:
    """The terms of Eq. 1.6 that are constants of a cell. Defaults are the chapter's setting.

    The chapter fixes only T_b = T_r + T_s = 0.5 s and v_s = v_r; with v_s = v_r the split of T_b
    between T_r and T_s does not change S, so the defaults put it all in ``reaction_time_s``.
    """

    reaction_time_s: float = 0.5
    """T_r: time from the operator's presence to the robot starting to stop, s, >= 0."""
    stopping_time_s: float = 0.0
    """T_s: time to bring the robot to a controlled stop, s, >= 0."""
    stopping_speed_mps: float | None = None
    """v_s: the robot's directed speed while stopping, m/s, >= 0; None means v_s = v_r (chapter)."""
    intrusion_m: float = 0.0
    """C: intrusion distance (the reach of a body part past the sensing field), m, >= 0."""
    robot_uncertainty_m: float = 0.0
    """Z_r: robot position uncertainty, m, >= 0."""
    sensor_uncertainty_m: float = 0.0
    """Z_s: operator (sensor) position uncertainty, m, >= 0."""
    speed_mode: str = "directed"
    """How v_h and v_r are read from the velocities: one of :data:`SPEED_MODES`."""

    def __post_init__(self) -> None:
        _checks.non_negative("reaction_time_s", self.reaction_time_s)
        _checks.non_negative("stopping_time_s", self.stopping_time_s)
        if self.stopping_speed_mps is not None:
            _checks.non_negative("stopping_speed_mps", self.stopping_speed_mps)
        _checks.non_negative("intrusion_m", self.intrusion_m)
        _checks.non_negative("robot_uncertainty_m", self.robot_uncertainty_m)
        _checks.non_negative("sensor_uncertainty_m", self.sensor_uncertainty_m)
        _checks.choice("speed_mode", self.speed_mode, SPEED_MODES)

    @property
    def brake_time_s(self) -> float:
        """T_b = T_r + T_s, s."""
        return self.reaction_time_s + self.stopping_time_s

    @property
    def constant_m(self) -> float:
        """C + Z_r + Z_s, m: the part of S that does not scale with speed."""
        return self.intrusion_m + self.robot_uncertainty_m + self.sensor_uncertainty_m

    def speed_part(self, v_h, v_r):  # floats or arrays alike: plain arithmetic only
        """v_h (T_r + T_s) + v_r T_r + v_s T_s, m, for directed speeds v_h, v_r in m/s."""
        v_s = v_r if self.stopping_speed_mps is None else self.stopping_speed_mps
        return (
            v_h * (self.reaction_time_s + self.stopping_time_s)
            + v_r * self.reaction_time_s
            + v_s * self.stopping_time_s
        )


def directed_speeds(
    p_r: ArrayLike,
    v_r: ArrayLike,
    p_h: ArrayLike,
    v_h: ArrayLike,
    mode: str = "directed",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The operator's and the robot's speeds toward each other, m/s (positive = approaching).

    Args:
        p_r, v_r, p_h, v_h: centres (m) and velocities (m/s), shape (..., 3), broadcasting.
        mode: one of :data:`SPEED_MODES` (module docstring).

    Returns:
        ``(v_h_dir, v_r_dir)``, each with the broadcast batch shape. Where the centres coincide
        the direction is undefined and both directed speeds are 0 (the spheres overlap, and the
        distance test stops the robot anyway).
    """
    _checks.choice("mode", mode, SPEED_MODES)
    p_r, v_r = _checks.vec3("p_r", p_r), _checks.vec3("v_r", v_r)
    p_h, v_h = _checks.vec3("p_h", p_h), _checks.vec3("v_h", v_h)
    _checks.broadcast_batch(p_r=p_r, v_r=v_r, p_h=p_h, v_h=v_h)
    # the products added and divided as directed_speeds_pair does: the same numbers (inf * 0
    # and overflows give NaN or inf, as there)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if mode == "magnitude":
            vh = np.sqrt(dot3(v_h, v_h))
            vr = np.sqrt(dot3(v_r, v_r))
            return np.broadcast_arrays(vh, vr)
        d = p_h - p_r
        norm = np.sqrt(dot3(d, d))
        zero = norm == 0.0  # NaN stays NaN
        vr = np.where(zero, 0.0, dot3(v_r, d) / norm)
        vh = np.where(zero, 0.0, -dot3(v_h, d) / norm)
    if mode == "directed_clamped":
        vr, vh = np.maximum(vr, 0.0), np.maximum(vh, 0.0)
    return vh, vr


def directed_speeds_pair(p_r, v_r, p_h, v_h, mode: str) -> tuple[float, float]:
    """:func:`directed_speeds` for one pair in plain Python (the control loop's hot path)."""
    if mode == "magnitude":
        return (
            math.sqrt(v_h[0] * v_h[0] + v_h[1] * v_h[1] + v_h[2] * v_h[2]),
            math.sqrt(v_r[0] * v_r[0] + v_r[1] * v_r[1] + v_r[2] * v_r[2]),
        )
    dx, dy, dz = p_h[0] - p_r[0], p_h[1] - p_r[1], p_h[2] - p_r[2]
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not norm > 0.0:
        return (0.0, 0.0) if norm == 0.0 else (math.nan, math.nan)
    vr = (v_r[0] * dx + v_r[1] * dy + v_r[2] * dz) / norm
    vh = -(v_h[0] * dx + v_h[1] * dy + v_h[2] * dz) / norm
    if mode == "directed_clamped":
        # written so that NaN stays NaN (max(nan, 0.0) would give nan or 0.0 by argument order)
        vr = 0.0 if vr < 0.0 else vr
        vh = 0.0 if vh < 0.0 else vh
    return vh, vr


def protective_distance(
    v_h: ArrayLike,
    v_r: ArrayLike,
    *,
    reaction_time_s: float,
    stopping_time_s: float,
    stopping_speed_mps: ArrayLike | None = None,
    intrusion_m: float = 0.0,
    robot_uncertainty_m: float = 0.0,
    sensor_uncertainty_m: float = 0.0,
) -> NDArray[np.float64] | float:
    """ISO/TS 15066 protective separation distance S, m, linear form (chapter Eq. 1.6).

    Args:
        v_h: operator's directed speed toward the robot, m/s (see :func:`directed_speeds`).
        v_r: robot's directed speed toward the operator, m/s.
        reaction_time_s: T_r, s, >= 0.
        stopping_time_s: T_s, s, >= 0.
        stopping_speed_mps: v_s, m/s; None means v_s = v_r (the chapter's assumption). For a
            constant deceleration from v_r, the mean stopping speed v_r / 2 makes v_s T_s the
            braking distance.
        intrusion_m: C, m, >= 0.
        robot_uncertainty_m: Z_r, m, >= 0.
        sensor_uncertainty_m: Z_s, m, >= 0.

    Returns:
        S with the broadcast shape of the speeds (a float for scalars). Not clamped: directed
        speeds of agents moving apart make it negative, which the shields read as "no stop
        unless touching".
    """
    params = ISOParams(
        reaction_time_s=reaction_time_s,
        stopping_time_s=stopping_time_s,
        intrusion_m=intrusion_m,
        robot_uncertainty_m=robot_uncertainty_m,
        sensor_uncertainty_m=sensor_uncertainty_m,
    )
    v_h, v_r = np.asarray(v_h, dtype=np.float64), np.asarray(v_r, dtype=np.float64)
    v_s = (
        v_r
        if stopping_speed_mps is None
        else _checks.non_negative_array("stopping_speed_mps", stopping_speed_mps)
    )
    s = (
        v_h * params.brake_time_s
        + v_r * params.reaction_time_s
        + v_s * params.stopping_time_s
        + params.constant_m
    )
    return s if np.ndim(s) else float(s)


def simplified_protective_distance(
    v_h: ArrayLike, v_r: ArrayLike, brake_time_s: float, alpha: ArrayLike = 1.0
) -> NDArray[np.float64] | float:
    """The chapter's S = alpha (v_h + v_r) T_b, m (Eq. 1.7; Eq. 1.8 with the Fuzzy ISO alpha).

    Args:
        v_h, v_r: directed speeds, m/s.
        brake_time_s: T_b = T_r + T_s, s, >= 0.
        alpha: the Fuzzy ISO scaling in (0, 1]; 1 gives plain Eq. 1.7.
    """
    _checks.non_negative("brake_time_s", brake_time_s)
    alpha = np.asarray(alpha, dtype=np.float64)
    if not np.all((alpha > 0.0) & (alpha <= 1.0)):
        raise ValueError(f"alpha must lie in (0, 1], got {_checks._short(alpha)}")
    s = alpha * (np.asarray(v_h, dtype=np.float64) + np.asarray(v_r, dtype=np.float64))
    s = s * brake_time_s
    return s if np.ndim(s) else float(s)


def separation_distance(
    p_r: ArrayLike,
    p_h: ArrayLike,
    r_r: ArrayLike,
    r_h: ArrayLike,
    *,
    surface: bool = True,
) -> NDArray[np.float64] | float:
    """Distance between two spheres, m: between surfaces (negative when they overlap), or
    between centres with ``surface=False``. Shapes as in :func:`~.ttc.time_to_contact`."""
    p_r, p_h = _checks.vec3("p_r", p_r), _checks.vec3("p_h", p_h)
    _checks.broadcast_batch(p_r=p_r, p_h=p_h)
    radius = _checks.positive_array("r_r", r_r) + _checks.positive_array("r_h", r_h)
    d = p_r - p_h
    centre = np.sqrt(np.einsum("...i,...i->...", d, d))
    out = centre - radius if surface else centre + 0.0 * radius
    return out if np.ndim(out) else float(out)
