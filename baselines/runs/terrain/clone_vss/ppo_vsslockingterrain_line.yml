algo: ppo
env_id: rollbot_gym/RollbotVSSLockingTerrain-v0
env_kwargs:
  task: line
  timestep: 0.005
  frame_skip: 4
  randomize: true
  history: 8
vecnormalize: ppo_vsslockingterrain_line_vecnormalize.pkl
wrapper: null
from_scratch: false
timesteps: 2064896
seed: 1000
wall_time_s: 1726.7
vec_env_wrapper:
  class: rollbot_gym.training.curriculum.TerrainCurriculum
  kwargs:
    max_grade_deg: 3.0
    max_roughness: 0.004
    levels: 10
    start_levels: 5
n_envs: 512
vec_env: batched
nthread: 1
eval_freq: 250000
eval_episodes: 20
eval_envs: 10
checkpoint_freq: 1000000
budget: 5000000
hyperparameters:
  n_timesteps: 10000000
  policy: MlpPolicy
  n_envs: 512
  normalize: true
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
    randomize: true
  n_steps: 8
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0001
  clip_range: 0.2
  target_kl: 0.03
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-3.0, net_arch=dict(pi=[256, 256], vf=[256, 256]),
    activation_fn=nn.Tanh)
  vec_env_wrapper:
  - rollbot_gym.training.curriculum.TerrainCurriculum:
      max_grade_deg: 3.0
      max_roughness: 0.004
      levels: 10
      start_levels: 5
versions:
  python: 3.11.7
  rollbot_gym: 0.3.0
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
start:
  cloned_from: controller
  rounds:
  - round: 0
    beta: 1.0
    samples: 307200
    episodes: 77
    success: 0.948051948051948
    actor_mse: 0.00030857246019877493
    value_mse: 0.033423490822315216
  - round: 1
    beta: 0.5
    samples: 614400
    episodes: 462
    success: 0.9978354978354979
    actor_mse: 0.0012599327601492405
    value_mse: 0.04594317823648453
  - round: 2
    beta: 0.25
    samples: 921600
    episodes: 486
    success: 0.9958847736625515
    actor_mse: 0.001213965704664588
    value_mse: 0.019234484061598778
  env_steps: 921600
  plan:
    expert: controller
    rounds: 3
    steps: 600
    beta_decay: 0.5
    epochs: 10
    batch_size: 4096
    learning_rate: 0.001
    value_horizon: 300
interrupted: true
curve: ppo_vsslockingterrain_line_curve.csv
