algo: ppo
env_id: rollbot_gym/RollbotVSS-v1
env_kwargs:
  task: line
  timestep: 0.005
  frame_skip: 4
  spring_stiffness: 200.0
vecnormalize: ppo_vss200_line_vecnormalize.pkl
wrapper: null
from_scratch: true
timesteps: 5005312
seed: 1000
wall_time_s: 1396.5
vec_env_wrapper:
  class: rollbot_gym.training.shaping.VecHoldingCost
  kwargs:
    weight: 10.0
n_envs: 32
vec_env: batched
hyperparameters:
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 32
  normalize: true
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  target_kl: 0.03
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]),
    activation_fn=nn.Tanh)
  vec_env_wrapper:
  - rollbot_gym.training.shaping.VecHoldingCost:
      weight: 10.0
versions:
  python: 3.11.7
  rollbot_gym: 0.2.0
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
curve: ppo_vss200_line_curve.csv
