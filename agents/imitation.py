"""A warm start for a MaskablePPO planner: behaviour cloning of a scripted planner.

``ttc-gym train --imitate nearest`` runs the scripted planner on the training population
(episodes seeded from :data:`IMITATION_SEED_OFFSET` past the run's seed, away from the
training envs', the evaluation callback's and the model selection's), and fits the policy to
it before PPO starts: the actor by the masked log-likelihood of the planner's actions, the
critic by the discounted returns those episodes earned under the training reward (the value
of the planner's own policy). PPO then starts from the scripted planner's behaviour with a
critic that knows it, instead of from a uniform policy and a critic that knows nothing. This is
the warm start of demonstration-augmented policy gradients (Rajeswaran et al., RSS 2018, "DAPG":
behaviour cloning, then the policy gradient), without the demonstrations' term during RL.

A recurrent policy (``--policy lstm``) is fitted on whole episodes: each one a sequence that
its LSTM reads from a zero state, as it does when it acts, the loss taken on the episode's own
decisions only (episodes are padded to the longest of their minibatch).
"""

from __future__ import annotations

import numpy as np

IMITATION_SEED_OFFSET = 30_000
"""Demonstration episodes use seeds from the run's seed plus this."""


def record(env, planner, seed: int, gamma: float) -> dict:
    """One episode of ``planner`` on ``env`` from ``seed``: per decision its observation, mask,
    action and discounted return, and ``info``, the last step's."""
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    planner.reset(seed)
    rows, rewards, done, info = [], [], False, {}
    while not done:
        mask = u.action_masks().copy()
        action = int(planner.act(obs, mask))
        rows.append((np.asarray(obs, dtype=np.float32), mask, action))
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        done = terminated or truncated
    g, returns = 0.0, []
    for r in reversed(rewards):
        g = r + gamma * g
        returns.append(g)
    returns.reverse()
    return {
        "obs": np.stack([r[0] for r in rows]),
        "mask": np.stack([r[1] for r in rows]),
        "action": np.array([r[2] for r in rows], dtype=np.int64),
        "return": np.array(returns, dtype=np.float32),
        "info": info,
    }


def _demonstrate(job: tuple) -> list[dict]:
    """One chunk of demonstration episodes (:func:`record`)."""
    import gymnasium as gym
    from ttc_gym.agents.scripted import make_planner

    import ttc_gym  # noqa: F401  (registers TrayCollab-v0 in a pool's worker)

    planner_name, env_kwargs, seeds, gamma = job
    env = gym.make("TrayCollab-v0", **env_kwargs)  # the training env (no frame stack)
    planner = make_planner(planner_name, env, None)
    out = []
    for seed in seeds:
        episode = record(env, planner, seed, gamma)
        del episode["info"]
        out.append(episode)
    env.close()
    return out


def stack(episodes: list[dict]) -> dict[str, np.ndarray]:
    """Episodes of :func:`record` as one set of decisions (``start``: each one's first)."""
    out = {k: np.concatenate([e[k] for e in episodes]) for k in ("obs", "mask", "action", "return")}
    out["start"] = np.concatenate([np.arange(len(e["action"])) == 0 for e in episodes])
    return out


def run_episodes(
    planner: str, env_kwargs: dict, n: int, seed: int, gamma: float, workers: int = 2
) -> list[dict]:
    """``n`` episodes of the scripted ``planner`` from seed ``seed`` (:func:`record`, without
    ``info``), in seed order."""
    from ttc_gym.agents.evaluate import map_seeds

    return map_seeds(
        _demonstrate,
        lambda chunk: (planner, env_kwargs, chunk, gamma),
        list(range(seed, seed + n)),
        workers,
    )


def demonstrations(
    planner: str, env_kwargs: dict, episodes: int, seed: int, gamma: float, workers: int = 2
) -> dict[str, np.ndarray]:
    """``episodes`` episodes of the scripted ``planner`` from seed ``seed``, stacked per
    decision (:func:`stack`): ``obs``, ``mask``, ``action`` and ``return`` (discounted by
    ``gamma``), and ``start`` (True at each episode's first decision)."""
    return stack(run_episodes(planner, env_kwargs, episodes, seed, gamma, workers))


def clone(
    policy,
    demos: dict[str, np.ndarray],
    epochs: int = 30,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    value_coef: float = 0.5,
    seed: int = 0,
) -> dict[str, float]:
    """Fit a MaskablePPO ``policy``, or a recurrent one (module docstring), to ``demos``
    (:func:`demonstrations`) in place; returns the share of the demonstrations' actions the
    fitted policy takes deterministically (``accuracy``) and the critic's root-mean-square
    error on their returns (``value_rmse``). ``batch_size`` counts decisions (a recurrent
    policy's minibatch: whole episodes up to about that many)."""
    import torch

    data = _data(policy, demos)
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    for _ in range(epochs):
        for idx in data.minibatches(batch_size, gen):
            values, log_prob, returns = data.evaluate(idx)
            value_loss = torch.mean((values - returns) ** 2)
            loss = -log_prob.mean() + value_coef * value_loss
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    return _scores(data)


