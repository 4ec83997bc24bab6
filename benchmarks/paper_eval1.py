"""Reproduce the chapter's Evaluation I (section 1.5.1): cases A, C, E x TTC, ISO, Fuzzy ISO.

    ttc-gym paper eval1 [--out results/] [--runs 1000] [--seed 0] [--preset paper]
                                     [--speed-mode ...] [--noise-on ...] [--distance ...]
                                     [--final-distance ...] [--initial-distance ...]

Writes into ``--out``: ``paper_eval1.json`` (its schema: ``benchmarks/schemas/paper_eval1.json``),
``paper_eval1.md`` (our figures beside the chapter's, gaps over 15 % flagged) and the figures
``fig1_3_human_path.png``, ``fig1_4_time_moving.png``, ``fig1_6_final_distance.png``, and beside
them ``fig_eval1_scaled.png``: the speed-scaling shields on the same runs. Prints the
table, the runtime and the speed-up of the vectorised simulator over a per-run loop measured in
the same run. Every file is written whole or not at all.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from ttc_gym.humans import scenario
from ttc_gym.safety import SPEED_MODES
from ttc_gym.sim.two_spheres import (
    DISTANCES,
    METHODS,
    NOISE_TARGETS,
    PRESETS,
    SCALED_METHODS,
    RunBatch,
    TwoSphereConfig,
    draw_noise,
    make_method_shields,
    simulate,
    simulate_loop,
)
from ttc_gym.utils.cli import Parser, atomic_write_bytes, fail

CASES = ("A", "C", "E")
PAIRS = (("ttc", "iso"), ("ttc", "fuzzy_iso"), ("iso", "fuzzy_iso"))
GAP_FLAG = 0.15  # explain every gap larger than 15 % of the chapter's value

# The chapter's figures (section 1.5.1). Relative differences of TTC against each method:
# "time": % more time moving; "distance": % shorter final distance. None: not reported.
CHAPTER = {
    "relative": {
        "A": {
            "time": {"iso": 5.85, "fuzzy_iso": None},
            "distance": {"iso": 7.69, "fuzzy_iso": -2.19},
        },
        "C": {
            "time": {"iso": 110.52, "fuzzy_iso": 71.81},
            "distance": {"iso": 48.51, "fuzzy_iso": 42.46},
        },
        "E": {
            "time": {"iso": 802.68, "fuzzy_iso": 358.83},
            "distance": {"iso": 51.82, "fuzzy_iso": 49.06},
        },
    },
    "kruskal_H": {
        "A": {"time_moving": 55.08, "final_distance": 290.71},
        "C": {"time_moving": 1113.0, "final_distance": 2138.0},
        "E": {"time_moving": 1812.8, "final_distance": 2132.5},
    },
}


def run_case(
    key: str, cfg: TwoSphereConfig, runs: int, seed: int, record: bool, scaled: bool = False
) -> dict[str, RunBatch]:
    """The three methods (``scaled``: their speed-scaling twins instead) on one case; both
    share the case's human speeds and noise (common random numbers)."""
    rng = np.random.default_rng([seed, ord(key)])
    sc = scenario(key)
    speeds = sc.human_speeds(rng, runs)
    noise = draw_noise(rng, runs, cfg)
    shields = make_method_shields(cfg, scaled=scaled)
    return {
        m: simulate(sc, shields[m], speeds, noise, cfg, record=0 if record and m == "ttc" else None)
        for m in shields
    }


def method_row(b: RunBatch) -> dict:
    """One method's runs in the chapter's terms: n, mean time moving and final distance,
    collisions."""
    return {
        "n": len(b.time_moving_s),
        "time_moving_mean_s": float(b.time_moving_s.mean()),
        "final_distance_mean_m": float(b.final_distance_m.mean()),
        "collisions": int(b.collided.sum()),
    }


def scaling_table(results: dict[str, RunBatch]) -> dict:
    """Per method, stop-only and scaled: what the robot did before its stop."""
    return {
        m: method_row(b := results[m])
        | {
            "travelled_mean_m": float(b.travelled_m.mean()),
            "min_surface_distance_mean_m": float(b.min_surface_distance_m.mean()),
            "stopped_frac": float(b.stopped.mean()),
        }
        for m in METHODS + SCALED_METHODS
    }


