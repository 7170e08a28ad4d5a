# PPO on slopes and rough ground (the terrain IDs), in rl-zoo3's format: the recipe of the terrain
# study (docs/results/learning.md, "On slopes and rough ground"). The batched env's 512 robots x 8
# steps an update as in ppo.yml, with domain randomisation on, and a terrain curriculum
# (rollbot_gym.training.curriculum.TerrainCurriculum: half the robots on grades, half on reliefs, each
# a level up on success and down on failure), on the env's own reward: the flat recipe's holding cost
# (rollbot_gym.training.shaping.VecHoldingCost at 10 /J) is left out, since on a grade the stretched
# springs' holding power is watts, and charged ten times over it outweighed the tracking terms (a
# start from the controller lost its lines to it in a first run). The levers of the study are
# --env-kwargs history=N (the last N observations), the asymmetric critic (--env-kwargs
# observe_terrain=True --hyperparams policy=rollbot_gym.training.asymmetric.AsymmetricActorCriticPolicy),
# and a start from the controller (rollbot-gym clone, then rollbot-gym train --resume).
#   rollbot-gym train --algo ppo --conf ppo_terrain --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 \
#       --vec-env batched --nthread 2

rollbot_gym/RollbotVSSLockingTerrain-v0: &terrain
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
  learning_rate: 0.0003
  clip_range: 0.2
  target_kl: 0.03
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)"
  vec_env_wrapper:
    - rollbot_gym.training.curriculum.TerrainCurriculum:
        max_grade_deg: 3.0
        max_roughness: 0.004
        levels: 10
        start_levels: 5

# The nominal robot holds steeper grades (docs/theory/terrain.md): its curriculum reaches 3.5 degrees.
rollbot_gym/RollbotNominalTerrain-v0:
  <<: *terrain
  vec_env_wrapper:
    - rollbot_gym.training.curriculum.TerrainCurriculum:
        max_grade_deg: 3.5
        max_roughness: 0.004
        levels: 10
        start_levels: 5

