"""A start from the analytic controller: behaviour cloning with DAgger, then PPO on the env's reward.

Example-guided reinforcement learning starts from a policy near a known good one and lets RL look
for a better one. :func:`clone` builds the training envs of a run (the batched env under the
section's VecEnv wrappers and ``VecNormalize``, as :func:`rollbot_gym.training.run.train` does) and a
PPO model of the section's networks, then for each of ``rounds`` rounds (DAgger, Ross et al. 2011):

1. plays ``steps`` control steps of every robot, each step's action the expert's with probability
   ``beta = beta_decay^round`` (1 in the first round) and the student's mean action otherwise, and
   labels every observation with the expert's action (the controller follows the episodes itself:
   it acts on the observations alone, whoever drives);
2. fits the actor's mean to the expert's actions over everything gathered so far (mean squared
   error), and the critic to the discounted returns of the env's normalised reward on the rounds'
   episodes, so that PPO's first updates start from a value that knows what the policy earns.

The observations are normalised with the statistics gathered over all rounds, the ones saved
beside the model. The model is saved as a run saves one (``<name>.zip``, the statistics, and a
sidecar with ``from_scratch: false`` and the cloning's record under ``start``), so that
``rollbot-gym train --resume <name>.zip`` fine-tunes it on the env's own reward, and the benchmark
and the videos load it as any agent. ``rollbot-gym clone`` is this function behind argparse.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from rollbot_gym.agents.saved import vecnormalize_path
from rollbot_gym.agents.sidecar import sidecar_path
from rollbot_gym.agents.spec import load_policy
from rollbot_gym.training import atomic, set_torch_threads
from rollbot_gym.training.envs import training_envs
from rollbot_gym.training.experiment import Experiment


@dataclass(frozen=True)
class CloningPlan:
    """How much to gather and fit (module docstring)."""

    expert: str = "controller"  # a policy spec (rollbot_gym.agents.spec.load_policy)
    rounds: int = 3
    steps: int = 600  # control steps of every robot per round: about an episode of the line task
    beta_decay: float = 0.5
    epochs: int = 10
    batch_size: int = 4096
    learning_rate: float = 1e-3
    value_horizon: int = 300  # control steps at a round's end left out of the critic's targets (cut returns)


@dataclass
class Cloned:
    """What :func:`clone` wrote and measured."""

    model_path: Path
    sidecar: dict[str, Any]
    rounds: list[dict[str, float]]


def _returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Discounted returns ``(T, n)`` of each robot's rewards, cut at each episode's end."""
    out = np.zeros_like(rewards)
    following = np.zeros(rewards.shape[1])
    for t in range(len(rewards) - 1, -1, -1):
        following = rewards[t] + gamma * following * (1.0 - dones[t])
        out[t] = following
    return out


def _fit(model: PPO, data: dict[str, np.ndarray], plan: CloningPlan, rng: np.random.Generator) -> dict[str, float]:
    """Fit the actor's mean to the expert's actions and the critic to the returns (``nan``: none) by Adam."""
    policy = model.policy
    obs = th.as_tensor(data["observations"], dtype=th.float32)
    target = th.as_tensor(data["actions"], dtype=th.float32)
    returns = th.as_tensor(data["returns"], dtype=th.float32)
    has_return = ~th.isnan(returns)
    optimizer = th.optim.Adam(policy.parameters(), lr=plan.learning_rate)
    actor_loss = value_loss = th.zeros(())
    for _ in range(plan.epochs):
        order = th.as_tensor(rng.permutation(len(obs)))
        for pick in order.split(plan.batch_size):
            actor = policy.mlp_extractor.forward_actor(_features(policy, obs[pick], policy.pi_features_extractor))
            actor_loss = th.mean((policy.action_net(actor) - target[pick]) ** 2)
            critic = policy.mlp_extractor.forward_critic(_features(policy, obs[pick], policy.vf_features_extractor))
            mask = has_return[pick]
            values = policy.value_net(critic)[:, 0]
            value_loss = th.mean((values[mask] - returns[pick][mask]) ** 2) if bool(mask.any()) else th.zeros(())
            optimizer.zero_grad()
            (actor_loss + 0.5 * value_loss).backward()
            optimizer.step()
    return {"actor_mse": float(actor_loss.detach()), "value_mse": float(value_loss.detach())}


def _features(policy: Any, observations: th.Tensor, extractor: Any) -> th.Tensor:
    """The features one of the policy's extractors gives (one tensor: the extractors here are not shared)."""
    return cast(th.Tensor, policy.extract_features(observations, extractor))


def _student(model: PPO, observations: np.ndarray) -> np.ndarray:
    """The student's mean actions on normalised ``observations``, clipped to the action space."""
    with th.no_grad():
        actions = model.policy.get_distribution(th.as_tensor(observations, dtype=th.float32)).mode().numpy()
    return np.clip(actions, -1.0, 1.0)


