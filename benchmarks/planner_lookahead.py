"""How much could a task planner win? Planners that plan with the simulator itself.

    python -m ttc_gym.benchmarks.planner_lookahead [--planner clairvoyant] [--futures 4]
        [--shield ttc] [--interaction high] [--population test] [--episodes 20]
        [--seed 100000] [--workers 2] [--fetch-action [--candidates planners]] [--out DIR]

Two reference planners that no robot could run, to read a real planner's score against. Both
choose the robot's next compartment (or a wait) by simulating what follows each allowed action
to the end of the episode, with nearest-first after it (the base heuristic):

- ``clairvoyant`` knows the episode's whole future: it tries each action on a copy of the env,
  which continues the seeded episode's own random draws, keeps whichever gives the most targets
  per minute, and never ends below a trajectory it has already seen (a "fortified" rollout, so it
  never scores below nearest-first on a seed; Bertsekas, Tsitsiklis and Wu, J. Heuristics 3,
  1997). What it wins includes luck: the person's random choices (its next compartment,
  pauses, whether it yields) differ with the robot's action, and it picks the action whose
  draws turn out best.
- ``lookahead`` knows the person's parameters and the state of its motion, but not its future
  draws: each action is scored by its mean over ``--futures`` sampled futures (the env's
  generator reseeded from the seed, the decision and the future's index, the same futures for
  every action), and it takes the best mean, nearest-first's action on a tie. A planner that
  reads the person from the observation knows less than this one.

With ``--fetch-action`` the env has the fetch decision (``TrayCollab-v0(fetch_action=True)``)
and the base heuristic is ``late`` (fetch first, then nearest-first away from the person's
announced target), the strongest scripted planner there: both planners then ask what the
planners with that decision could win over ``late``. ``--candidates planners`` (with
``--fetch-action``) lets the lookahead choose only between what ``late`` and nearest-first would
do at each decision (commit late or commit now): what knowing the person's state wins from
that one lever, at a fraction of the cost of scoring every allowed action.

The gap from nearest-first to ``lookahead`` shows what knowing the person wins with this many
futures; the gap from ``lookahead`` to ``clairvoyant`` is what only knowing the future can win.
A rollout runs on a copy of the env at the decision (``copy.deepcopy``, which continues bit for
bit as the original would), once per allowed action (and future) per decision.

``DIR/evaluation.json`` has the schema of ``ttc-gym evaluate`` (the planner named
``clairvoyant`` or ``lookahead4``, plus ``rollouts`` and ``actions`` per episode), so
``planners_report`` pairs it with nearest-first's evaluation on the common seeds.
``lookahead`` adds what deviating from nearest-first is worth at each of its decisions
(:func:`_advantages`), summed per episode (``advantage_upper``, ``advantage_split``) and
averaged with 95 % CIs (``advantage``): the first is biased up (the best of noisy means), the
second scores the action chosen on half the futures on the other half.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from ttc_gym.humans.population import POPULATIONS
from ttc_gym.utils.stats import mean_ci95

PLANNERS = ("clairvoyant", "lookahead")
CANDIDATES = ("all", "planners")


def _replay(env, seed: int, actions: list[int]) -> dict:
    """Reset with ``seed`` and take ``actions``: the last step's info."""
    env.reset(seed=seed)
    for a in actions:
        *_, info = env.step(a)
    return info


def _score(env, info) -> float:
    """Targets per simulated minute, as ``ttc-gym evaluate`` counts them."""
    filled = info["targets_filled_robot"] + info["targets_filled_human"]
    return filled / (float(env.unwrapped.data.time) / 60.0)


def _rollout(snapshot, first: int, base, future=None) -> tuple[float, list[int]]:
    """A copy of ``snapshot`` (an env at a decision) takes ``first``, then the base heuristic
    (``base``: nearest-first, or ``late`` with the fetch decision) to the episode's end: its
    score and actions. ``future``, a generator, replaces the copy's random state (a sampled
    future); without it the copy continues the episode's own."""
    env = copy.deepcopy(snapshot)  # continues bit for bit as the original would
    u = env.unwrapped
    if future is not None:
        u.np_random.bit_generator.state = future.bit_generator.state
    actions = [first]
    obs, _, terminated, truncated, info = env.step(first)
    while not (terminated or truncated):
        a = int(base.act(obs, u.action_masks()))
        obs, _, terminated, truncated, info = env.step(a)
        actions.append(a)
    return _score(env, info), actions