def statistics(results: dict[str, RunBatch]) -> dict:
    """Kruskal-Wallis over the three methods, then Dunn's test with Sidak correction."""
    import scikit_posthocs as sp
    from scipy.stats import kruskal

    out = {"kruskal": {}, "dunn_sidak": {}}
    for metric, field in (("time_moving", "time_moving_s"), ("final_distance", "final_distance_m")):
        groups = [getattr(results[m], field) for m in METHODS]
        if all(np.ptp(np.concatenate(groups)) == 0 for _ in (0,)):
            h, p = 0.0, 1.0  # all values equal: no difference to test
        else:
            h, p = kruskal(*groups)
        out["kruskal"][metric] = {"H": float(h), "p": float(p)}
        dunn = sp.posthoc_dunn(groups, p_adjust="sidak")
        idx = {m: i + 1 for i, m in enumerate(METHODS)}
        out["dunn_sidak"][metric] = {f"{a}-{b}": float(dunn.loc[idx[a], idx[b]]) for a, b in PAIRS}
    return out


def relative(results: dict[str, RunBatch]) -> dict:
    """The chapter's relative figures: TTC's % more time moving and % shorter final distance."""
    t = {m: float(results[m].time_moving_s.mean()) for m in METHODS}
    d = {m: float(results[m].final_distance_m.mean()) for m in METHODS}
    return {
        "time": {
            m: (t["ttc"] / t[m] - 1) * 100 if t[m] > 0 else math.inf for m in ("iso", "fuzzy_iso")
        },
        "distance": {m: (1 - d["ttc"] / d[m]) * 100 for m in ("iso", "fuzzy_iso")},
    }


