"""The suite's figure: productivity against safety per shield, the trade-off in one picture.

Two panels share the x axis, the episode's minimum hand-robot separation while the robot
moved (safety, right is safer); the y axes are productivity: targets filled per minute (left)
and the share of time the robot moved (middle). Each dot is an episode; the large marker is the
shield's mean with its 95 % CI on both axes. Episodes with a contact while the robot moved are
ringed in black. The third panel is the team's fluency (Hoffman 2019): per shield, the mean
share of time the robot was idle, the person was idle and both worked at once.
"""

from __future__ import annotations

import io
import textwrap

__all__ = ["frontier_png", "tradeoff_png"]

COLOURS = {"ttc": "#1b9e77", "iso": "#d95f02", "fuzzy_iso": "#7570b3", "none": "#777777"}
COLOURS |= {f"{k}_scaled": COLOURS[k] for k in ("ttc", "iso", "fuzzy_iso")}
LABELS = {"ttc": "TTC", "iso": "ISO", "fuzzy_iso": "Fuzzy ISO", "none": "no shield"}
LABELS |= {f"{k}_scaled": f"{LABELS[k]} scaled" for k in ("ttc", "iso", "fuzzy_iso")}


def tradeoff_png(rows: list[dict], stats: dict[str, dict], title: str) -> bytes:
    """The figure as PNG bytes; ``stats`` is :func:`~ttc_gym.benchmarks.suite.report.headline`'s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, all_axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    axes = all_axes[:2]
    axes[1].sharex(axes[0])
    panels = (
        ("targets_per_min", "targets filled / min", 1.0),
        ("time_moving_frac", "% time moving", 100.0),
    )
    for ax, (metric, label, scale) in zip(axes, panels, strict=True):
        for shield, st in stats.items():
            mine = [r for r in rows if r["shield"] == shield]
            x = [r["min_separation_moving_m"] for r in mine]
            y = [r[metric] * scale for r in mine]
            colour = COLOURS.get(shield, "black")
            ax.scatter(x, y, s=10, alpha=0.25, color=colour, linewidths=0)
            hit = [(a, b) for a, b, r in zip(x, y, mine, strict=True) if r["contacts_moving"]]
            if hit:
                ax.scatter(
                    *zip(*hit, strict=True),
                    s=22,
                    facecolors="none",
                    edgecolors="black",
                    linewidths=0.6,
                )
            sx, sy = st["min_separation_moving_m"], st[metric]
            ax.errorbar(
                sx["mean"],
                sy["mean"] * scale,
                xerr=[[sx["mean"] - sx["ci95"][0]], [sx["ci95"][1] - sx["mean"]]],
                yerr=[
                    [(sy["mean"] - sy["ci95"][0]) * scale],
                    [(sy["ci95"][1] - sy["mean"]) * scale],
                ],
                fmt="o",
                ms=8,
                color=colour,
                mec="black",
                capsize=3,
                label=f"{LABELS.get(shield, shield)} ({st['contacts_moving']} contacts moving)",
            )
        ax.axvline(0.0, color="black", lw=0.8, ls="--")
        ax.annotate(
            "contact",
            (0.0, 0.02),
            xycoords=("data", "axes fraction"),
            rotation=90,
            fontsize=7,
            ha="right",
            va="bottom",
        )
        ax.set_xlabel("minimum separation while the robot moved (m)  - safer →")
        ax.set_ylabel(f"{label}  - more productive →")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, loc="lower left")
    _fluency_panel(all_axes[2], stats)
    fig.suptitle(textwrap.fill(title, 120), fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    return buf.getvalue()


def _fluency_panel(ax, stats: dict[str, dict]) -> None:
    """Grouped bars: per shield, robot idle, human idle and concurrent activity (% of time)."""
    metrics = (
        ("robot_idle_frac", "robot idle"),
        ("human_idle_frac", "human idle"),
        ("concurrent_activity_frac", "concurrent activity"),
    )
    width = 0.8 / len(stats)
    for i, (shield, st) in enumerate(stats.items()):
        xs = [j + (i - (len(stats) - 1) / 2) * width for j in range(len(metrics))]
        means = [st[m]["mean"] * 100 for m, _ in metrics]
        err = [[(st[m]["mean"] - st[m]["ci95"][0]) * 100 for m, _ in metrics],
               [(st[m]["ci95"][1] - st[m]["mean"]) * 100 for m, _ in metrics]]  # fmt: skip
        ax.bar(xs, means, width, yerr=err, capsize=2, color=COLOURS.get(shield, "black"),
               label=LABELS.get(shield, shield))  # fmt: skip
    ax.set_xticks(range(len(metrics)), [label for _, label in metrics])
    ax.set_ylabel("% of the episode (mean, 95 % CI)")
    ax.set_title("fluency (Hoffman 2019)", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)


def frontier_png(summary: dict, title: str) -> bytes:
    """A sweep run's trade-off frontier as PNG bytes, from
    :func:`~ttc_gym.benchmarks.suite.report.sweep_summary`: a row of two panels per swept
    parameter, productivity (targets filled per minute, left; the share of time the robot
    moved, right) against safety (the minimum separation while the robot moved). One curve per
    shield through its values (labelled), a shield the parameter does not apply to as one hollow
    marker at its defaults; 95 % CIs on both axes of every point. Contacts while moving: a point
    with any is ringed in red and labelled with its count of episodes; the legend gives each
    shield's total (the table gives each point's rate with its Clopper-Pearson interval)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = summary["sweeps"]
    fig, axes = plt.subplots(
        len(sweeps), 2, figsize=(12, 4.4 * len(sweeps)), constrained_layout=True, squeeze=False
    )
    xm = "min_separation_moving_m"
    for row, entry in zip(axes, sweeps, strict=True):
        name = entry["parameter"].split(".", 1)[1]
        for ax, (ym, ys, ylabel) in zip(
            row,
            (("targets_per_min", 1.0, "targets filled / min"),
             ("time_moving_frac", 100.0, "% time moving")),
            strict=True,
        ):  # fmt: skip
            for shield in dict.fromkeys(p["shield"] for p in entry["points"]):
                pts = [p for p in entry["points"] if p["shield"] == shield]
                colour = COLOURS.get(shield, "black")
                x = [p[xm]["mean"] for p in pts]
                y = [p[ym]["mean"] * ys for p in pts]
                xerr = [[p[xm]["mean"] - p[xm]["ci95"][0] for p in pts],
                        [p[xm]["ci95"][1] - p[xm]["mean"] for p in pts]]  # fmt: skip
                yerr = [[(p[ym]["mean"] - p[ym]["ci95"][0]) * ys for p in pts],
                        [(p[ym]["ci95"][1] - p[ym]["mean"]) * ys for p in pts]]  # fmt: skip
                swept = pts[0]["value"] is not None
                hit = sum(p["episodes_with_person_contact_moving"] for p in pts)
                n = sum(p["episodes"] for p in pts)
                fmt = ("o--" if shield.endswith("_scaled") else "o-") if swept else "s"
                ax.errorbar(
                    x, y, xerr=xerr, yerr=yerr, fmt=fmt, ms=6 if swept else 8, color=colour,
                    mfc=colour if swept else "none", capsize=2, lw=1.2, alpha=0.9,
                    label=f"{LABELS.get(shield, shield)}" + ("" if swept else " (default)")
                    + f": contact moving in {hit}/{n} episodes",
                )  # fmt: skip
                for p, a, b in zip(pts, x, y, strict=True):
                    k = p["episodes_with_person_contact_moving"]
                    if k:
                        ax.scatter([a], [b], s=140, facecolors="none", edgecolors="red", lw=1.5)
                    if swept or k:
                        text = ("" if not swept else f"{p['value']}") + (f" ({k} hit)" if k else "")
                        ax.annotate(text, (a, b), textcoords="offset points", xytext=(4, 4),
                                    fontsize=7, color=colour)  # fmt: skip
            ax.set_ylabel(f"{ylabel}  - more productive →")
            ax.set_xlabel("minimum separation while the robot moved (m)  - safer →")
            ax.set_title(f"sweep of {name}", fontsize=9)
            ax.grid(alpha=0.3)
        row[0].legend(fontsize=7)
    fig.suptitle(textwrap.fill(title, 120), fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
