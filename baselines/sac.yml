# SAC hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id).
# Read by scripts/train.py and by `python -m rl_zoo3.train --gym-packages rollbot_gym --algo sac
# --env <id> --conf-file baselines/sac.yml`. Sized for a 2-core CPU.
# The task is an env argument (train.py --task, rl_zoo3 --env-kwargs task:"'goal'"); default line.

rollbot_gym/RollbotNominal-v0: &sac
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1              # every vector step (2 transitions with 2 envs) ...
  gradient_steps: 1          # ... one gradient step
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"

rollbot_gym/RollbotSpring-v0:
  <<: *sac

rollbot_gym/RollbotVSS-v0:
  <<: *sac
