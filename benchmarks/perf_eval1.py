"""Evaluation I against a bare vectorised NumPy reference of the same simulation, side by side.

    python -m ttc_gym.benchmarks.perf_eval1 [--runs 1000] [--repeat 5] [--seed 0]

Times the chapter's Evaluation I as :mod:`~ttc_gym.benchmarks.paper_eval1` runs it (cases A, C,
E x TTC, ISO, Fuzzy ISO, ``--runs`` runs each: :func:`~ttc_gym.benchmarks.paper_eval1.run_case`,
which draws the case's speeds and noise and steps each shield through Algorithm 1's
:class:`~ttc_gym.safety.BatchSafetyMonitor` in :func:`~ttc_gym.sim.two_spheres.simulate`)
against :func:`bare_case`: the same draws and kinematics with each criterion written out as its
formula over the runs still moving, with no validation, no shield, no monitor and no record
of anything Evaluation I does not report. Fuzzy ISO's alpha comes from the same Mamdani
system's batch inference (:meth:`~ttc_gym.safety.MamdaniSystem.evaluate`): the one part the
reference does not write out. Before timing, it checks that the two give every run the same
time moving, final distance and smallest surface distance (the same simulation, to the bit),
then prints the best of ``--repeat`` interleaved rounds of each and their ratio (issue 13's
goal: within 3x).
"""

from __future__ import annotations

import time

import numpy as np
from ttc_gym.benchmarks.paper_eval1 import CASES, run_case

from ttc_gym.humans import scenario
from ttc_gym.sim.two_spheres import (
    METHODS,
    PRESETS,
    TwoSphereConfig,
    draw_noise,
    initial_state,
    make_method_shields,
)
from ttc_gym.utils.cli import Parser, fail

GOAL_RATIO = 3.0


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def bare_case(key: str, cfg: TwoSphereConfig, runs: int, seed: int) -> dict[str, tuple]:
    """One case's three methods, bare: {method: (time moving s, final distance m, smallest
    surface distance m)}, arrays of shape (runs,). The draws are :func:`run_case`'s (the same
    generator, in the same order); each tick computes, over the runs still moving, the noisy
    velocities, the criterion and the stop (margin not above 0), then moves the runs that go
    on. ``cfg``'s readings: magnitude or directed speeds, surface or centre distances."""
    rng = np.random.default_rng([seed, ord(key)])
    sc = scenario(key)
    speeds = sc.human_speeds(rng, runs)
    noise_r, noise_h = draw_noise(rng, runs, cfg)
    fuzzy = make_method_shields(cfg)["fuzzy_iso"].fuzzy
    radius = 2.0 * cfg.radius_m
    t_b, dt = cfg.brake_time_s, cfg.dt_s
    surface_iso = cfg.distance == "surface"
    surface_final = cfg.final_distance == "surface"
    out = {}
    for method in METHODS:
        p_r, v_r0, p_h, v_h0 = initial_state(sc, speeds, cfg)
        time_moving = np.full(runs, cfg.horizon_s)
        final = np.empty(runs)
        least = np.full(runs, np.inf)
        idx = np.arange(runs)
        for k in range(cfg.n_ticks):
            v_r = v_r0[idx] + noise_r[k, idx]
            v_h = v_h0[idx] + noise_h[k, idx]
            pr, ph = p_r[idx], p_h[idx]
            p = pr - ph
            centre = np.sqrt(_dot(p, p))
            gap = centre - radius
            least[idx] = np.minimum(least[idx], gap)
            if method == "ttc":  # the smaller root of |p + v t| = R, when closing
                v = v_r - v_h
                a, beta, c = _dot(v, v), _dot(p, v), _dot(p, p) - radius * radius
                disc = beta * beta - a * c
                with np.errstate(invalid="ignore", divide="ignore"):
                    ttc = c / (np.sqrt(disc) - beta)
                ttc[~((beta < 0.0) & (disc >= 0.0))] = np.inf
                ttc[c <= 0.0] = 0.0
                stop = ~(ttc - cfg.ttstop_s > 0.0)
            else:  # S = alpha (v_h + v_r) T_b, never below contact
                if cfg.speed_mode == "magnitude":
                    vh, vr = np.sqrt(_dot(v_h, v_h)), np.sqrt(_dot(v_r, v_r))
                else:
                    inv = np.where(centre == 0.0, 0.0, 1.0 / centre)
                    vr, vh = -_dot(v_r, p) * inv, _dot(v_h, p) * inv
                    if cfg.speed_mode == "directed_clamped":
                        vr, vh = np.maximum(vr, 0.0), np.maximum(vh, 0.0)
                s = vh * t_b + vr * t_b + vr * 0.0
                if method == "fuzzy_iso":
                    d_dot = np.where(centre > 0.0, _dot(p, v_r - v_h) / centre, 0.0)
                    s = fuzzy.evaluate(d_dot, _dot(v_r, v_h)) * s
                value, floor = (gap, 0.0) if surface_iso else (centre, radius)
                stop = ~(value - np.maximum(s + 0.0, floor) > 0.0)
            if stop.any():
                time_moving[idx[stop]] = k * dt
                final[idx[stop]] = (gap if surface_final else centre)[stop]
            go = ~stop
            idx = idx[go]
            if idx.size == 0:
                break
            p_r[idx] = pr[go] + v_r[go] * dt
            p_h[idx] = ph[go] + v_h[go] * dt
        if idx.size:
            p = p_r[idx] - p_h[idx]
            centre = np.sqrt(_dot(p, p))
            least[idx] = np.minimum(least[idx], centre - radius)
            final[idx] = centre - radius if surface_final else centre
        out[method] = (time_moving, final, least)
    return out


