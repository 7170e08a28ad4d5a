# PPO as a residual on the slope-aware controller, on slopes and rough ground: the robot gets
# controller(obs) + scale * action (rollbot_gym.agents.residual.ResidualOnController; in the batched
# training env its VecEnv twin), so a zero policy is the controller, which holds the grades up to 80 %
# of the holding limit; PPO looks for what it leaves. The recipe is ppo_terrain.yml's
# (512 robots x 8 steps, randomisation, the terrain curriculum) with the residual's scales: 1 cm of
# mass setpoint and 10 mm of spring base per unit action. null: the controller's defaults for the
# env (the slope tuning and the robot's own spring-base schedule). The study's row "from the
# controller, residual" (docs/results/learning.md, "On slopes and rough ground").
#   rollbot-gym train --algo ppo --conf ppo_terrain_residual \
#       --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 --vec-env batched --nthread 2

rollbot_gym/RollbotVSSLockingTerrain-v0: &residual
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
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)"
  vec_env_wrapper:
    - rollbot_gym.training.curriculum.TerrainCurriculum:
        max_grade_deg: 3.0
        max_roughness: 0.004
        levels: 10
        start_levels: 5

rollbot_gym/RollbotNominalTerrain-v0:
  <<: *residual
  vec_env_wrapper:
    - rollbot_gym.training.curriculum.TerrainCurriculum:
        max_grade_deg: 3.5
        max_roughness: 0.004
        levels: 10
        start_levels: 5
