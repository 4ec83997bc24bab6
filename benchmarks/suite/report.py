"""The suite's numbers from its rows: the headline per shield, means and 95 % CIs per shield and
setting, and the Kruskal-Wallis and Dunn-Sidak comparisons between shields.

A *setting* is (human, interaction, planner): the shields are compared within one, on the same
seeds. The headline pools a shield's episodes over every setting of the run.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict

import numpy as np
from ttc_gym.benchmarks.suite.units import params_text

from ttc_gym.utils.stats import mean_ci95, rate_ci95, rate_upper95

__all__ = [
    "HEADLINE",
    "TESTED",
    "headline",
    "markdown",
    "paired",
    "per_setting",
    "statistics",
    "summarise",
    "sweep_markdown",
    "sweep_summary",
]

HEADLINE = (
    ("targets_per_min", "targets / min", 1.0, "{:.2f}"),
    ("time_moving_frac", "% time moving", 100.0, "{:.1f}"),
    ("n_stops", "stops / episode", 1.0, "{:.2f}"),
    ("min_separation_moving_m", "min separation moving (m)", 1.0, "{:.3f}"),
    ("episode_min_separation_m", "min separation (m)", 1.0, "{:.3f}"),
)
"""(metric, label, scale, format) of the mean-and-CI columns; contacts are counted apart."""

FLUENCY = (
    ("robot_idle_frac", "% robot idle", 100.0, "{:.1f}"),
    ("human_idle_frac", "% human idle", 100.0, "{:.1f}"),
    ("concurrent_activity_frac", "% concurrent activity", 100.0, "{:.1f}"),
    ("functional_delay_s", "functional delay (s)", 1.0, "{:.1f}"),
    ("human_wait_s", "human waits (s)", 1.0, "{:.1f}"),
)
"""The fluency metrics (Hoffman 2019; :mod:`ttc_gym.envs.metrics`), a table of their own."""

_SCALES = {m: (scale, fmt) for m, _, scale, fmt in HEADLINE + FLUENCY}
TESTED = (
    "targets_per_min",
    "time_moving_frac",
    "n_stops",
    "min_separation_moving_m",
    "episode_min_separation_m",
)
"""The metrics compared between shields (Kruskal-Wallis, then Dunn-Sidak)."""


def _stats(rows: list[dict]) -> dict:
    out = {m: mean_ci95([r[m] for r in rows]) for m, *_ in HEADLINE + FLUENCY}
    out["episodes"] = len(rows)
    out["arm_contacts_moving"] = int(sum(r["arm_contacts_moving"] for r in rows))
    out["contacts_stopped"] = int(
        sum(r["contacts_stopped"] + r["arm_contacts_stopped"] for r in rows)
    )
    out["contacts_moving"] = int(sum(r["contacts_moving"] for r in rows))
    out["episodes_with_contact_moving"] = int(sum(r["contacts_moving"] > 0 for r in rows))
    # the episodes in which the person (hand or arm) met the moving robot, and the 95 % upper
    # bound on that rate per episode (0 in n: about 3 / n)
    k = int(sum(r["contacts_moving"] + r["arm_contacts_moving"] > 0 for r in rows))
    out["episodes_with_person_contact_moving"] = k
    out["person_contact_rate_moving_upper95"] = rate_upper95(k, len(rows))
    out["closest_moving_m"] = float(min(r["min_separation_moving_m"] for r in rows))
    out["completed"] = int(sum(r["completion_time_s"] is not None for r in rows))
    return out


def _setting(r: dict) -> tuple[str, str, str]:
    return (r["human"], r["interaction"], r["planner"])


def _group(rows, key) -> dict:
    groups: dict = defaultdict(list)
    for r in rows:
        groups[key(r)].append(r)
    return groups


def _shield_order(rows) -> list[str]:
    from ttc_gym.safety import ALL_SHIELD_NAMES

    present = {r["shield"] for r in rows}
    return [s for s in ALL_SHIELD_NAMES if s in present]


def headline(rows: list[dict]) -> dict[str, dict]:
    """Per shield, pooled over the run's settings."""
    groups = _group(rows, lambda r: r["shield"])
    return {s: _stats(groups[s]) for s in _shield_order(rows)}


def per_setting(rows: list[dict]) -> dict[tuple, dict[str, dict]]:
    """Per setting (human, interaction, planner), per shield."""
    out = {}
    for setting, group in _group(rows, _setting).items():
        by_shield = _group(group, lambda r: r["shield"])
        out[setting] = {s: _stats(by_shield[s]) for s in _shield_order(group)}
    return out


