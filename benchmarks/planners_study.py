"""The learned planner against every scripted one, on people it never met.

    python -m ttc_gym.benchmarks.planners_study [--model ppo_ttc_high] [--episodes 100]
                                                [--workers 2] [--out docs/results]
    python -m ttc_gym.benchmarks.planners_study --compare BEFORE.json AFTER.json [--out DIR]

Evaluates (``ttc-gym evaluate``, high interaction, seeds from 100000, paired across planners)
``random``, ``nearest``, ``human_aware``, ``predictive`` and the model under ``ttc``, ``iso`` and
``fuzzy_iso`` on the held-out ``test`` population, and ``nearest``, ``predictive`` and the model
under ``ttc`` on the ``train`` population too (the generalisation gap); measures the ceiling of
each population (:mod:`~ttc_gym.benchmarks.planner_ceiling`, 20 people). Writes
``OUT/planners_study.md`` (the tables of :mod:`~ttc_gym.benchmarks.planners_report`, the ceiling,
the goals of the learned planner and whether each is met, the gap), ``OUT/planners_study.json``
(every evaluation's means and CIs, and per episode its seed and targets per minute) and
``docs/figures/planners_study.png`` beside ``OUT``'s parent. About 8 minutes on 2 cores at the
10 ms default. ``--compare`` sets two studies' ``planners_study.json`` side by side (a change of
the person, of the physics; :func:`compare`) into ``OUT/planners_compare.md``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ttc_gym.agents.evaluate import DEFAULT_SEED, evaluate, model_path, prepare_study
from ttc_gym.benchmarks import planner_ceiling, planners_report

from ttc_gym.utils.cli import (
    Parser,
    atomic_write_bytes,
    atomic_write_text,
    compare_files,
)

SCRIPTED = ("random", "nearest", "human_aware", "predictive")
SHIELDS = ("ttc", "iso", "fuzzy_iso")


def run(model: str, episodes: int, workers: int) -> dict:
    def one(planner, shield, population):
        kw = {"population": population}
        print(f"  {planner} / {shield} / {population}", flush=True)
        return evaluate(planner, shield, "high", episodes, DEFAULT_SEED, workers, kw)

    test = [one(p, s, "test") for s in SHIELDS for p in (*SCRIPTED, model)]
    train = [one(p, "ttc", "train") for p in ("nearest", "predictive", model)]
    ceilings = {pop: planner_ceiling.ceiling(20, "high", "ttc", pop) for pop in ("train", "test")}
    return {"model": model, "test": test, "train": train, "ceilings": ceilings}


def _mean(doc: dict, key: str) -> float:
    return doc["metrics"][key]["mean"]


def goals(study: dict) -> list[str]:
    """The issue's goals for the learned planner, per shield, each with its numbers."""
    model = study["model"]
    ceiling = study["ceilings"]["test"]["ceiling_targets_per_min"]
    lines = [
        "| shield | learned vs nearest | vs best scripted | of the ceiling | stops (learned / "
        "nearest) | contacts moving | human idle (learned / nearest) | human wait s (learned "
        "/ nearest) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for shield in SHIELDS:
        docs = {d["planner"]: d for d in study["test"] if d["shield"] == shield}
        m, n = docs[model], docs["nearest"]
        best = max(SCRIPTED, key=lambda p: _mean(docs[p], "targets_per_min"))
        tm, tn, tb = (_mean(d, "targets_per_min") for d in (m, n, docs[best]))
        paired = planners_report.paired_difference(m, n)
        lo, hi = paired["ci95"]
        contacts = sum(r["contacts_moving"] for r in m["per_episode"])

        def mark(ok: bool) -> str:
            return "met" if ok else "**not met**"

        lines.append(
            f"| `{shield}` | {100 * (tm / tn - 1):+.1f} % (paired {paired['mean']:+.2f} "
            f"[{lo:+.2f}, {hi:+.2f}]; goal +10 %: {mark(tm >= 1.10 * tn)}) "
            f"| {100 * (tm / tb - 1):+.1f} % over {best} (goal +5 %: {mark(tm >= 1.05 * tb)}) "
            f"| {100 * tm / ceiling:.0f} % | {_mean(m, 'n_stops'):.2f} / {_mean(n, 'n_stops'):.2f} "
            f"({mark(_mean(m, 'n_stops') <= _mean(n, 'n_stops'))}) | {contacts:.0f} "
            f"({mark(contacts == 0)}) | {_mean(m, 'human_idle_frac'):.3f} / "
            f"{_mean(n, 'human_idle_frac'):.3f} | {_mean(m, 'human_wait_s'):.1f} / "
            f"{_mean(n, 'human_wait_s'):.1f} |"
        )
    return lines


def gap(study: dict) -> list[str]:
    lines = [
        "| planner (ttc) | train population | test population | test minus train |",
        "|---|---|---|---|",
    ]
    test = {d["planner"]: d for d in study["test"] if d["shield"] == "ttc"}
    for d in study["train"]:
        a, b = _mean(d, "targets_per_min"), _mean(test[d["planner"]], "targets_per_min")
        lines.append(
            f"| {planners_report.label(d)} | {a:.2f} | {b:.2f} | "
            f"{b - a:+.2f} ({100 * (b / a - 1):+.1f} %) |"
        )
    return lines


def markdown(study: dict) -> str:
    c = study["ceilings"]
    out = [
        "# The learned planner on people it never met",
        "",
        "Written by `python -m ttc_gym.benchmarks.planners_study`. High interaction, seeds from "
        f"{DEFAULT_SEED} (the same people for every planner: differences are paired).",
        "",
        "## Ceiling",
        "",
        "| population | robot alone (s / token) | co-worker alone (s / token) "
        "| ceiling (targets / min) |",
        "|---|---|---|---|",
        *(
            f"| {pop} | {v['robot_s_per_token']:.2f} | {v['human_s_per_token']:.2f} | "
            f"{v['ceiling_targets_per_min']:.2f} |"
            for pop, v in c.items()
        ),
        "",
        "## Goals of the learned planner (test population)",
        "",
        *goals(study),
        "",
        "## Generalisation: train against test population",
        "",
        *gap(study),
        "",
        "## Every planner",
        "",
        planners_report.markdown(study["test"] + study["train"]),
    ]
    return "\n".join(out)


def _slim(doc: dict) -> dict:
    return {
        **{k: v for k, v in doc.items() if k != "per_episode"},
        "per_episode": [
            {"seed": r["seed"], "targets_per_min": r["targets_per_min"],
             "n_stops": r["n_stops"], "contacts_moving": r["contacts_moving"]}
            for r in doc["per_episode"]
        ],
    }  # fmt: skip


STORM_STOPS = 40  # an episode with more stops than this is a stop storm
STUCK_TPM = 10.0  # an episode filling fewer targets per minute than this is stuck


def compare(before: dict, after: dict) -> str:
    """Two studies side by side: for every planner, shield and population in both, targets
    per minute before and after, their paired difference on the seeds both ran (mean [95 %
    CI]), the mean and the largest number of stops, and the episodes of a stop storm (more
    than :data:`STORM_STOPS` stops) and stuck ones (under :data:`STUCK_TPM` targets per
    minute)."""

    def evaluations(study):
        return {
            (d["planner"], d["shield"], d.get("population", "train")): d
            for d in study["test"] + study["train"]
        }

    then, now = evaluations(before), evaluations(after)
    lines = [
        "# Two planners studies compared",
        "",
        "Targets per minute, mean of each study and paired difference (after - before on the "
        f"same seeds, [95 % CI]); stops per episode, mean (largest); storms: episodes with more "
        f"than {STORM_STOPS} stops; stuck: episodes under {STUCK_TPM:g} targets per minute.",
        "",
        "| planner | shield | population | episodes | targets / min before | after | paired "
        "difference | stops before | after | storms before / after | stuck before / after |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, doc in now.items():
        ref = then.get(key)
        diff = None if ref is None else planners_report.paired_difference(doc, ref)
        if diff is None:
            continue
        old, new = ({r["seed"]: r for r in d["per_episode"]} for d in (ref, doc))
        seeds = sorted(old.keys() & new.keys())
        tpm = [[d[s]["targets_per_min"] for s in seeds] for d in (old, new)]
        stops = [[d[s]["n_stops"] for s in seeds] for d in (old, new)]
        lo, hi = diff["ci95"]
        storms = [sum(v > STORM_STOPS for v in x) for x in stops]
        stuck = [sum(v < STUCK_TPM for v in x) for x in tpm]
        lines.append(
            f"| {key[0]} | `{key[1]}` | {key[2]} | {len(seeds)} | "
            f"{sum(tpm[0]) / len(seeds):.2f} | {sum(tpm[1]) / len(seeds):.2f} | "
            f"{diff['mean']:+.2f} [{lo:+.2f}, {hi:+.2f}] | "
            f"{sum(stops[0]) / len(seeds):.2f} ({max(stops[0]):.0f}) | "
            f"{sum(stops[1]) / len(seeds):.2f} ({max(stops[1]):.0f}) | "
            f"{storms[0]} / {storms[1]} | {stuck[0]} / {stuck[1]} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    p = Parser(
        prog="python -m ttc_gym.benchmarks.planners_study", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--model", default="ppo_ttc_high", help="a shipped model's name or a model.zip")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("docs") / "results")
    p.add_argument(
        "--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"),
        help="set two studies' planners_study.json side by side (no run)",
    )  # fmt: skip
    args = p.parse_args(argv)
    if args.compare:
        md = compare_files(
            args.compare, args.out, "planners_compare.md", "planners_study.json",
            {"test", "train"}, compare,
        )  # fmt: skip
        return {"compare": md}
    prepare_study(args.model, args.episodes, args.workers, args.out, check=model_path)
    study = run(args.model, args.episodes, args.workers)
    md = markdown(study)
    slim = {**study, **{k: [_slim(d) for d in study[k]] for k in ("test", "train")}}
    atomic_write_text(args.out / "planners_study.json", json.dumps(slim, indent=1) + "\n")
    atomic_write_text(args.out / "planners_study.md", md)
    figures = args.out.parent / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(
        figures / "planners_study.png",
        planners_report.figure(study["test"], study["ceilings"]["test"]["ceiling_targets_per_min"]),
    )
    print(md)
    return study


if __name__ == "__main__":
    main()
