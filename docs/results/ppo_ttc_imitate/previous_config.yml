# Trained at the default physics of 2026-12-21 (10 ms, the Gen3 without joint friction), in
# free-running rollouts, with the reward of agents/hyperparams/maskable_ppo.yml that pays the
# person's waits (human_wait_per_s); trained with --hyperparams holding that same file's
# contents, before they became its default. The final model, which beat the callback's best
# (35000 decisions) on 40 train-population episodes at seeds 20000-20039.
env_id: TrayCollab-v0
env_kwargs:
  interaction: high
  population: train
  reward_weights:
    robot_fill: 0.5
    time_per_s: -0.1
    safety_stop: -0.5
    human_wait_per_s: -0.3
  shield: ttc
algo: MaskablePPO
policy: MlpPolicy
hyperparams:
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
n_envs: 2
frame_stack: 1
n_timesteps: 45000
seed: 0
sampler: free
eval_seed_offset: 10000
command: python -m ttc_gym.agents.train --shield ttc --interaction high --seed 0 --out
  runs/ppo_ttc_high --eval-freq 5000 --eval-episodes 10 --no-progress
wall_s: 1602.433649702998
