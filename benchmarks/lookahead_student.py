"""A student of the lookahead: a planner fitted to the lookahead planner's own decisions.

    python -m ttc_gym.benchmarks.lookahead_student LOOKAHEAD.json --out DIR
        [--warm late [--warm-episodes 400]] [--teacher-weight 4] [--epochs 100] [--seed 0]

``LOOKAHEAD.json`` is the ``evaluation.json`` of a ``planner_lookahead`` run: the actions it
took in each episode. The lookahead knows the simulator's state and scores every action by its
mean over sampled futures, so its choices carry much less of the outcomes' noise than the
returns PPO learns from (one decision is worth about 0.05 targets per minute, the person's
futures spread an episode's score by about 1.1). A student that sees only the observation,
fitted to a privileged teacher's labels, is the scheme of "learning by cheating" (Chen, Zhou,
Koltun and Krähenbühl, CoRL 2019).

Each of the teacher's episodes is replayed on the env it ran on (its shield, interaction,
population and fetch decision; the same seed and actions give the same episode): the replay
must fill the tray at the rate the file records, to the bit, or the run stops with the seed
that differs. The replays give the observation and the mask of each of the teacher's decisions.
The student, MaskablePPO's flat MLP of the hyperparameters (``agents/hyperparams``), is fitted
to them by behaviour cloning (:func:`ttc_gym.agents.imitation.clone`, the actor by the masked
likelihood of the teacher's actions, the critic by the returns under the training reward).
``--warm PLANNER`` adds that scripted planner's ``--warm-episodes`` episodes on the train
population (the warm start of ``ttc-gym train --imitate``) beside the teacher's, whose episodes
then count ``--teacher-weight`` times each, so that the student knows the states the teacher's
few episodes never visit.

``DIR/model.zip`` and ``DIR/config.yml`` (the env, the teacher's file, planner and seeds, the
fit): ``ttc-gym evaluate --planner DIR/model.zip`` plans with it. The teacher's episodes are
usually of the test population: evaluate the student on seeds the teacher did not see
(``config.yml``'s ``teacher.seeds``), never on them.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import yaml

from ttc_gym.envs.tray_collab import DEFAULT_EPISODE_S
from ttc_gym.utils.cli import Parser, atomic_write_text, fail

ENV_FIELDS = ("shield", "interaction", "population", "fetch_action", "substeps", "joint_friction")
"""What an evaluation file records of its env, for the replay."""


class Replay:
    """A planner that takes the actions it is given, in order (and fails past their end)."""

    def __init__(self, actions: list[int]):
        self.actions = [int(a) for a in actions]
        self.i = 0

    def reset(self, seed=None) -> None:
        self.i = 0

    def act(self, obs, mask) -> int:
        if self.i >= len(self.actions):
            raise ValueError(f"the episode goes on past the {len(self.actions)} recorded actions")
        a = self.actions[self.i]
        if not mask[a]:
            raise ValueError(f"recorded action {a} at decision {self.i} is masked in the replay")
        self.i += 1
        return a


def teacher_env_kwargs(doc: dict, reward_weights: dict | None = None) -> dict:
    """The env settings of the teacher's evaluation (its ``max_episode_s`` and ``person`` when
    it records them; and the training reward, which changes no episode, only the returns the
    critic is fitted to)."""
    missing = [k for k in ("shield", "interaction", "per_episode") if k not in doc]
    if missing:
        raise ValueError(f"not an evaluation of planner_lookahead: no {', '.join(missing)}")
    kw = {k: doc[k] for k in ENV_FIELDS if doc.get(k) is not None}
    kw["fetch_action"] = bool(kw.get("fetch_action", False))
    kw["max_episode_s"] = float(doc.get("max_episode_s", DEFAULT_EPISODE_S))
    if doc.get("person"):  # the fixed parameters of every drawn person
        kw["human_params"] = dict(doc["person"])
    if reward_weights:
        kw["reward_weights"] = dict(reward_weights)
    return kw


def replay_episodes(doc: dict, gamma: float, env_kwargs: dict | None = None) -> list[dict]:
    """The teacher's episodes replayed (:func:`ttc_gym.agents.imitation.record`) on
    ``env_kwargs`` (None: :func:`teacher_env_kwargs` of ``doc``); each checked against the
    file's targets per minute."""
    from ttc_gym.agents.evaluate import evaluation_metrics, make_env
    from ttc_gym.agents.imitation import record

    kw = dict(teacher_env_kwargs(doc) if env_kwargs is None else env_kwargs)
    shield, interaction = kw.pop("shield"), kw.pop("interaction")
    env = make_env(shield, interaction, kw)
    out = []
    for row in doc["per_episode"]:
        if "actions" not in row:
            raise ValueError(f"episode {row.get('seed')} records no actions")
        seed = int(row["seed"])
        episode = record(env, Replay(row["actions"]), seed, gamma)
        got = evaluation_metrics(episode.pop("info"), float(env.unwrapped.data.time))
        if got["targets_per_min"] != row["targets_per_min"] or len(episode["action"]) != len(
            row["actions"]
        ):
            raise ValueError(
                f"seed {seed}: the replay fills {got['targets_per_min']!r} targets per minute in "
                f"{len(episode['action'])} decisions, the file {row['targets_per_min']!r} in "
                f"{len(row['actions'])}: not the env the teacher ran on"
            )
        out.append(episode)
    env.close()
    return out


