"""Stable-Baselines3 ``VecEnv`` over the batched :class:`~rollbot_gym.envs.vector.RollbotVectorEnv`.

SB3 resets a finished environment inside the same step and hands back its last observation as
``info["terminal_observation"]``; the adapter runs the vector env with
``AutoresetMode.SAME_STEP`` and translates. Wrap it in ``VecMonitor`` for SB3's episode logging
(and ``VecNormalize`` as usual)::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    env = VecMonitor(RollbotSb3VecEnv(64, robot="vss"))
    PPO("MlpPolicy", env).learn(100_000)

Requires stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from rollbot_gym.envs.vector import RollbotVectorEnv


class RollbotSb3VecEnv(VecEnv):
    """``num_envs`` robots in one MuJoCo batch, as an SB3 ``VecEnv``; kwargs as :class:`RollbotVectorEnv`."""

    def __init__(self, num_envs: int, **env_kwargs: Any):
        self.venv = RollbotVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **env_kwargs)
        self.render_mode = None
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else self._seeds
        options = self._options[0] if self._options and self._options[0] else None
        obs, info = self.venv.reset(seed=seeds, options=options)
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
        return [getattr(self.venv.template, attr_name) for _ in self._indices(indices)]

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
