# SAC hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id): the package's
# file, which `rollbot-gym train --algo sac` reads from any folder, and
# `python -m rl_zoo3.train --gym-packages rollbot_gym --algo sac --env <id> --conf-file <this file>`.
# Sized for the batched env on a 2-core CPU (`--vec-env batched`): 32 robots, 2 gradient steps per
# batch of 32 transitions (--hyperparams gradient_steps=4 doubles the updates per sample; a gradient
# step of the 256-unit networks is what a run's wall time goes to). The task is an env argument
# (rollbot-gym train --task, rl_zoo3 --env-kwargs task:"'goal'"); default line.

rollbot_gym/RollbotNominal-v1: &sac
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 32
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  learning_rate: 0.0003
  buffer_size: 1000000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.99
  tau: 0.005
  train_freq: 1              # every vector step (32 transitions) ...
  gradient_steps: 2          # ... 2 gradient steps: one per 16 transitions
  ent_coef: auto
  # 256-unit networks: the 128-unit ones never met the line targets (docs/results/learning.md,
  # "Learning from scratch").
  policy_kwargs: "dict(net_arch=[256, 256])"

rollbot_gym/RollbotSpring-v1:
  <<: *sac

rollbot_gym/RollbotVSS-v1:
  <<: *sac

rollbot_gym/RollbotVSSLocking-v1:
  <<: *sac

rollbot_gym/RollbotVSSLocking-v2:
  <<: *sac
