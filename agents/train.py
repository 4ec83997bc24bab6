"""Train a MaskablePPO task planner for ``TrayCollab-v0`` under a shield.

    python -m ttc_gym.agents.train --shield ttc [--interaction high] [--timesteps N] [--n-envs 2]
                           [--seed 0] [--out runs/ppo_ttc_high] [--hyperparams FILE]
                           [--eval-freq 1000] [--eval-episodes 5] [--no-progress]
                           [--imitate nearest [--imitate-episodes 200]] [--fetch-action]
                           [--policy mlp|compartment|lstm]

Hyperparameters come from ``agents/hyperparams/maskable_ppo.yml``, keyed by env id (RL Zoo
style); command-line values override them. Several envs run in a ``SubprocVecEnv`` (seeded
``seed``, ``seed + 1``, ...); a ``MaskableEvalCallback`` evaluates on its own seeds (from
``seed + 10_000``) and keeps the best model; TensorBoard logs go to ``OUT/tb``, checkpoints to
``OUT/checkpoints``. The run ends with ``OUT/model.zip`` beside ``OUT/config.yml`` (everything
needed to rebuild the env and retrain), ``OUT/learning_curve.png`` and the evaluation log
``OUT/eval/evaluations.npz``. ``--imitate PLANNER`` first fits the policy (actor and critic) to
that scripted planner's episodes on the training population (:mod:`~ttc_gym.agents.imitation`),
a warm start saved as ``OUT/imitation.zip``. ``--policy compartment`` trains the policy that
scores every compartment with one shared network (:mod:`~ttc_gym.agents.policies`) instead of
SB3's flat MLP; ``--policy lstm`` trains an LSTM policy with sb3-contrib's ``RecurrentPPO``
(masked by the observation, :class:`~ttc_gym.agents.policies.MaskedLstmPolicy`; SB3's lockstep
sampler and ``EvalCallback``), the warm start fitted on whole episodes.
"""

from __future__ import annotations

import copy
import io
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import yaml

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams" / "maskable_ppo.yml"
ENV_ID = "TrayCollab-v0"
EVAL_SEED_OFFSET = 10_000  # evaluation episodes during training use seeds from here


def load_hyperparams(path: Path = HYPERPARAMS, env_id: str = ENV_ID) -> dict:
    try:
        table = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read hyperparameters {path}: {exc}") from None
    if not isinstance(table, dict) or env_id not in table:
        raise ValueError(f"{path} has no entry for {env_id!r}")
    return copy.deepcopy(table[env_id])


def make_env(env_kwargs: dict, frame_stack: int = 1):
    """The env, made in whatever process calls it (a SubprocVecEnv worker imports ttc_gym here,
    which registers the id). ``frame_stack`` > 1: the policy sees the last that many
    observations, oldest first, in one flat vector (Gymnasium's ``FrameStackObservation``, which
    repeats an episode's first observation until there are enough; ``ModelPlanner`` stacks
    them the same way)."""
    import gymnasium as gym

    import ttc_gym  # noqa: F401

    env = gym.make(ENV_ID, **env_kwargs)
    if frame_stack > 1:
        from gymnasium.wrappers import FlattenObservation, FrameStackObservation

        env = FlattenObservation(FrameStackObservation(env, frame_stack))
    return env


SAMPLERS = ("free", "lockstep")
"""How the training envs run: ``free``, each env's process runs its own copy of the policy for
its share of a rollout (:mod:`ttc_gym.agents.sampler`; MaskablePPO's policies); ``lockstep``,
SB3's loop, every decision of every env waiting for the slowest."""

LSTM_DEFAULTS = {"lstm_hidden_size": 64, "enable_critic_lstm": False}
"""``--policy lstm``'s policy arguments unless the hyperparameters' ``policy_kwargs`` set them:
an LSTM of the flat MLP's width for the actor; the critic an MLP on the observation (the value
of the team's remaining time depends on the tray and the clock, which the observation holds),
so that the model stays under 1 MB."""


def make_vec(
    env_kwargs: dict,
    n_envs: int,
    seed: int,
    subproc: bool,
    free: bool = False,
    frame_stack: int = 1,
):
    from functools import partial

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    from ttc_gym.agents.sampler import PolicyRollouts

    return make_vec_env(
        partial(make_env, env_kwargs, frame_stack),
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=SubprocVecEnv if subproc and n_envs > 1 else DummyVecEnv,
        wrapper_class=PolicyRollouts if free else None,
    )


