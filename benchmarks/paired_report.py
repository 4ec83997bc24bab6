"""One planner against others on the same people, seed by seed, over several metrics.

    python -m ttc_gym.benchmarks.paired_report FILE [FILE ...] --planner NAME
       [--against nearest,late] [--metrics targets_per_min,n_stops,...] [--out DIR]

Each ``FILE`` is an ``evaluation.json`` of ``ttc-gym evaluate`` (or of
:mod:`~ttc_gym.benchmarks.planner_lookahead`), a ``timing.json`` of
:mod:`~ttc_gym.benchmarks.planner_timing` (several planners), or a folder holding one of them.
The evaluations are grouped by shield, interaction and population; in each group ``--planner``
(a planner's name, or a shipped model's folder name for a ``model.zip``) is paired with each
planner of ``--against`` (default: every other planner of the group) on the seeds both ran, and
the report gives, per metric, every planner's mean over those seeds and ``--planner`` minus each
other one: the mean of the per-seed differences with its 95 % t interval. Unlike
``planners_report``, which pairs targets per minute against nearest-first within one setting,
this pairs across settings (a planner with the robot's fetch decision against nearest-first
without it: the same people, the same seeds).

Writes ``paired.md`` and ``paired.json`` into ``--out`` when given, and prints the table.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ttc_gym.utils.cli import Parser, fail, write_outputs

DEFAULT_METRICS = (
    "targets_per_min",
    "n_stops",
    "contacts_moving",
    "min_separation_moving_m",
    "time_moving_frac",
    "human_wait_s",
    "human_idle_frac",
)
"""The metrics reported unless ``--metrics`` names others (any per-episode field)."""


def name(doc: dict) -> str:
    """A planner's name: a model's folder for a ``model.zip``, the planner's name otherwise."""
    p = str(doc["planner"])
    return Path(p).parent.name if p.endswith(".zip") else p


def load(path: Path) -> list[dict]:
    """The evaluation documents of ``path``: an ``evaluation.json`` (one), a ``timing.json``
    (one per planner), or a folder holding either."""
    if path.is_dir():
        found = [path / f for f in ("evaluation.json", "timing.json") if (path / f).is_file()]
        if not found:
            fail(f"{path} holds no evaluation.json or timing.json")
        path = found[0]
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        fail(f"cannot read {path}: {exc}")
    docs = data if isinstance(data, list) else [data]
    for d in docs:
        if not isinstance(d, dict) or not {"planner", "shield", "per_episode"} <= set(d):
            fail(f"{path} is not an evaluation (needs planner, shield and per_episode)")
    return docs


def _group(doc: dict) -> tuple[str, str, str]:
    return doc["shield"], doc.get("interaction", "high"), doc.get("population", "train")


