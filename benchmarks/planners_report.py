"""Compare task planners (``ttc-gym evaluate`` outputs): a table with 95 % CIs and a figure.

    python -m ttc_gym.benchmarks.planners_report
       EVAL_DIR [EVAL_DIR ...] [--out results/] [--ceiling X]

Each ``EVAL_DIR`` holds an ``evaluation.json``. Writes ``planners.md`` (per shield, population and
fixed person parameters: each planner's targets per minute, robot targets per minute, time
moving, the robot's time stopped, stops, minimum separation and contacts while moving, mean [95 %
CI], and each planner against ``nearest`` of the same group: the relative difference of the means
and the paired difference over the same seeds with its 95 % CI) and
``planners.png`` (targets per minute with the CIs, per shield and planner; the ceiling of
:mod:`ttc_gym.benchmarks.planner_ceiling` as a line when given).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

from ttc_gym.utils.cli import Parser, fail, write_outputs


def label(doc: dict) -> str:
    p = doc["planner"]
    return f"MaskablePPO ({Path(p).parent.name})" if p.endswith(".zip") else p


def setting(doc: dict) -> str:
    """What the evaluation fixed beyond shield and population, as text: the person's parameters
    (``ttc-gym evaluate --person``) and the robot's fetch decision (``--fetch-action``); "" for
    neither. Evaluations of other settings are compared apart."""
    fixed = [f"{k} {v:g}" for k, v in sorted(doc.get("person", {}).items())]
    return ", ".join(fixed + (["the fetch decision"] if doc.get("fetch_action") else []))


def _group(doc: dict) -> tuple[str, str, str]:
    return doc["shield"], doc.get("population", "train"), setting(doc)


def load(dirs: list[Path]) -> list[dict]:
    docs = []
    for d in dirs:
        f = d / "evaluation.json"
        try:
            docs.append(json.loads(f.read_text()))
        except (OSError, ValueError) as exc:
            fail(f"cannot read {f}: {exc}")
    return docs


def paired_difference(doc: dict, ref: dict) -> dict | None:
    """Targets per minute of ``doc`` minus ``ref`` on the episodes of the same seeds: the mean
    and its 95 % t interval (the planners saw the same humans), or None without common seeds."""
    from ttc_gym.utils.stats import mean_ci95

    base = {r["seed"]: r["targets_per_min"] for r in ref.get("per_episode", [])}
    diffs = [
        r["targets_per_min"] - base[r["seed"]]
        for r in doc.get("per_episode", [])
        if r["seed"] in base
    ]
    return mean_ci95(diffs) if diffs else None


def markdown(docs: list[dict]) -> str:
    lines = []
    fixed_of = {  # by value, the fetch decision last
        _group(d): (sorted(d.get("person", {}).items()), bool(d.get("fetch_action"))) for d in docs
    }
    groups = sorted(
        fixed_of,
        key=lambda g: (
            ("ttc", "iso", "fuzzy_iso", "none").index(g[0]),
            g[1] != "test",
            fixed_of[g],
        ),
    )
    for group in groups:
        shield, population, fixed = group
        # nearest-first, the reference, leads; the others in the order given
        rows = sorted(
            (d for d in docs if _group(d) == group), key=lambda d: d["planner"] != "nearest"
        )
        ref = rows[0] if rows[0]["planner"] == "nearest" else None
        lines += [
            f"### Shield `{shield}`, {rows[0]['interaction']} interaction, {population} "
            f"population{f' ({fixed})' if fixed else ''}, {rows[0]['episodes']} episodes "
            f"(seeds from {rows[0]['seed']})",
            "",
            "| planner | targets / min | vs nearest | robot targets / min | time moving "
            "| robot stopped | stops | min separation (m) | contacts moving | human idle "
            "| human wait (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for d in rows:
            m = d["metrics"]

            def cell(k, fmt="{:.2f}", m=m):
                lo, hi = m[k]["ci95"]
                return f"{fmt.format(m[k]['mean'])} [{fmt.format(lo)}, {fmt.format(hi)}]"

            rel = "-"
            if ref is not None and d is not ref:
                base = ref["metrics"]["targets_per_min"]["mean"]
                rel = f"{100 * (m['targets_per_min']['mean'] - base) / base:+.1f} %"
                paired = paired_difference(d, ref)
                if paired is not None:
                    lo, hi = paired["ci95"]
                    rel += f" (paired {paired['mean']:+.2f} [{lo:+.2f}, {hi:+.2f}])"
            lines.append(
                f"| {label(d)} | {cell('targets_per_min')} | {rel} | "
                f"{cell('robot_targets_per_min')} | {cell('time_moving_frac', '{:.3f}')} | "
                f"{_fluency(m, 'time_stopped_frac', '{:.3f}')} | {cell('n_stops')} | "
                f"{cell('episode_min_separation_m', '{:.3f}')} | "
                f"{m['contacts_moving']['mean']:.2f} | {_fluency(m, 'human_idle_frac', '{:.3f}')} "
                f"| {_fluency(m, 'human_wait_s', '{:.1f}')} |"
            )
        lines.append("")
    return "\n".join(lines)


def _fluency(m: dict, key: str, fmt: str) -> str:
    """A fluency metric's mean and CI, or "-" for an evaluation made before it was reported."""
    if key not in m or m[key]["mean"] is None:
        return "-"
    lo, hi = m[key]["ci95"]
    return f"{fmt.format(m[key]['mean'])} [{fmt.format(lo)}, {fmt.format(hi)}]"


def figure(docs: list[dict], ceiling: float | None) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shields = [
        s for s in ("ttc", "iso", "fuzzy_iso", "none") if any(d["shield"] == s for d in docs)
    ]

    def name(d: dict) -> str:
        return f"{label(d)} ({setting(d)})" if setting(d) else label(d)

    planners = list(dict.fromkeys(name(d) for d in docs))
    fig, ax = plt.subplots(figsize=(8, 3.8))
    width = 0.8 / max(1, len(planners))
    for i, p in enumerate(planners):
        xs, ys, errs = [], [], []
        for j, s in enumerate(shields):
            d = next((d for d in docs if d["shield"] == s and name(d) == p), None)
            if d is None:
                continue
            m = d["metrics"]["targets_per_min"]
            xs.append(j + (i - (len(planners) - 1) / 2) * width)
            ys.append(m["mean"])
            errs.append([[m["mean"] - m["ci95"][0]], [m["ci95"][1] - m["mean"]]])
        if xs:
            yerr = [[e[0][0] for e in errs], [e[1][0] for e in errs]]
            colour = plt.cm.tab20(i % 20) if len(planners) > 10 else None  # tab10 repeats
            ax.bar(xs, ys, width, yerr=yerr, capsize=3, label=p, color=colour)
    if ceiling:
        ax.axhline(ceiling, color="k", ls="--", lw=1, label=f"ceiling {ceiling:.1f}")
    ax.set_xticks(range(len(shields)), shields)
    ax.set_ylabel("targets filled per minute (team)")
    lo = min(d["metrics"]["targets_per_min"]["ci95"][0] for d in docs)
    ax.set_ylim(lo * 0.9, (ceiling or 0) * 1.03 or None)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3, axis="y")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def main(argv: list[str] | None = None) -> str:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.planners_report", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("dirs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--ceiling", type=float, help="targets/min ceiling to draw")
    args = parser.parse_args(argv)
    docs = load(args.dirs)
    md = markdown(docs)
    write_outputs(args.out, {"planners.md": md, "planners.png": figure(docs, args.ceiling)})
    print(md)
    return md


if __name__ == "__main__":
    main()
