"""Evaluate a task planner on ``TrayCollab-v0`` over seeded episodes.

    ttc-gym evaluate --planner NAME_OR_MODEL_PATH [--shield ttc] [--interaction high]
                              [--population train] [--episodes 50] [--seed 100000]
                              [--workers 2] [--person NAME=VALUE] [--fetch-action]
                              [--out DIR]

``--planner`` is a scripted planner's name (``random``, ``nearest``, ``human_aware``,
``predictive``, ``late``) or the path of a saved MaskablePPO ``model.zip`` (acting
deterministically, with the action mask). ``--fetch-action`` gives the robot the fetch decision
(the env's ``fetch_action``: pick a token, choose its compartment at the next decision; ``late``
uses it, a model trained without it is refused). Episode ``i`` uses seed ``seed + i`` for the
env and the planner (the default seeds start at 100000, away from training's). Prints a table
and writes ``DIR/evaluation.json``: the settings and, per metric, the mean and its 95 % confidence
interval (Student's t), plus the per-episode values.

``--population`` picks the reactive co-worker's population (``train``, the default, or the
held-out ``test``: people a planner never met). Metrics per episode: ``targets_per_min``
(compartments filled by the team per simulated minute), ``robot_targets_per_min``,
``time_moving_frac`` (share of the episode the TCP moved), ``time_stopped_frac`` (share of the
episode the robot stood in a safety stop), ``n_stops``,
``episode_min_separation_m``, ``min_separation_moving_m`` (null if the robot never moved),
``contacts_moving`` (the hand's) and ``arm_contacts_moving``, ``completion_time_s`` (null when
the tray was not filled in time), and Hoffman's fluency metrics ``robot_idle_frac``,
``human_idle_frac``, ``concurrent_activity_frac``, ``functional_delay_s`` and ``human_wait_s``.
``python -m ttc_gym.benchmarks.planners_report`` pairs evaluations on their common seeds.
"""

from __future__ import annotations

import collections
import functools
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ttc_gym.humans.population import POPULATIONS
from ttc_gym.sim.tick import MAX_SUBSTEPS, SimConfig
from ttc_gym.utils.resources import data_path
from ttc_gym.utils.stats import mean_ci95

FLUENCY = (
    "robot_idle_frac",
    "human_idle_frac",
    "concurrent_activity_frac",
    "functional_delay_s",
    "human_wait_s",
)
METRICS = (
    "targets_per_min",
    "robot_targets_per_min",
    "time_moving_frac",
    "time_stopped_frac",
    "n_stops",
    "episode_min_separation_m",
    "min_separation_moving_m",
    "contacts_moving",
    "arm_contacts_moving",
    "completion_time_s",
    *FLUENCY,
)
DEFAULT_SEED = 100_000
POPULATION_NAMES = tuple(POPULATIONS)


