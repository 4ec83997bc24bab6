"""Calibrate the Fuzzy ISO reconstruction against the chapter's Evaluation I (section 1.5.1).

    python -m ttc_gym.benchmarks.calibrate_fuzzy
       [--runs 300] [--seed 0] [--maxfev 500] [--start X ...]

The original's membership functions and rules are unpublished, so the shipped default
(:func:`ttc_gym.safety.fuzzy.fuzzy_iso_system`) has seven knobs fitted here: the d_dot and
v_r.v_h scales, the alpha levels (low, medium, high, head-on) and the width of the output sets.
The fit (Nelder-Mead) runs the ``paper`` preset of the two-sphere simulator with common random
numbers, so that the objective is deterministic, and minimises the squared gaps to the
chapter's TTC-vs-Fuzzy-ISO figures: % more time moving in C and E (on a log scale, as these are
ratios), % shorter final distance in A, C, E, and no time difference in case A. It prints the
knobs to paste into ``DEFAULT_FUZZY_ISO`` and the figures they give (about 2 minutes).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from ttc_gym.humans import scenario
from ttc_gym.safety import FuzzyISOShield, fuzzy_iso_system
from ttc_gym.sim.two_spheres import PRESETS, draw_noise, make_method_shields, simulate
from ttc_gym.utils.cli import Parser

# the chapter's TTC vs Fuzzy ISO: % more time moving ("t") and % shorter final distance ("d")
TARGETS = {
    ("A", "t"): 0.0,
    ("C", "t"): 71.81,
    ("E", "t"): 358.83,
    ("A", "d"): -2.19,
    ("C", "d"): 42.46,
    ("E", "d"): 49.06,
}
KNOBS = (
    "d_dot_scale_mps",
    "v_dot_scale_m2ps2",
    "alpha_low",
    "alpha_medium",
    "alpha_high",
    "spread",
    "alpha_head_on",
)
START = (0.0103, 0.1174, 0.2554, 0.8962, 0.9674, 0.0495, 0.9674)


def relative_figures(ttc: dict, fuzzy: dict) -> dict:
    out = {}
    for key in "ACE":
        out[key, "t"] = (ttc[key][0] / fuzzy[key][0] - 1) * 100
        out[key, "d"] = (1 - ttc[key][1] / fuzzy[key][1]) * 100
    return out


def objective_terms(fig: dict) -> float:
    total = 0.0
    for (key, metric), target in TARGETS.items():
        if metric == "t":
            total += (math.log1p(fig[key, metric] / 100) - math.log1p(target / 100)) ** 2
        else:
            total += ((fig[key, metric] - target) / 100) ** 2
    return total


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--maxfev", type=int, default=200, help="evaluations of the fit")
    parser.add_argument(
        "--start",
        type=float,
        nargs=len(KNOBS),
        default=START,
        metavar="X",
        help=f"starting knobs: {' '.join(KNOBS)}",
    )
    args = parser.parse_args(argv)
    cfg = PRESETS["paper"]
    cases = {}
    for key in "ACE":
        rng = np.random.default_rng([args.seed, ord(key)])
        sc = scenario(key)
        speeds = sc.human_speeds(rng, args.runs)
        cases[key] = (sc, speeds, draw_noise(rng, args.runs, cfg))
    ttc_shield = make_method_shields(cfg)["ttc"]
    ttc = {}
    for key, (sc, speeds, noise) in cases.items():
        r = simulate(sc, ttc_shield, speeds, noise, cfg)
        ttc[key] = (r.time_moving_s.mean(), r.final_distance_m.mean())
    iso = make_method_shields(cfg)["iso"]

    def figures(x) -> dict:
        system = fuzzy_iso_system(**dict(zip(KNOBS, x, strict=True)))
        shield = FuzzyISOShield(
            iso.params, fuzzy=system, robot_radius_m=cfg.radius_m, human_radius_m=cfg.radius_m
        )
        fz = {}
        for key, (sc, speeds, noise) in cases.items():
            r = simulate(sc, shield, speeds, noise, cfg)
            fz[key] = (r.time_moving_s.mean(), r.final_distance_m.mean())
        return relative_figures(ttc, fz)

    def loss(x) -> float:
        d, v, lo, m, h, w, a = x
        if not (
            0.01 <= d <= 1.0
            and 0.002 <= v <= 0.5
            and 0.05 < lo < m < h <= 1.0
            and 0.01 <= w <= 0.4
            and 0.05 < a <= 1.0
        ):
            return 1e6
        return objective_terms(figures(x))

    res = minimize(
        loss,
        args.start,
        method="Nelder-Mead",
        options={"xatol": 1e-3, "fatol": 1e-5, "maxfev": args.maxfev},
    )
    best = dict(zip(KNOBS, (round(float(v), 4) for v in res.x), strict=True))
    fig = figures(list(best.values()))
    print(
        f"calibrated knobs ({res.nfev} evaluations, "
        f"loss {res.fun:.5f} from {loss(args.start):.5f}):"
    )
    for k, v in best.items():
        print(f"  {k} = {v}")
    print("TTC vs Fuzzy ISO      ours    chapter")
    for (key, metric), target in TARGETS.items():
        label = "% more time" if metric == "t" else "% shorter distance"
        print(f"  {key} {label:20s} {fig[key, metric]:7.2f}  {target:7.2f}")
    return best


if __name__ == "__main__":
    main()