def scores(policy, demos: dict[str, np.ndarray]) -> dict[str, float]:
    """How ``policy`` fits ``demos`` as :func:`clone` reports it (``accuracy``, ``value_rmse``,
    ``decisions``), without fitting."""
    return _scores(_data(policy, demos))


def _data(policy, demos):
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

    fit = _Sequences if isinstance(policy, RecurrentActorCriticPolicy) else _Decisions
    return fit(policy, demos)


def _scores(data) -> dict[str, float]:
    import torch

    with torch.no_grad():
        taken, values = data.predict()
    return {
        "accuracy": float((taken == data.actions).float().mean()),
        "value_rmse": float(torch.sqrt(torch.mean((values - data.returns) ** 2))),
        "decisions": len(data.actions),
    }


class _Decisions:
    """A MaskablePPO policy's demonstrations: one decision per sample, masked as the env."""

    def __init__(self, policy, demos):
        import torch

        self.policy = policy
        self.obs = torch.as_tensor(demos["obs"], dtype=torch.float32)
        self.masks = torch.as_tensor(demos["mask"], dtype=torch.bool)
        self.actions = torch.as_tensor(demos["action"], dtype=torch.int64)
        self.returns = torch.as_tensor(demos["return"], dtype=torch.float32)

    def minibatches(self, batch_size, gen):
        import torch

        perm = torch.randperm(len(self.actions), generator=gen)
        return [perm[i : i + batch_size] for i in range(0, len(perm), batch_size)]

    def evaluate(self, idx):
        values, log_prob, _ = self.policy.evaluate_actions(
            self.obs[idx], self.actions[idx], action_masks=self.masks[idx]
        )
        return values.flatten(), log_prob, self.returns[idx]

    def predict(self):
        dist = self.policy.get_distribution(self.obs, action_masks=self.masks.numpy())
        return dist.get_actions(deterministic=True), self.policy.predict_values(self.obs).flatten()


class _Sequences:
    """A recurrent policy's demonstrations: whole episodes, padded to the longest of a
    minibatch, each read from a zero LSTM state (the policy masks itself from the observation,
    :class:`~ttc_gym.agents.policies.MaskedLstmPolicy`)."""

    def __init__(self, policy, demos):
        import torch

        starts = np.flatnonzero(np.asarray(demos["start"], dtype=bool))
        if len(starts) == 0 or starts[0] != 0:
            raise ValueError("demos['start'] must mark each episode's first decision")
        self.policy = policy
        self.bounds = list(zip(starts, [*starts[1:], len(demos["action"])], strict=True))
        self.obs = torch.as_tensor(demos["obs"], dtype=torch.float32)
        self.actions = torch.as_tensor(demos["action"], dtype=torch.int64)
        self.returns = torch.as_tensor(demos["return"], dtype=torch.float32)

    def minibatches(self, batch_size, gen):
        import torch

        perm = torch.randperm(len(self.bounds), generator=gen).tolist()
        per = max(1, batch_size // max(1, len(self.actions) // len(self.bounds)))
        return [perm[i : i + per] for i in range(0, len(perm), per)]

    def _padded(self, episodes):
        """The episodes' observations, actions and returns as (B * T) rows, sequence by
        sequence, and which rows are decisions (not padding)."""
        import torch

        T = max(b - a for a, b in (self.bounds[e] for e in episodes))
        obs = torch.zeros(len(episodes), T, self.obs.shape[1])
        actions = torch.zeros(len(episodes), T, dtype=torch.int64)
        returns = torch.zeros(len(episodes), T)
        real = torch.zeros(len(episodes), T, dtype=torch.bool)
        for i, e in enumerate(episodes):
            a, b = self.bounds[e]
            obs[i, : b - a], actions[i, : b - a] = self.obs[a:b], self.actions[a:b]
            returns[i, : b - a], real[i, : b - a] = self.returns[a:b], True
        return obs.flatten(0, 1), actions.flatten(), returns.flatten(), real.flatten()

    def _states(self, n):
        import torch
        from sb3_contrib.common.recurrent.type_aliases import RNNStates

        lstm = self.policy.lstm_actor
        zero = torch.zeros(lstm.num_layers, n, lstm.hidden_size)
        return RNNStates((zero, zero), (zero, zero))

    def evaluate(self, episodes):
        obs, actions, returns, real = self._padded(episodes)
        starts = obs.new_zeros(len(obs))  # a zero state at each sequence's start already
        values, log_prob, _ = self.policy.evaluate_actions(
            obs, actions, self._states(len(episodes)), starts
        )
        return values.flatten()[real], log_prob[real], returns[real]

    def predict(self):
        episodes = list(range(len(self.bounds)))
        obs, _, _, real = self._padded(episodes)
        states = self._states(len(episodes))
        starts = obs.new_zeros(len(obs))
        dist, _ = self.policy.get_distribution(obs, states.pi, starts)
        values = self.policy.predict_values(obs, states.vf, starts).flatten()
        return dist.get_actions(deterministic=True)[real], values[real]
