env_wrapper:
- rollbot_gym.wrappers.ResidualOnController:
    base_scale: 1.0
    mass_scale: 0.1
