"""``ttc-gym bench``: the shield benchmark suite, on this machine or on a Ray cluster.

    ttc-gym bench [--quick | --full] [--shields ...] [--humans ...] [--interaction ...]
                  [--planners ...] [--episodes N] [--seed S] [--max-episode-s T]
                  [--sweep NAME=V1,V2,... ...] [--population train|test]
                  [--workers N | --ray ADDRESS] [--out DIR] [--no-progress]

Runs the matrix shields x humans x interaction levels x planners x seeds of ``TrayCollab-v0``,
one work unit per episode (episode ``i`` of every setting and shield uses seed ``S + i``, so
the shields are compared on the same episodes), and writes into ``--out``:

- ``episodes.csv``: one row per episode (the unit and the env's metrics), appended as each
  finishes; a rerun into the same folder skips the units it holds (resume);
- ``summary.md``: the headline per shield, mean and 95 % CI per shield and setting, TTC against
  each other shield paired on the same episodes (mean difference, CI, Wilcoxon signed-rank), and
  the Kruskal-Wallis and Dunn-Sidak comparisons between shields per setting (also printed);
- ``stats.json``: the same numbers; ``tradeoff.png``: productivity against safety per shield;
  ``run.json``: the settings, the wall time and any unit that failed twice.

With ``--sweep NAME=V1,V2,...`` (repeatable, one parameter at a time) the matrix runs once per
value of a shield parameter (``ttstop_s``, ISO's ``reaction_time_s`` ...: for the shields that
take it; the others once at their defaults) or of an env argument (``nominal_speed_mps`` ...:
for every shield), and the run writes ``frontier.png`` instead of ``tradeoff.png``: the
productivity against the safety of every point, one curve per shield, and ``summary.md`` /
``stats.json`` per point (:mod:`~ttc_gym.benchmarks.suite.sweep`).

Presets (options given explicitly override them): ``--quick`` (the default) is the four shields
beside the co-worker at high interaction with the nearest and human-aware planners, 20 seeds:
160 episodes, about 2 minutes on 2 cores. ``--full`` is the study: 4 shields x the co-worker
x 3 interaction levels x 3 scripted planners x 30 seeds, 1080 episodes, about 20 minutes on
2 cores (it scales with the cores or the Ray cluster). The other humans are for ``--humans``:
``scripted:A``..``G`` repeat a taxonomy case against every robot move (a stress test), and
``replay`` is one recording (its episodes differ by seed only through the planner); neither
fills compartments, so below high interaction their trays cannot be filled.

Execution: a local process pool of ``--workers`` processes (default: all cores), or with
``--ray ADDRESS`` (``auto``, ``HOST:PORT`` or ``ray://HOST:PORT``) the same units as Ray tasks
on a cluster whose nodes have ttc-gym installed (``pip install -e '.[ray]'``); both give the
same rows. A failed unit is retried once, then reported (exit code 1). Ctrl-C keeps every
finished episode on disk (exit code 130); run the same command to go on. Bad arguments end with
a one-line error and exit code 2, before anything is written.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

from ttc_gym.benchmarks.suite import report
from ttc_gym.benchmarks.suite.runner import (
    Failure,
    connect_ray_or_exit,
    default_workers,
    interrupts_ignored,
    run_units,
)
from ttc_gym.benchmarks.suite.store import EpisodeStore, StoreError
from ttc_gym.benchmarks.suite.sweep import check_values, parse_sweep, sweep_params
from ttc_gym.benchmarks.suite.units import (
    HUMAN_NAMES,
    SCRIPTED_PLANNERS,
    WorkUnit,
    check_human,
    check_planner,
    matrix,
)

from ttc_gym.envs.task import INTERACTIONS, check_max_episode_s
from ttc_gym.humans.population import POPULATIONS
from ttc_gym.safety import ALL_SHIELD_NAMES, SHIELD_NAMES
from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail

DEFAULT_SEED = 100_000  # as ttc_gym.agents.evaluate: away from the seeds planners were trained on
PRESETS = {
    "quick": {
        "shields": list(SHIELD_NAMES),
        "humans": ["coworker"],
        "interaction": ["high"],
        "planners": ["nearest", "human_aware"],
        "episodes": 20,
    },
    "full": {
        "shields": list(SHIELD_NAMES),
        "humans": ["coworker"],
        "interaction": list(INTERACTIONS),
        # the three of the published full preset (docs/results/bench_full.md); add predictive
        # with --planners
        "planners": ["random", "nearest", "human_aware"],
        "episodes": 30,
    },
}
LOCK = ".bench.lock"  # held while a run writes into the folder
FILES = ("episodes.csv", "summary.md", "stats.json", "tradeoff.png", "run.json")


def _names(values: list[str] | None) -> list[str] | None:
    """``--shields ttc iso`` and ``--shields ttc,iso`` alike; order kept, repeats dropped."""
    if values is None:
        return None
    out = [v for item in values for v in item.split(",") if v]
    return list(dict.fromkeys(out))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = Parser(
        prog="ttc-gym bench",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n\n".join(__doc__.split("\n\n")[2:]),
    )
    preset = p.add_mutually_exclusive_group()
    preset.add_argument(
        "--quick",
        action="store_const",
        dest="preset",
        const="quick",
        help="the quick preset (the default)",
    )
    preset.add_argument(
        "--full", action="store_const", dest="preset", const="full", help="the full study"
    )
    p.add_argument("--shields", nargs="+", metavar="NAME", help=f"of {list(ALL_SHIELD_NAMES)}")
    p.add_argument(
        "--humans", nargs="+", metavar="NAME", help=f"of {list(HUMAN_NAMES)} or replay:<csv path>"
    )
    p.add_argument("--interaction", nargs="+", metavar="LEVEL", help=f"of {list(INTERACTIONS)}")
    p.add_argument(
        "--planners",
        nargs="+",
        metavar="NAME",
        help=f"of {list(SCRIPTED_PLANNERS)} or a MaskablePPO model .zip",
    )
    p.add_argument(
        "--population",
        choices=tuple(POPULATIONS),
        default="train",
        help="the reactive co-worker's population (default train; test: held-out people)",
    )
    p.add_argument(
        "--sweep",
        action="append",
        metavar="NAME=V1,V2,...",
        help="run the matrix once per value of a shield parameter (ttstop_s, reaction_time_s "
        "...) or an env argument (nominal_speed_mps ...); repeatable: one parameter at a time",
    )
    p.add_argument("--episodes", type=int, metavar="N", help="seeds per setting and shield")
    p.add_argument(
        "--seed",
        metavar="S",
        type=int,
        default=DEFAULT_SEED,
        help=f"first seed (default {DEFAULT_SEED})",
    )
    p.add_argument(
        "--max-episode-s",
        metavar="T",
        type=float,
        default=180.0,
        help="episode time limit, simulated s (default 180)",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local processes (default: all cores)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster: auto or HOST:PORT")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        default=Path("results/bench"),
        help="output folder (default results/bench)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    args.preset = args.preset or "quick"
    for key, value in PRESETS[args.preset].items():
        given = getattr(args, key)
        setattr(
            args, key, value if given is None else (_names(given) if key != "episodes" else given)
        )
    return args


def validate(args: argparse.Namespace) -> list[WorkUnit]:
    """The run's units, or a one-line error (exit 2) before anything is written."""
    for key in ("shields", "humans", "interaction", "planners"):
        if not getattr(args, key):
            fail(f"--{key} needs at least one name, got none")
    for name in args.shields:
        if name not in ALL_SHIELD_NAMES:
            fail(f"unknown shield {name!r}: --shields takes {list(ALL_SHIELD_NAMES)}")
    for name in args.interaction:
        if name not in INTERACTIONS:
            fail(f"unknown interaction level {name!r}: --interaction takes {list(INTERACTIONS)}")
    for name, check in [(h, check_human) for h in args.humans] + [
        (q, check_planner) for q in args.planners
    ]:
        try:
            check(name)
        except ValueError as exc:
            fail(str(exc))
    if args.episodes < 1:
        fail(f"--episodes must be >= 1, got {args.episodes}")
    if args.seed < 0:
        fail(f"--seed must be >= 0, got {args.seed}")
    try:
        check_max_episode_s(args.max_episode_s, "--max-episode-s")
    except ValueError as exc:
        fail(str(exc))
    if args.workers is not None and args.ray is not None:
        fail("--workers and --ray exclude each other (Ray schedules one CPU per episode)")
    if args.workers is not None and args.workers < 1:
        fail(f"--workers must be >= 1, got {args.workers}")
    out = args.out
    if out.exists() and not out.is_dir():
        fail(f"--out must be a folder, got the file {out}")
    if (
        out.is_dir()
        and {p.name for p in out.iterdir()} - {LOCK}
        and not (out / "episodes.csv").is_file()
    ):
        fail(f"--out {out} holds other files and no episodes.csv: give an empty or a bench folder")
    args.sweeps = []
    for text in args.sweep or []:
        try:
            sweep = parse_sweep(text, args.shields)
            check_values(sweep)
        except ValueError as exc:
            fail(str(exc))
        if sweep.name in {s.name for s in args.sweeps}:
            fail(f"--sweep {sweep.label} is given twice: give its values once")
        args.sweeps.append(sweep)
    seeds = range(args.seed, args.seed + args.episodes)
    params = (lambda shield: sweep_params(args.sweeps, shield)) if args.sweeps else None
    return matrix(
        args.shields, args.humans, args.interaction, args.planners, seeds, args.max_episode_s,
        args.population, params,
    )  # fmt: skip