class ModelPlanner:
    """A saved MaskablePPO policy as a planner (deterministic, masked), or a RecurrentPPO one
    (the run's ``config.yml`` says ``algo: RecurrentPPO``; its LSTM state carried from one
    decision to the next, a zero state at each episode's start)."""

    def __init__(self, path: str | Path):
        import torch
        from sb3_contrib import MaskablePPO, RecurrentPPO

        # One thread: the policy is a small MLP (more threads only cost), and a process that
        # forks a pool after a forward pass must hold no OpenMP worker threads (the children
        # would deadlock in them: seen with `ttc-gym evaluate` once the parent tried the model).
        torch.set_num_threads(1)

        self.path = Path(path)
        if not self.path.is_file():
            raise ValueError(f"planner model {self.path} does not exist")
        config = _run_config(self.path)
        algo = config.get("algo", "MaskablePPO")
        classes = {"MaskablePPO": MaskablePPO, "RecurrentPPO": RecurrentPPO}
        if algo not in classes:
            raise ValueError(
                f"planner model {self.path}: config.yml's algo must be one of "
                f"{sorted(classes)}, got {algo!r}"
            )
        self.recurrent = algo == "RecurrentPPO"
        try:
            self.model = classes[algo].load(self.path, device="cpu")
        except Exception as exc:  # a corrupt zip, a CSV, a model of another library
            first = (str(exc).strip().splitlines() or [""])[0]
            raise ValueError(
                f"planner model {self.path} cannot be loaded as a {algo} model "
                f"({type(exc).__name__}: {first})"
            ) from None

        self.obs_size = int(self.model.observation_space.shape[0])
        # a policy trained on stacked observations (config.yml's frame_stack) sees the last k,
        # oldest first, an episode's first repeated until there are k (FrameStackObservation)
        self.frame_stack = _frame_stack(self.path, config)
        if self.obs_size % self.frame_stack:
            raise ValueError(
                f"planner model {self.path} takes {self.obs_size} elements, which is not "
                f"frame_stack = {self.frame_stack} observations (config.yml)"
            )
        self.obs_size //= self.frame_stack
        self._frames: collections.deque = collections.deque(maxlen=self.frame_stack)
        self._state = None  # the LSTM's (recurrent models), None: a new episode's zero state

    def reset(self, seed=None) -> None:
        """A new episode: forget the stacked observations (or the LSTM's state)."""
        self._frames.clear()
        self._state = None

    def act(self, obs, mask) -> int:
        obs = np.asarray(obs)
        if obs.shape[-1] != self.obs_size:
            obs = self._prefix(obs)
        if self.frame_stack > 1:
            if not self._frames:
                self._frames.extend([obs] * (self.frame_stack - 1))
            self._frames.append(obs)
            obs = np.concatenate(self._frames)
        if self.recurrent:  # masked by the observation itself (policies.MaskedLstmPolicy)
            start = np.array([self._state is None])
            action, self._state = self.model.predict(
                obs, state=self._state, episode_start=start, deterministic=True
            )
            if not mask[int(action)]:
                raise ValueError(
                    f"planner model {self.path} chose action {int(action)}, which the env's "
                    "mask forbids: its policy does not mask by the observation"
                )
            return int(action)
        action, _ = self.model.predict(obs, action_masks=mask, deterministic=True)
        return int(action)

    def _prefix(self, obs):
        """A model trained before the ``partner_*`` elements were added sees the observation's
        first ``18 + 4 n`` elements (``ObsLayout.base_size``), which are unchanged."""
        from ttc_gym.envs.layout import ObsLayout

        layout = ObsLayout.of_size(len(obs))
        if layout is not None and layout.base_size == self.obs_size:
            return obs[: self.obs_size]
        raise ValueError(
            f"planner model {self.path} takes observations of {self.obs_size} elements, the env "
            f"gives {len(obs)}: it was trained on another tray or observation"
        )


def _config_path(model: Path) -> Path | None:
    """The ``config.yml`` of a model's run: beside the model, or one folder up for ``best/``
    and ``checkpoints/`` (None without one)."""
    configs = [d / "config.yml" for d in (model.parent, model.parent.parent)]
    return next((c for c in configs if c.is_file()), None)


def _run_config(model: Path) -> dict:
    """What the ``config.yml`` of a model's run records (empty without one)."""
    path = _config_path(model)
    if path is None:
        return {}
    import yaml

    try:
        config = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from None
    if not isinstance(config, dict):
        raise ValueError(f"cannot read {path}: not a mapping of settings")
    return config


def _frame_stack(model: Path, config: dict) -> int:
    """The ``frame_stack`` that ``config``, the model's :func:`_run_config`, records (1 without
    one, or before it was recorded)."""
    k = config.get("frame_stack", 1)
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"{_config_path(model)}: frame_stack must be an integer >= 1, got {k!r}")
    return k


@functools.cache
def shipped_models() -> dict[str, Path]:
    """The planner models that ship with the package, by name (their folder under
    ``agents/models/``): usable as ``--planner NAME`` from a checkout or an installed wheel."""
    root = data_path("ttc_gym.agents", "models")
    return {path.parent.name: path for path in sorted(root.glob("*/model.zip"))}