def statistics(rows: list[dict]) -> list[dict]:
    """Per setting with two or more shields and per metric of :data:`TESTED`: Kruskal-Wallis H
    and p between the shields, and Dunn's pairwise p-values with the Sidak adjustment."""
    import scikit_posthocs as sp
    from scipy.stats import kruskal

    out = []
    for setting, group in _group(rows, _setting).items():
        shields = _shield_order(group)
        if len(shields) < 2:
            continue
        by_shield = _group(group, lambda r: r["shield"])
        for metric in TESTED:
            samples = [np.array([r[metric] for r in by_shield[s]], dtype=float) for s in shields]
            entry = {"setting": list(setting), "metric": metric, "shields": shields}
            if np.ptp(np.concatenate(samples)) == 0:  # all equal: nothing to rank
                entry |= {"H": 0.0, "p": 1.0, "dunn_sidak": None}
            else:
                h, p = kruskal(*samples)
                with warnings.catch_warnings():  # Sidak's log1p(-p) at p = 1 is -inf: harmless
                    warnings.simplefilter("ignore", RuntimeWarning)
                    dunn = sp.posthoc_dunn(samples, p_adjust="sidak").to_numpy()
                entry |= {"H": float(h), "p": float(p), "dunn_sidak": dunn.tolist()}
            out.append(entry)
    return out


def paired(rows: list[dict], reference: str = "ttc") -> list[dict]:
    """``reference`` against each other shield on the same episodes: the units that differ only
    by the shield (same setting, same seed) are paired, over every setting of the run. Per
    metric of :data:`TESTED`: the mean paired difference (reference minus other) with its 95 %
    t-interval, and the Wilcoxon signed-rank p (zero differences dropped; 1 when all are zero).
    """
    from scipy.stats import wilcoxon

    def key(r):
        return (*_setting(r), r["seed"])

    by_shield = _group(rows, lambda r: r["shield"])
    if reference not in by_shield:
        return []
    ref = {key(r): r for r in by_shield[reference]}
    out = []
    for other in _shield_order(rows):
        if other == reference:
            continue
        mine = {key(r): r for r in by_shield[other]}
        common = sorted(set(ref) & set(mine))
        if len(common) < 2:
            continue
        for metric in TESTED:
            d = np.array([ref[k][metric] - mine[k][metric] for k in common], dtype=float)
            p = 1.0 if not np.any(d) else float(wilcoxon(d, zero_method="wilcox").pvalue)
            out.append(
                {
                    "reference": reference,
                    "other": other,
                    "metric": metric,
                    "pairs": len(common),
                    "diff": mean_ci95(d),
                    "wilcoxon_p": p,
                }
            )
    return out


def _cell(stat: dict, scale: float, fmt: str) -> str:
    if stat["mean"] is None:
        return "-"
    lo, hi = stat["ci95"]
    return (
        f"{fmt.format(stat['mean'] * scale)} [{fmt.format(lo * scale)}, {fmt.format(hi * scale)}]"
    )