def clairvoyant(env, seed: int, base) -> tuple[list[int], int]:
    """The fortified rollout over the seed's own future (module docstring): its actions and the
    number of rollouts it ran."""
    obs, _ = env.reset(seed=seed)
    best_score, best = _rollout(env, int(base.act(obs, env.unwrapped.action_masks())), base)
    prefix: list[int] = []
    rollouts = 1
    while len(prefix) < len(best):
        for a in np.flatnonzero(env.unwrapped.action_masks()).tolist():
            if a != best[len(prefix)]:
                score, actions = _rollout(env, a, base)
                rollouts += 1
                if score > best_score:
                    best, best_score = [*prefix, *actions], score
        prefix.append(best[len(prefix)])
        env.step(prefix[-1])
    return best, rollouts


def lookahead(
    env, seed: int, base, futures: int, others: tuple = ()
) -> tuple[list[int], int, list[dict]]:
    """Each allowed action's mean over ``futures`` sampled futures (module docstring): the
    actions taken, the number of rollouts run, and per decision with a choice its index among
    the episode's decisions (``step``), the number of allowed actions, the base heuristic's
    action and the one taken (``nearest``, ``choice``; the wait is ``n``, the fetch ``n + 1``),
    and the estimates of :func:`_advantages`. With ``others`` (planners), only the base's
    action and theirs are candidates, not every allowed action."""
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    prefix: list[int] = []
    rollouts = 0
    decisions = []
    done = False
    while not done:
        mask = u.action_masks()
        default = choice = int(base.act(obs, mask))
        if others:
            allowed = sorted({default, *(int(p.act(obs, mask)) for p in others)})
        else:
            allowed = np.flatnonzero(mask).tolist()
        if len(allowed) > 1:
            scores = {
                a: [
                    _rollout(env, a, base, np.random.default_rng([seed, len(prefix), k]))[0]
                    for k in range(futures)
                ]
                for a in allowed
            }
            rollouts += futures * len(allowed)
            means = {a: float(np.mean(v)) for a, v in scores.items()}
            best = max(allowed, key=lambda a: means[a])
            if means[best] > means[default]:
                choice = best
            decisions.append(
                {
                    "step": len(prefix),
                    "allowed": len(allowed),
                    "nearest": default,
                    "choice": choice,
                    **_advantages(scores, default),
                }
            )
        prefix.append(choice)
        obs, _, terminated, truncated, _ = env.step(choice)
        done = terminated or truncated
    return prefix, rollouts, decisions


def _advantages(scores: dict[int, list[float]], default: int) -> dict[str, float | None]:
    """What deviating from nearest-first (``default``) here is worth, in targets per minute, from
    each action's scores over the same futures: ``upper``, the best mean minus the default's
    (biased up: the best of noisy means), and ``split``, the action that is best on the even
    futures scored against the default on the odd ones (unbiased for that action; None with
    one future)."""
    means = {a: np.mean(v) for a, v in scores.items()}
    out: dict[str, float | None] = {"upper": float(max(means.values()) - means[default])}
    if len(scores[default]) < 2:
        out["split"] = None
        return out
    pick = max(scores, key=lambda a: (np.mean(scores[a][0::2]), a == default))
    out["split"] = float(np.mean(scores[pick][1::2]) - np.mean(scores[default][1::2]))
    return out


def base_planner(env):
    """The base heuristic the rollouts follow: ``late`` on an env with the fetch decision,
    nearest-first otherwise (module docstring)."""
    from ttc_gym.agents.scripted import LatePlanner, NearestPlanner

    return (LatePlanner if env.unwrapped.fetch_action is not None else NearestPlanner)(env=env)


def _run(job: tuple) -> list[dict]:
    from ttc_gym.agents.evaluate import evaluation_metrics, make_env
    from ttc_gym.agents.scripted import NearestPlanner

    planner, futures, candidates, shield, interaction, seeds, env_kwargs = job
    env = make_env(shield, interaction, env_kwargs)
    base = base_planner(env)
    others = (NearestPlanner(env=env),) if candidates == "planners" else ()
    rows = []
    for seed in seeds:
        extra = {}
        if planner == "clairvoyant":
            actions, rollouts = clairvoyant(env, seed, base)
        else:
            actions, rollouts, decisions = lookahead(env, seed, base, futures, others)
            extra = {
                "advantage_upper": sum(d["upper"] for d in decisions),
                "advantage_split": None if futures < 2 else sum(d["split"] for d in decisions),
                "decisions": decisions,
            }
        info = _replay(env, seed, actions)  # the episode it chose, played once more
        row = evaluation_metrics(info, float(env.unwrapped.data.time))
        rows.append({"seed": seed, **row, "rollouts": rollouts, "actions": actions, **extra})
    env.close()
    return rows