def preflight(units: list[WorkUnit]) -> None:
    """Try what the units need before the run writes anything: every human model's env and
    every planner, one reset and one decision each. A replay file that does not parse, a model
    file that does not load or does not fit the observation ends here in one line (exit 2),
    instead of failing in every unit."""
    humans: set[str] = set()
    planners: set[str] = set()
    for unit in units:
        if unit.human in humans and unit.planner in planners:
            continue
        humans.add(unit.human)
        planners.add(unit.planner)
        try:
            env = unit.make_env()
            try:
                obs, _ = env.reset(seed=unit.seed)
                planner = unit.make_planner(env)
                planner.reset(unit.seed)
                env.step(planner.act(obs, env.unwrapped.action_masks()))
            finally:
                env.close()
        except Exception as exc:
            first = (str(exc).strip().splitlines() or [""])[0]
            fail(
                f"human {unit.human!r} with planner {unit.planner!r} cannot run an episode: "
                f"{type(exc).__name__}: {first}"
            )


def _title(args, n: int) -> str:
    planners = [Path(q).parent.name if q.endswith(".zip") else q for q in args.planners]
    return (
        f"TrayCollab-v0 shield benchmark: {n} episodes ({args.preset} preset), "
        f"humans {', '.join(args.humans)}, {', '.join(args.interaction)} interaction, "
        f"planners {', '.join(planners)}, "
        f"seeds {args.seed}-{args.seed + args.episodes - 1}"
    )


