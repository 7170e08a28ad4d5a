# A diagnostic, not a recipe: PPO sets only the four spring-base setpoints, while the COM-shift
# controller drives the masses (rollbot_gym.agents.residual.ResidualOnController with mass_scale 0 and the
# bases' whole span on top of the controller's bases at home). Tracking is then solved, so the
# runs show whether a learner finds the springs' saving at all (docs/results/learning.md, "Learning
# to use the springs"). With and without the holding-power shaping:
#   rollbot-gym train --algo ppo --conf ppo_bases_only \
#       --env-id rollbot_gym/RollbotVSSLocking-v1 --task line --seed 1000 --timesteps 400000 \
#       --eval-freq 50000 --eval-episodes 10 [--hyperparams "vec_env_wrapper=[...]"]

rollbot_gym/RollbotVSSLocking-v1: &bases_only
  n_timesteps: 400000
  policy: MlpPolicy
  n_envs: 8
  normalize: true
  env_kwargs:
    timestep: 0.005
    frame_skip: 4
  env_wrapper:
    - rollbot_gym.agents.residual.ResidualOnController:
        mass_scale: 0.0
        base_scale: 1.0
        spring_bases: home
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  target_kl: 0.03
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh)"

rollbot_gym/RollbotVSS-v1:
  <<: *bases_only
