# PPO as a residual on the COM-shift controller (rollbot_gym.agents.residual.ResidualOnController): the
# robot gets controller(obs) + scale * action, so a zero policy already tracks. Same layout as
# ppo.yml; the wrapper is rl-zoo3's env_wrapper entry, recorded beside the saved agent
# (<name>_wrapper.yml) so that the benchmark replays it. --conf takes the package's file by name:
#   rollbot-gym train --algo ppo --conf ppo_residual \
#       --env-id rollbot_gym/RollbotVSS-v1 --task line --env-kwargs spring_stiffness=200.0

rollbot_gym/RollbotVSS-v1: &residual
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 2
  normalize: true
  env_wrapper:
    - rollbot_gym.agents.residual.ResidualOnController:
        mass_scale: 0.1    # 1 cm of mass setpoint per unit action: corrections, not a new steering law
        base_scale: 1.0    # the spring bases' whole span: the controller leaves them at home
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
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

rollbot_gym/RollbotNominal-v1:
  <<: *residual

rollbot_gym/RollbotSpring-v1:
  <<: *residual

# Issue 12's learned agent: a residual on the support schedule of the first recommended robot (400 N/m
# springs on self-locking bases). Energy is weighted 30 /J so that the few joules per line the screws
# draw weigh against tracking (v1's 1 /J makes them a small share of the return); the benchmark
# reports J/m, not this reward. base_scale 0.2 lets the agent move a base up to 10 mm off the
# schedule: enough to leave small load changes to the mass motors, whose copper loss is quadratic.
# The residual starts on the best analytic schedule (support_fraction 0.9), with a smaller learning
# rate and initial noise than the other sections; its runs are the learning page's residual table
# (docs/results/learning.md, "Residuals on the analytic schedules").
#   rollbot-gym train --algo ppo --conf ppo_residual --env-id rollbot_gym/RollbotVSSLocking-v1 --task line
rollbot_gym/RollbotVSSLocking-v1:
  <<: *residual
  n_timesteps: 1000000
  n_envs: 4
  n_steps: 512
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
    energy_weight: 30.0
  env_wrapper:
    - rollbot_gym.agents.residual.ResidualOnController:
        mass_scale: 0.1
        base_scale: 0.2
        spring_bases: support
        support_fraction: 0.9
  learning_rate: 0.0001
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"
