env_id: TrayCollab-v0
env_kwargs:
  shield: ttc
  interaction: high
  fetch_action: true
  substeps: 1
  joint_friction: false
  max_episode_s: 180.0
  reward_weights:
    robot_fill: 0.5
    time_per_s: -0.1
    safety_stop: -0.5
    human_wait_per_s: -0.3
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
frame_stack: 1
seed: 0
teacher:
  file: docs/results/lookahead/lookahead12_ttc_fetch/evaluation.json
  planner: lookahead12
  population: test
  seeds:
  - 100000
  - 100001
  - 100002
  - 100003
  - 100004
  - 100005
  - 100006
  - 100007
  - 100008
  - 100009
  - 100010
  - 100011
  - 100012
  - 100013
  - 100014
  - 100015
  - 100016
  - 100017
  - 100018
  - 100019
  - 100020
  - 100021
  - 100022
  - 100023
  - 100024
  - 100025
  - 100026
  - 100027
  - 100028
  - 100029
  - 100030
  - 100031
  - 100032
  - 100033
  - 100034
  - 100035
  - 100036
  - 100037
  - 100038
  - 100039
  - 100040
  - 100041
  - 100042
  - 100043
  - 100044
  - 100045
  - 100046
  - 100047
  decisions: 526
  weight: 4
  agreement: 0.9277566539923955
warm: null
fit:
  accuracy: 0.927756667137146
  value_rmse: 0.36146169900894165
  decisions: 2104
  epochs: 200
  wall_s: 15.227979875999154
command: python -m ttc_gym.benchmarks.lookahead_student docs/results/lookahead/lookahead12_ttc_fetch/evaluation.json
  --out runs/student_only --epochs 200
