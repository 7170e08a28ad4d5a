"""rollbot_gym: Gymnasium/MuJoCo environments of a spherical robot rolled by four sliding masses.

Importing the package registers three environments (Gymnasium 1.x reads no plugin entry points):

- ``rollbot_gym/RollbotNominal-v0``: no springs (report sec. 3.1);
- ``rollbot_gym/RollbotSpring-v0``: a fixed-stiffness spring in parallel with each mass actuator (3.2);
- ``rollbot_gym/RollbotVSS-v0``: springs with actuated bases, variable stiffness (3.3).

``gymnasium.make("rollbot_gym:rollbot_gym/RollbotVSS-v0")`` imports the package itself, so it works
in fresh processes (e.g. ``SubprocVecEnv`` workers); ``gymnasium.register_envs(rollbot_gym)`` is the
idiom after ``import rollbot_gym``. Other projects can register variants of
``rollbot_gym.envs:RollbotEnv`` with their own keyword arguments.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENTRY_POINT = "rollbot_gym.envs:RollbotEnv"
VECTOR_ENTRY_POINT = "rollbot_gym.envs.vector:RollbotVectorEnv"
MAX_EPISODE_STEPS = 1000  # 20 s at the default 50 Hz control rate: the longest task episode
ENV_IDS = {
    "rollbot_gym/RollbotNominal-v0": "nominal",
    "rollbot_gym/RollbotSpring-v0": "spring",
    "rollbot_gym/RollbotVSS-v0": "vss",
}

for _env_id, _robot in ENV_IDS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point=ENTRY_POINT,
            vector_entry_point=VECTOR_ENTRY_POINT,
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs={"robot": _robot},
        )
