algo: ppo
env_id: rollbot_gym/RollbotVSS-v1
env_kwargs:
  task: line
  spring_stiffness: 200.0
  energy_weight: 10
vecnormalize: ppo_residual_vss_line_vecnormalize.pkl
wrapper:
  class: rollbot_gym.agents.residual.ResidualOnController
  kwargs:
    mass_scale: 0.1
    base_scale: 0.2
    spring_bases: share
from_scratch: false
timesteps: 501760
seed: 1000
wall_time_s: 1046.7
n_envs: 2
vec_env: dummy
hyperparameters:
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 2
  normalize: true
  env_wrapper:
  - rollbot_gym.agents.residual.ResidualOnController:
      mass_scale: 0.1
      base_scale: 0.2
      spring_bases: share
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0001
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-3.0, net_arch=dict(pi=[128, 128], vf=[128, 128]),
    activation_fn=nn.Tanh)
versions:
  python: 3.11.7
  rollbot_gym: 0.2.0
  gymnasium: 1.4.0
  mujoco: 4.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
curve: ppo_residual_vss_line_curve.csv
