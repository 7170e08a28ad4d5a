algo: ppo
env_id: rollbot_gym/RollbotNominalTerrain-v0
env_kwargs:
  task: line
  timestep: 0.005
  frame_skip: 4
  randomize: true
vecnormalize: ppo_residual_nominalterrain_line_vecnormalize.pkl
wrapper:
  class: rollbot_gym.agents.residual.ResidualOnController
  kwargs:
    mass_scale: 0.1
    base_scale: 0.2
    tuning: null
    spring_bases: null
    spring_feedforward: null
from_scratch: false
timesteps: 499712
seed: 1000
wall_time_s: 152.6
vec_env_wrapper:
  class: rollbot_gym.training.curriculum.TerrainCurriculum
  kwargs:
    max_grade_deg: 3.5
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
budget: null
hyperparameters:
  n_timesteps: 5000000
  policy: MlpPolicy
  n_envs: 512
  normalize: true
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
    randomize: true
  env_wrapper:
  - rollbot_gym.agents.residual.ResidualOnController:
      mass_scale: 0.1
      base_scale: 0.2
      tuning: null
      spring_bases: null
      spring_feedforward: null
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
      max_grade_deg: 3.5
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
curve: ppo_residual_nominalterrain_line_curve.csv
selected:
  model: best_model
  by: highest mean return on the run's evaluation episodes (its own evaluation seeds,
    11000-11009)
  at_timesteps: 499712
  run_timesteps: 5001216
  run_wall_time_s: 1408.6
  wall_time_note: two runs side by side on the 2 cores; wall_time_s is the run's time
    to this evaluation, from its TensorBoard log
