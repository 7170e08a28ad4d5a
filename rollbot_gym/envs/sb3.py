"""Stable-Baselines3 ``VecEnv`` over the batched :class:`~rollbot_gym.envs.vector.RollbotVectorEnv`.

SB3 resets a finished environment inside the same step and hands back its last observation as
``info["terminal_observation"]``; the adapter runs the vector env with
``AutoresetMode.SAME_STEP`` and translates. Wrap it in ``VecMonitor`` for SB3's episode logging
(and ``VecNormalize`` as usual)::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    env = VecMonitor(RollbotSb3VecEnv(64, robot="vss"))
    PPO("MlpPolicy", env).learn(100_000)

Episodes end with their task, as the single env's (``max_episode_steps`` may cut them sooner).
``set_options`` gives each robot its own task options at the next ``reset``; ``get_attr`` answers
each robot's ``task`` from that robot, the shared configuration from the one template env, and
refuses per-robot state the batch does not hold as env attributes (``data``, ``setpoint``, ...).

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from rollbot_gym.envs.vector import RollbotVectorEnv

# Attributes of RollbotEnv that every robot of the batch shares: the template answers for all.
SHARED_ATTRIBUTES = frozenset({
    "config", "robot", "energy_model", "weights", "energy_weight", "tracking_weight", "distance_weight",
    "velocity_weight", "motor_constant", "base_drive", "base_efficiency", "energy_meter", "randomize",
    "reset_noise_scale", "render_mode", "render_reference", "params", "layout", "servo", "observer",
    "observation_structure", "observation_space", "action_space", "dt", "frame_skip", "metadata",
})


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
        for i, item in enumerate(infos):
            item["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                item["terminal_observation"] = info["final_obs"][i]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """Each robot's ``task``, or an attribute all robots share (:data:`SHARED_ATTRIBUTES`)."""
        indices = self._indices(indices)
        if attr_name == "task":
            return [self.venv.tasks[i] for i in indices]
        if attr_name not in SHARED_ATTRIBUTES:
            raise AttributeError(f"RollbotSb3VecEnv holds no per-robot env objects: {attr_name!r} is not one of "
                                 f"the attributes its robots share ({sorted(SHARED_ATTRIBUTES)}) nor 'task'")
        value = getattr(self.venv.template, attr_name)
        return [value for _ in indices]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError("RollbotSb3VecEnv shares one configuration across robots; set attributes at construction")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError("RollbotSb3VecEnv has no per-robot env objects to call methods on")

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
        if key.startswith("_") or key == "final_obs":
            continue
        column = values.tolist() if values.ndim == 1 and values.dtype != object else list(values)
        mask = info.get(f"_{key}")
        if mask is None or mask.all():
            for item, value in zip(out, column):
                item[key] = value
        else:
            for i in np.flatnonzero(mask):
                out[i][key] = column[i]
    return out
