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
"""

from __future__ import annotations

import numpy as np

IMITATION_SEED_OFFSET = 30_000
"""Demonstration episodes use seeds from the run's seed plus this."""


def _demonstrate(job: tuple) -> list[dict]:
    """One chunk of demonstration episodes: per decision its observation, mask, action and
    discounted return."""
    import gymnasium as gym
    from ttc_gym.agents.scripted import make_planner

    import ttc_gym  # noqa: F401  (registers TrayCollab-v0 in a pool's worker)

    planner_name, env_kwargs, seeds, gamma = job
    env = gym.make("TrayCollab-v0", **env_kwargs)  # the training env (no frame stack)
    planner = make_planner(planner_name, env, None)
    u = env.unwrapped
    out = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        planner.reset(seed)
        rows, rewards, done = [], [], False
        while not done:
            mask = u.action_masks().copy()
            action = int(planner.act(obs, mask))
            rows.append((np.asarray(obs, dtype=np.float32), mask, action))
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards.append(float(reward))
            done = terminated or truncated
        g, returns = 0.0, []
        for r in reversed(rewards):
            g = r + gamma * g
            returns.append(g)
        returns.reverse()
        out.append(
            {
                "obs": np.stack([r[0] for r in rows]),
                "mask": np.stack([r[1] for r in rows]),
                "action": np.array([r[2] for r in rows], dtype=np.int64),
                "return": np.array(returns, dtype=np.float32),
            }
        )
    env.close()
    return out


def demonstrations(
    planner: str, env_kwargs: dict, episodes: int, seed: int, gamma: float, workers: int = 2
) -> dict[str, np.ndarray]:
    """``episodes`` episodes of the scripted ``planner`` from seed ``seed``, stacked per
    decision: ``obs``, ``mask``, ``action`` and ``return`` (discounted by ``gamma``)."""
    from ttc_gym.agents.evaluate import map_seeds

    eps = map_seeds(
        _demonstrate,
        lambda chunk: (planner, env_kwargs, chunk, gamma),
        list(range(seed, seed + episodes)),
        workers,
    )
    return {k: np.concatenate([e[k] for e in eps]) for k in ("obs", "mask", "action", "return")}


def clone(
    policy,
    demos: dict[str, np.ndarray],
    epochs: int = 30,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    value_coef: float = 0.5,
    seed: int = 0,
) -> dict[str, float]:
    """Fit a MaskablePPO ``policy`` to ``demos`` (:func:`demonstrations`) in place; returns
    the share of the demonstrations' actions the fitted policy takes deterministically
    (``accuracy``) and the critic's root-mean-square error on their returns (``value_rmse``)."""
    import torch

    obs = torch.as_tensor(demos["obs"], dtype=torch.float32)
    masks = torch.as_tensor(demos["mask"], dtype=torch.bool)
    actions = torch.as_tensor(demos["action"], dtype=torch.int64)
    returns = torch.as_tensor(demos["return"], dtype=torch.float32)
    n = len(actions)
    gen = torch.Generator().manual_seed(seed)
    opt = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    for _ in range(epochs):
        perm = torch.randperm(n, generator=gen)
        for i in range(0, n, batch_size):
            idx = perm[i : i + batch_size]
            values, log_prob, _ = policy.evaluate_actions(
                obs[idx], actions[idx], action_masks=masks[idx]
            )
            value_loss = torch.mean((values.flatten() - returns[idx]) ** 2)
            loss = -log_prob.mean() + value_coef * value_loss
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        dist = policy.get_distribution(obs, action_masks=masks.numpy())
        taken = dist.get_actions(deterministic=True)
        values = policy.predict_values(obs).flatten()
    return {
        "accuracy": float((taken == actions).float().mean()),
        "value_rmse": float(torch.sqrt(torch.mean((values - returns) ** 2))),
        "decisions": int(n),
    }
