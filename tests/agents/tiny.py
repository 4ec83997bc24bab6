"""Hyperparameters of a training run small enough for a test: 32 decisions, one env, 20 s
episodes (the learning rate is MaskablePPO's default, named so that a grid can vary it)."""

TINY_HYPERPARAMS = {
    "TrayCollab-v0": {
        "n_envs": 1,
        "n_timesteps": 32,
        "policy": "MlpPolicy",
        "n_steps": 16,
        "batch_size": 16,
        "n_epochs": 2,
        "learning_rate": 3.0e-4,
        "policy_kwargs": {"net_arch": [16]},
        "env_kwargs": {"max_episode_s": 20.0},
    }
}
