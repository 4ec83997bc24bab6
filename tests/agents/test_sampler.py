"""Free-running rollouts (ttc_gym.agents.sampler): the buffer SB3's own loop would fill, the
trainer's random stream left alone, each env's transitions its own, deterministic training."""

import numpy as np
import pytest
import torch as th
import yaml
from sb3_contrib import MaskablePPO
from stable_baselines3.common.callbacks import BaseCallback
from ttc_gym.agents import train
from ttc_gym.agents.sampler import FreeRunningMaskablePPO

from tests.agents.tiny import TINY_HYPERPARAMS

# 30 s episodes: a rollout of 12 decisions crosses two truncated episodes
ENV_KWARGS = {"shield": "ttc", "interaction": "high", "max_episode_s": 30.0}
BUFFER = (
    "observations",
    "actions",
    "rewards",
    "episode_starts",
    "values",
    "log_probs",
    "returns",
    "advantages",
    "action_masks",
)


class _Count(BaseCallback):
    def _on_step(self) -> bool:
        return True


def _vec(n_envs: int, seed: int, free: bool):
    return train.make_vec(ENV_KWARGS, n_envs, seed, subproc=False, free=free)


def _collect(model, n_steps: int) -> _Count:
    model._setup_learn(10 * n_steps, None)
    cb = _Count()
    cb.init_callback(model)
    assert model.collect_rollouts(model.env, cb, model.rollout_buffer, n_steps)
    return cb


