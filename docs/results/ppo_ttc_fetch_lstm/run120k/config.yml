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
  fetch_action: true
algo: RecurrentPPO
policy: MaskedLstmPolicy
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
    lstm_hidden_size: 64
    enable_critic_lstm: false
    net_arch:
    - 64
    - 64
n_envs: 2
frame_stack: 1
n_timesteps: 120000
seed: 0
sampler: lockstep
eval_seed_offset: 10000
command: python -m ttc_gym.agents.train --shield ttc --interaction high --seed 0 --out
  runs/lstm_ttc_high_fetch_120k --timesteps 120000 --eval-freq 10000 --eval-episodes
  10 --no-progress --imitate late --imitate-episodes 400 --fetch-action --policy lstm
imitate:
  planner: late
  episodes: 400
  seed: 30000
  accuracy: 0.9635050892829895
  value_rmse: 0.9884389638900757
  decisions: 5124
  wall_s: 33.77535801200429
wall_s: 2029.487401166989
