# SAC hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id).
# Read by scripts/train.py and by `python -m rl_zoo3.train --gym-packages rollbot_gym --algo sac
# --env <id> --conf-file baselines/sac.yml`. Sized for the batched env on a 2-core CPU
# (`--vec-env batched`): 32 robots, 2 gradient steps per batch of 32 transitions (a gradient step
# of the 256-unit networks costs about 30 ms on one core here; --hyperparams gradient_steps=4
# doubles the updates per sample).
# The task is an env argument (train.py --task, rl_zoo3 --env-kwargs task:"'goal'"); default line.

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
  # 256-unit networks: after 1.5 M steps on the VSS line the 128-unit ones tracked the benchmark lines
  # to 25.9 mm RMS, these to 8.7 mm (baselines/README.md, "Learning from scratch").
  policy_kwargs: "dict(net_arch=[256, 256])"

rollbot_gym/RollbotSpring-v1:
  <<: *sac

rollbot_gym/RollbotVSS-v1:
  <<: *sac

rollbot_gym/RollbotVSSLocking-v1:
  <<: *sac

rollbot_gym/RollbotVSSLocking-v2:
  <<: *sac
