# PPO hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id).
# Read by scripts/train.py and by `python -m rl_zoo3.train --gym-packages rollbot_gym --algo ppo
# --env <id> --conf-file baselines/ppo.yml`. Sized for a 2-core CPU: 2 envs, small MLPs.
# The task is an env argument (train.py --task, rl_zoo3 --env-kwargs task:"'goal'"); default line.

rollbot_gym/RollbotNominal-v0: &ppo
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 2
  normalize: true            # observations and rewards; the stats are saved beside the model
  n_steps: 1024              # per env: 2048 steps per update
  batch_size: 128
  n_epochs: 10
  gamma: 0.99                # 50 Hz control: a 2 s horizon
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

rollbot_gym/RollbotSpring-v0:
  <<: *ppo

rollbot_gym/RollbotVSS-v0:
  <<: *ppo