def model_path(planner: str) -> Path:
    """The model file a planner names: a shipped model's name or an existing file's path;
    ``ValueError`` naming what is allowed otherwise."""
    from ttc_gym.agents.scripted import PLANNERS

    path = shipped_models().get(planner) or Path(planner)
    if not path.is_file():
        raise ValueError(
            f"planner must be one of {sorted(PLANNERS)}, a shipped model "
            f"{sorted(shipped_models())} or an existing MaskablePPO model .zip, got {planner!r}"
        )
    return path


def resolve_planner(planner: str) -> str:
    """``planner`` if it is a scripted planner's name or names a model (:func:`model_path`)."""
    from ttc_gym.agents.scripted import PLANNERS

    if planner not in PLANNERS:
        model_path(planner)
    return planner


def prepare_study(planner: str, episodes: int, workers: int, out: Path, check=resolve_planner):
    """A study's command line (``--episodes``, ``--workers``, the planner or model ``check``
    accepts, ``--out`` made): a one-line error and exit code 2 for what is not allowed, before
    anything runs."""
    from ttc_gym.utils.cli import fail

    if episodes < 2 or workers < 1:
        fail(f"--episodes must be >= 2 and --workers >= 1, got {episodes}, {workers}")
    try:
        check(planner)
        out.mkdir(parents=True, exist_ok=True)
    except (ValueError, OSError) as exc:
        fail(str(exc))


def make(planner: str, env, seed: int | None):
    """The planner ``planner`` (:func:`resolve_planner`) for ``env``, seeded."""
    from ttc_gym.agents.scripted import PLANNERS, make_planner

    if planner in PLANNERS:
        return make_planner(planner, env, seed)
    model = ModelPlanner(model_path(planner))
    k, m = int(model.model.action_space.n), int(env.action_space.n)
    if k != m:
        fix = "with" if k > m else "without"
        raise ValueError(
            f"planner model {model.path} chooses among Discrete({k}) actions, the env has "
            f"Discrete({m}): it was trained {fix} the fetch decision, "
            f"evaluate it {fix} --fetch-action (the env's fetch_action)"
        )
    return model


def episode_metrics(info: dict, sim_time_s: float) -> dict[str, float]:
    minutes = sim_time_s / 60.0
    filled = info["targets_filled_robot"] + info["targets_filled_human"]
    return {
        "targets_per_min": filled / minutes,
        "robot_targets_per_min": info["targets_filled_robot"] / minutes,
        "time_moving_frac": info["time_moving_s"] / sim_time_s,
        "n_stops": float(info["n_stops"]),
        "episode_min_separation_m": float(info["episode_min_separation_m"]),
        "contacts_moving": float(info["contacts_moving"]),
        "completion_time_s": info.get("completion_time_s"),  # None: the tray was not filled
    }


def _finite_or_none(x) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def evaluation_metrics(info: dict, sim_time_s: float) -> dict[str, float | None]:
    """:func:`episode_metrics` and what an evaluation adds (module docstring)."""
    return {
        **episode_metrics(info, sim_time_s),
        "time_stopped_frac": info["time_stopped_s"] / sim_time_s,
        "min_separation_moving_m": _finite_or_none(info["min_separation_moving_m"]),
        "arm_contacts_moving": float(info["arm_contacts_moving"]),
        **{k: float(info[k]) for k in FLUENCY},
    }


def make_env(shield: str, interaction: str, env_kwargs: dict):
    """``TrayCollab-v0`` with these settings (registered on first use)."""
    import gymnasium as gym

    import ttc_gym  # noqa: F401  (registers TrayCollab-v0)

    return gym.make("TrayCollab-v0", shield=shield, interaction=interaction, **env_kwargs)


