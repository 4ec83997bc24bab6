# Trained on 2026-12-22 at today's defaults (10 ms physics, free-running rollouts, the reward of
# agents/hyperparams/maskable_ppo.yml) under ISO, warm-started by behaviour cloning of
# nearest-first on 400 train-population episodes (seeds 30000-30399; agents/imitation.py;
# 98.7 % of its 3448 decisions taken as nearest-first took them). The final model, which beat
# the callback's best on 40 train-population episodes under ISO at seeds 20000-20039 (15.258
# against 15.255 targets per minute; the clone before PPO 15.246, nearest-first 15.252).
env_id: TrayCollab-v0
env_kwargs:
  interaction: high
  population: train
  reward_weights:
    robot_fill: 0.5
    time_per_s: -0.1
    safety_stop: -0.5
    human_wait_per_s: -0.3
  shield: iso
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
command: python -m ttc_gym.agents.train --shield iso --interaction high --seed 0 --out
  runs/ppo_iso_high --eval-freq 5000 --eval-episodes 10 --no-progress --imitate nearest
  --imitate-episodes 400
imitate:
  planner: nearest
  episodes: 400
  seed: 30000
  accuracy: 0.9872390031814575
  value_rmse: 0.9916893839836121
  decisions: 3448
  wall_s: 122.32677895199959
wall_s: 1093.249136116
