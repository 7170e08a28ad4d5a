algo: sbx-sac
env_id: rollbot_gym/RollbotVSS-v1
env_kwargs:
  task: line
  timestep: 0.005
  frame_skip: 4
vecnormalize: sbx-sac_vss_line_vecnormalize.pkl
wrapper: null
from_scratch: true
timesteps: 2300000
seed: 2000
wall_time_s: 952.6
n_envs: 32
vec_env: batched
eval_envs: 10
hyperparameters:
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 32
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  learning_rate: 0.0003
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_kwargs: dict(net_arch=[256, 256])
versions:
  python: 3.11.7
  rollbot_gym: 0.2.0
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  sbx: 0.28.0
  jax: 0.10.2
curve: sbx-sac_vss_line_curve.csv
