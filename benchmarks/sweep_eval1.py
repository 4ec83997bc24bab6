"""Rank the open readings of Evaluation I against the chapter's TTC-vs-ISO figures.

    python -m ttc_gym.benchmarks.sweep_eval1 [--runs 500] [--seed 0] [--top 10]

The chapter leaves open which speeds enter Eq. 1.7, which velocities carry the noise, and
whether its distances (ISO's, the reported final one, the initial one) are between centres or
surfaces. This runs every combination (3 x 3 x 2 x 2 x 2 = 72) on cases A, C, E and ranks them
by the mean gap to the six published TTC-vs-ISO figures: for "% more time moving" the gap of
log(1 + x/100) (these are ratios, up to +800 %), for "% shorter final distance" the gap in
fractions. The winner is the ``paper`` preset of ``ttc_gym.sim.two_spheres``.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

from ttc_gym.benchmarks.paper_eval1 import CASES, CHAPTER, relative, run_case

from ttc_gym.safety import SPEED_MODES
from ttc_gym.sim.two_spheres import DISTANCES, PRESETS
from ttc_gym.utils.cli import Parser

NOISE = ("both", "human", "none")


def gap(rel: dict) -> float:
    """Mean gap of our TTC-vs-ISO figures to the chapter's (see the module docstring)."""
    terms = []
    for key in CASES:
        ours, ref = rel[key]["time"]["iso"], CHAPTER["relative"][key]["time"]["iso"]
        terms.append(abs(math.log1p(ours / 100) - math.log1p(ref / 100)))
        ours, ref = rel[key]["distance"]["iso"], CHAPTER["relative"][key]["distance"]["iso"]
        terms.append(abs(ours - ref) / 100)
    return sum(terms) / len(terms)


def main(argv: list[str] | None = None) -> list[tuple[float, dict]]:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--top", type=int, default=10)
    args = parser.parse_args(argv)
    rows = []
    for mode, noise, dist, final, initial in itertools.product(
        SPEED_MODES, NOISE, DISTANCES, DISTANCES, DISTANCES
    ):
        choice = {
            "speed_mode": mode,
            "noise_on": noise,
            "distance": dist,
            "final_distance": final,
            "initial_distance": initial,
        }
        cfg = dataclasses.replace(PRESETS["paper"], **choice)
        rel = {
            key: relative(run_case(key, cfg, args.runs, args.seed, record=False)) for key in CASES
        }
        rows.append((gap(rel), choice, rel))
    rows.sort(key=lambda r: r[0])
    head = " ".join(
        f"{k}{m[0]}:{CHAPTER['relative'][k][m]['iso']:7.1f}"
        for k in CASES
        for m in ("time", "distance")
    )
    print(f"{'chapter':78s} {head}")
    for g, choice, rel in rows[: args.top]:
        label = " ".join(f"{v}" for v in choice.values())
        figs = " ".join(
            f"{k}{m[0]}:{rel[k][m]['iso']:7.1f}" for k in CASES for m in ("time", "distance")
        )
        print(f"gap {g:5.3f}  {label:66s} {figs}")
    return rows


if __name__ == "__main__":
    main()
