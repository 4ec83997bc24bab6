"""``ttc-gym train``: one training run, or a set of them on a pool or a Ray cluster.

    ttc-gym train [the options of python -m ttc_gym.agents.train]       one run
    ttc-gym train --shields ttc,iso --seeds 0,1 [--grid NAME=V1,V2 ...]
                  [--workers N | --ray ADDRESS] [--timesteps N] [--out runs/grid]
                  [--imitate nearest [--imitate-episodes 200]] [--fetch-action]

With ``--shields``, ``--seeds``, ``--grid``, ``--workers`` or ``--ray`` it runs every combination
of shields x seeds x the grid's hyperparameter values (``--grid learning_rate=3e-4,1e-3``: a
field of ``agents/hyperparams/maskable_ppo.yml``, values read as YAML; ``--grid
policy=MlpPolicy,lstm`` sets MaskablePPO's flat MLP beside RecurrentPPO's masked LSTM,
:mod:`~ttc_gym.agents.policies`) as independent trials:
locally on ``--workers`` processes (default 1), or as Ray tasks on the cluster at ``--ray``
(``auto`` or ``HOST:PORT``), one CPU each. A trial is one call of
:func:`ttc_gym.agents.train.train` with its envs in its own process (``DummyVecEnv``) and one
torch thread, so a trial gives the same model, bit for bit, wherever it runs. A trial trains in
a temporary folder where it runs and sends its files back (``model.zip``, ``config.yml``,
``evaluations.npz``, ``learning_curve.png``: a few hundred KB), so Ray workers need no shared
disk; the driver writes each into ``OUT/<trial>/`` whole, as the trial finishes. A trial whose
``OUT/<trial>/config.yml`` exists is done and is not run again (a rerun after Ctrl-C goes on).
``--imitate PLANNER`` warm-starts every trial from that scripted planner, as a single run's
(:mod:`~ttc_gym.agents.imitation`; its demonstrations run in the trial's process).
``--fetch-action`` trains every trial on the env with the fetch decision (its name ends in
``_fetch``; its test scores are of that env too).

At the end ``OUT/grid.md`` and ``OUT/grid.json`` hold one row per trial (its settings, final
and best evaluation return, decisions per second, wall time) and ``OUT/learning_curves.png`` the
evaluation returns of every trial against the decisions trained.

``--test-episodes N`` scores each trial's final model where it trained (on the pool or the
cluster) on ``N`` episodes of the held-out ``"test"`` population from ``--test-seed`` (default
100000, as ``ttc-gym evaluate``), under the trial's shield, and nearest-first on the same seeds
here, once per shield (``OUT/nearest_<shield>/evaluation.json``). The table adds each trial's
targets per minute with its 95 % CI, the paired difference to nearest-first on the same seeds,
stops, the person's waits and contacts while moving; a second table sums up the trials that
differ only in their seed (the mean of their paired differences, the lowest and the highest).
A trial's ``test_evaluation.json`` has the schema of ``ttc-gym evaluate``; a trial finished
before without one (or with other test settings) is scored here on a rerun.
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
from ttc_gym.agents.scripted import PLANNERS

from ttc_gym.utils.cli import Parser, atomic_write_bytes, atomic_write_text, fail

GRID_FLAGS = ("--shields", "--seeds", "--grid", "--workers", "--ray")
SHIELDS = ("ttc", "iso", "fuzzy_iso", "none")
RETURNED = (
    "model.zip",
    "config.yml",
    "eval/evaluations.npz",
    "learning_curve.png",
    "test_evaluation.json",
)
TEST_SEED = 100_000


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
    test_episodes: int = 0  # 0: no test evaluation
    test_seed: int = TEST_SEED
    imitate: str | None = None  # the scripted planner of the warm start, or None
    imitate_episodes: int = 200
    fetch_action: bool = False  # the env's fetch decision

    @property
    def name(self) -> str:
        extra = "".join(f"_{k}={v}" for k, v in self.params)
        if self.imitate:
            extra += f"_imitate={self.imitate}{self.imitate_episodes}"
        if self.fetch_action:
            extra += "_fetch"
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
            tensorboard=False, verbose=0, imitate=trial.imitate,
            imitate_episodes=trial.imitate_episodes, fetch_action=trial.fetch_action,
        )  # fmt: skip
        run = tmp / "run"
        if trial.test_episodes:
            doc = test_evaluation(run / "model.zip", trial.test_episodes, trial.test_seed)
            doc["planner"] = f"{trial.name}/model.zip"  # as in OUT, not this temporary folder
            (run / "test_evaluation.json").write_text(json.dumps(doc, indent=2) + "\n")
        files = {name: (run / name).read_bytes() for name in RETURNED if (run / name).exists()}
    config = yaml.safe_load(files["config.yml"])
    return {"trial": trial.name, "files": files, **_summary(config, files)}


def test_env_kwargs(config: dict) -> dict:
    """The env settings a run's model is scored with: its training env's, on the ``"test"``
    people (its reward weights do not change what is measured)."""
    kw = {k: v for k, v in config["env_kwargs"].items() if k not in ("shield", "interaction")}
    kw.pop("reward_weights", None)
    return {**kw, "population": "test"}


def test_evaluation(model: Path, episodes: int, seed: int, workers: int = 1) -> dict:
    """``ttc-gym evaluate`` of the model beside its run's ``config.yml`` on the test people,
    under the shield and interaction it trained with."""
    from ttc_gym.agents.evaluate import evaluate

    config = yaml.safe_load((model.parent / "config.yml").read_text())
    kw = config["env_kwargs"]
    env_kwargs = test_env_kwargs(config)
    return evaluate(
        str(model), kw["shield"], kw["interaction"], episodes, seed, workers, env_kwargs
    )


def _test_matches(doc: dict | None, episodes: int, seed: int) -> bool:
    return doc is not None and doc["episodes"] == episodes and doc["seed"] == seed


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
            args.test_episodes or 0,
            args.test_seed,
            args.imitate,
            args.imitate_episodes,
            args.fetch_action,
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
    p.add_argument(
        "--test-episodes",
        type=int,
        help="score each final model on this many episodes of the test people (default: none)",
    )
    p.add_argument("--test-seed", type=int, default=TEST_SEED, help="their first seed")
    p.add_argument(
        "--imitate",
        choices=tuple(PLANNERS),
        help="warm-start every trial from this scripted planner (agents/imitation.py)",
    )
    p.add_argument("--imitate-episodes", type=int, default=200, help="its episodes (default 200)")
    p.add_argument(
        "--fetch-action", action="store_true", help="train on the env with the fetch decision"
    )
    p.add_argument("--workers", type=int, help="local processes (default 1)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster: auto or HOST:PORT")
    p.add_argument("--out", type=Path, default=Path("runs") / "grid")
    args = p.parse_args(argv)
    if args.workers is not None and args.ray is not None:
        fail("--workers and --ray exclude each other (Ray schedules one CPU per trial)")
    for name in (
        "timesteps", "workers", "eval_freq", "eval_episodes", "test_episodes", "imitate_episodes"
    ):  # fmt: skip
        v = getattr(args, name)
        if v is not None and v < 1:
            fail(f"--{name.replace('_', '-')} must be >= 1, got {v}")
    if args.test_seed < 0:
        fail(f"--test-seed must be >= 0, got {args.test_seed}")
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


def collect(out: Path, names: list[str], nearest: dict[str, dict] | None = None) -> list[dict]:
    """The rows of the trials ``names`` from their folders; with ``nearest`` (nearest-first's
    test evaluation per shield), each trial's test scores paired with it."""
    rows = []
    for name in names:
        folder = out / name
        files = {n: (folder / n).read_bytes() for n in RETURNED if (folder / n).exists()}
        row = {"trial": name, **_summary(yaml.safe_load(files["config.yml"]), files)}
        doc = json.loads(files["test_evaluation.json"]) if "test_evaluation.json" in files else None
        if doc is not None and nearest is not None and row["shield"] in nearest:
            row["test"] = _test_row(doc, nearest[row["shield"]])
        rows.append(row)
    return rows