def _table(per_shield: dict[str, dict]) -> list[str]:
    head = ["shield", "episodes"] + [label for _, label, *_ in HEADLINE]
    head += ["contacts while moving (episodes)", "person contact rate moving, 95 % bound"]
    head += ["closest while moving (m)", "tray filled"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for shield, st in per_shield.items():
        cells = [shield, str(st["episodes"])]
        cells += [_cell(st[m], scale, fmt) for m, _, scale, fmt in HEADLINE]
        cells += [
            f"{st['contacts_moving']} ({st['episodes_with_contact_moving']})",
            f"<= {100 * st['person_contact_rate_moving_upper95']:.2f} %",
            f"{st['closest_moving_m']:.3f}",
            f"{st['completed']}/{st['episodes']}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _fluency_table(per_shield: dict[str, dict]) -> list[str]:
    head = ["shield", *(label for _, label, *_ in FLUENCY)]
    head += ["arm contacts while moving", "contacts while stopped (hand + arm)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for shield, st in per_shield.items():
        cells = [shield] + [_cell(st[m], scale, fmt) for m, _, scale, fmt in FLUENCY]
        cells += [str(st["arm_contacts_moving"]), str(st["contacts_stopped"])]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _p(p: float) -> str:
    return "< 1e-4" if p < 1e-4 else f"{p:.4f}"


def summarise(rows: list[dict]) -> dict:
    """Every number of the run, once (what ``stats.json`` holds and ``summary.md`` shows):
    ``headline``, ``per_setting`` (a list of ``{"setting", "shields"}``), ``paired`` and
    ``statistics``."""
    return {
        "headline": headline(rows),
        "per_setting": [{"setting": list(k), "shields": v} for k, v in per_setting(rows).items()],
        "paired": paired(rows),
        "statistics": statistics(rows),
    }


def markdown(summary: dict, title: str) -> str:
    """``summary.md`` from :func:`summarise`: the headline, the table of every setting, the
    comparisons."""
    lines = [
        f"# {title}",
        "",
        "Mean [95 % CI] over episodes; contacts are counted (episodes with one in brackets). "
        "Separations are between surfaces (negative: the hand inside a robot sphere); "
        "*moving*: over the ticks the robot's TCP moved. The contact rate bound: with a contact "
        "of the person (hand or arm) with the moving robot in k of n episodes, the one-sided "
        "95 % upper bound on that rate per episode (Clopper-Pearson; for k = 0 about 3 / n, "
        "the rule of three).",
        "",
    ]
    lines += ["## Per shield (all settings pooled)", "", *_table(summary["headline"]), ""]
    lines += [
        "Fluency (Hoffman 2019) and the arm's contacts, same episodes:",
        "",
        *_fluency_table(summary["headline"]),
        "",
    ]
    settings = summary["per_setting"]
    if len(settings) > 1:
        for entry in sorted(settings, key=lambda e: e["setting"]):
            human, interaction, planner = entry["setting"]
            lines += [f"## human {human}, {interaction} interaction, planner {planner}", ""]
            lines += [*_table(entry["shields"]), "", *_fluency_table(entry["shields"]), ""]
    pairs, stats = summary["paired"], summary["statistics"]
    if pairs:
        lines += [
            "## TTC against each shield on the same episodes (paired by setting and seed)",
            "",
            "| metric | TTC minus | pairs | mean difference [95 % CI] | Wilcoxon p |",
            "|---|---|---|---|---|",
        ]
        for e in pairs:
            scale, fmt = _SCALES[e["metric"]]
            lines.append(
                f"| {e['metric']} | {e['other']} | {e['pairs']} | "
                f"{_cell(e['diff'], scale, fmt)} | {_p(e['wilcoxon_p'])} |"
            )
        lines.append("")
    if stats:
        lines += [
            "## Between shields: Kruskal-Wallis, then Dunn's test (Sidak-adjusted p)",
            "",
            "| setting | metric | H | p | pairs with p < 0.05 |",
            "|---|---|---|---|---|",
        ]
        for e in stats:
            pairs = []
            if e["dunn_sidak"] is not None:
                sh = e["shields"]
                for i in range(len(sh)):
                    for j in range(i + 1, len(sh)):
                        p = e["dunn_sidak"][i][j]
                        if not math.isnan(p) and p < 0.05:
                            pairs.append(f"{sh[i]}-{sh[j]} ({_p(p)})")
            lines.append(
                f"| {' / '.join(e['setting'])} | {e['metric']} | {e['H']:.1f} | {_p(e['p'])} | "
                f"{', '.join(pairs) or '-'} |"
            )
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"


def _point(rows: list[dict]) -> dict:
    out = _stats(rows)
    out["person_contact_rate_moving"] = rate_ci95(
        out["episodes_with_person_contact_moving"], len(rows)
    )
    return out


def sweep_summary(rows: list[dict], sweeps) -> dict:
    """A sweep run's numbers (``stats.json``): per swept parameter, its points, one per shield
    and value (pooled over the run's settings), each with the numbers of :func:`headline` and
    the person's contact rate while moving with its two-sided 95 % interval; a shield the
    parameter does not apply to is one point at its defaults (``value`` None)."""
    groups = _group(rows, lambda r: (r["shield"], r["params"]))
    out = []
    for sweep in sweeps:
        points = []
        for shield in _shield_order(rows):
            cases = (
                [(v, sweep.params(shield, v)) for v in sweep.values]
                if shield in sweep.shields
                else [(None, ())]
            )
            for value, params in cases:
                if group := groups.get((shield, params_text(params))):
                    points.append({"shield": shield, "value": value, **_point(group)})
        out.append({"parameter": sweep.name, "values": list(sweep.values), "points": points})
    return {"sweeps": out}


def sweep_markdown(summary: dict, title: str) -> str:
    """``summary.md`` of a sweep run, from :func:`sweep_summary`: a table per parameter."""
    lines = [
        f"# {title}",
        "",
        "One parameter varied at a time, every other at its default; a shield the parameter "
        "does not apply to runs once at its defaults (*default*). Mean [95 % CI] over "
        "episodes, pooled over the run's settings; the contact rate is the share of episodes "
        "in which the person (hand or arm) met the moving robot, with its two-sided 95 % "
        "Clopper-Pearson interval.",
        "",
    ]
    head = ["shield", "value", "episodes", *(label for _, label, *_ in HEADLINE[:4])]
    head += ["contacts while moving (episodes)", "person contact rate moving [95 % CI]"]
    head += ["closest while moving (m)", "tray filled"]
    for entry in summary["sweeps"]:
        lines += [f"## {entry['parameter']} = {', '.join(map(str, entry['values']))}", ""]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for pt in entry["points"]:
            rate = pt["person_contact_rate_moving"]
            cells = [pt["shield"], "default" if pt["value"] is None else str(pt["value"])]
            cells.append(str(pt["episodes"]))
            cells += [_cell(pt[m], scale, fmt) for m, _, scale, fmt in HEADLINE[:4]]
            cells += [
                f"{pt['contacts_moving']} ({pt['episodes_with_contact_moving']})",
                f"{100 * rate['mean']:.1f} % [{100 * rate['ci95'][0]:.1f}, "
                f"{100 * rate['ci95'][1]:.1f}]",
                f"{pt['closest_moving_m']:.3f}",
                f"{pt['completed']}/{pt['episodes']}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"