def evaluate_lookahead(
    planner: str,
    shield: str = "ttc",
    interaction: str = "high",
    episodes: int = 20,
    seed: int = 100_000,
    workers: int = 2,
    futures: int = 4,
    env_kwargs: dict | None = None,
    candidates: str = "all",
) -> dict:
    """``planner`` (``clairvoyant`` or ``lookahead``) on ``episodes`` seeds from ``seed``: a
    document with the schema of ``ttc-gym evaluate``. ``candidates``: ``all`` allowed actions,
    or (``lookahead`` with the fetch decision) only what the ``planners`` late and nearest-first
    would do."""
    from ttc_gym.agents.evaluate import evaluation_doc, map_seeds

    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {', '.join(PLANNERS)}, got {planner!r}")
    kwargs = env_kwargs or {}
    if candidates not in CANDIDATES:
        raise ValueError(f"candidates must be one of {', '.join(CANDIDATES)}, got {candidates!r}")
    if candidates == "planners" and (planner != "lookahead" or not kwargs.get("fetch_action")):
        raise ValueError(
            "candidates 'planners' needs the lookahead with the fetch decision, got "
            f"{planner!r} with fetch_action {bool(kwargs.get('fetch_action'))}"
        )
    rows = map_seeds(
        _run,
        lambda chunk: (planner, futures, candidates, shield, interaction, chunk, kwargs),
        list(range(seed, seed + episodes)),
        workers,
    )
    name = planner if planner == "clairvoyant" else f"lookahead{futures}"
    name += "_planners" if candidates == "planners" else ""
    doc = evaluation_doc(name, shield, interaction, episodes, seed, kwargs, rows)
    per_episode = doc.pop("per_episode")  # kept last, after what only these planners add
    doc["base"] = "late" if kwargs.get("fetch_action") else "nearest"
    doc["futures"] = futures if planner == "lookahead" else None
    doc["candidates"] = candidates
    doc["advantage"] = (
        None
        if planner == "clairvoyant"
        else {k: mean_ci95([r[f"advantage_{k}"] for r in rows]) for k in ("upper", "split")}
    )
    doc["per_episode"] = per_episode
    return doc


def main(argv: list[str] | None = None) -> dict:
    from ttc_gym.agents.evaluate import make_env, report

    from ttc_gym.utils.cli import Parser, fail

    parser = Parser(
        prog="python -m ttc_gym.benchmarks.planner_lookahead",
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("--planner", choices=PLANNERS, default="clairvoyant")
    parser.add_argument("--futures", type=int, default=4, help="sampled futures (lookahead)")
    parser.add_argument("--shield", choices=("ttc", "iso", "fuzzy_iso", "none"), default="ttc")
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    parser.add_argument("--population", choices=tuple(POPULATIONS), default="test")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-episode-s", type=float, default=180.0)
    parser.add_argument(
        "--fetch-action",
        action="store_true",
        help="the env with the fetch decision; the rollouts follow late instead of nearest-first",
    )
    parser.add_argument(
        "--candidates",
        choices=CANDIDATES,
        default="all",
        help="all allowed actions, or (lookahead, --fetch-action) only late's and nearest-first's",
    )
    parser.add_argument("--out", type=Path, help="folder for evaluation.json (default: print only)")
    args = parser.parse_args(argv)
    for name in ("futures", "episodes", "workers"):
        if getattr(args, name) < 1:
            fail(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.seed < 0:
        fail(f"--seed must be >= 0, got {args.seed}")
    if args.candidates == "planners" and (args.planner != "lookahead" or not args.fetch_action):
        fail("--candidates planners needs --planner lookahead and --fetch-action")
    env_kwargs = {"max_episode_s": args.max_episode_s, "population": args.population}
    if args.fetch_action:
        env_kwargs["fetch_action"] = True
    try:  # the env's own checks, once here: a bad value ends in one line, not in N workers
        make_env(args.shield, args.interaction, env_kwargs).close()
    except ValueError as exc:
        fail(str(exc))
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        fail(f"--out must be a folder, got the file {args.out}")
    doc = evaluate_lookahead(
        args.planner,
        args.shield,
        args.interaction,
        args.episodes,
        args.seed,
        args.workers,
        args.futures,
        env_kwargs,
        args.candidates,
    )
    report(doc, args.out)
    return doc


if __name__ == "__main__":
    main()
