env_id: TrayCollab-v0
env_kwargs:
  interaction: high
  population: train
  reward_weights:
    robot_fill: 0.0
    time_per_s: -0.1
    safety_stop: -0.5
  shield: ttc
algo: MaskablePPO
policy: MlpPolicy
hyperparams:
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.01
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
n_envs: 2
n_timesteps: 45000
seed: 1
eval_seed_offset: 10000
command: python -m ttc_gym.agents.train --shield ttc --interaction high --seed 1 --out
  runs/team/ppo_ttc_team_s1 --eval-freq 5000 --eval-episodes 10 --hyperparams runs/team/hyperparams.yml
  --no-progress
wall_s: 2248.0576570849953
