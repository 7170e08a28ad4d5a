# PPO hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id).
# Read by scripts/train.py and by `python -m rl_zoo3.train --gym-packages rollbot_gym --algo ppo
# --env <id> --conf-file baselines/ppo.yml`. Sized for the batched env on a 2-core CPU:
#   python scripts/train.py --algo ppo --env-id rollbot_gym/RollbotNominal-v1 --vec-env batched
# 32 robots in one MuJoCo batch; many small minibatch steps per sample (the env, not the network,
# is the cost here). The task is an env argument (train.py --task, rl_zoo3 --env-kwargs
# task:"'goal'"); default line. The 5 ms physics step with 4 substeps keeps the 20 ms control
# step at 40 % of the physics cost; it is validated against the analytic model as the 2 ms one is
# (README, "Validation").

rollbot_gym/RollbotNominal-v1: &ppo
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 32
  normalize: true            # observations and rewards; the stats are saved beside the model
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  n_steps: 128               # per env: 4096 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99                # 50 Hz control: a 2 s horizon
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  target_kl: 0.03            # many epochs: stop an update that moves the policy too far
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

rollbot_gym/RollbotSpring-v1:
  <<: *ppo

rollbot_gym/RollbotVSS-v1:
  <<: *ppo

# The self-locking VSS robot exists to save energy: its section charges the holding power once more
# (rollbot_gym.shaping.VecHoldingCost, 10 /J, training only), with which PPO learns from scratch to
# have the springs carry the loads (baselines/README.md, "Learning to use the springs"). The same
# entry on RollbotVSS-v1 with --env-kwargs spring_stiffness=200.0 trains the direct-drive agent.
rollbot_gym/RollbotVSSLocking-v1: &locking
  <<: *ppo
  n_timesteps: 5000000
  vec_env_wrapper:
    - rollbot_gym.shaping.VecHoldingCost:
        weight: 10.0

# The stiffer recommended robot (1600 N/m) takes the same recipe; no agent has been trained on it yet.
rollbot_gym/RollbotVSSLocking-v2:
  <<: *locking

# The first release's reward; kept so that its agents can be retrained as they were.
rollbot_gym/RollbotNominal-v0: &ppo_v0
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 2
  normalize: true
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

rollbot_gym/RollbotSpring-v0:
  <<: *ppo_v0

rollbot_gym/RollbotVSS-v0:
  <<: *ppo_v0