def markdown(report: dict) -> str:
    lines = [
        "# Evaluation I: our reproduction beside the chapter",
        "",
        f"Configuration: `{json.dumps(report['config'], sort_keys=True)}`",
        "",
        "## TTC against each method (chapter section 1.5.1)",
        "",
        "| case | figure | vs | ours | chapter | gap |",
        "|---|---|---|---:|---:|---|",
    ]
    for key in CASES:
        for metric, label in (
            ("time", "% more time moving"),
            ("distance", "% shorter final distance"),
        ):
            for m in ("iso", "fuzzy_iso"):
                ours = report["relative"][key][metric][m]
                ref = CHAPTER["relative"][key][metric][m]
                if ref is None:
                    gap = "chapter: no significant difference"
                    ref_s = "n.s."
                else:
                    rel = abs(ours - ref) / max(abs(ref), 1e-9)
                    gap = f"{rel * 100:.0f} %" + (" **> 15 %**" if rel > GAP_FLAG else "")
                    ref_s = f"{ref:.2f}"
                lines.append(f"| {key} | {label} | {m} | {ours:.2f} | {ref_s} | {gap} |")
    lines += ["", "## Means, collisions and statistics", ""]
    lines += [
        "| case | method | n | time moving (s) | final distance (m) | collisions |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for key in CASES:
        for m in METHODS:
            r = report["cases"][key]["methods"][m]
            lines.append(
                f"| {key} | {m} | {r['n']} | {r['time_moving_mean_s']:.3f} | "
                f"{r['final_distance_mean_m']:.4f} | {r['collisions']} |"
            )
    lines += [
        "",
        "| case | metric | Kruskal H (ours) | H (chapter) | p "
        "| Dunn-Sidak p: ttc-iso, ttc-fuzzy, iso-fuzzy |",
    ]
    lines += ["|---|---|---:|---:|---:|---|"]
    for key in CASES:
        c = report["cases"][key]
        for metric in ("time_moving", "final_distance"):
            k, dn = c["kruskal"][metric], c["dunn_sidak"][metric]
            lines.append(
                f"| {key} | {metric} | {k['H']:.1f} | {CHAPTER['kruskal_H'][key][metric]} "
                f"| {k['p']:.3g} | " + ", ".join(f"{dn[f'{a}-{b}']:.3g}" for a, b in PAIRS) + " |"
            )
    lines += [
        "",
        "## Beyond the chapter: the speed-scaling shields on the same runs",
        "",
        "The chapter's future work: the robot slows instead of running at full speed until it "
        "stops (`ttc_gym.safety.scaled`, same thresholds and readings; the robot takes the "
        "scale at once here, the cell's arm within its acceleration limits). *travelled*: the "
        "robot's path before its stop or the horizon, the productivity that time moving "
        "stands for once the speed varies.",
        "",
        "| case | method | time moving (s) | travelled (m) | final distance (m) "
        "| min surface distance (m) | stopped | collisions |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for key in CASES:
        for m, r in report["speed_scaling"][key].items():
            lines.append(
                f"| {key} | {m} | {r['time_moving_mean_s']:.3f} | {r['travelled_mean_m']:.4f} | "
                f"{r['final_distance_mean_m']:.4f} | {r['min_surface_distance_mean_m']:.4f} | "
                f"{100 * r['stopped_frac']:.0f} % | {r['collisions']} |"
            )
    lines += [
        "",
        f"Runtime: {report['runtime_s']:.2f} s for {3 * 3} case-method pairs (and "
        f"{report['runtime_scaled_s']:.2f} s for the scaled shields'); "
        f"speed-up over a per-run loop: {report['speedup_vs_loop']:.0f}x.",
        "",
    ]
    return "\n".join(lines)


def figures(results: dict[str, dict[str, RunBatch]], cfg: TwoSphereConfig) -> dict[str, bytes]:
    """PNG bytes of Fig. 1.3, 1.4 and 1.6 (rendered in memory, written by the caller)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def png(fig) -> bytes:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        return buf.getvalue()

    out = {}
    path = results["A"]["ttc"].path
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, (i, j, name) in zip(axes, ((0, 1, "XY"), (0, 2, "XZ")), strict=True):
        ax.plot(path[:, i], path[:, j], lw=1)
        ax.plot(path[0, i], path[0, j], "go", label="start")
        ax.plot(path[-1, i], path[-1, j], "rs", label="at the stop")
        ax.set_xlabel(f"{name[0]} (m)")
        ax.set_ylabel(f"{name[1]} (m)")
        ax.set_title(f"Human path, plane {name} (case A, one run)")
        ax.grid(alpha=0.3)
    axes[0].legend()
    out["fig1_3_human_path.png"] = png(fig)

    labels = {"ttc": "TTC", "iso": "ISO", "fuzzy_iso": "Fuzzy ISO"}
    for name, field, unit in (
        ("fig1_4_time_moving.png", "time_moving_s", "time moving before the stop (s)"),
        (
            "fig1_6_final_distance.png",
            "final_distance_m",
            f"final distance, {cfg.final_distance}s (m)",
        ),
    ):
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
        for ax, key in zip(axes, CASES, strict=True):
            data = [getattr(results[key][m], field) for m in METHODS]
            ax.violinplot(data, showextrema=True)
            ax.plot(range(1, 4), [d.mean() for d in data], "ko", label="mean")
            ax.set_xticks(range(1, 4), [labels[m] for m in METHODS])
            ax.set_title(f"case {key}")
            ax.set_ylabel(unit)
            ax.grid(alpha=0.3, axis="y")
        axes[0].legend()
        out[name] = png(fig)

    every = METHODS + SCALED_METHODS
    short = labels | {f"{m}_scaled": f"{labels[m]}\nscaled" for m in METHODS}
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for row, (field, unit) in zip(
        axes,
        (
            ("travelled_m", "robot path before the stop (m)"),
            ("final_distance_m", f"final distance, {cfg.final_distance}s (m)"),
        ),
        strict=True,
    ):
        for ax, key in zip(row, CASES, strict=True):
            data = [getattr(results[key][m], field) for m in every]
            parts = ax.violinplot(data, showextrema=True)
            for body, m in zip(parts["bodies"], every, strict=True):
                body.set_alpha(0.35 if m in SCALED_METHODS else 0.6)
            ax.plot(range(1, len(every) + 1), [d.mean() for d in data], "ko", label="mean")
            ax.set_xticks(range(1, len(every) + 1), [short[m] for m in every], fontsize=7)
            ax.set_title(f"case {key}")
            ax.set_ylabel(unit)
            ax.grid(alpha=0.3, axis="y")
    axes[0][0].legend()
    fig.suptitle("Evaluation I with the speed-scaling shields (same runs)", fontsize=10)
    out["fig_eval1_scaled.png"] = png(fig)
    return out


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.paper_eval1", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default results/)"
    )
    parser.add_argument(
        "--runs", type=int, default=1000, help="runs per case and method (default 1000)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the speeds and the noise (default 0)"
    )
    parser.add_argument(
        "--preset", choices=sorted(PRESETS), default="paper", help="base configuration"
    )
    parser.add_argument("--speed-mode", choices=SPEED_MODES, help="speeds in Eq. 1.7")
    parser.add_argument(
        "--noise-on", choices=NOISE_TARGETS, help="which velocities carry the noise"
    )
    parser.add_argument("--distance", choices=DISTANCES, help="distance ISO compares with S")
    parser.add_argument("--final-distance", choices=DISTANCES, help="reported final distance")
    parser.add_argument(
        "--initial-distance", choices=DISTANCES, help="what the initial distance separates"
    )
    parser.add_argument("--noise-dbw", type=float, help="noise power per axis, dBW (chapter: -20)")
    parser.add_argument(
        "--loop-runs", type=int, default=20, help="runs timed in the per-run loop (default 20)"
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    args = parser.parse_args(argv)
    if args.runs < 2:
        parser.error(f"--runs must be >= 2 (the statistics need it), got {args.runs}")
    if args.loop_runs < 1:
        parser.error(f"--loop-runs must be >= 1, got {args.loop_runs}")
    return args


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    overrides = {
        k: v
        for k, v in (
            ("speed_mode", args.speed_mode),
            ("noise_on", args.noise_on),
            ("distance", args.distance),
            ("final_distance", args.final_distance),
            ("initial_distance", args.initial_distance),
            ("noise_dbw", args.noise_dbw),
        )
        if v is not None
    }
    try:
        cfg = dataclasses.replace(PRESETS[args.preset], **overrides)
    except ValueError as exc:
        fail(str(exc))

    t0 = time.perf_counter()
    results = {
        key: run_case(key, cfg, args.runs, args.seed, record=not args.no_figures) for key in CASES
    }
    runtime = time.perf_counter() - t0
    t_scaled = time.perf_counter()
    for key in CASES:
        results[key] |= run_case(key, cfg, args.runs, args.seed, record=False, scaled=True)
    runtime_scaled = time.perf_counter() - t_scaled

    # The same work one run at a time, on a slice of the runs, measured in this process.
    n_loop = min(args.loop_runs, args.runs)
    t1 = time.perf_counter()
    for key in CASES:
        rng = np.random.default_rng([args.seed, ord(key)])
        sc = scenario(key)
        speeds = sc.human_speeds(rng, args.runs)
        noise = draw_noise(rng, args.runs, cfg)
        sliced = tuple(a[:, :n_loop] for a in noise)
        for shield in make_method_shields(cfg).values():
            simulate_loop(sc, shield, speeds[:n_loop], sliced, cfg)
    loop_per_run = (time.perf_counter() - t1) / n_loop
    speedup = loop_per_run * args.runs / runtime

    report = {
        "config": {
            "preset": args.preset,
            "runs": args.runs,
            "seed": args.seed,
            **dataclasses.asdict(cfg),
        },
        "runtime_s": runtime,
        "runtime_scaled_s": runtime_scaled,
        "speedup_vs_loop": speedup,
        "cases": {},
        "relative": {},
        "chapter": CHAPTER,
    }
    for key in CASES:
        res = results[key]
        report["cases"][key] = {
            "methods": {m: method_row(res[m]) for m in METHODS},
            **statistics(res),
        }
        report["relative"][key] = relative(res)
        report.setdefault("speed_scaling", {})[key] = scaling_table(res)

    files = {
        "paper_eval1.json": json.dumps(report, indent=2).encode(),
        "paper_eval1.md": markdown(report).encode(),
    }
    if not args.no_figures:
        files.update(figures(results, cfg))
    args.out.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        atomic_write_bytes(args.out / name, data)

    print(markdown(report))
    print(
        f"runtime {runtime:.2f} s (vectorised, {args.runs} runs x 9); per-run loop "
        f"{loop_per_run * 1e3:.1f} ms/run x 9 -> speed-up {speedup:.0f}x; wrote {args.out}/"
    )
    return report


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
