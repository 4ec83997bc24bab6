"""``ttc-gym falsify``: search for the hand motions that bring the moving robot closest to the
person, and that hit it fastest, under one shield; beside it, random sampling with the same
budget; then the worst motions found played in the MuJoCo cell.

    ttc-gym falsify --shield NAME [--shield-param NAME=V ...] [--budget N] [--popsize P]
                    [--seed S] [--min-start-gap-m G] [--sensor-latency-s L]
                    [--table-below-m T] [--workers N | --ray ADDRESS] [--no-cell]
                    [--out DIR] [--no-progress]

The motions are :class:`~ttc_gym.humans.adversary.HandMotionSpace` (a start, a velocity, a
switch to a new velocity aimed at where the robot then is, within 2.0 m/s and 40 m/s^2); the
simulator is :mod:`~ttc_gym.sim.adversarial` (the robot brakes within ``stopping_time_s``,
vectorised over a population; the hand slides on a table ``--table-below-m`` under the robot,
the cell's 0.10 m by default, never through it). The search screens a fifth of its budget at
random, then runs four CMA-ES runs (Hansen's ``cma``) from the best screened motions,
minimising ``min separation while moving - 10 x robot speed at contact``: once in contact,
faster first, then deeper.
Random sampling draws the same number of motions uniformly
(:mod:`~ttc_gym.benchmarks.falsify_search`). The worst motion of each (the closest while
moving, and the search's fastest contact) is then played in the MuJoCo cell
(:mod:`~ttc_gym.sim.adversarial_cell`: the Gen3 model on a 0.95 m segment under the same
shield), which confirms or refutes it; ``--no-cell`` skips that.

The work runs as units on a local pool of ``--workers`` processes (default: all cores) or, with
``--ray ADDRESS``, as Ray tasks on a cluster; the numbers are the same either way, and the same
for the same seed. Writes into ``--out`` (default ``results/falsify/<shield>``): ``units.jsonl``
(each finished unit, as it finishes: a rerun into the same folder goes on from there; Ctrl-C
keeps them, exit code 130), ``falsify.json``, ``falsify.md`` and ``falsify.png`` (the worst
motion found, top and side views, the cell's replay dashed). Bad arguments: a one-line error,
exit code 2, nothing written.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from ttc_gym.benchmarks.falsify_report import figure, markdown
from ttc_gym.benchmarks.falsify_search import (
    CMA_RUNS,
    FalsifyRun,
    UnitLog,
    UnitLogError,
    cma_units,
    evaluate,
    first_units,
    merge,
    run_falsify_unit,
    screen_starts,
)
from ttc_gym.benchmarks.suite.runner import connect_ray_or_exit, default_workers, run_units
from ttc_gym.benchmarks.suite.sweep import parse_value

from ttc_gym.humans.adversary import HandMotion, HandMotionSpace
from ttc_gym.safety import ALL_SHIELD_NAMES, make_shield
from ttc_gym.sim.adversarial import AdversaryConfig
from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail

__all__ = ["main"]


def parse_args(argv):
    p = Parser(
        prog="ttc-gym falsify",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[2:]),
    )
    p.add_argument("--shield", required=True, metavar="NAME", help=f"of {list(ALL_SHIELD_NAMES)}")
    p.add_argument(
        "--shield-param",
        action="append",
        default=[],
        metavar="NAME=V",
        help="a shield parameter (ttstop_s=1.0, intrusion_m=0.3 ...); repeatable",
    )
    p.add_argument("--budget", type=int, default=4000, help="motions per method (default 4000)")
    p.add_argument("--popsize", type=int, default=40, help="CMA-ES population (default 40)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument(
        "--min-start-gap-m",
        type=float,
        default=0.02,
        help="the hand's closest start to the robot, surfaces, m (default 0.02)",
    )
    p.add_argument("--sensor-latency-s", type=float, default=0.0,
                   help="the shield sees the hand this late, s (default 0, the env's)")  # fmt: skip
    p.add_argument(
        "--table-below-m",
        type=float,
        default=0.10,
        help="a table this far under the robot's centre, which the hand cannot pass, m (default "
        "0.10, the cell's; inf: no table, the chapter's free space)",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local processes (default: all cores)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster: auto or HOST:PORT")
    p.add_argument("--no-cell", action="store_true", help="no confirmation in the MuJoCo cell")
    p.add_argument("--out", type=Path, help="output folder (default results/falsify/<shield>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def _check(args) -> FalsifyRun:
    """Every argument checked before anything is written; the run they define."""
    if args.shield not in ALL_SHIELD_NAMES:
        fail(f"unknown shield {args.shield!r}: --shield takes {list(ALL_SHIELD_NAMES)}")
    params = {}
    for text in args.shield_param:
        name, sep, value = text.partition("=")
        if not sep or not name or not value:
            fail(f"--shield-param takes NAME=V, got {text!r}")
        params[name.strip()] = parse_value(value.strip())
    try:
        make_shield(args.shield, **params)
    except ValueError as exc:
        fail(f"--shield-param: {exc}")
    if args.popsize < 4:
        fail(f"--popsize must be >= 4, got {args.popsize}")
    if args.budget < 2 * args.popsize:
        fail(f"--budget must be at least 2 x --popsize ({2 * args.popsize}), got {args.budget}")
    if args.seed < 0:
        fail(f"--seed must be >= 0, got {args.seed}")
    try:
        HandMotionSpace(args.min_start_gap_m)
    except ValueError as exc:
        fail(f"--{exc}".replace("min_start_gap_m", "min-start-gap-m", 1))
    try:
        cfg = AdversaryConfig(sensor_latency_s=args.sensor_latency_s)
        if abs(cfg.latency_ticks * cfg.dt_s - args.sensor_latency_s) > 1e-9:
            raise ValueError(
                f"sensor_latency_s must be a whole number of {cfg.dt_s} s ticks, "
                f"got {args.sensor_latency_s}"
            )
    except ValueError as exc:
        fail(f"--sensor-latency-s: {exc}")
    try:
        AdversaryConfig(table_below_m=args.table_below_m)
    except ValueError as exc:
        fail(f"--{exc}".replace("table_below_m", "table-below-m", 1))
    if args.workers is not None and args.ray is not None:
        fail("--workers and --ray exclude each other (Ray schedules one CPU per unit)")
    if args.workers is not None and args.workers < 1:
        fail(f"--workers must be >= 1, got {args.workers}")
    args.out = args.out or Path("results/falsify") / args.shield
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    return FalsifyRun(
        args.shield,
        tuple(sorted(params.items())),
        args.budget,
        args.popsize,
        args.seed,
        args.min_start_gap_m,
        args.sensor_latency_s,
        None if np.isinf(args.table_below_m) else args.table_below_m,
    )


def _run_phase(units, log: UnitLog, bar, workers: int, ray: bool) -> bool:
    """Run the units ``log`` lacks; False when interrupted (what finished is on disk)."""
    todo = [u for u in units if u.key not in log.results]
    bar.update(sum(u.size for u in units) - sum(u.size for u in todo))

    def on_row(unit, result) -> None:
        log.append(unit.key, result)
        bar.update(unit.size)

    report = run_units(todo, on_row, workers=workers, ray=ray, fn=run_falsify_unit)
    if report.failures:
        f = report.failures[0]
        fail(f"unit {f.unit.key} failed twice: {f.error} (finished units kept in {log.path})")
    return not report.interrupted


def _report_case(shield, space, cfg, x) -> dict | None:
    if x is None:
        return None
    out = evaluate(shield, space, np.asarray(x)[None, :], cfg)
    return {
        "min_separation_moving_m": float(out["min_sep"][0]),
        "contact_speed_mps": float(out["contact_speed"][0]),
        "params": space.decode(np.asarray(x)[None, :]).at(0),
    }


def _confirm(run: FalsifyRun, cases: dict[str, dict | None]) -> tuple[dict, dict]:
    """Each case played in the cell: the JSON part and the cell runs (for the figure)."""
    from ttc_gym.sim.adversarial_cell import SEGMENT_M, CellStage

    shield, _, cfg = run.make()
    stage = CellStage(shield, cfg)
    doc, runs = {"segment_m": [list(p) for p in SEGMENT_M], "cases": {}}, {}
    for name, case in cases.items():
        if case is None:
            continue
        r = stage.run(HandMotion.one(case["params"]))
        runs[name] = r
        sim_contact = case["contact_speed_mps"] > 0.0
        doc["cases"][name] = {
            "simulator": {k: case[k] for k in ("min_separation_moving_m", "contact_speed_mps")},
            "min_separation_moving_m": r.min_separation_moving_m,
            "contact_speed_mps": r.contact_speed_mps,
            "body_min_separation_moving_m": r.body_min_separation_moving_m,
            "body_contact_speed_mps": r.body_contact_speed_mps,
            "stop_time_s": r.stop_time_s,
            "hand_below_table": r.hand_below_table,
            "confirmed": sim_contact == (r.contact_speed_mps > 0.0),
        }
    return doc, runs


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    run = _check(args)
    out = args.out
    try:
        log = UnitLog(out / "units.jsonl", run)
    except UnitLogError as exc:
        fail(f"--out {out}: {exc}")
    ray = connect_ray_or_exit(args.ray)
    workers = args.workers or default_workers()
    try:
        out.mkdir(parents=True, exist_ok=True)
        log.open()
    except OSError as exc:
        fail(f"cannot write into --out {out}: {exc.strerror or exc}")

    from tqdm import tqdm

    t0 = time.perf_counter()
    phase1 = first_units(run)
    with tqdm(total=2 * run.budget, unit="motion", file=sys.stderr, disable=args.no_progress,
              dynamic_ncols=True) as bar:  # fmt: skip
        try:
            done = _run_phase(phase1, log, bar, workers, ray)
            if done:
                phase2 = cma_units(run, screen_starts(run, log.results))
                done = _run_phase(phase2, log, bar, workers, ray)
        finally:
            log.close()
    if not done:
        print(f"interrupted: {len(log.results)} units on disk in {log.path}; run the same "
              "command to go on", file=sys.stderr)  # fmt: skip
        return 130
    searched = merge(phase1 + phase2, log.results, ("screen", "cma"))
    sampled = merge(phase1, log.results, ("random",))
    shield, space, cfg = run.make()
    doc = {
        "shield": run.shield,
        "shield_params": dict(run.shield_params),
        "evaluations": searched.n,
        "search": f"random screening (a fifth), then {CMA_RUNS} CMA-ES runs (cma) from the best "
        "screened",
        "restarts": searched.restarts,
        "worst": _report_case(shield, space, cfg, searched.x_sep),
        "fastest_contact": _report_case(shield, space, cfg, searched.x_speed),
        "contacts_found": searched.contacts,
        "random_baseline": {
            "evaluations": sampled.n,
            "min_separation_moving_m": sampled.sep,
            "contact_speed_mps": sampled.speed,
            "contacts_found": sampled.contacts,
            "worst": _report_case(shield, space, cfg, sampled.x_sep),
        },
        "config": {
            **{k: v for k, v in run.as_dict().items() if k not in ("shield", "shield_params")},
            "nominal_speed_mps": cfg.nominal_speed_mps,
            "stopping_time_s": cfg.stopping_time_s,
            "moving_threshold_mps": cfg.moving_threshold_mps,
            "horizon_s": cfg.horizon_s,
            "cma": _version("cma"),
            "numpy": np.__version__,
        },
        "cell_confirmation": None,
        "backend": f"ray {args.ray}" if ray else f"local pool, {workers} workers",
        "wall_s": None,
    }
    cell_runs = {}
    if not args.no_cell:
        cases = {"worst": doc["worst"], "fastest_contact": doc["fastest_contact"],
                 "random_worst": doc["random_baseline"]["worst"]}  # fmt: skip
        doc["cell_confirmation"], cell_runs = _confirm(run, cases)
    doc["wall_s"] = time.perf_counter() - t0
    text = markdown(doc)
    setting = "".join(f", {k} = {v}" for k, v in run.shield_params)
    table = "no table" if run.table_below_m is None else f"table {run.table_below_m} m below"
    title = (
        f"worst motion found for {run.shield}{setting} (start >= {run.min_start_gap_m} m, "
        f"{table}): min separation while moving {searched.sep:.3f} m, robot at "
        f"{doc['worst']['contact_speed_mps']:.3f} m/s at contact"
    )
    png = figure(shield, space, cfg, searched.x_sep, title, cell_runs.get("worst"))
    try:
        atomic_write_text(out / "falsify.json", json.dumps(doc, indent=2) + "\n")
        atomic_write_text(out / "falsify.md", text)
        atomic_write_bytes(out / "falsify.png", png)
    except OSError as exc:
        fail(f"cannot write into --out {out}: {exc.strerror or exc}")
    sys.stdout.write(text)
    return 0


def _version(dist: str) -> str:
    from importlib.metadata import version

    return version(dist)


if __name__ == "__main__":
    from ttc_gym.benchmarks.cli import exit_with

    exit_with(main())
