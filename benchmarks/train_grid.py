"""``ttc-gym train``: one MaskablePPO training run, or a set of them on a pool or a Ray cluster.

    ttc-gym train [the options of python -m ttc_gym.agents.train]       one run
    ttc-gym train --shields ttc,iso --seeds 0,1 [--grid NAME=V1,V2 ...]
                  [--workers N | --ray ADDRESS] [--timesteps N] [--out runs/grid]

With ``--shields``, ``--seeds``, ``--grid``, ``--workers`` or ``--ray`` it runs every combination
of shields x seeds x the grid's hyperparameter values (``--grid learning_rate=3e-4,1e-3``: a
field of ``agents/hyperparams/maskable_ppo.yml``, values read as YAML) as independent trials:
locally on ``--workers`` processes (default 1), or as Ray tasks on the cluster at ``--ray``
(``auto`` or ``HOST:PORT``), one CPU each. A trial is one call of
:func:`ttc_gym.agents.train.train` with its envs in its own process (``DummyVecEnv``) and one
torch thread, so a trial gives the same model, bit for bit, wherever it runs. A trial trains in
a temporary folder where it runs and sends its files back (``model.zip``, ``config.yml``,
``evaluations.npz``, ``learning_curve.png``: a few hundred KB), so Ray workers need no shared
disk; the driver writes each into ``OUT/<trial>/`` whole, as the trial finishes. A trial whose
``OUT/<trial>/config.yml`` exists is done and is not run again (a rerun after Ctrl-C goes on).

At the end ``OUT/grid.md`` and ``OUT/grid.json`` hold one row per trial (its settings, final
and best evaluation return, decisions per second, wall time) and ``OUT/learning_curves.png`` the
evaluation returns of every trial against the decisions trained.
"""

from __future__ import annotations

import io
import itertools
import json
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from ttc_gym.agents import train as single

from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail

GRID_FLAGS = ("--shields", "--seeds", "--grid", "--workers", "--ray")
SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
RETURNED = ("model.zip", "config.yml", "eval/evaluations.npz", "learning_curve.png")


@dataclass(frozen=True)
class Trial:
    """One training run of the set: hashable, so that the runner can key it."""

    shield: str
    seed: int
    params: tuple[tuple[str, str], ...]  # the grid's values for this trial, as JSON
    interaction: str
    timesteps: int | None
    hyperparams: str  # the YAML text of the hyperparameter file (no shared disk needed)
    eval_freq: int
    eval_episodes: int

    @property
    def name(self) -> str:
        extra = "".join(f"_{k}={v}" for k, v in self.params)
        return re.sub(r"[^A-Za-z0-9._=+-]", "", f"{self.shield}_seed{self.seed}{extra}")


def run_trial(trial: Trial) -> dict:
    """Train ``trial`` in a temporary folder here; its metrics and its files' bytes."""
    import torch

    torch.set_num_threads(1)  # the same arithmetic in every process, pool or Ray
    table = yaml.safe_load(trial.hyperparams)
    table[single.ENV_ID].update({k: json.loads(v) for k, v in trial.params})
    with tempfile.TemporaryDirectory(prefix="ttc-gym-trial-") as tmp:
        tmp = Path(tmp)
        hp = tmp / "hyperparams.yml"
        hp.write_text(yaml.safe_dump(table, sort_keys=False))
        single.train(
            trial.shield, trial.interaction, tmp / "run", trial.timesteps, None, trial.seed, hp,
            trial.eval_freq, trial.eval_episodes, progress=False, subproc=False,
            tensorboard=False, verbose=0,
        )  # fmt: skip
        run = tmp / "run"
        files = {name: (run / name).read_bytes() for name in RETURNED if (run / name).exists()}
    config = yaml.safe_load(files["config.yml"])
    return {"trial": trial.name, "files": files, **_summary(config, files)}


def _summary(config: dict, files: dict) -> dict:
    curve = _curve(files)
    steps = config["n_timesteps"]
    return {
        "shield": config["env_kwargs"]["shield"],
        "seed": config["seed"],
        "decisions": steps,
        "wall_s": config["wall_s"],
        "decisions_per_s": steps / config["wall_s"],
        "final_return": curve[-1][1] if curve else None,
        "best_return": max(r for _, r in curve) if curve else None,
        "curve": curve,
    }


def _curve(files: dict) -> list[tuple[int, float]]:
    if "eval/evaluations.npz" not in files:
        return []
    data = np.load(io.BytesIO(files["eval/evaluations.npz"]))
    return [
        (int(s), float(r))
        for s, r in zip(data["timesteps"], data["results"].mean(axis=1), strict=True)
    ]


def trials(args, hyperparams_text: str) -> list[Trial]:
    grid = [[(name, json.dumps(v)) for v in values] for name, values in args.grid]
    return [
        Trial(
            shield,
            seed,
            tuple(combo),
            args.interaction,
            args.timesteps,
            hyperparams_text,
            args.eval_freq,
            args.eval_episodes,
        )
        for shield, seed, combo in itertools.product(
            args.shields, args.seeds, itertools.product(*grid)
        )
    ]


def _grid_value(text: str) -> tuple[str, list]:
    name, sep, values = text.partition("=")
    if not sep or not name or not values:
        raise ValueError(f"--grid must be NAME=V1,V2,..., got {text!r}")
    parsed = [yaml.safe_load(v) for v in values.split(",")]
    return name, parsed


def _list(kind, allowed=None):
    def parse(text: str) -> list:
        out = [kind(v) for v in text.split(",") if v]
        if not out:
            raise ValueError(f"an empty list: {text!r}")
        for v in out:
            if allowed is not None and v not in allowed:
                raise ValueError(f"{v!r} is not one of {list(allowed)}")
        return out

    return parse