def student(
    lookahead: Path,
    out: Path,
    warm: str | None = None,
    warm_episodes: int = 400,
    teacher_weight: int = 4,
    epochs: int = 100,
    seed: int = 0,
) -> Path:
    """Fit and save the student (module docstring); returns ``DIR/model.zip``."""
    from sb3_contrib import MaskablePPO
    from ttc_gym.agents import imitation, train

    if teacher_weight < 1 or epochs < 1 or warm_episodes < 1:
        raise ValueError(
            "teacher_weight, epochs and warm_episodes must be >= 1, got "
            f"{teacher_weight}, {epochs}, {warm_episodes}"
        )
    try:
        doc = json.loads(Path(lookahead).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read {lookahead}: {exc}") from None
    hp = train.load_hyperparams()
    for key in ("n_envs", "n_timesteps", "frame_stack"):
        hp.pop(key, None)
    hp.pop("policy", None)
    env_hp = hp.pop("env_kwargs", {})
    gamma = float(hp.get("gamma", 0.99))
    t0 = time.perf_counter()
    kw = teacher_env_kwargs(doc, env_hp.get("reward_weights"))
    teacher = replay_episodes(doc, gamma, kw)
    episodes = teacher * teacher_weight
    if warm is not None:
        warm_kw = {**env_hp, **{k: kw[k] for k in ("shield", "interaction", "fetch_action")}}
        episodes += imitation.run_episodes(
            warm, warm_kw, warm_episodes, seed + imitation.IMITATION_SEED_OFFSET, gamma
        )
    demos = imitation.stack(episodes)
    venv = train.make_vec({**kw, "population": "train"}, 1, seed, subproc=False)
    model = MaskablePPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **hp)
    fit = imitation.clone(model.policy, demos, epochs=epochs, seed=seed)
    with_teacher = imitation.scores(model.policy, imitation.stack(teacher))
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    venv.close()
    config = {
        "env_id": train.ENV_ID,
        "env_kwargs": {k: v for k, v in kw.items() if k != "population"},
        "algo": "MaskablePPO",
        "policy": "MlpPolicy",
        "hyperparams": hp,
        "frame_stack": 1,
        "seed": seed,
        "teacher": {
            "file": str(lookahead),
            "planner": doc.get("planner"),
            "population": doc.get("population"),
            "seeds": [int(r["seed"]) for r in doc["per_episode"]],
            "decisions": with_teacher["decisions"],
            "weight": teacher_weight,
            "agreement": with_teacher["accuracy"],
        },
        "warm": None if warm is None else {"planner": warm, "episodes": warm_episodes},
        "fit": {**fit, "epochs": epochs, "wall_s": time.perf_counter() - t0},
        "command": " ".join(["python -m ttc_gym.benchmarks.lookahead_student", *sys.argv[1:]])
        if sys.argv[1:]
        else None,
    }
    atomic_write_text(out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    return out / "model.zip"


def main(argv: list[str] | None = None) -> Path:
    from ttc_gym.agents.scripted import PLANNERS

    parser = Parser(
        prog="python -m ttc_gym.benchmarks.lookahead_student",
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("lookahead", type=Path, help="a planner_lookahead evaluation.json")
    parser.add_argument("--out", type=Path, required=True, help="folder for model.zip")
    parser.add_argument("--warm", choices=tuple(PLANNERS), help="a scripted planner beside it")
    parser.add_argument("--warm-episodes", type=int, default=400)
    parser.add_argument("--teacher-weight", type=int, default=4)
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        path = student(
            args.lookahead, args.out, args.warm, args.warm_episodes, args.teacher_weight,
            args.epochs, args.seed,
        )  # fmt: skip
    except (ValueError, OSError) as exc:
        fail(str(exc))
    print(f"saved {path} and {path.parent / 'config.yml'}")
    return path


if __name__ == "__main__":
    main()
