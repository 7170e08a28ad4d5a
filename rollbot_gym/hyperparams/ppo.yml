# PPO hyperparameters for rollbot_gym, in rl-zoo3's format (one section per env id): the package's
# file, which `rollbot-gym train --algo ppo` reads from any folder (--conf FILE names another), and
# `python -m rl_zoo3.train --gym-packages rollbot_gym --algo ppo --env <id> --conf-file <this file>`.
# Sized for the batched env on a 2-core CPU:
#   rollbot-gym train --algo ppo --env-id rollbot_gym/RollbotVSSLocking-v2 --vec-env batched --nthread 2
# 512 robots in one MuJoCo batch, 8 steps each per update: the same 4096 samples an update as 32
# robots x 128 steps, but drawn from 512 episodes, so each update sees more of the task; the
# learning page's "A faster recipe" (docs/results/learning.md) compares the two. The task is an env
# argument (rollbot-gym train --task, rl_zoo3 --env-kwargs task:"'goal'"); default line. The 5 ms
# physics step with 4 substeps keeps the 20 ms control step and is validated against the analytic
# model as the 2 ms one is (docs/results/validation.md).

rollbot_gym/RollbotNominal-v1: &ppo
  n_timesteps: 2000000
  policy: MlpPolicy
  n_envs: 512
  normalize: true            # observations and rewards; the stats are saved beside the model
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  n_steps: 8                 # per env: 4096 steps per update
  batch_size: 1024           # 4 minibatches an epoch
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
# (rollbot_gym.training.shaping.VecHoldingCost, 10 /J, training only), with which PPO learns from scratch to
# have the springs carry the loads (docs/results/learning.md, "Learning to use the springs"). The same
# entry on RollbotVSS-v1 with --env-kwargs spring_stiffness=200.0 trains the direct-drive agent.
# That study ran 32 robots x 128 steps (minibatch 256), which this section keeps.
rollbot_gym/RollbotVSSLocking-v1: &locking
  <<: *ppo
  n_envs: 32
  n_steps: 128
  batch_size: 256
  n_timesteps: 5000000
  vec_env_wrapper:
    - rollbot_gym.training.shaping.VecHoldingCost:
        weight: 10.0

# The stiffer recommended robot (1600 N/m) takes the same recipe, for 10 M steps (its curve is in the
# learning page's spring-learning table; the shipped agent baselines/agents/ppo_vsslocking_v2_line).
rollbot_gym/RollbotVSSLocking-v2:
  <<: *locking
  n_timesteps: 10000000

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