def parse(argv: list[str]):
    p = Parser(
        prog="ttc-gym train",
        description=__doc__.split("\n\n")[0],
        epilog="Without --shields, --seeds, --grid, --workers or --ray: one run, with the options "
        "of 'python -m ttc_gym.agents.train --help' (--shield, --seed, --n-envs, --out, ...).",
    )
    p.add_argument("--shields", type=_arg(_list(str, SHIELDS)), default=["ttc"])
    p.add_argument("--seeds", type=_arg(_list(int)), default=[0])
    p.add_argument("--grid", type=_arg(_grid_value), action="append", default=[])
    p.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    p.add_argument("--timesteps", type=int, help="decisions per trial (default: hyperparams)")
    p.add_argument("--hyperparams", type=Path, default=single.HYPERPARAMS)
    p.add_argument("--eval-freq", type=int, default=5000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--workers", type=int, help="local processes (default 1)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster: auto or HOST:PORT")
    p.add_argument("--out", type=Path, default=Path("runs") / "grid")
    args = p.parse_args(argv)
    if args.workers is not None and args.ray is not None:
        fail("--workers and --ray exclude each other (Ray schedules one CPU per trial)")
    for name in ("timesteps", "workers", "eval_freq", "eval_episodes"):
        v = getattr(args, name)
        if v is not None and v < 1:
            fail(f"--{name.replace('_', '-')} must be >= 1, got {v}")
    return args


def _arg(fn):
    def wrapped(text):
        try:
            return fn(text)
        except ValueError as exc:
            import argparse

            raise argparse.ArgumentTypeError(str(exc)) from None

    wrapped.__name__ = fn.__name__
    return wrapped


def _check_hyperparams(path: Path, grid) -> str:
    hp = single.load_hyperparams(path)  # ValueError naming the file
    for name, _ in grid:
        if name not in hp:
            raise ValueError(f"--grid {name}: not a field of {path} (fields: {sorted(hp)})")
    return path.read_text()


def write_trial(out: Path, result: dict) -> None:
    folder = out / result["trial"]
    (folder / "eval").mkdir(parents=True, exist_ok=True)
    for name, data in result["files"].items():
        if name != "config.yml":
            atomic_write_bytes(folder / name, data)
    atomic_write_bytes(folder / "config.yml", result["files"]["config.yml"])  # last: done


def collect(out: Path, names: list[str]) -> list[dict]:
    rows = []
    for name in names:
        folder = out / name
        files = {n: (folder / n).read_bytes() for n in RETURNED if (folder / n).exists()}
        rows.append({"trial": name, **_summary(yaml.safe_load(files["config.yml"]), files)})
    return rows


def table(rows: list[dict]) -> str:
    lines = [
        "| trial | shield | seed | decisions | final return | best return | decisions / s "
        "| wall (min) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        fin = "-" if r["final_return"] is None else f"{r['final_return']:.2f}"
        best = "-" if r["best_return"] is None else f"{r['best_return']:.2f}"
        lines.append(
            f"| {r['trial']} | {r['shield']} | {r['seed']} | {r['decisions']} | {fin} | {best} "
            f"| {r['decisions_per_s']:.1f} | {r['wall_s'] / 60:.1f} |"
        )
    return "\n".join(lines) + "\n"


def curves_png(rows: list[dict]) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for r in rows:
        if r["curve"]:
            x, y = zip(*r["curve"], strict=True)
            ax.plot(x, y, "o-", ms=3, label=r["trial"])
    ax.set_xlabel("decisions trained")
    ax.set_ylabel("evaluation return (mean)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def main(argv: list[str] | None = None):
    argv = list(sys.argv[1:] if argv is None else argv)
    grid = any(a.split("=")[0] in GRID_FLAGS for a in argv)
    if not grid and not {"-h", "--help"} & set(argv):
        return single.main(argv)
    from ttc_gym.benchmarks.suite.runner import connect_ray_or_exit, run_units

    args = parse(argv)
    try:
        text = _check_hyperparams(args.hyperparams, args.grid)
        args.out.mkdir(parents=True, exist_ok=True)
    except (ValueError, OSError) as exc:
        fail(str(exc))
    todo = trials(args, text)
    names = [t.name for t in todo]
    pending = [t for t in todo if not (args.out / t.name / "config.yml").exists()]
    ray = connect_ray_or_exit(args.ray)
    print(f"{len(todo)} trials, {len(todo) - len(pending)} done before", flush=True)
    t0 = time.perf_counter()

    def on_row(trial, result):
        write_trial(args.out, result)
        print(f"  {trial.name}: {result['decisions_per_s']:.1f} decisions/s", flush=True)

    report = run_units(pending, on_row, workers=args.workers or 1, ray=ray, fn=run_trial, retries=0)
    if report.interrupted:
        print("interrupted: the finished trials are kept; run again to go on", file=sys.stderr)
        return 130
    if report.failures:
        for f in report.failures:
            print(f"error: trial {f.unit.name} failed: {f.error}", file=sys.stderr)
        return 1
    rows = collect(args.out, names)
    doc = {
        "backend": f"ray {args.ray}" if ray else f"local pool, {args.workers or 1} workers",
        "wall_s": time.perf_counter() - t0,
        "trials": [{k: v for k, v in r.items()} for r in rows],
    }
    atomic_write_text(args.out / "grid.json", json.dumps(doc, indent=2) + "\n")
    atomic_write_text(args.out / "grid.md", table(rows))
    atomic_write_bytes(args.out / "learning_curves.png", curves_png(rows))
    sys.stdout.write(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