@pytest.mark.parametrize("n", [12, 13])  # 13: the rollout's last step ends an episode
def test_one_env_fills_the_buffer_of_sb3s_own_loop_bit_for_bit(n):
    hp = {"n_steps": n, "batch_size": n // 2, "n_epochs": 1, "device": "cpu"}
    sb3 = MaskablePPO("MlpPolicy", _vec(1, 3, free=False), seed=1, **hp)
    free = FreeRunningMaskablePPO("MlpPolicy", _vec(1, 3, free=True), seed=1, **hp)
    free.policy.load_state_dict(sb3.policy.state_dict())
    th.manual_seed(5)  # SB3 draws its actions from the global stream
    sb3_cb = _collect(sb3, n)
    free._setup_learn(10 * n, None)
    free.env.envs[0]._rng_state = th.Generator().manual_seed(5).get_state()  # the same stream
    cb = _Count()
    cb.init_callback(free)
    assert free.collect_rollouts(free.env, cb, free.rollout_buffer, n)
    for name in BUFFER:
        a, b = getattr(sb3.rollout_buffer, name), getattr(free.rollout_buffer, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    starts = free.rollout_buffer.episode_starts[:, 0]
    assert starts[0] == 1 and starts[1:].sum() >= 1  # an episode ended inside the rollout
    # the episodes' Monitor records, the step count and the callbacks' calls as SB3's
    assert [e["r"] for e in sb3.ep_info_buffer] == [e["r"] for e in free.ep_info_buffer]
    assert len(free.ep_info_buffer) >= 1
    assert free.num_timesteps == sb3.num_timesteps == n and cb.n_calls == sb3_cb.n_calls == n
    assert np.array_equal(free._last_obs, sb3._last_obs)
    assert np.array_equal(free._last_episode_starts, sb3._last_episode_starts)
    # (which n ends an episode on its last step depends on the physics and the person: 13 at
    # the 10 ms default, with a person who sees the tray)
    assert bool(sb3._last_episode_starts[0]) == (n == 13)


def test_the_policys_draws_leave_the_trainers_random_stream_alone():
    model = FreeRunningMaskablePPO(
        "MlpPolicy", _vec(1, 0, free=True), seed=1, n_steps=4, batch_size=4, device="cpu"
    )
    model._setup_learn(40, None)
    before = th.get_rng_state()
    cb = _Count()
    cb.init_callback(model)
    model.collect_rollouts(model.env, cb, model.rollout_buffer, 4)
    assert th.equal(th.get_rng_state(), before)


def test_each_envs_column_is_that_envs_own_episode():
    """Two envs: env i's actions, replayed on a fresh env seeded seed + i (the model's seed,
    which SB3 hands to the envs' next reset), give back its column's observations, masks and
    (but for a timeout's bootstrap) rewards."""
    import gymnasium as gym

    import ttc_gym  # noqa: F401

    model = FreeRunningMaskablePPO(
        "MlpPolicy", _vec(2, 7, free=True), seed=7, n_steps=10, batch_size=10, device="cpu"
    )
    _collect(model, 10)
    buf = model.rollout_buffer
    assert not np.array_equal(buf.actions[:, 0], buf.actions[:, 1])
    timeouts = 0
    for i in range(2):
        env = gym.make("TrayCollab-v0", **ENV_KWARGS)
        obs, _ = env.reset(seed=7 + i)
        for t in range(10):
            assert np.array_equal(buf.observations[t, i], obs), (i, t)
            assert np.array_equal(buf.action_masks[t, i], env.unwrapped.action_masks())
            obs, reward, terminated, truncated, _ = env.step(int(buf.actions[t, i, 0]))
            if truncated and not terminated:  # plus gamma V(s'), as SB3 bootstraps a timeout
                timeouts += 1
                with th.no_grad():
                    v = model.policy.predict_values(model.policy.obs_to_tensor(obs)[0])[0]
                assert buf.rewards[t, i] == np.float32(reward) + model.gamma * v, (i, t)
            else:
                assert buf.rewards[t, i] == np.float32(reward), (i, t)
            if terminated or truncated:
                obs, _ = env.reset()
    assert timeouts >= 2


@pytest.fixture(scope="module")
def hp_two_envs(tmp_path_factory):
    hp = {"TrayCollab-v0": {**TINY_HYPERPARAMS["TrayCollab-v0"], "n_envs": 2, "n_steps": 8}}
    path = tmp_path_factory.mktemp("hp") / "hp.yml"
    path.write_text(yaml.safe_dump(hp))
    return path


def _params(path):
    return MaskablePPO.load(path, device="cpu").policy.state_dict()


def test_training_in_two_worker_processes_is_deterministic_for_a_seed(tmp_path, hp_two_envs):
    kw = {"hyperparams": hp_two_envs, "eval_freq": 10**6, "progress": False, "verbose": 0}
    kw["tensorboard"] = False
    runs = [
        train.train("ttc", "high", tmp_path / f"r{k}", seed=s, **kw)
        for k, s in enumerate((4, 4, 5))
    ]
    a, b, c = (_params(p) for p in runs)
    assert all(th.equal(a[k], b[k]) for k in a)
    assert not all(th.equal(a[k], c[k]) for k in a)
    cfg = yaml.safe_load((tmp_path / "r0" / "config.yml").read_text())
    assert cfg["sampler"] == "free" and cfg["n_envs"] == 2


def test_a_sampler_that_is_not_known_is_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ValueError, match="sampler must be one of free, lockstep, got 'fast'"):
        train.train("ttc", "high", tmp_path / "run", sampler="fast")
    assert not (tmp_path / "run").exists()


def test_a_policy_of_a_class_defined_in_a_function_reaches_worker_processes():
    """The policy goes to the workers cloudpickled, as SB3 sends the env factories: a class that
    plain pickle cannot send (a local one, or one in a user's __main__) arrives too."""
    from stable_baselines3.common.torch_layers import FlattenExtractor
    from stable_baselines3.common.vec_env import SubprocVecEnv

    class LocalExtractor(FlattenExtractor):  # plain pickle: "Can't pickle local object"
        pass

    venv = train.make_vec(ENV_KWARGS, 2, 0, subproc=True, free=True)
    assert isinstance(venv, SubprocVecEnv)
    try:
        model = FreeRunningMaskablePPO(
            "MlpPolicy", venv, seed=0, n_steps=4, batch_size=8, n_epochs=1, device="cpu",
            policy_kwargs={"features_extractor_class": LocalExtractor},
        )  # fmt: skip
        model.learn(8)
        assert model.num_timesteps == 8 and model._free
    finally:
        venv.close()


def test_a_vec_env_wrapper_falls_back_to_sb3s_loop_with_a_warning():
    """VecFrameStack changes what the trainer's policy sees, which the workers' copies would
    bypass: the rollout is SB3's own, the same buffer as MaskablePPO's for the same stream."""
    from stable_baselines3.common.vec_env import VecFrameStack

    hp = {"n_steps": 6, "batch_size": 6, "n_epochs": 1, "device": "cpu"}
    sb3 = MaskablePPO("MlpPolicy", VecFrameStack(_vec(1, 3, free=False), 2), seed=1, **hp)
    free = FreeRunningMaskablePPO(
        "MlpPolicy", VecFrameStack(_vec(1, 3, free=True), 2), seed=1, **hp
    )
    free.policy.load_state_dict(sb3.policy.state_dict())
    th.manual_seed(5)
    _collect(sb3, 6)
    th.manual_seed(5)
    with pytest.warns(UserWarning, match="VecFrameStack.*collecting in lockstep"):
        _collect(free, 6)
    assert not free._free
    for name in BUFFER:
        assert np.array_equal(getattr(sb3.rollout_buffer, name), getattr(free.rollout_buffer, name))
    assert free.rollout_buffer.observations.shape[-1] == 2 * 84  # two stacked frames
