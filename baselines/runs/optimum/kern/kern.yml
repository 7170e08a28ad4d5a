algo: sbx-ppo
env_id: rollbot_gym/RollbotVSSLocking-v2
env_kwargs:
  task: line
  timestep: 0.005
  frame_skip: 4
vecnormalize: kern_vecnormalize.pkl
wrapper: null
from_scratch: true
timesteps: 10002432
seed: 1000
wall_time_s: 3201.7
vec_env_wrapper:
- class: rollbot_gym.training.shaping.VecHoldingCost
  kwargs:
    weight: 10.0
- class: rollbot_gym.training.shaping.VecTrackingKernel
  kwargs:
    weight: 1.0
    scale: 0.005
n_envs: 512
vec_env: batched
eval_envs: 10
hyperparameters:
  n_timesteps: 10000000
  policy: MlpPolicy
  n_envs: 32
  normalize: true
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  n_steps: 8
  batch_size: 1024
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
  - rollbot_gym.training.shaping.VecTrackingKernel:
      weight: 1.0
      scale: 0.005
versions:
  python: 3.11.7
  rollbot_gym: 0.2.0
  gymnasium: 1.4.0
  mujoco: 4.2.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  sbx: 0.28.0
  jax: 0.10.2
curve: kern_curve.csv