def learning_curve_png(eval_npz: Path, title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(eval_npz)
    steps, results = data["timesteps"], data["results"]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    mean, std = results.mean(axis=1), results.std(axis=1)
    ax.plot(steps, mean, "o-", label="evaluation return (mean)")
    ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
    ax.set_xlabel("decisions (env steps)")
    ax.set_ylabel("episode return")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def train(
    shield: str,
    interaction: str,
    out: Path,
    timesteps: int | None = None,
    n_envs: int | None = None,
    seed: int = 0,
    hyperparams: Path = HYPERPARAMS,
    eval_freq: int = 1000,
    eval_episodes: int = 5,
    progress: bool = True,
    subproc: bool = True,
    tensorboard: bool = True,
    verbose: int = 1,
    substeps: int | None = None,
    sampler: str | None = None,
    frame_stack: int | None = None,
    joint_friction: bool = False,
    imitate: str | None = None,
    imitate_episodes: int = 200,
    fetch_action: bool = False,
    policy: str | None = None,
) -> Path:
    """Train and save; returns the path of ``model.zip`` (``verbose=0``: no line per
    evaluation; ``substeps``: the env's physics substeps per tick, None for its default; the
    shipped models were trained with 5, the 2 ms physics that was the default then;
    ``sampler``: one of :data:`SAMPLERS`, None for ``free`` (``lockstep`` for a recurrent
    policy, which runs only in SB3's loop); ``frame_stack``: observations the policy sees at
    once, :func:`make_env`, None for the hyperparameters' ``frame_stack`` or 1;
    ``joint_friction``: the Gen3's joint friction the shipped models were trained with,
    :attr:`~ttc_gym.sim.tick.SimConfig.joint_friction`; ``imitate``: a scripted planner whose
    ``imitate_episodes`` episodes the policy is first fitted to, :mod:`~ttc_gym.agents.imitation`,
    saved as ``OUT/imitation.zip`` before PPO starts; ``fetch_action``: the env's fetch decision,
    for a policy that may commit late, :class:`~ttc_gym.envs.TrayCollabEnv`; ``policy``: a name
    of :data:`~ttc_gym.agents.policies.POLICIES`, None for the hyperparameters' policy)."""
    from sb3_contrib import MaskablePPO, RecurrentPPO
    from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from ttc_gym.agents.policies import POLICIES
    from ttc_gym.agents.sampler import FreeRunningMaskablePPO

    from ttc_gym.utils.cli import atomic_write_bytes, atomic_write_text

    if sampler is not None and sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if policy is not None and policy not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {policy!r}")
    if imitate is not None:
        from ttc_gym.agents.scripted import PLANNERS

        if imitate not in PLANNERS:
            raise ValueError(f"imitate must be one of {sorted(PLANNERS)}, got {imitate!r}")
        if (
            isinstance(imitate_episodes, bool)
            or not isinstance(imitate_episodes, int)
            or (imitate_episodes < 1)
        ):
            raise ValueError(f"imitate_episodes must be an integer >= 1, got {imitate_episodes!r}")
    hp = load_hyperparams(hyperparams)
    n_envs = int(n_envs or hp.pop("n_envs", 1))
    hp.pop("n_envs", None)
    timesteps = int(timesteps or hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    frame_stack = hp.pop("frame_stack", 1) if frame_stack is None else frame_stack
    hp.pop("frame_stack", None)
    if isinstance(frame_stack, bool) or not isinstance(frame_stack, int) or frame_stack < 1:
        raise ValueError(f"frame_stack must be an integer >= 1, got {frame_stack!r}")
    if imitate is not None and frame_stack != 1:
        raise ValueError(f"imitate needs frame_stack 1, got {frame_stack!r}")
    env_kwargs = {**hp.pop("env_kwargs", {}), "shield": shield, "interaction": interaction}
    if substeps is not None:
        env_kwargs["substeps"] = substeps
    if joint_friction:
        env_kwargs["joint_friction"] = True
    if fetch_action:
        env_kwargs["fetch_action"] = True
    name = hp.pop("policy", "MlpPolicy")
    name = name if policy is None else policy
    policy_cls = POLICIES.get(name, name)  # a name of POLICIES, or SB3's own ("MlpPolicy")
    own = not isinstance(policy_cls, str)  # one of ours, not SB3's by name
    recurrent = own and issubclass(policy_cls, RecurrentActorCriticPolicy)
    if recurrent and sampler == "free":
        raise ValueError(f"policy {name!r} trains only with sampler 'lockstep', got 'free'")
    if own and frame_stack != 1:
        raise ValueError(f"policy {name!r} needs frame_stack 1, got {frame_stack!r}")
    sampler = sampler or ("lockstep" if recurrent else "free")
    model_hp = hp
    if recurrent:  # the LSTM's defaults under the hyperparameters' own policy arguments
        model_hp = {**hp, "policy_kwargs": {**LSTM_DEFAULTS, **hp.get("policy_kwargs", {})}}
    elif own:  # the shared scorer: the tray's compartments too
        probe = make_env(env_kwargs)
        centres = probe.unwrapped.compartments.tolist()
        probe.close()
        kw = {**hp.get("policy_kwargs", {}), "compartments": centres}
        model_hp = {**hp, "policy_kwargs": kw}
    out.mkdir(parents=True, exist_ok=True)
    config = {
        "env_id": ENV_ID,
        "env_kwargs": env_kwargs,
        "algo": "RecurrentPPO" if recurrent else "MaskablePPO",
        "policy": policy_cls if isinstance(policy_cls, str) else policy_cls.__name__,
        "hyperparams": model_hp if recurrent else hp,
        "n_envs": n_envs,
        "frame_stack": frame_stack,
        "n_timesteps": timesteps,
        "seed": seed,
        "sampler": sampler,
        "eval_seed_offset": EVAL_SEED_OFFSET,
        "command": " ".join(["python -m ttc_gym.agents.train", *sys.argv[1:]])
        if sys.argv[1:]
        else None,
    }
    free = sampler == "free"
    venv = make_vec(env_kwargs, n_envs, seed, subproc, free, frame_stack)
    eval_env = make_vec(
        env_kwargs, 1, seed + EVAL_SEED_OFFSET, subproc=False, frame_stack=frame_stack
    )
    algo = RecurrentPPO if recurrent else FreeRunningMaskablePPO if free else MaskablePPO
    model = algo(
        policy_cls,
        venv,
        seed=seed,
        verbose=0,
        tensorboard_log=str(out / "tb") if tensorboard else None,
        device="cpu",
        **model_hp,
    )
    if imitate is not None:
        from ttc_gym.agents import imitation

        t0 = time.perf_counter()
        demos = imitation.demonstrations(
            imitate, env_kwargs, imitate_episodes, seed + imitation.IMITATION_SEED_OFFSET,
            float(hp.get("gamma", 0.99)), workers=n_envs if subproc else 1,
        )  # fmt: skip
        fit = imitation.clone(model.policy, demos, seed=seed)
        config["imitate"] = {
            "planner": imitate,
            "episodes": imitate_episodes,
            "seed": seed + imitation.IMITATION_SEED_OFFSET,
            **fit,
            "wall_s": time.perf_counter() - t0,
        }
        if verbose:
            print(f"imitated {imitate}: {fit}", flush=True)
        model.save(out / "imitation.zip")
    callbacks = [
        (EvalCallback if recurrent else MaskableEvalCallback)(
            eval_env,
            n_eval_episodes=eval_episodes,
            eval_freq=max(1, eval_freq // n_envs),
            log_path=str(out / "eval"),
            best_model_save_path=str(out / "best"),
            deterministic=True,
            verbose=verbose,
        ),
        CheckpointCallback(save_freq=max(1, 5000 // n_envs), save_path=str(out / "checkpoints")),
    ]
    t0 = time.perf_counter()  # the PPO phase's wall time (the imitation's is its own)
    with warnings.catch_warnings():
        # the evaluation env is a DummyVecEnv beside SubprocVecEnv workers on purpose (one
        # process, its own seeds); SB3 warns about it at every run
        warnings.filterwarnings("ignore", "Training and eval env are not of the same type")
        model.learn(total_timesteps=timesteps, callback=callbacks, progress_bar=progress)
    config["wall_s"] = time.perf_counter() - t0
    model.save(out / "model.zip")
    atomic_write_text(out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    npz = out / "eval" / "evaluations.npz"
    if npz.exists():
        title = f"{config['algo']}, {shield} shield, {interaction} interaction"
        atomic_write_bytes(out / "learning_curve.png", learning_curve_png(npz, title))
    venv.close()
    eval_env.close()
    return out / "model.zip"


def main(argv: list[str] | None = None) -> Path:
    from ttc_gym.agents.scripted import PLANNERS

    from ttc_gym.sim.tick import MAX_SUBSTEPS
    from ttc_gym.utils.cli import Parser, check_int_range, fail

    parser = Parser(prog="ttc-gym train", description=__doc__.split("\n\n")[0])
    parser.add_argument("--shield", choices=("ttc", "iso", "fuzzy_iso", "none"), default="ttc")
    parser.add_argument("--interaction", choices=("low", "medium", "high"), default="high")
    parser.add_argument("--timesteps", type=int, help="decisions to train (default: hyperparams)")
    parser.add_argument("--n-envs", type=int, help="parallel envs (default: hyperparams)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="run folder (default runs/ppo_<shield>_<level>)")
    parser.add_argument("--hyperparams", type=Path, default=HYPERPARAMS)
    parser.add_argument("--eval-freq", type=int, default=1000, help="decisions between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--substeps",
        type=int,
        help=f"physics substeps per 10 ms tick, 1..{MAX_SUBSTEPS} (default: the env's; the "
        "shipped models: 5)",
    )
    parser.add_argument(
        "--joint-friction",
        action="store_true",
        help="the Gen3's joint friction of the shipped models' training (dropped since)",
    )
    parser.add_argument(
        "--sampler",
        choices=SAMPLERS,
        help="free: each env runs its own copy of the policy for its share of a rollout; "
        "lockstep: SB3's loop (default: free; lockstep for --policy lstm)",
    )
    parser.add_argument(
        "--frame-stack",
        type=int,
        help="the policy sees the last K observations at once (default: hyperparams, or 1)",
    )
    parser.add_argument(
        "--imitate",
        choices=tuple(PLANNERS),
        help="fit the policy to this scripted planner's episodes before PPO (a warm start)",
    )
    parser.add_argument(
        "--imitate-episodes", type=int, default=200, help="its episodes (default 200)"
    )
    parser.add_argument(
        "--fetch-action",
        action="store_true",
        help="give the robot the fetch decision (the env's fetch_action: a token first, its "
        "compartment at the next decision)",
    )
    parser.add_argument(
        "--policy",
        choices=("mlp", "compartment", "lstm"),
        help="mlp: SB3's flat MLP; compartment: one network scores every compartment; lstm: "
        "an LSTM policy trained by RecurrentPPO (default: the hyperparameters', mlp)",
    )
    args = parser.parse_args(argv)
    if args.imitate_episodes < 1:
        fail(f"--imitate-episodes must be >= 1, got {args.imitate_episodes}")
    if args.frame_stack is not None and args.frame_stack < 1:
        fail(f"--frame-stack must be >= 1, got {args.frame_stack}")
    check_int_range("--substeps", args.substeps, 1, MAX_SUBSTEPS)
    for name in ("timesteps", "n_envs"):
        v = getattr(args, name)
        if v is not None and v < 1:
            fail(f"--{name.replace('_', '-')} must be >= 1, got {v}")
    if args.eval_freq < 1 or args.eval_episodes < 1:
        fail("--eval-freq and --eval-episodes must be >= 1")
    out = args.out or Path("runs") / f"ppo_{args.shield}_{args.interaction}"
    try:
        path = train(
            args.shield,
            args.interaction,
            out,
            args.timesteps,
            args.n_envs,
            args.seed,
            args.hyperparams,
            args.eval_freq,
            args.eval_episodes,
            not args.no_progress,
            substeps=args.substeps,
            sampler=args.sampler,
            frame_stack=args.frame_stack,
            joint_friction=args.joint_friction,
            imitate=args.imitate,
            imitate_episodes=args.imitate_episodes,
            fetch_action=args.fetch_action,
            policy=args.policy,
        )
    except (ValueError, OSError) as exc:  # bad settings, or --out cannot be written
        fail(str(exc))
    print(f"saved {path} and {path.parent / 'config.yml'}")
    return path


if __name__ == "__main__":
    main()