def _test_row(doc: dict, ref: dict) -> dict:
    """A trial's test scores: its means, and its targets per minute paired with nearest-first's
    on the same seeds."""
    from ttc_gym.benchmarks.planners_report import paired_difference

    keys = ("targets_per_min", "n_stops", "human_wait_s", "contacts_moving")
    m, r = doc["metrics"], ref["metrics"]
    return {
        "episodes": doc["episodes"],
        "seed": doc["seed"],
        **{k: m[k] for k in keys},
        "nearest": {k: r[k] for k in keys},
        "minus_nearest": paired_difference(doc, ref),
    }


def table(rows: list[dict]) -> str:
    tested = any("test" in r for r in rows)
    head = (
        "| trial | shield | seed | decisions | final return | best return | decisions / s "
        "| wall (min) |"
    )
    rule = "|---|---|---|---|---|---|---|---|"
    if tested:
        head += (
            " test targets / min | minus nearest-first, paired | stops (nearest) "
            "| human wait, s (nearest) | contacts moving |"
        )
        rule += "---|---|---|---|---|"
    lines = [head, rule]
    for r in rows:
        fin = "-" if r["final_return"] is None else f"{r['final_return']:.2f}"
        best = "-" if r["best_return"] is None else f"{r['best_return']:.2f}"
        line = (
            f"| {r['trial']} | {r['shield']} | {r['seed']} | {r['decisions']} | {fin} | {best} "
            f"| {r['decisions_per_s']:.1f} | {r['wall_s'] / 60:.1f} |"
        )
        if tested:
            line += _test_cells(r.get("test"))
        lines.append(line)
    out = "\n".join(lines) + "\n"
    if tested:
        out += "\n" + _over_seeds(rows)
    return out


