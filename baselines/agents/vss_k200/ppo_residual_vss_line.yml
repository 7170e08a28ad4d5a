# Migrated from the first release's files; trained before sidecars existed (its run.yml was not kept).
algo: ppo
env_id: rollbot_gym/RollbotVSS-v0
env_kwargs:
  task: line
  spring_stiffness: 200.0
vecnormalize: ppo_residual_vss_line_vecnormalize.pkl
wrapper:
  class: rollbot_gym.agents.residual.ResidualOnController
  kwargs:
    mass_scale: 0.1
    base_scale: 1.0
from_scratch: false
timesteps: 600064
seed: 0
wall_time_s: 728  # 600 000 steps at the 824 steps/s measured for this run (2 DummyVecEnv envs, 2-core machine)