def _run(job: tuple[str, str, str, list[int], dict]) -> list[dict]:
    from ttc_gym.agents.scripted import run_episode

    planner_name, shield, interaction, seeds, env_kwargs = job
    env = make_env(shield, interaction, env_kwargs)
    planner = make(planner_name, env, None)
    rows = []
    for seed in seeds:
        if hasattr(planner, "rng"):
            planner.reset(seed)
        info = run_episode(env, planner, seed=seed)
        rows.append({"seed": seed, **evaluation_metrics(info, float(env.unwrapped.data.time))})
    env.close()
    return rows


def map_seeds(run, job, seeds: list[int], workers: int) -> list[dict]:
    """The rows of ``run(job(chunk))`` over chunks of ``seeds`` (twice as many as ``workers``,
    so a slow chunk does not hold a worker idle), in seed order; on a process pool when
    ``workers > 1`` (``run`` and the jobs must pickle; ``job`` runs here)."""
    chunks = np.array_split(np.array(seeds), max(1, min(workers * 2, len(seeds))))
    jobs = [job(c.tolist()) for c in chunks if c.size]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(run, jobs))
    else:
        parts = [run(j) for j in jobs]
    return [r for part in parts for r in part]


def evaluate(
    planner: str,
    shield: str,
    interaction: str,
    episodes: int,
    seed: int,
    workers: int = 2,
    env_kwargs: dict | None = None,
) -> dict:
    rows = map_seeds(
        _run,
        lambda chunk: (planner, shield, interaction, chunk, env_kwargs or {}),
        list(range(seed, seed + episodes)),
        workers,
    )
    return evaluation_doc(planner, shield, interaction, episodes, seed, env_kwargs, rows)


def evaluation_doc(
    planner: str,
    shield: str,
    interaction: str,
    episodes: int,
    seed: int,
    env_kwargs: dict | None,
    rows: list[dict],
    metrics: tuple[str, ...] = METRICS,
) -> dict:
    """The document of an evaluation (``evaluation.json``): its settings (``max_episode_s`` when
    it is not the env's default), each of ``metrics`` as the mean and 95 % CI over ``rows`` (one
    per episode), and the rows."""
    from ttc_gym.envs.tray_collab import DEFAULT_EPISODE_S

    kw = env_kwargs or {}
    length = float(kw.get("max_episode_s", DEFAULT_EPISODE_S))
    return {
        "planner": planner,
        "shield": shield,
        "interaction": interaction,
        "population": kw.get("population", "train"),
        "substeps": kw.get("substeps", SimConfig.substeps),
        "joint_friction": bool(kw.get("joint_friction", False)),
        "fetch_action": bool(kw.get("fetch_action", False)),
        **({"person": person} if (person := kw.get("human_params")) else {}),
        **({"max_episode_s": length} if length != DEFAULT_EPISODE_S else {}),  # when not 180 s
        "episodes": episodes,
        "seed": seed,
        "metrics": {k: mean_ci95([r[k] for r in rows]) for k in metrics},
        "per_episode": rows,
    }


def person_params(items: list[str]) -> dict[str, float]:
    """``--person NAME=VALUE`` items as the co-worker's fixed parameters; a bad one ends the
    command in one line naming it and what is allowed."""
    from ttc_gym.humans.population import check_person
    from ttc_gym.utils.cli import fail

    params: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError("give NAME=VALUE")
            params[name.strip()] = float(value)
            check_person({name.strip(): params[name.strip()]})
        except ValueError as exc:
            fail(f"--person {item!r}: {exc}")
    return params