def main(argv: list[str] | None = None) -> int:
    """The command; its exit code (0, 1: units failed, 2: bad arguments, 130: interrupted)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before the run, or between its parts: nothing half-written
        with interrupts_ignored():
            print("interrupted: every finished episode is on disk", file=sys.stderr)
        return 130


def _open_out(out: Path):
    """Make ``--out`` and take its lock, or a one-line error (a read-only place, a path
    through a file, another run writing there)."""
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        lock = open(out / LOCK, "a")  # noqa: SIM115 (held for the run)
    except OSError as exc:
        fail(f"cannot write into --out {out}: {exc.strerror or exc}")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        fail(f"another ttc-gym bench is writing into --out {out}: wait, or give another")
    return lock, created


def _main(argv: list[str] | None) -> int:
    args = parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else list(argv)
    units = validate(args)
    connect_ray_or_exit(args.ray)
    preflight(units)
    lock, created = _open_out(args.out)
    try:
        store = EpisodeStore(args.out / "episodes.csv")
        try:
            store.load()  # under the lock: it may repair a torn last line
        except (StoreError, OSError) as exc:
            fail(str(exc))
        return _execute(args, units, store)
    finally:
        (args.out / LOCK).unlink(missing_ok=True)
        lock.close()
        if created and not any(args.out.iterdir()):  # interrupted before the first episode
            args.out.rmdir()


def _execute(args, units: list[WorkUnit], store: EpisodeStore) -> int:
    todo = [u for u in units if u.key not in store.rows]
    workers = args.workers or default_workers()
    where = f"Ray at {args.ray}" if args.ray else f"{workers} local process(es)"
    print(
        f"{len(units)} episodes, {len(units) - len(todo)} already in {store.path}, "
        f"{len(todo)} to run on {where}",
        file=sys.stderr,
    )
    failures: list[Failure] = []
    t0 = time.perf_counter()
    from tqdm import tqdm

    bar = tqdm(
        total=len(units),
        initial=len(units) - len(todo),
        unit="ep",
        file=sys.stderr,
        disable=args.no_progress,
        dynamic_ncols=True,
        smoothing=0.1,
    )

    def on_row(unit: WorkUnit, row: dict) -> None:
        store.append(row)
        bar.update(1)

    def on_failure(f: Failure) -> None:
        failures.append(f)
        bar.write(f"failed twice: {f.unit.key}: {f.error}", file=sys.stderr)

    try:
        result = run_units(
            todo, on_row, workers=workers, ray=args.ray is not None, on_failure=on_failure
        )
    finally:
        bar.close()
        store.close()
    wall = time.perf_counter() - t0
    if result.interrupted:
        print(
            f"interrupted: {len(store.rows)} episodes on disk in {store.path}; run the same "
            "command to go on",
            file=sys.stderr,
        )
        return 130
    store.finalize([u.key for u in units])
    rows = [store.rows[u.key] for u in units if u.key in store.rows]
    if not rows:
        fail("no episode finished; nothing to summarise")
    title = _title(args, len(units))
    if args.sweeps:
        title += "; sweep of " + ", ".join(s.label for s in args.sweeps)
        doc = report.sweep_summary(rows, args.sweeps)
        text = report.sweep_markdown(doc, title)
    else:
        doc = report.summarise(rows)
        text = report.markdown(doc, title)
    if failures:
        text += "\n## Units that failed twice (not in the numbers above)\n\n" + "".join(
            f"- {f.unit.key}: {f.error}\n" for f in failures
        )
    run = {
        "preset": args.preset,
        "units": len(units),
        "ran": result.done,
        "resumed": len(units) - len(todo),
        "retried": result.retried,
        "failed": [{**asdict(f.unit), "attempts": f.attempts, "error": f.error} for f in failures],
        "backend": f"ray {args.ray}" if args.ray else f"local pool, {workers} workers",
        "wall_s": wall,
        "argv": args.argv,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    from ttc_gym.benchmarks.suite.figures import frontier_png, tradeoff_png

    if args.sweeps:
        figure, png = "frontier.png", frontier_png(doc, title)
        run["sweeps"] = [{"parameter": s.name, "values": list(s.values)} for s in args.sweeps]
    else:
        figure, png = "tradeoff.png", tradeoff_png(rows, doc["headline"], title)
    try:
        atomic_write_text(args.out / "summary.md", text)
        atomic_write_text(args.out / "stats.json", json.dumps(doc, indent=2) + "\n")
        atomic_write_bytes(args.out / figure, png)
        atomic_write_text(args.out / "run.json", json.dumps(run, indent=2) + "\n")
    except OSError as exc:
        fail(f"cannot write into --out {args.out}: {exc}")
    sys.stdout.write(text)
    files = [f if f != "tradeoff.png" else figure for f in FILES]
    print(
        f"\n{result.done} episodes run in {wall:.0f} s ({len(units) - len(todo)} resumed); "
        f"wrote {', '.join(str(args.out / f) for f in files)}",
        file=sys.stderr,
    )
    return 1 if failures else 0


if __name__ == "__main__":
    from ttc_gym.benchmarks.cli import exit_with

    exit_with(main())