def draws(cfg: TwoSphereConfig, runs: int, seed: int) -> None:
    """The draws alone (the speeds and the noise of the three cases), which both share."""
    for key in CASES:
        rng = np.random.default_rng([seed, ord(key)])
        scenario(key).human_speeds(rng, runs)
        draw_noise(rng, runs, cfg)


def evaluation_i(cfg: TwoSphereConfig, runs: int, seed: int) -> dict:
    return {key: run_case(key, cfg, runs, seed, record=False) for key in CASES}


def bare_evaluation_i(cfg: TwoSphereConfig, runs: int, seed: int) -> dict:
    return {key: bare_case(key, cfg, runs, seed) for key in CASES}


def check_same(library: dict, bare: dict) -> None:
    """Every run's time moving, final distance and smallest surface distance, to the bit."""
    for key in CASES:
        for m in METHODS:
            b, (t, final, least) = library[key][m], bare[key][m]
            for name, ours, ref in (
                ("time moving", b.time_moving_s, t),
                ("final distance", b.final_distance_m, final),
                ("smallest surface distance", b.min_surface_distance_m, least),
            ):
                if not np.array_equal(ours, ref):
                    n = int((ours != ref).sum())
                    raise AssertionError(f"case {key}, {m}: {name} differs in {n} runs")


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs per case and method")
    parser.add_argument("--repeat", type=int, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="the draws' seed (default 0)")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.repeat < 1:
        fail(f"--runs and --repeat must be >= 1, got {args.runs} and {args.repeat}")
    cfg = PRESETS["paper"]
    check_same(
        evaluation_i(cfg, args.runs, args.seed), bare_evaluation_i(cfg, args.runs, args.seed)
    )
    best = {"library": np.inf, "bare": np.inf, "draws": np.inf}
    for _ in range(args.repeat):
        for name, fn in (("library", evaluation_i), ("bare", bare_evaluation_i), ("draws", draws)):
            t0 = time.perf_counter()
            fn(cfg, args.runs, args.seed)
            best[name] = min(best[name], time.perf_counter() - t0)
    ratio = best["library"] / best["bare"]
    # the simulations alone: the draws, common to both, taken out of each
    sims = (best["library"] - best["draws"]) / max(best["bare"] - best["draws"], 1e-12)
    n = args.runs * len(CASES) * len(METHODS)
    print(
        f"Evaluation I ({n} runs, the paper preset; the same results run for run): "
        f"{best['library']:.3f} s, a bare vectorised NumPy reference {best['bare']:.3f} s: "
        f"{ratio:.2f}x (goal <= {GOAL_RATIO:g}x), best of {args.repeat} interleaved; the "
        f"draws both share {best['draws']:.3f} s, the simulations alone {sims:.2f}x"
    )
    return {
        "library_s": best["library"],
        "bare_s": best["bare"],
        "draws_s": best["draws"],
        "ratio": ratio,
        "simulation_ratio": sims,
    }


if __name__ == "__main__":
    main()
