"""Episodes of many robots at once: one :class:`~rollbot_gym.envs.vector.RollbotVectorEnv` step per
control step for the whole set, scored as :func:`~rollbot_gym.agents.episodes.run_episode` scores one.

A study that plays hundreds of lines (the terrain study: grades x directions x policies) would spend
most of its time in Python's per-robot loop; here the policy acts on the batch of observations (the
controller and SB3's policies take ``(k, n)`` observations and per-robot memory) and MuJoCo steps the
batch on its own threads. Robot ``i`` is reset with ``seed = seeds[i]`` and ``options[i]``, so its
episode is the single env's ``reset(seed=seeds[i], options=options[i])`` episode (the vector env's
tests check that the two agree step by step).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rollbot_gym.agents.episodes import Episode, on_ground
from rollbot_gym.agents.spec import Policy
from rollbot_gym.envs.vector import RollbotVectorEnv


def _record(venv: RollbotVectorEnv, i: int, episode: Episode) -> None:
    reference = np.asarray(venv.reference(i)["position"], dtype=float)
    ground = venv.grounds[i]
    episode.positions.append(on_ground(venv.qpos[i], ground))
    episode.references.append(reference if ground is None else np.append(reference, ground.height(reference)))


def run_batch(
    venv: RollbotVectorEnv,
    policy: Policy,
    seeds: Sequence[int],
    options: Sequence[dict[str, Any] | None],
    deterministic: bool = True,
) -> list[Episode]:
    """One episode per robot of ``venv`` (``len(seeds) == venv.num_envs``), each until it terminates or
    truncates; the robots that end first wait (their autoreset is ignored) for the others."""
    n = venv.num_envs
    if len(seeds) != n or len(options) != n:
        raise ValueError(
            f"run_batch needs one seed and one options dict per robot ({n}), got {len(seeds)}, {len(options)}"
        )
    observation, _ = venv.reset(seed=list(seeds), options={"robot_options": list(options)})
    gravity = float(np.linalg.norm(venv.model.opt.gravity))
    masses = venv.body_masses(np.arange(n))[:, 1:].sum(axis=1)  # every body but the world's, per robot
    masses = np.broadcast_to(masses, (n,))
    episodes = [Episode(int(seeds[i]), float(masses[i]), gravity, venv.core.energy_model) for i in range(n)]
    for i in range(n):
        _record(venv, i, episodes[i])
    done = np.zeros(n, dtype=bool)
    state, start = None, np.ones(n, dtype=bool)
    keys: list[str] | None = None
    while not done.all():
        action, state = policy.predict(observation, state=state, episode_start=start, deterministic=deterministic)
        observation, reward, terminated, truncated, info = venv.step(action)
        start = np.zeros(n, dtype=bool)
        if keys is None:
            keys = [key for key in info if not key.startswith("_") and key != "physics_error"]
        for i in map(int, np.flatnonzero(~done)):
            step = {key: info[key][i] for key in keys}
            step["is_success"] = bool(step["is_success"])
            if "physics_error" in info and info["_physics_error"][i]:
                step["physics_error"] = info["physics_error"][i]
            episodes[i].rewards.append(float(reward[i]))
            episodes[i].infos.append(step)
            _record(venv, i, episodes[i])
        done |= terminated | truncated
    return episodes
