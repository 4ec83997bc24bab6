# Trained with the 2 ms physics, the default then: env_kwargs.substeps and --substeps 5 in
# the command (added since) train it again in the same physics. Trained with SB3's lockstep
# loop, the only one then: --sampler lockstep (added since) trains it again the same way.
# Trained with the Gen3's joint friction (frictionloss), dropped since: env_kwargs.joint_friction
# and --joint-friction in the command train it again in the same physics.
env_id: TrayCollab-v0
env_kwargs:
  interaction: high
  population: train
  reward_weights:
    robot_fill: 0.5
    time_per_s: -0.1
    safety_stop: -0.5
  shield: iso
  substeps: 5
  joint_friction: true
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
n_timesteps: 45000
seed: 0
sampler: lockstep
eval_seed_offset: 10000
command: python -m ttc_gym.agents.train --shield iso --interaction high --seed 0 --out
  runs/ppo_iso_high --eval-freq 5000 --eval-episodes 10 --no-progress --substeps 5 --joint-friction --sampler lockstep
wall_s: 3530.264007642003
model: 'the callback''s best, at 35000 decisions (runs/ppo_iso_high/best/best_model.zip):
  it beat the final model on 40 train-population episodes under ISO, seeds 20000-20039,
  15.09 against 14.76 targets per minute (nearest-first 14.90)'
