"""Fuzzy ISO (Campomaggiore et al., ICINCO 2019): a Mamdani system that scales the ISO distance.

The chapter uses S = alpha (v_h + v_r) T_b (Eq. 1.8) with alpha in (0, 1) from a fuzzy inference
system whose inputs are the time derivative of the human-robot distance, d_dot (m/s, negative
when closing), and the scalar product of the two velocities, v_r . v_h (m^2/s^2, negative when
they move in opposite directions). The original's membership functions, rule table and
defuzzification are not published. :data:`DEFAULT_FUZZY_ISO` is therefore a *documented
reconstruction* that follows the known intent (alpha near 1 when the agents close in, smaller
when they move apart or travel the same way) and is data: build a :class:`MamdaniSystem` of your
own to replace it.

The engine: trapezoidal memberships; AND = min; rules of one consequent combined by max; each
consequent set clipped at its strength (Mamdani implication), aggregated by max, and defuzzified
by the centroid of the aggregate's linear interpolant on a sampled output universe (the same
integral as scikit-fuzzy's ``defuzz(..., "centroid")``). If no rule fires, alpha = 1: no
relaxation of ISO, the safe side.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import _checks
from ttc_gym.safety.mamdani import FuzzyRule, FuzzyVariable, MamdaniSystem, Trapezoid

__all__ = [
    "DEFAULT_FUZZY_ISO",
    "FuzzyRule",
    "FuzzyVariable",
    "MamdaniSystem",
    "Trapezoid",
    "fuzzy_alpha",
    "fuzzy_iso_system",
]


def _tri(a: float, b: float, c: float) -> Trapezoid:
    return Trapezoid(a, b, b, c)


_INF = math.inf


def fuzzy_iso_system(
    d_dot_scale_mps: float = 0.2,
    v_dot_scale_m2ps2: float = 0.05,
    alpha_low: float = 0.2,
    alpha_medium: float = 0.6,
    alpha_high: float = 0.9,
    spread: float = 0.2,
    alpha_head_on: float | None = None,
    resolution: int = 201,
) -> MamdaniSystem:
    """The Fuzzy ISO reconstruction, built from a few named knobs.

    Inputs: d_dot has terms closing / steady / separating, with the steady triangle spanning
    +-``d_dot_scale_mps``; v_dot = v_r . v_h has opposite / crossing / same, the crossing
    triangle spanning +-``v_dot_scale_m2ps2``. The output alpha has three triangles of
    half-width ``spread`` peaking at ``alpha_low`` < ``alpha_medium`` < ``alpha_high``; a rule
    firing alone gives about its peak. Rules (the known intent of Campomaggiore et al.):

    ============  ========  ========  ======
    d_dot / v.v   opposite  crossing  same
    ============  ========  ========  ======
    closing       head_on   high      medium
    steady        medium    medium    low
    separating    low       low       low
    ============  ========  ========  ======

    ``head_on`` is a fourth output set peaking at ``alpha_head_on`` (None: the same level as
    ``high``, so that the table has three levels).
    """
    for name, value in (
        ("d_dot_scale_mps", d_dot_scale_mps),
        ("v_dot_scale_m2ps2", v_dot_scale_m2ps2),
        ("spread", spread),
    ):
        _checks.positive(name, value)
    if not (0.0 < alpha_low < alpha_medium < alpha_high <= 1.0):
        raise ValueError(
            "need 0 < alpha_low < alpha_medium < alpha_high <= 1, got "
            f"{alpha_low!r}, {alpha_medium!r}, {alpha_high!r}"
        )
    head_on = alpha_high if alpha_head_on is None else alpha_head_on
    if not (0.0 < head_on <= 1.0):
        raise ValueError(f"alpha_head_on must lie in (0, 1], got {alpha_head_on!r}")
    d, v = d_dot_scale_mps, v_dot_scale_m2ps2
    return MamdaniSystem(
        inputs=(
            FuzzyVariable(
                "d_dot",  # m/s, time derivative of the human-robot distance; < 0 closing
                {
                    "closing": Trapezoid(-_INF, -_INF, -d, 0.0),
                    "steady": _tri(-d, 0.0, d),
                    "separating": Trapezoid(0.0, d, _INF, _INF),
                },
            ),
            FuzzyVariable(
                "v_dot",  # m^2/s^2, v_r . v_h; < 0 opposite directions, > 0 the same direction
                {
                    "opposite": Trapezoid(-_INF, -_INF, -v, 0.0),
                    "crossing": _tri(-v, 0.0, v),
                    "same": Trapezoid(0.0, v, _INF, _INF),
                },
            ),
        ),
        output=FuzzyVariable(
            "alpha",
            {
                "low": _tri(alpha_low - spread, alpha_low, alpha_low + spread),
                "medium": _tri(alpha_medium - spread, alpha_medium, alpha_medium + spread),
                "high": _tri(alpha_high - spread, alpha_high, alpha_high + spread),
                "head_on": _tri(head_on - spread, head_on, head_on + spread),
            },
        ),
        rules=(
            FuzzyRule(("closing", "opposite"), "head_on"),  # the case ISO is written for
            FuzzyRule(("closing", "crossing"), "high"),
            FuzzyRule(("closing", "same"), "medium"),  # one follows the other: relax
            FuzzyRule(("steady", "opposite"), "medium"),
            FuzzyRule(("steady", "crossing"), "medium"),
            FuzzyRule(("steady", "same"), "low"),
            FuzzyRule(("separating", None), "low"),  # moving apart: relax most
        ),
        universe=(0.0, 1.0),
        resolution=resolution,
    )


DEFAULT_FUZZY_ISO = fuzzy_iso_system(
    # fitted to the chapter's Evaluation I by `python -m ttc_gym.benchmarks.calibrate_fuzzy
    # --runs 300 --maxfev 500 --start 0.0103 0.1174 0.2554 0.8962 0.99 0.0495 0.9` (README).
    # The fit makes a head-on approach relax ISO a little more than crossing paths: the
    # chapter's case A figures (Fuzzy ISO stopping slightly closer than TTC) need it.
    d_dot_scale_mps=0.0106,
    v_dot_scale_m2ps2=0.1251,
    alpha_low=0.2602,
    alpha_medium=0.8958,
    alpha_high=0.9936,
    spread=0.0459,
    alpha_head_on=0.9046,
)
"""The reconstruction shipped as the default; see the module docstring and the README."""


def fuzzy_alpha(
    d_dot: ArrayLike,
    v_dot_product: ArrayLike,
    system: MamdaniSystem = DEFAULT_FUZZY_ISO,
) -> NDArray[np.float64] | float:
    """The Fuzzy ISO scaling alpha in (0, 1] of S = alpha (v_h + v_r) T_b.

    Args:
        d_dot: time derivative of the human-robot distance, m/s (negative when closing).
        v_dot_product: v_r . v_h, m^2/s^2 (negative when moving in opposite directions).
        system: the inference system (two inputs in this order, output on a universe within
            [0, 1]); :data:`DEFAULT_FUZZY_ISO` unless given.

    Returns:
        alpha with the broadcast shape of the inputs (a float for scalars); NaN where an input is
        not finite (the Fuzzy ISO shield stops there).
    """
    return system.evaluate(d_dot, v_dot_product)
