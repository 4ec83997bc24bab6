"""What ``ttc-gym falsify`` writes for people: ``falsify.md`` (the worst cases against random
sampling's, the cell's confirmation) and ``falsify.png`` (the worst motion, top and side views)."""

from __future__ import annotations

import io

import numpy as np

from ttc_gym.sim.adversarial import simulate_motions

__all__ = ["figure", "markdown"]


def figure(shield, space, cfg, x, title: str, cell=None) -> bytes:
    """Top and side views of motion ``x`` in the simulator; the cell's replay (a
    :class:`~ttc_gym.sim.adversarial_cell.CellRun`, moved so its TCP starts at the origin)
    dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = simulate_motions(shield, space.decode(x[None, :]), cfg, record=0)
    rob, hand = r.robot_path, r.hand_path
    gap = np.linalg.norm(rob - hand, axis=1) - 2 * cfg.radius_m
    k = int(np.argmin(gap))
    stop = round(min(r.stop_time_s[0], cfg.horizon_s - cfg.dt_s) / cfg.dt_s)
    end = min(len(gap), k + 30)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    for ax, (i, j, name) in zip(axes, ((0, 1, "top view, x-y"), (0, 2, "side view, x-z")),
                                strict=True):  # fmt: skip
        ax.plot(hand[:end, i], hand[:end, j], "-", color="#d95f02", lw=1.5, label="hand centre")
        ax.plot(rob[:end, i], rob[:end, j], "-", color="#1b9e77", lw=3, label="robot centre")
        if cell is not None:  # the cell's TCP starts where the simulator's robot does
            c_end = min(len(cell.tcp_path_m), end)
            c_tcp, c_hand = (path[:c_end] - cell.tcp_path_m[0]
                             for path in (cell.tcp_path_m, cell.hand_path_m))  # fmt: skip
            ax.plot(c_hand[:, i], c_hand[:, j], "--", color="#7570b3", lw=1, label="hand, cell")
            ax.plot(c_tcp[:, i], c_tcp[:, j], "--", color="black", lw=1,
                    label="TCP, cell (Gen3 model)")  # fmt: skip
        ax.plot(hand[0, i], hand[0, j], "o", color="#d95f02", label="hand start")
        if stop < len(rob):
            ax.plot(rob[stop, i], rob[stop, j], "s", color="black", label="stop issued")
        for c, colour in ((rob[k], "#1b9e77"), (hand[k], "#d95f02")):
            ax.add_patch(plt.Circle((c[i], c[j]), cfg.radius_m, color=colour, alpha=0.3))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[i]} (m)")
        ax.set_ylabel(f"{'xyz'[j]} (m)")
        ax.set_title(f"{name}; spheres at the closest tick ({k * cfg.dt_s:.2f} s)", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def markdown(doc: dict) -> str:
    w, f, r = doc["worst"], doc["fastest_contact"], doc["random_baseline"]
    lines = [
        f"# Falsifying `{doc['shield']}` {doc['shield_params'] or ''}",
        "",
        f"{doc['evaluations']} motions by the search (a fifth screened at random, then CMA-ES "
        f"from the best, {doc['restarts']} runs) and "
        f"{r['evaluations']} drawn at random; hand starts at least "
        f"{doc['config']['min_start_gap_m']} m from the robot (surfaces), sensor latency "
        f"{doc['config']['sensor_latency_s']} s, robot at {doc['config']['nominal_speed_mps']} m/s "
        f"braking within {doc['config']['stopping_time_s']} s; "
        + (
            "no table."
            if doc["config"].get("table_below_m") is None
            else f"a table {doc['config']['table_below_m']} m under the robot's centre."
        ),
        "",
        "| method | min separation while moving (m) | fastest robot at a contact (m/s) "
        "| motions with a contact while moving |",
        "|---|---|---|---|",
        f"| CMA-ES | {w['min_separation_moving_m']:.4f} | "
        f"{(f or {}).get('contact_speed_mps', 0.0):.4f} | {doc['contacts_found']} |",
        f"| random | {r['min_separation_moving_m']:.4f} | {r['contact_speed_mps']:.4f} | "
        f"{r['contacts_found']} |",
        "",
        "The worst motion found (closest while moving):",
        "",
        "| parameter | value |",
        "|---|---|",
        *(f"| {k} | {v:.3f} |" for k, v in w["params"].items()),
        "",
    ]
    cell = doc.get("cell_confirmation")
    if cell:
        a, b = cell["segment_m"]
        lines += [
            f"In the MuJoCo cell (the Gen3 model from {a} to {b} m under the same shield, on the "
            "effector pair; the hand released once the TCP cruises):",
            "",
            "| motion | simulator: min separation moving (m) | cell: min separation moving (m) "
            "| simulator: robot at contact (m/s) | cell: TCP at contact (m/s) "
            "| cell: hand to any robot sphere (m) | stop at (s) | confirmed |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for name, c in cell["cases"].items():
            sim = c["simulator"]
            note = " (through the table)" if c["hand_below_table"] else ""
            lines.append(
                f"| {name.replace('_', ' ')}{note} | {sim['min_separation_moving_m']:.4f} | "
                f"{c['min_separation_moving_m']:.4f} | {sim['contact_speed_mps']:.3f} | "
                f"{c['contact_speed_mps']:.3f} | {c['body_min_separation_moving_m']:.4f} | "
                f"{c['stop_time_s']:.2f} | {'yes' if c['confirmed'] else 'no'} |"
            )
        lines += [
            "",
            "*confirmed*: the cell agrees with the simulator on whether the motion makes "
            "contact with the moving robot.",
            "",
        ]
    return "\n".join(lines)
