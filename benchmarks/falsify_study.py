"""The falsification of every shield, as the README reports it: ``ttc-gym falsify`` for each
shield and setting of :data:`CASES`, at two bounds on the hand's start, in one table each.

    python -m ttc_gym.benchmarks.falsify_study [--budget 4000] [--seed 0] [--workers N]
                                               [--out results/falsify_study] [--no-progress]

Each case runs into a folder of its own, ``--out/gap<G>_table<T>/<shield>[_<param>_<value>]/``,
with every file of ``ttc-gym falsify`` (so a rerun goes on where it stopped, and a finished
case is only reported again); the study writes ``--out/falsify_study.md``, the tables of
``docs/results/falsify.md``. The README's figures ``docs/figures/falsify_ttc.png`` and
``falsify_iso.png`` are the ``falsify.png`` of ``gap0.5_table0.1/ttc`` and ``.../iso``. About
five minutes on 2 cores at the default budget.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ttc_gym.benchmarks import falsify

from ttc_gym.utils.cli import Parser, atomic_write_text, fail

__all__ = ["CASES", "main", "markdown"]

_STOP_ONLY = ("ttc", "iso", "fuzzy_iso")
_SCALED = ("ttc_scaled", "iso_scaled", "fuzzy_iso_scaled")
CASES: dict[tuple[float, float | None], tuple[tuple[str, tuple[tuple[str, float], ...]], ...]] = {
    (0.5, 0.10): (
        ("none", ()),
        ("ttc", ()),
        ("ttc", (("ttstop_s", 1.0),)),
        ("ttc", (("ttstop_s", 2.0),)),
        ("ttc", (("ttstop_s", 4.0),)),
        ("ttc_scaled", ()),
        ("iso", ()),
        ("iso", (("reaction_time_s", 1.0),)),
        ("iso", (("reaction_time_s", 2.0),)),
        ("iso", (("reaction_time_s", 3.0),)),
        ("iso", (("stopping_time_s", 1.0),)),
        ("iso", (("intrusion_m", 0.3),)),
        ("iso", (("intrusion_m", 0.4),)),
        ("iso", (("intrusion_m", 0.5),)),
        ("iso", (("intrusion_m", 0.7),)),
        ("iso_scaled", ()),
        ("fuzzy_iso", ()),
        ("fuzzy_iso_scaled", ()),
    ),
    (0.02, 0.10): (
        ("none", ()),
        *((name, ()) for name in _STOP_ONLY + _SCALED),
        ("iso", (("intrusion_m", 0.6),)),
        ("iso", (("reaction_time_s", 2.0),)),
        ("ttc", (("ttstop_s", 2.0),)),
    ),
    (0.5, None): (("none", ()), *((name, ()) for name in _STOP_ONLY)),
}
"""Per (bound on the hand's start (m, surfaces), the table under the robot's centre (m; None:
none, the chapter's free space)): the shields and their settings."""


def _folder(out: Path, gap: float, table: float | None, shield: str, params) -> Path:
    tail = "".join(f"_{k}_{v}" for k, v in params)
    return out / f"gap{gap}_table{table or 'none'}" / f"{shield}{tail}"


def _label(shield: str, params) -> str:
    return f"`{shield}`" + "".join(f", {k} = {v}" for k, v in params)


def parse_args(argv):
    p = Parser(
        prog="python -m ttc_gym.benchmarks.falsify_study",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--budget", type=int, default=4000, help="motions per method (default 4000)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--workers", type=int, help="local processes per case (default: all cores)")
    p.add_argument("--out", type=Path, default=Path("results/falsify_study"), help="folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.budget < 80:
        fail(f"--budget must be at least 80 (2 x the population of 40), got {args.budget}")
    if args.workers is not None and args.workers < 1:
        fail(f"--workers must be >= 1, got {args.workers}")
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    docs: dict[tuple, list[tuple[str, dict]]] = {}
    for (gap, table), cases in CASES.items():
        docs[gap, table] = rows = []
        for shield, params in cases:
            folder = _folder(args.out, gap, table, shield, params)
            argv_case = ["--shield", shield, "--budget", str(args.budget), "--seed", str(args.seed)]
            argv_case += ["--min-start-gap-m", str(gap), "--out", str(folder)]
            argv_case += ["--table-below-m", "inf" if table is None else str(table)]
            argv_case += [f"--shield-param={k}={v}" for k, v in params]
            argv_case += ["--workers", str(args.workers)] if args.workers else []
            argv_case += ["--no-progress"] if args.no_progress else []
            print(f"falsify {' '.join(argv_case)}", file=sys.stderr)
            code = _quiet(falsify.main, argv_case)
            if code != 0:
                return code
            rows.append((_label(shield, params), json.loads((folder / "falsify.json").read_text())))
    text = markdown(docs, args.budget, args.seed)
    atomic_write_text(args.out / "falsify_study.md", text)
    sys.stdout.write(text)
    return 0


def _quiet(fn, argv) -> int:
    """``fn(argv)`` with its printed report kept off the study's standard output."""
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        return fn(argv)


def _cell(doc: dict, case: str, key: str, fmt: str) -> str:
    c = ((doc.get("cell_confirmation") or {}).get("cases") or {}).get(case)
    if c is None:
        return "-"
    flag = "" if c["confirmed"] else " (refuted)"
    flag += " (through the table)" if c["hand_below_table"] else ""
    return f"{c[key]:{fmt}}{flag}"


def markdown(docs: dict[tuple, list[tuple[str, dict]]], budget: int, seed: int) -> str:
    lines = [
        "# Falsifying the shields: the worst hand motions found",
        "",
        f"`ttc-gym falsify --shield NAME [--shield-param ...] --budget {budget} --seed {seed}` "
        f"({budget} motions for the search, {budget} at random; the robot at 0.2 m/s braking "
        "within 0.25 s, no sensor latency, the two-sphere simulator `ttc_gym.sim.adversarial`), "
        "made by `python -m ttc_gym.benchmarks.falsify_study`. Then the search's worst motion "
        "(the closest while moving) and its fastest contact played in the MuJoCo cell "
        "(`ttc_gym.sim.adversarial_cell`: the Gen3 model on a 0.95 m segment, the same "
        "shield on the effector pair).",
        "",
    ]
    first = next(iter(docs.values()))[0][1]["config"]
    for (gap, table), rows in docs.items():
        what = "the default bound" if gap == 0.02 else f"`--min-start-gap-m {gap}`"
        where = (
            "no table (`--table-below-m inf`: the chapter's free space)"
            if table is None
            else f"a table {table} m under the robot's centre (the cell's, the default)"
        )
        lines += [
            f"## A hand that starts at least {gap} m from the robot ({what}); {where}",
            "",
            "| shield | search: min separation moving (m) | search: fastest robot at contact "
            "(m/s) | search: motions with contact | random: min separation moving (m) | "
            "random: fastest robot at contact (m/s) | random: motions with contact | "
            "cell: the worst's min separation (m) | cell: the fastest contact's TCP speed "
            "(m/s) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for label, d in rows:
            w, f, r = d["worst"], d["fastest_contact"], d["random_baseline"]
            lines.append(
                f"| {label} | {w['min_separation_moving_m']:.4f} | "
                f"{(f or {}).get('contact_speed_mps', 0.0):.3f} | {d['contacts_found']} | "
                f"{r['min_separation_moving_m']:.4f} | {r['contact_speed_mps']:.3f} | "
                f"{r['contacts_found']} | "
                f"{_cell(d, 'worst', 'min_separation_moving_m', '.4f')} | "
                f"{_cell(d, 'fastest_contact', 'contact_speed_mps', '.3f')} |"
            )
        lines.append("")
    lines += [
        "Negative separations: the spheres overlap (-0.1 m: centres together). *fastest robot at "
        "contact*: the robot's speed at the first tick of a contact while it moved (0.2 m/s: the "
        "shield had not slowed it at all). *refuted*: the cell disagrees with the simulator on "
        "whether the motion makes contact; *through the table*: the hand passed below the "
        "table's top on its way (the simulator has no table).",
        "",
        f"Made with cma {first['cma']} and NumPy {first['numpy']} (CMA-ES's path, and so the "
        "search's exact numbers, depend on the cma release).",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    from ttc_gym.benchmarks.cli import exit_with

    exit_with(main())
