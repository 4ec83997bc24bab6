"""The shared compartment scorer (agents/policies.py): its features against a hand-built oracle,
its sharing, saving and loading, a training run with it, and its refusals."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml
from sb3_contrib import MaskablePPO
from ttc_gym.agents import evaluate, train
from ttc_gym.agents.policies import COMPARTMENT_FEATURES, CompartmentNet, CompartmentPolicy

import ttc_gym  # noqa: F401
from tests.agents.tiny import TINY_HYPERPARAMS
from ttc_gym.envs.layout import ObsLayout

N = 12


@pytest.fixture(scope="module")
def env():
    e = gym.make("TrayCollab-v0", shield="ttc", interaction="high", fetch_action=True)
    yield e
    e.close()


def _model(env, seed=0):
    kw = {"compartments": env.unwrapped.compartments.tolist(), "net_arch": [16]}
    return MaskablePPO(CompartmentPolicy, env, policy_kwargs=kw, n_steps=16, batch_size=16,
                       device="cpu", seed=seed)  # fmt: skip


def _random_obs(rng, layout):
    obs = rng.uniform(-0.8, 0.8, layout.size).astype(np.float32)
    for block in ("filled", "robot_may_fill", "robot_target", "human_target"):
        obs[getattr(layout, block)] = rng.integers(0, 2, layout.n)
    return obs


def test_each_compartments_features_are_what_the_docstring_lists(env):
    """The features against a plain loop over the compartments on the observation's blocks."""
    net = _model(env).policy.mlp_extractor
    layout, centres = ObsLayout(N), env.unwrapped.compartments
    rng = np.random.default_rng(0)
    obs = np.stack([_random_obs(rng, layout) for _ in range(3)])
    got = net.compartment_features(th.as_tensor(obs)).numpy()
    assert got.shape == (3, N, len(COMPARTMENT_FEATURES))
    for b in range(3):
        o = obs[b]
        for k in range(N):
            c = centres[k]
            to_tcp, to_hand = c - o[layout.tcp], c - o[layout.hand]
            flags = [o[getattr(layout, name)][k] for name in COMPARTMENT_FEATURES[8:13]]
            want = [*to_tcp, np.linalg.norm(to_tcp), *to_hand, np.linalg.norm(to_hand),
                    *flags, c[0], c[1]]  # fmt: skip
            np.testing.assert_allclose(got[b, k], want, rtol=1e-6, atol=1e-6)


def test_one_scorer_serves_every_compartment(env):
    """Each compartment's logit is the one scorer's value on that compartment's features and the
    observation's embedding; the wait's and the fetch's come from the embedding."""
    net = _model(env).policy.mlp_extractor
    rng = np.random.default_rng(1)
    obs = th.as_tensor(_random_obs(rng, ObsLayout(N))[None])
    logits = net.forward_actor(obs)[0]
    g = net.embed(obs)
    f = net.compartment_features(obs)[0]
    for k in range(N):
        alone = net.scorer(th.cat([f[k], g[0]]))[0]
        assert th.allclose(logits[k], alone, atol=1e-6)
    assert th.allclose(logits[N:], net.extra(g)[0], atol=1e-6)  # the wait and the fetch
    assert logits.shape == (N + 2,)


def test_the_first_policy_is_near_uniform_and_acts_within_the_mask(env):
    model = _model(env)
    obs, _ = env.reset(seed=4)
    dist = model.policy.get_distribution(th.as_tensor(obs[None]))
    probs = dist.distribution.probs[0].detach().numpy()
    assert probs.max() / probs.min() < 1.2  # the last layers start small, as SB3's action_net
    for _ in range(4):
        mask = env.unwrapped.action_masks()
        a, _ = model.predict(obs, action_masks=mask, deterministic=False)
        assert mask[int(a)]
        obs, *_ = env.step(int(a))


def test_a_saved_model_loads_with_its_compartments_and_the_same_logits(env, tmp_path):
    model = _model(env)
    model.learn(16)
    model.save(tmp_path / "m.zip")
    again = MaskablePPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(again.policy, CompartmentPolicy)
    np.testing.assert_array_equal(again.policy.compartments, env.unwrapped.compartments)
    obs = th.as_tensor(_random_obs(np.random.default_rng(2), ObsLayout(N))[None])
    with th.no_grad():
        a = model.policy.get_distribution(obs).distribution.logits
        b = again.policy.get_distribution(obs).distribution.logits
    assert th.equal(a, b)


def test_a_training_run_with_it_records_it_and_is_evaluated_with_it(tmp_path):
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(TINY_HYPERPARAMS))
    path = train.train("ttc", "high", tmp_path / "run", hyperparams=hp, eval_freq=16,
                       eval_episodes=1, progress=False, subproc=False, tensorboard=False,
                       policy="compartment")  # fmt: skip
    cfg = yaml.safe_load((path.parent / "config.yml").read_text())
    assert cfg["policy"] == "CompartmentPolicy"
    assert "compartments" not in cfg["hyperparams"]["policy_kwargs"]  # from the env, not a knob
    doc = evaluate.evaluate(str(path), "ttc", "high", 1, 5, 1, {"max_episode_s": 5.0})
    assert doc["metrics"]["targets_per_min"]["n"] == 1


def test_the_hyperparameters_may_name_it_as_a_grid_does(tmp_path):
    """``policy: compartment`` in the hyperparameter file (what ``ttc-gym train --grid
    policy=MlpPolicy,compartment`` writes into each trial's) trains the shared scorer."""
    table = {"TrayCollab-v0": {**TINY_HYPERPARAMS["TrayCollab-v0"], "policy": "compartment"}}
    hp = tmp_path / "hp.yml"
    hp.write_text(yaml.safe_dump(table))
    path = train.train("ttc", "high", tmp_path / "run", hyperparams=hp, eval_freq=16,
                       eval_episodes=1, progress=False, subproc=False,
                       tensorboard=False)  # fmt: skip
    assert isinstance(MaskablePPO.load(path, device="cpu").policy, CompartmentPolicy)


def test_bad_settings_are_refused_with_what_is_allowed(env, tmp_path):
    with pytest.raises(ValueError, match="policy must be one of \\['compartment', 'lstm', 'mlp'"):
        train.train("ttc", "high", tmp_path / "x", policy="transformer")
    assert not (tmp_path / "x").exists()
    with pytest.raises(ValueError, match="needs compartments"):
        MaskablePPO(CompartmentPolicy, env, device="cpu")
    with pytest.raises(ValueError, match="the observation has 10 elements"):
        CompartmentNet(10, N + 1, env.unwrapped.compartments)
    with pytest.raises(ValueError, match="n_actions must be n \\+ 1 or n \\+ 2"):
        CompartmentNet(ObsLayout(N).size, N + 3, env.unwrapped.compartments)
    with pytest.raises(ValueError, match="compartments must be \\(n, 3\\)"):
        CompartmentNet(ObsLayout(N).size, N + 1, np.zeros((N, 2)))