def clone(experiment: Experiment, plan: CloningPlan = CloningPlan(), progress=None) -> Cloned:
    """Clone ``plan.expert`` into a PPO model of ``experiment``'s section, on its batched training
    envs (``experiment.vec_env`` must be ``"batched"``, its ``algo`` ``"ppo"``), seeded from its seed;
    writes the model, its statistics and its sidecar to its run folder as ``<name>.zip``.
    ``progress(round_record)``, where given, is called after each round."""
    if experiment.algo != "ppo" or experiment.vec_env != "batched":
        raise ValueError(
            f"cloning fits a PPO model on the batched env, not {experiment.algo!r} on {experiment.vec_env!r}"
        )
    started = time.perf_counter()
    set_torch_threads(experiment.torch_threads)
    recipe = experiment.resolve()
    hyper, seed, env_kwargs, out, name = recipe.hyper, experiment.seed, recipe.env_kwargs, recipe.out, recipe.name
    out.mkdir(parents=True, exist_ok=True)
    venv = training_envs(recipe, seed, out / "monitor")
    normalizer = cast(VecNormalize, venv)  # the outermost layer (cloning needs the section's normalize)
    if not isinstance(venv, VecNormalize):
        venv.close()
        raise ValueError("cloning normalises observations as the run will: the section must set normalize")
    try:
        model = PPO(env=venv, seed=seed, device="cpu", **hyper.algo_kwargs)
        expert = load_policy(plan.expert, gym.make(experiment.env_id, **env_kwargs))
        rng = np.random.default_rng(seed)
        n = venv.num_envs
        gathered: dict[str, list[np.ndarray]] = {"raw": [], "actions": [], "rewards": [], "dones": []}
        records = []
        venv.reset()
        raw = cast(np.ndarray, normalizer.get_original_obs())
        state, starts = None, np.ones(n, dtype=bool)
        for round_number in range(plan.rounds):
            beta = plan.beta_decay**round_number
            raws, actions, rewards, dones, successes = [], [], [], [], []
            for _ in range(plan.steps):
                expert_action, state = expert.predict(raw, state=state, episode_start=starts, deterministic=True)
                expert_action = np.asarray(expert_action, dtype=np.float32)
                drive = expert_action
                if beta < 1.0:
                    student = _student(model, cast(np.ndarray, normalizer.normalize_obs(raw)))
                    drive = np.where((rng.uniform(size=n) < beta)[:, None], expert_action, student)
                raws.append(raw.astype(np.float32))
                actions.append(expert_action)
                _, _, done, infos = venv.step(drive)
                rewards.append(normalizer.get_original_reward().copy())
                dones.append(done.copy())
                successes += [bool(infos[i].get("is_success")) for i in np.flatnonzero(done)]
                raw, starts = cast(np.ndarray, normalizer.get_original_obs()), done
            for key, value in (("raw", raws), ("actions", actions), ("rewards", rewards), ("dones", dones)):
                gathered[key].append(np.stack(value))
            data = _dataset(gathered, normalizer, model.gamma, plan.value_horizon)
            record = {"round": round_number, "beta": beta, "samples": len(data["observations"])}
            record["episodes"] = len(successes)
            record["success"] = float(np.mean(successes)) if successes else float("nan")
            record |= _fit(model, data, plan, rng)
            records.append(record)
            if progress is not None:
                progress(record)
        wall = time.perf_counter() - started
        model_path = atomic.save_model(model, out / f"{name}.zip")
        statistics = atomic.save_vecnormalize(normalizer, vecnormalize_path(model_path))
        sidecar = recipe.sidecar_entries() | {
            "vecnormalize": statistics.name,
            "curve": None,
            "from_scratch": False,
            "wall_time_s": round(wall, 1),
            "start": {
                "cloned_from": plan.expert,
                "rounds": records,
                "env_steps": int(plan.rounds * plan.steps * n),
                "plan": {key: getattr(plan, key) for key in plan.__dataclass_fields__},
            },
        }
        atomic.write_yaml(sidecar_path(model_path), sidecar)
    finally:
        venv.close()
    return Cloned(model_path, sidecar, records)


def _dataset(
    gathered: dict[str, list[np.ndarray]], normalizer: Any, gamma: float, horizon: int
) -> dict[str, np.ndarray]:
    """Every round's samples, flat: observations normalised with the statistics as they stand now, the
    expert's actions, and the returns of the normalised reward (``nan`` in each round's last ``horizon``
    steps, whose returns the round's end cuts short)."""
    observations, actions, returns = [], [], []
    for raw, action, reward, done in zip(
        gathered["raw"], gathered["actions"], gathered["rewards"], gathered["dones"], strict=True
    ):
        scaled = normalizer.normalize_reward(reward) if normalizer.norm_reward else reward
        ret = _returns(scaled, done, gamma)
        ret[max(0, len(ret) - horizon) :] = np.nan
        observations.append(normalizer.normalize_obs(raw.reshape(-1, raw.shape[-1])))
        actions.append(action.reshape(-1, action.shape[-1]))
        returns.append(ret.reshape(-1))
    return {
        "observations": np.concatenate(observations).astype(np.float32),
        "actions": np.concatenate(actions),
        "returns": np.concatenate(returns).astype(np.float32),
    }
