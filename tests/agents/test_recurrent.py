"""The LSTM planner (``--policy lstm``): its mask read from the observation against the env's,
masked actions never taken or learnt from, the warm start on whole episodes, the planner that
carries the LSTM's state, a training run, and its refusals."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from sb3_contrib import RecurrentPPO
from ttc_gym.agents import evaluate, imitation, train
from ttc_gym.agents.policies import MaskedLstmPolicy, observed_mask
from ttc_gym.agents.scripted import make_planner

import ttc_gym  # noqa: F401
from tests.agents.tiny import TINY_HYPERPARAMS
from ttc_gym.envs.layout import ObsLayout

N = 12
KW = {"interaction": "high", "shield": "ttc", "max_episode_s": 20.0}


@pytest.fixture(scope="module")
def env():
    e = gym.make("TrayCollab-v0", **KW, fetch_action=True)
    yield e
    e.close()


def _model(env, seed=0, learning_rate=3e-4):
    kw = {"lstm_hidden_size": 16, "enable_critic_lstm": False, "net_arch": [16]}
    return RecurrentPPO(MaskedLstmPolicy, env, policy_kwargs=kw, n_steps=16, batch_size=16,
                        n_epochs=2, learning_rate=learning_rate, device="cpu",
                        seed=seed)  # fmt: skip


def _mask_oracle(obs, n_actions):
    """The env's rule, element by element in plain Python."""
    L = ObsLayout((len(obs) - 24) // 5)
    free = [obs[L.filled][k] == 0 and obs[L.robot_may_fill][k] == 1 for k in range(L.n)]
    mask = [*free, True]
    if n_actions == L.n + 2:
        mask.append(obs[L.holding] == 0 and any(free))
    return mask


@pytest.mark.parametrize("fetch, planner", [(False, "nearest"), (True, "late"), (True, "random")])
def test_the_observed_mask_is_the_envs_mask_at_every_decision(fetch, planner):
    """Two episodes of each planner (the random one fetches early, holds, and leaves
    compartments the robot may not fill): the mask read from the observation is the env's,
    and the plain-Python oracle's."""
    e = gym.make("TrayCollab-v0", **KW, fetch_action=fetch)
    p = make_planner(planner, e, 3)
    decisions, held = 0, 0
    for seed in (5, 6):
        obs, _ = e.reset(seed=seed)
        p.reset(seed)
        done = False
        while not done:
            mask = e.unwrapped.action_masks()
            seen = observed_mask(th.as_tensor(obs[None]), e.action_space.n).numpy()[0]
            assert seen.tolist() == mask.tolist() == _mask_oracle(obs, e.action_space.n)
            decisions, held = decisions + 1, held + bool(e.unwrapped.cell.holding)
            obs, _, terminated, truncated, _ = e.step(int(p.act(obs, mask)))
            done = terminated or truncated
    assert decisions >= 6 and (held > 0 or planner != "late")  # late: a held token masks a fetch
    e.close()


def test_the_observed_mask_by_hand():
    L = ObsLayout(N)
    obs = np.zeros((2, L.size), np.float32)
    obs[:, L.robot_may_fill] = 1.0
    obs[0, L.filled] = 1.0
    obs[0, L.filled.start + 4] = 0.0  # only compartment 4 free, the gripper empty
    obs[1, L.holding] = 1.0
    obs[1, L.robot_may_fill.start + 2] = 0.0  # all free but 2, the gripper holding
    mask = observed_mask(th.as_tensor(obs), N + 2).numpy()
    assert np.flatnonzero(mask[0]).tolist() == [4, N, N + 1]
    assert np.flatnonzero(~mask[1]).tolist() == [2, N + 1]
    assert observed_mask(th.as_tensor(obs), N + 1).shape == (2, N + 1)


@pytest.mark.parametrize(
    "shape, n_actions, match",
    [((2, 50), N + 1, "obs must be \\(batch, ObsLayout\\(n\\).size\\), got shape \\(2, 50\\)"),
     ((ObsLayout(N).size,), N + 1, "got shape \\(84,\\)"),
     ((1, ObsLayout(N).size), N + 3, "n_actions must be 13 or 14 for 12 compartments, got 15")],
)  # fmt: skip
def test_the_observed_mask_refuses_what_is_not_an_observation(shape, n_actions, match):
    with pytest.raises(ValueError, match=match):
        observed_mask(th.zeros(shape), n_actions)


def test_masked_actions_have_no_probability_when_collecting_or_learning(env):
    """A rollout's masked actions: probability 0 in the collecting pass, the same log-probability
    when PPO re-evaluates the rollout as when it was collected (a learning rate of 0 keeps the
    policy that collected it), and a learn() that keeps every parameter finite."""
    trained = _model(env)
    before = [p.detach().clone() for p in trained.policy.parameters()]
    trained.learn(32)
    after = list(trained.policy.parameters())
    assert all(th.isfinite(p).all() for p in after)
    assert any(not th.equal(a, b) for a, b in zip(after, before, strict=True))
    model = _model(env, learning_rate=0.0)
    model.learn(16)
    buf = model.rollout_buffer
    obs = th.as_tensor(buf.observations.reshape(-1, ObsLayout(N).size))
    mask = observed_mask(obs, N + 2)
    assert (~mask).any() and mask.any(dim=1).all()
    taken = th.as_tensor(buf.actions.reshape(-1)).long()
    assert mask[th.arange(len(taken)), taken].all()  # no collected action was masked
    batch = next(model.rollout_buffer.get(batch_size=None))  # the rollout, as train() sees it
    with th.no_grad():
        _, log_prob, _ = model.policy.evaluate_actions(
            batch.observations, batch.actions.long().flatten(), batch.lstm_states,
            batch.episode_starts,
        )  # fmt: skip
        dist, _ = model.policy.get_distribution(batch.observations, batch.lstm_states.pi,
                                                batch.episode_starts)  # fmt: skip
    real = batch.mask > 0
    th.testing.assert_close(log_prob[real], batch.old_log_prob[real], rtol=1e-5, atol=1e-5)
    probs = dist.distribution.probs[real]
    seen = observed_mask(batch.observations[real], N + 2)
    assert (probs[~seen] == 0).all() and th.allclose(probs.sum(1), th.ones(len(probs)))


def test_the_policy_refuses_to_sample_without_an_observation(env):
    with pytest.raises(RuntimeError, match="needs the observation"):
        _model(env).policy._get_action_dist_from_latent(th.zeros(1, 16))


@pytest.fixture(scope="module")
def demos():
    return imitation.demonstrations("late", {**KW, "fetch_action": True}, 3, 30_000, 0.9, 1)


def test_the_demonstrations_mark_each_episodes_first_decision(demos):
    starts = np.flatnonzero(demos["start"])
    assert starts[0] == 0 and len(starts) == 3 and demos["start"].dtype == bool
    first = demos["obs"][starts]  # every episode starts with the empty tray
    assert (first[:, ObsLayout(N).filled] == 0).all()


def test_a_cloned_lstm_takes_the_planners_actions_step_by_step(demos, tmp_path):
    """Fitted on whole padded episodes, the LSTM then acts one decision at a time from its
    carried state (as ModelPlanner does) and takes the actions it was fitted to: the padded
    sequences and the step-by-step pass are the same computation."""
    model = _model(gym.make("TrayCollab-v0", **KW, fetch_action=True))
    fit = imitation.clone(model.policy, demos, epochs=300, batch_size=32, seed=0)
    assert fit["decisions"] == len(demos["action"]) and fit["accuracy"] == 1.0
    assert fit["value_rmse"] < 0.5 * float(np.std(demos["return"])) + 0.05
    taken, state = [], None
    for obs, start in zip(demos["obs"], demos["start"], strict=True):
        a, state = model.predict(obs, state=state, episode_start=np.array([start]),
                                 deterministic=True)  # fmt: skip
        taken.append(int(a))
    assert taken == demos["action"].tolist()
    with pytest.raises(ValueError, match="must mark each episode's first decision"):
        imitation.clone(model.policy, {**demos, "start": np.zeros_like(demos["start"])})


def test_an_lstm_trains_records_itself_and_plans(tmp_path, demos):
    """The tiny training run with the warm start: config.yml says RecurrentPPO, lockstep and
    the LSTM's arguments; ModelPlanner loads it by that, carries the LSTM's state through an
    episode (the same actions as the model fed the same states), starts the next one from zero,
    and two evaluations on the same seeds agree."""
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(TINY_HYPERPARAMS))
    path = train.train(
        "ttc", "high", tmp_path / "run", hyperparams=hp, eval_freq=16, eval_episodes=1,
        progress=False, subproc=False, tensorboard=False, verbose=0, imitate="late",
        imitate_episodes=2, fetch_action=True, policy="lstm",
    )  # fmt: skip
    cfg = yaml.safe_load((path.parent / "config.yml").read_text())
    assert (cfg["algo"], cfg["policy"], cfg["sampler"]) == (
        "RecurrentPPO", "MaskedLstmPolicy", "lockstep")  # fmt: skip
    assert cfg["hyperparams"]["policy_kwargs"] == {
        **train.LSTM_DEFAULTS, "net_arch": [16]}  # fmt: skip
    assert (path.parent / "imitation.zip").is_file() and (path.parent / "eval").is_dir()
    planner = evaluate.ModelPlanner(path)
    assert planner.recurrent and isinstance(planner.model.policy, MaskedLstmPolicy)
    e = gym.make("TrayCollab-v0", **KW, fetch_action=True)
    runs = []
    for seed in (7, 7):  # the same episode twice: reset() forgets the state
        obs, _ = e.reset(seed=seed)
        planner.reset(seed)
        state, start, done, actions = None, True, False, []
        while not done:
            a = planner.act(obs, e.unwrapped.action_masks())
            expected, state = planner.model.predict(
                obs, state=state, episode_start=np.array([start]), deterministic=True
            )
            assert a == int(expected)
            start = False
            actions.append(a)
            obs, _, terminated, truncated, _ = e.step(a)
            done = terminated or truncated
        assert planner._state is not None
        runs.append(actions)
    assert runs[0] == runs[1] and len(runs[0]) >= 4
    docs = [evaluate.evaluate(str(path), "ttc", "high", 2, 0, 1, {"fetch_action": True,
                                                                 "max_episode_s": 20.0})
            for _ in range(2)]  # fmt: skip
    assert docs[0]["episodes"] == docs[1]["episodes"]
    assert docs[0]["metrics"]["targets_per_min"]["n"] == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [({"policy": "lstm", "sampler": "free"}, "trains only with sampler 'lockstep', got 'free'"),
     ({"policy": "lstm", "frame_stack": 2}, "policy 'lstm' needs frame_stack 1, got 2"),
     ({"policy": "gru"}, "policy must be one of \\['compartment', 'lstm', 'mlp'\\], got 'gru'")],
)  # fmt: skip
def test_bad_lstm_settings_are_refused_before_anything_is_written(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        train.train("ttc", "high", tmp_path / "run", **kwargs)
    assert not (tmp_path / "run").exists()


def test_a_model_whose_config_names_another_algorithm_is_refused(tmp_path):
    (tmp_path / "model.zip").write_bytes(b"not a zip")
    (tmp_path / "config.yml").write_text("algo: DQN\n")
    with pytest.raises(ValueError, match="algo must be one of \\['MaskablePPO', 'RecurrentPPO'"):
        evaluate.ModelPlanner(tmp_path / "model.zip")
    (tmp_path / "config.yml").write_text("algo: RecurrentPPO\n")
    with pytest.raises(ValueError, match="cannot be loaded as a RecurrentPPO model"):
        evaluate.ModelPlanner(tmp_path / "model.zip")
    (tmp_path / "config.yml").write_text("- a list\n")
    with pytest.raises(ValueError, match="not a mapping of settings"):
        evaluate.ModelPlanner(tmp_path / "model.zip")
