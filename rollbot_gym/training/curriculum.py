"""A terrain curriculum over the batched env's robots, as legged_gym's (Rudin et al. 2022).

legged_gym lays a grid of sub-terrains, a column per terrain type and a row per level of difficulty,
and moves each robot a row up when it solves its terrain and a row down when it fails. Here every
robot of the batch has a terrain type (:data:`TYPES`: a grade with its uphill direction drawn per
episode, or a relief on level ground; robot ``i`` takes type ``i mod 2``) and a level ``k`` of
``levels``: grade ``k / (levels - 1) * max_grade_deg`` or relief ``k / (levels - 1) * max_roughness``.
When an episode ends in the task's success the robot's level rises by one (from the top, to a random
level, as legged_gym sends the robots that solved the hardest terrain), when it fails it falls by one.
Robots start at random levels below ``start_levels``.

The new level reaches the robot at its next reset through
:meth:`~rollbot_gym.envs.vector.RollbotVectorEnv.set_ground_options`: the batched env resets a
robot in the step its episode ends, so a level takes effect an episode late. Each ended episode's
``info`` carries the level it ran at (``terrain_level``); :attr:`mean_level` is the batch's now.
It wraps the training env only (a ``vec_env_wrapper`` entry of a hyperparameter file); evaluation
runs the terrain ID's own draws.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

TYPES = ("slope", "rough")


class TerrainCurriculum(VecEnvWrapper):
    """The curriculum of the module docstring over ``venv`` (a batched terrain env, or wrappers over one)."""

    def __init__(
        self,
        venv: VecEnv,
        max_grade_deg: float = 3.0,
        max_roughness: float = 0.004,
        levels: int = 10,
        start_levels: int = 5,
        seed: int = 0,
    ):
        super().__init__(venv)
        if levels < 2 or not 1 <= start_levels <= levels:
            raise ValueError(f"levels must be >= 2 and start_levels in [1, levels], got {levels} and {start_levels}")
        self.max_grade_deg, self.max_roughness, self.levels = float(max_grade_deg), float(max_roughness), int(levels)
        self._rng = np.random.default_rng(seed)
        self.types = np.arange(self.num_envs) % len(TYPES)
        self.level = self._rng.integers(0, start_levels, self.num_envs)
        self._running = self.level.copy()  # the level each robot's current episode runs at

    @property
    def mean_level(self) -> float:
        return float(self.level.mean())

    def ground(self, robot: int) -> dict[str, float]:
        """Robot ``robot``'s ground at its level: the reset options of :mod:`rollbot_gym.sim.terrain`."""
        share = self.level[robot] / (self.levels - 1)
        if TYPES[self.types[robot]] == "slope":
            return {"grade_deg": share * self.max_grade_deg, "roughness": 0.0}
        return {"grade_deg": 0.0, "roughness": share * self.max_roughness}

    def _send(self, robots: np.ndarray) -> None:
        options = [self.ground(int(i)) for i in robots]
        self.venv.env_method("set_ground_options", options, indices=[int(i) for i in robots])

    def reset(self) -> VecEnvObs:
        self._send(np.arange(self.num_envs))
        self._running = self.level.copy()
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, dones, infos = self.venv.step_wait()
        ended = np.flatnonzero(dones)
        if len(ended):
            for i in ended:
                infos[i]["terrain_level"] = int(self._running[i])
                # The robot was reset in this step already, at the level its options held: its level until now.
                self._running[i] = self.level[i]
                if infos[i].get("is_success"):
                    top = self.level[i] == self.levels - 1
                    self.level[i] = self._rng.integers(0, self.levels) if top else self.level[i] + 1
                else:
                    self.level[i] = max(0, self.level[i] - 1)
            self._send(ended)  # from the episode after the one that began
        return observations, rewards, dones, infos
