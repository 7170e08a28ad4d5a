"""Stable-Baselines3 ``VecEnv`` over the batched :class:`~rollbot_gym.envs.vector.RollbotVectorEnv`.

SB3 resets a finished environment inside the same step, hands back its last observation as
``info["terminal_observation"]`` beside that step's ``info``, and keeps the reset's ``info`` in
``reset_infos``; the adapter runs the vector env with ``AutoresetMode.SAME_STEP`` (which returns the
reset's ``info`` and the step's in ``info["final_info"]``, as Gymnasium's) and translates. Wrap it
in ``VecMonitor`` for SB3's episode logging (and ``VecNormalize`` as usual)::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    env = VecMonitor(RollbotSb3VecEnv(64, robot="vss"))
    PPO("MlpPolicy", env).learn(100_000)

Episodes end with their task, as the single env's (``max_episode_steps`` may cut them sooner).
``set_options`` gives each robot its own task options at the next ``reset``. ``get_attr`` and
``env_method`` answer per robot, as a ``DummyVecEnv`` of :class:`~rollbot_gym.envs.RollbotEnv` would:
each robot's ``task`` and ``setpoint``, ``env_method("reference")``, and the configuration all
robots share (:data:`SHARED_ATTRIBUTES`: one :class:`~rollbot_gym.sim.core.RobotCore`); they refuse
what the batch does not hold per robot (``data``, ...).

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from rollbot_gym.envs.vector import RollbotVectorEnv
from rollbot_gym.sim import core

# Attributes of RollbotEnv that every robot of the batch shares: the core's, and the spaces and
# constants of one robot.
SHARED_ATTRIBUTES = frozenset(core.SHARED_ATTRIBUTES) | {
    "render_mode",
    "observation_space",
    "action_space",
    "dt",
    "frame_skip",
    "metadata",
}
_SINGLE = {"observation_space": "single_observation_space", "action_space": "single_action_space"}


class RollbotSb3VecEnv(VecEnv):
    """``num_envs`` robots in one MuJoCo batch, as an SB3 ``VecEnv``; kwargs as :class:`RollbotVectorEnv`."""

    def __init__(self, num_envs: int, **env_kwargs: Any):
        self.venv = RollbotVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        self.render_mode = None
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else self._seeds
        own = [dict(options) if options else None for options in self._options]  # one per robot (SB3)
        obs, info = self.venv.reset(seed=seeds, options={"robot_options": own} if any(own) else None)
        self.reset_infos = _split(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        infos = _split(info, self.num_envs)
        dones = terminated | truncated
        if dones.any():  # SB3's order: the step's info for the robot that ended, its reset's aside
            finals = _split(info["final_info"], self.num_envs)
            for i in np.flatnonzero(dones):
                self.reset_infos[i], infos[i] = infos[i], finals[i]
                infos[i]["terminal_observation"] = info["final_obs"][i]
        for j, item in enumerate(infos):
            item["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """Each robot's ``task`` or ``setpoint``, or an attribute all robots share (:data:`SHARED_ATTRIBUTES`)."""
        indices = self._indices(indices)
        venv = self.venv
        if attr_name == "task":
            return [venv.tasks[i] for i in indices]
        if attr_name == "setpoint":
            return [venv.setpoint(i) for i in indices]
        if attr_name not in SHARED_ATTRIBUTES:
            raise AttributeError(
                f"RollbotSb3VecEnv holds no per-robot env objects: {attr_name!r} is not one of "
                f"the attributes its robots share ({sorted(SHARED_ATTRIBUTES)}), 'task' or 'setpoint'"
            )
        if attr_name in _SINGLE:
            value = getattr(venv, _SINGLE[attr_name])
        elif attr_name in core.SHARED_ATTRIBUTES:
            value = getattr(venv.core, attr_name)
        else:
            value = getattr(venv, attr_name)
        return [value for _ in indices]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError("RollbotSb3VecEnv shares one configuration across robots; set attributes at construction")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """``"reference"``, each robot's reference at its step, and ``"set_ground_options"``, each
        robot's ground from its next reset on (:meth:`RollbotVectorEnv.set_ground_options`, one
        options dict per robot of ``indices``); no other method has a per-robot object."""
        if method_name == "set_ground_options":
            robots = list(self._indices(indices))
            self.venv.set_ground_options(robots, *method_args, **method_kwargs)
            return [None] * len(robots)
        if method_name != "reference":
            raise AttributeError(
                f"RollbotSb3VecEnv has no per-robot env objects: of RollbotEnv's methods it "
                f"answers only 'reference' and 'set_ground_options', not {method_name!r}"
            )
        return [self.venv.reference(i, *method_args, **method_kwargs) for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def _indices(self, indices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else list(indices)


def _split(info: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's batched info dict (arrays plus ``_key`` masks) as SB3's list of dicts.

    Scalars become Python scalars (``tolist``); rows of 2-D arrays stay arrays.
    """
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, values in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        column = values.tolist() if values.ndim == 1 and values.dtype != object else list(values)
        mask = info.get(f"_{key}")
        if mask is None or mask.all():
            for item, value in zip(out, column, strict=True):
                item[key] = value
        else:
            for i in np.flatnonzero(mask):
                out[i][key] = column[i]
    return out