def _mean(values: list[float]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else None


def pair(doc: dict, refs: list[dict], metrics: tuple[str, ...] | None = None) -> dict:
    """``doc`` against each of ``refs`` on the seeds all of them ran: per metric each one's mean
    there, and ``doc`` minus each ref (mean and 95 % t interval of the per-seed differences;
    a seed where either value is not finite, as a separation with no motion, is left out of
    that difference). ``metrics`` None: those of :data:`DEFAULT_METRICS` that every episode
    records (an evaluation made before the fluency metrics has none of them)."""
    from ttc_gym.utils.stats import mean_ci95

    rows = [{r["seed"]: r for r in d["per_episode"]} for d in [doc, *refs]]
    seeds = sorted(set(rows[0]).intersection(*rows[1:]))
    if not seeds:
        fail(
            f"{name(doc)} shares no seed with {', '.join(name(r) for r in refs)} "
            f"(shield {doc['shield']})"
        )
    common = set.intersection(*(set(row[s]) for row in rows for s in seeds))
    if metrics is None:
        metrics = tuple(k for k in DEFAULT_METRICS if k in common)
    for k in metrics:
        if k not in common:
            allowed = ", ".join(sorted(common - {"seed"}))
            fail(f"--metrics: {k!r} is not in every episode; allowed: {allowed}")
    out = {"episodes": len(seeds), "seeds": [seeds[0], seeds[-1]], "metrics": {}}
    for k in metrics:
        values = [[row[s][k] for s in seeds] for row in rows]
        entry = {"mean": {name(d): _mean(v) for d, v in zip([doc, *refs], values, strict=True)}}
        for ref, v in zip(refs, values[1:], strict=True):
            diffs = [
                a - b
                for a, b in zip(values[0], v, strict=True)
                if a is not None and b is not None and math.isfinite(a - b)
            ]
            entry[f"minus {name(ref)}"] = mean_ci95(diffs) if diffs else None
        out["metrics"][k] = entry
    return out


def report(
    docs: list[dict], planner: str, against: list[str] | None, metrics: tuple[str, ...] | None
) -> list[dict]:
    """Every group (shield, interaction, population) holding ``planner``, paired (:func:`pair`)
    with ``against`` (default: the group's other planners)."""
    groups: dict[tuple, list[dict]] = {}
    for d in docs:
        groups.setdefault(_group(d), []).append(d)
    order = ("ttc", "iso", "fuzzy_iso", "none")
    out = []
    for g in sorted(groups, key=lambda g: (order.index(g[0]) if g[0] in order else 9, g)):
        members = groups[g]
        mine = [d for d in members if name(d) == planner]
        if not mine:
            continue
        if len(mine) > 1:
            fail(f"{planner} is evaluated twice under shield {g[0]}, {g[2]} population")
        others = [d for d in members if name(d) != planner]
        wanted = against or list(dict.fromkeys(name(d) for d in others))
        refs = []
        for w in wanted:
            hits = [d for d in others if name(d) == w]
            if len(hits) != 1:
                found = ", ".join(sorted({name(d) for d in others})) or "none"
                fail(
                    f"--against: {w!r} needs one evaluation under shield {g[0]}, {g[2]} "
                    f"population, found {len(hits)} (there: {found})"
                )
            refs.append(hits[0])
        if not refs:
            fail(f"nothing to pair {planner} with under shield {g[0]}, {g[2]} population")
        out.append(
            {"shield": g[0], "interaction": g[1], "population": g[2], "planner": planner,
             "against": [name(r) for r in refs], **pair(mine[0], refs, metrics)}
        )  # fmt: skip
    if not out:
        names = ", ".join(sorted({name(d) for d in docs}))
        fail(f"--planner: {planner!r} is in none of the files (there: {names})")
    return out


def _num(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.3f}" if abs(x) < 10 else f"{x:.2f}"


def markdown(tables: list[dict]) -> str:
    lines = []
    for t in tables:
        names = [t["planner"], *t["against"]]
        lines += [
            f"### Shield `{t['shield']}`, {t['interaction']} interaction, {t['population']} "
            f"population: {t['episodes']} seeds paired ({t['seeds'][0]}-{t['seeds'][1]})",
            "",
            "| metric | " + " | ".join(names) + " | "
            + " | ".join(f"{t['planner']} minus {r}" for r in t["against"]) + " |",
            "|---" * (1 + len(names) + len(t["against"])) + "|",
        ]  # fmt: skip
        for k, e in t["metrics"].items():
            cells = [_num(e["mean"][n]) for n in names]
            for r in t["against"]:
                c = e[f"minus {r}"]
                cells.append(
                    "-"
                    if c is None or c["ci95"] is None
                    else f"{c['mean']:+.3f} [{c['ci95'][0]:+.3f}, {c['ci95'][1]:+.3f}]"
                )
            lines.append(f"| {k} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> str:
    parser = Parser(
        prog="python -m ttc_gym.benchmarks.paired_report", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "files", nargs="+", type=Path, help="evaluation.json, timing.json or a folder"
    )
    parser.add_argument("--planner", required=True, help="the planner paired with the others")
    parser.add_argument("--against", help="comma-separated planners (default: all the others)")
    parser.add_argument(
        "--metrics",
        help="comma-separated per-episode fields (default: those of "
        f"{', '.join(DEFAULT_METRICS)} that every episode records)",
    )
    parser.add_argument("--out", type=Path, help="folder for paired.md and paired.json")
    args = parser.parse_args(argv)
    metrics = None
    if args.metrics is not None:
        metrics = tuple(m for m in args.metrics.split(",") if m)
        if not metrics:
            fail("--metrics must name at least one per-episode field")
    against = [a for a in args.against.split(",") if a] if args.against else None
    if against is not None and args.planner in against:
        fail(f"--against must not name --planner {args.planner!r}")
    docs = [d for f in args.files for d in load(f)]
    tables = report(docs, args.planner, against, metrics)
    md = markdown(tables)
    if args.out is not None:
        write_outputs(
            args.out, {"paired.json": json.dumps(tables, indent=1) + "\n", "paired.md": md}
        )
    print(md)
    return md


if __name__ == "__main__":
    main()
