"""rollbot_gym: Gymnasium/MuJoCo environments of a spherical robot rolled by four sliding masses.

Importing the package registers three robots, each in two versions (Gymnasium 1.x reads no plugin
entry points):

- ``rollbot_gym/RollbotNominal-v1``: no springs (report sec. 3.1);
- ``rollbot_gym/RollbotSpring-v1``: a fixed-stiffness spring in parallel with each mass actuator (3.2);
- ``rollbot_gym/RollbotVSS-v1``: springs with actuated bases, variable stiffness (3.3).

and one configuration, :data:`RECOMMENDED_ID`: the VSS robot that the energy study
(``docs/results/energy.md``) recommends for spending the least, springs of :data:`RECOMMENDED_KWARGS`
on self-locking spring-base drives, made to carry the spokes' loads (the controller's
``spring_bases="support"``, :mod:`rollbot_gym.control.controllers`). Its versions (:data:`LOCKING_VERSIONS`,
all on the current reward) are the study's picks: ``RollbotVSSLocking-v2`` (1600 N/m) since the
controller holds on the randomised robot, ``-v1`` (400 N/m) the first study's, kept for its agents.

``-v1`` is the current reward (:data:`rollbot_gym.sim.rewards.REWARD_V1`); ``-v0`` keeps the first
release's (:data:`~rollbot_gym.sim.rewards.REWARD_V0`) for reproducing its results. The version history
is in the docstring of :class:`rollbot_gym.envs.RollbotEnv`.

Two IDs put robots on slopes and rough ground (:data:`TERRAIN_IDS`, :mod:`rollbot_gym.sim.terrain`):
``rollbot_gym/RollbotNominalTerrain-v0`` and the recommended robot's ``rollbot_gym/RollbotVSSLockingTerrain-v0``
(:data:`RECOMMENDED_TERRAIN_ID`), each episode on a ground drawn from :data:`TERRAIN_KWARGS`.

``gymnasium.make("rollbot_gym:rollbot_gym/RollbotVSS-v1")`` imports the package itself, so it works
in fresh processes (e.g. ``SubprocVecEnv`` workers); ``gymnasium.register_envs(rollbot_gym)`` is the
idiom after ``import rollbot_gym``. Other projects can register variants of
``rollbot_gym.envs:RollbotEnv`` with their own keyword arguments.
"""

from typing import Any

from gymnasium.envs.registration import register, registry

from rollbot_gym import _moved
from rollbot_gym.sim.rewards import REWARD_V0

_moved.install()  # the flat module paths of 0.2 (rollbot_gym.shaping, ...) stay importable

__version__ = "0.3.0"

ENTRY_POINT = "rollbot_gym.envs:RollbotEnv"
VECTOR_ENTRY_POINT = "rollbot_gym.envs.vector:RollbotVectorEnv"
# No TimeLimit: the env truncates at its task's end, round(duration / dt) control steps, whatever
# the control step or the duration; a fixed step count would cut episodes at other control steps.
MAX_EPISODE_STEPS = None
ROBOTS_BY_NAME = {"Nominal": "nominal", "Spring": "spring", "VSS": "vss"}
VERSIONS = {"v0": REWARD_V0, "v1": {}}  # kwargs of each version on top of the constructor's defaults
LATEST = "v1"
#: The latest version's ID of each robot, mapped to its ``robot`` argument.
ENV_IDS = {f"rollbot_gym/Rollbot{name}-{LATEST}": robot for name, robot in ROBOTS_BY_NAME.items()}
#: ``robot`` argument -> the latest version's ID of that robot (:data:`ENV_IDS` turned round).
ROBOT_IDS = {robot: env_id for env_id, robot in ENV_IDS.items()}  # the latest version's ID of each robot
#: Every version's ID of each robot (``-v0`` and ``-v1``), mapped to its ``robot`` argument.
ALL_ENV_IDS = {
    f"rollbot_gym/Rollbot{name}-{version}": robot for version in VERSIONS for name, robot in ROBOTS_BY_NAME.items()
}

# The energy study's picks (docs/results/energy.md), on the current reward; not robots of ENV_IDS. v1: the
# first study's, when the servo's spring feed-forward made stiffer springs fight under randomisation;
# v2: the study run again with the controller that holds on the randomised robot.
_LOCKING = {"robot": "vss", "base_drive": "self_locking", "base_efficiency": 0.3}
#: The ``RollbotVSSLocking`` configurations by version: the kwargs each registers, on the v1 reward.
LOCKING_VERSIONS = {"v1": {**_LOCKING, "spring_stiffness": 400.0}, "v2": {**_LOCKING, "spring_stiffness": 1600.0}}
#: ``rollbot_gym/RollbotVSSLocking-<version>`` -> its version in :data:`LOCKING_VERSIONS`.
LOCKING_IDS = {f"rollbot_gym/RollbotVSSLocking-{version}": version for version in LOCKING_VERSIONS}
RECOMMENDED_VERSION = "v2"
#: The recommended robot's ID, the energy study's pick: ``rollbot_gym/RollbotVSSLocking-v2``.
RECOMMENDED_ID = f"rollbot_gym/RollbotVSSLocking-{RECOMMENDED_VERSION}"
#: The kwargs the recommended ID registers: the VSS robot with 1600 N/m springs on self-locking bases.
RECOMMENDED_KWARGS = LOCKING_VERSIONS[RECOMMENDED_VERSION]
# Slopes and rough ground (rollbot_gym.sim.terrain): each episode draws its grade, uphill direction and relief.
#: The ground every terrain ID draws from, on the v1 reward: a grade of 0-3 degrees and a relief of 0-3 mm RMS.
TERRAIN_KWARGS = {"grade_deg": (0.0, 3.0), "roughness": (0.0, 0.003)}
#: ``rollbot_gym/Rollbot<name>Terrain-v0`` -> the robot's kwargs: the nominal robot and the recommended one.
TERRAIN_IDS: dict[str, dict[str, Any]] = {
    "rollbot_gym/RollbotNominalTerrain-v0": {"robot": "nominal"},
    "rollbot_gym/RollbotVSSLockingTerrain-v0": dict(RECOMMENDED_KWARGS),
}
#: The recommended robot on terrain: ``rollbot_gym/RollbotVSSLockingTerrain-v0``.
RECOMMENDED_TERRAIN_ID = "rollbot_gym/RollbotVSSLockingTerrain-v0"
_KWARGS = {env_id: {"robot": robot, **VERSIONS[env_id.rpartition("-")[2]]} for env_id, robot in ALL_ENV_IDS.items()}
_KWARGS |= {env_id: {**VERSIONS[LATEST], **LOCKING_VERSIONS[version]} for env_id, version in LOCKING_IDS.items()}
_KWARGS |= {env_id: {**VERSIONS[LATEST], **robot, **TERRAIN_KWARGS} for env_id, robot in TERRAIN_IDS.items()}

#: Every ID this package registers: the robots' versions, the self-locking configurations and the terrain IDs.
REGISTERED_IDS = tuple(_KWARGS)

for _env_id, _kwargs in _KWARGS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point=ENTRY_POINT,
            vector_entry_point=VECTOR_ENTRY_POINT,
            max_episode_steps=MAX_EPISODE_STEPS,
            # Gymnasium 1.4's PassiveEnvChecker marks its first reset done before calling it, so a
            # first reset that raises (a bad option) broke every later step(); the test suite runs
            # gymnasium's and SB3's check_env on every robot and task instead.
            disable_env_checker=True,
            kwargs=_kwargs,
        )