def table(doc: dict) -> str:
    person = "".join(f", {k} {v:g}" for k, v in doc.get("person", {}).items())
    person += ", the fetch decision" if doc.get("fetch_action") else ""
    lines = [
        f"planner {doc['planner']}, shield {doc['shield']}, {doc['interaction']} interaction, "
        f"{doc.get('population', 'train')} population{person}, {doc['episodes']} episodes "
        f"from seed {doc['seed']}",
        "",
        "| metric | mean | 95 % CI |",
        "|---|---|---|",
    ]
    for k, v in doc["metrics"].items():
        if v["mean"] is None:
            lines.append(f"| {k} | - | - |")
            continue
        lo, hi = v["ci95"]
        lines.append(f"| {k} | {v['mean']:.3f} | [{lo:.3f}, {hi:.3f}] |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    from ttc_gym.utils.cli import Parser, check_int_range, fail

    parser = Parser(prog="ttc-gym evaluate", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--planner",
        required=True,
        help="random | nearest | human_aware | predictive | late | a shipped model | a model.zip",
    )
    parser.add_argument("--shield", choices=("ttc", "iso", "fuzzy_iso", "none"), default="ttc")
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    parser.add_argument(
        "--population", choices=POPULATION_NAMES, default="train", help="people (default train)"
    )
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument(
        "--seed", type=int, default=DEFAULT_SEED, help=f"first seed (default {DEFAULT_SEED})"
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-episode-s", type=float, default=180.0)
    parser.add_argument(
        "--substeps",
        type=int,
        help=f"physics substeps per 10 ms tick, 1..{MAX_SUBSTEPS} (default: the env's, "
        f"{SimConfig.substeps}; 2: the 5 ms and 5: the 2 ms of the results recorded before)",
    )
    parser.add_argument(
        "--joint-friction",
        action="store_true",
        help="the Gen3's joint friction of the results recorded before it was dropped (with "
        "--substeps 2 or 5: their physics to the bit)",
    )
    parser.add_argument(
        "--person",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="fix one of every drawn person's parameters (repeatable), e.g. effort_per_m=10: "
        "the reactive co-worker's PersonParams",
    )
    parser.add_argument(
        "--fetch-action",
        action="store_true",
        help="give the robot the fetch decision (TrayCollab-v0's fetch_action: pick a token, "
        "choose its compartment at the next decision), for planners that commit late (late)",
    )
    parser.add_argument("--out", type=Path, help="folder for evaluation.json (default: print only)")
    args = parser.parse_args(argv)
    check_int_range("--substeps", args.substeps, 1, MAX_SUBSTEPS)
    person = person_params(args.person)
    if args.episodes < 1 or args.workers < 1 or args.seed < 0 or not args.max_episode_s > 0:
        fail(
            "--episodes and --workers must be >= 1, --seed >= 0 and --max-episode-s > 0, "
            f"got {args.episodes}, {args.workers}, {args.seed}, {args.max_episode_s}"
        )
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    try:  # everything an episode needs, once here: a bad model ends in one line, not N workers
        env_kwargs = {"max_episode_s": args.max_episode_s, "population": args.population}
        if args.substeps is not None:
            env_kwargs["substeps"] = args.substeps
        if args.joint_friction:
            env_kwargs["joint_friction"] = True
        if person:
            env_kwargs["human_params"] = person
        if args.fetch_action:
            env_kwargs["fetch_action"] = True
        env = make_env(args.shield, args.interaction, env_kwargs)
        try:
            obs, _ = env.reset(seed=args.seed)
            make(args.planner, env, args.seed).act(obs, env.unwrapped.action_masks())
        finally:
            env.close()
    except ValueError as exc:
        fail(f"--planner {args.planner}: {exc}")
    doc = evaluate(
        args.planner,
        args.shield,
        args.interaction,
        args.episodes,
        args.seed,
        args.workers,
        env_kwargs,
    )
    report(doc, args.out)
    return doc


def report(doc: dict, out: Path | None) -> None:
    """Print ``doc``'s table and, with ``out``, write ``out/evaluation.json`` (atomically)."""
    from ttc_gym.utils.cli import atomic_write_text, fail

    sys.stdout.write(table(doc))
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
            atomic_write_text(out / "evaluation.json", json.dumps(doc, indent=2) + "\n")
        except OSError as exc:
            fail(f"cannot write into --out {out}: {exc}")


if __name__ == "__main__":
    main()