def _test_cells(t: dict | None) -> str:
    if t is None:
        return " - | - | - | - | - |"
    tp, d, n = t["targets_per_min"], t["minus_nearest"], t["nearest"]
    rel = 100.0 * d["mean"] / n["targets_per_min"]["mean"]
    return (
        f" {tp['mean']:.2f} [{tp['ci95'][0]:.2f}, {tp['ci95'][1]:.2f}] "
        f"| {d['mean']:+.2f} [{d['ci95'][0]:+.2f}, {d['ci95'][1]:+.2f}] ({rel:+.1f} %) "
        f"| {t['n_stops']['mean']:.2f} ({n['n_stops']['mean']:.2f}) "
        f"| {t['human_wait_s']['mean']:.1f} ({n['human_wait_s']['mean']:.1f}) "
        f"| {t['contacts_moving']['mean']:.2f} |"
    )


def _over_seeds(rows: list[dict]) -> str:
    """The trials that differ only in their seed, summed up: the mean of their paired
    differences to nearest-first on the test people, and the lowest and highest."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if "test" in r:
            settings = r["trial"].replace(f"_seed{r['seed']}", "", 1)
            groups.setdefault(settings, []).append(r)
    lines = [
        "| settings | seeds | test targets / min, mean over seeds | minus nearest-first: mean "
        "over seeds [lowest, highest] |",
        "|---|---|---|---|",
    ]
    for settings, members in groups.items():
        diffs = [m["test"]["minus_nearest"]["mean"] for m in members]
        scores = [m["test"]["targets_per_min"]["mean"] for m in members]
        ref = members[0]["test"]["nearest"]["targets_per_min"]["mean"]
        mean = sum(diffs) / len(diffs)
        lines.append(
            f"| {settings} | {', '.join(str(m['seed']) for m in members)} "
            f"| {sum(scores) / len(scores):.2f} | {mean:+.2f} ({100 * mean / ref:+.1f} %) "
            f"[{min(diffs):+.2f}, {max(diffs):+.2f}] |"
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
    nearest = None
    if args.test_episodes:
        nearest = score_on_test(args, todo)
    rows = collect(args.out, names, nearest)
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


def score_on_test(args, todo: list[Trial]) -> dict[str, dict]:
    """The test evaluations the table pairs, made here where a trial has none that matches
    (it finished before without one): each trial's, and nearest-first's per shield (kept in
    ``OUT/nearest_<shield>/``, made again when its settings differ). Returns nearest-first's
    by shield."""
    from ttc_gym.agents.evaluate import evaluate

    n, seed, workers = args.test_episodes, args.test_seed, args.workers or 1
    nearest: dict[str, dict] = {}
    for t in todo:
        folder = args.out / t.name
        path = folder / "test_evaluation.json"
        doc = json.loads(path.read_text()) if path.exists() else None
        if not _test_matches(doc, n, seed):
            print(f"  {t.name}: scoring on {n} test episodes", flush=True)
            doc = test_evaluation(folder / "model.zip", n, seed, workers)
            doc["planner"] = f"{t.name}/model.zip"  # as a trial scored where it ran names it
            atomic_write_text(path, json.dumps(doc, indent=2) + "\n")
        if t.shield in nearest:
            continue
        ref_path = args.out / f"nearest_{t.shield}" / "evaluation.json"
        ref = json.loads(ref_path.read_text()) if ref_path.exists() else None
        config = yaml.safe_load((folder / "config.yml").read_text())
        kw = test_env_kwargs(config)
        settings = (t.interaction, kw)
        if (
            not _test_matches(ref, n, seed)
            or (ref["interaction"], ref.get("env_kwargs")) != settings
        ):
            print(f"  nearest-first under {t.shield}: {n} test episodes", flush=True)
            ref = evaluate("nearest", t.shield, t.interaction, n, seed, workers, kw)
            ref["env_kwargs"] = kw  # what it was scored with, to know when it is stale
            ref_path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(ref_path, json.dumps(ref, indent=2) + "\n")
        nearest[t.shield] = ref
    return nearest


if __name__ == "__main__":
    sys.exit(main())
