# MaskablePPO hyperparameters keyed by env id, in the RL Baselines3 Zoo's style.
# n_timesteps counts decisions (env steps), each a whole pick-and-place in simulated time.
TrayCollab-v0:
  n_envs: 2
  n_timesteps: 45000      # 27 minutes on 2 cores at the 10 ms default (28 decisions per second with evaluations); 60 minutes with the 2 ms physics ppo_iso_high was trained in
  policy: MlpPolicy
  n_steps: 256            # per env: 512 decisions per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch: [64, 64]
  env_kwargs:
    interaction: high
    population: wide      # evaluation is on the held-out "test" population
    reward_weights:       # the team's time weighs more than the robot's own tokens
      robot_fill: 0.5
      time_per_s: -0.1
      safety_stop: -0.5
      human_wait_per_s: -0.3  # a second the person waits for the robot weighs three of the team's
